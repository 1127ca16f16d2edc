use codegen_macros::metric;

// g[x,x] g[y,y] - g[x,y]^2 = 0: the metric has no inverse.
#[metric(
    coordinates = "t x y",
    g = "g[t,t] = -1; g[x,x] = 1; g[y,y] = 1; g[x,y] = 1",
)]
struct Degenerate;

fn main() {}
