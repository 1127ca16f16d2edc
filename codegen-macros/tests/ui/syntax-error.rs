// Two syntax errors in two arguments, plus an unknown key: all three in one build.
use codegen_macros::metric;

#[metric(
    coordinates = "t r",
    let = "f = (1 - 2/r",
    g = "g[t,t] = -f; g[r,r] = 1 / f *",
    colour = "red",
)]
struct Broken;

fn main() {}
