use codegen_macros::metric;

#[metric(
    coordinates = "t x",
    g = "g[t,t] = -1; g[x,x] = 1
         g[t,x] = 1/2; g[x,t] = 1/3",
)]
struct Sheared;

fn main() {}
