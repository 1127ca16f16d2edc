//! `metricgen`: metric files in, curvature and kernels out.
fn main() {
    eprintln!("error: not implemented yet");
    std::process::exit(1);
}
