use codegen_macros::metric;

#[metric(
    coordinates = "t r theta phi",
    functions = "f(r)",
    g = "g[t,t] = -f
         g[r,r] = 1 / f
         g[theta,theta] = r^2
         g[phi,phi] = r^2 sin(theta)^2",
    numeric = "f = crate::f",
)]
struct Opaque;

fn f(r: f64) -> f64 {
    1.0 - 2.0 / r
}

fn main() {}
