use codegen_macros::metric;

#[metric(
    coordinates = "t r theta phi",
    parameters = "M",
    g = "g[t,t] = -(1 - 2 M / r)
         g[rho,rho] = 1 / (1 - 2 M / r)",
)]
struct Schwarzschild;

fn main() {}
