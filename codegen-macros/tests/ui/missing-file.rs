use codegen_macros::metric;

#[metric(file = "metrics/no-such.metric")]
struct Missing;

fn main() {}
