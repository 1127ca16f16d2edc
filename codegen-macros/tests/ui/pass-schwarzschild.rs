// The inline form, used like a generated module: the kernels and the trait.
use codegen_macros::metric;
use kernels::Spacetime;

#[metric(
    coordinates = "t r theta phi",
    parameters = "M",
    g = "g[t,t] = -(1 - 2 M / r)
         g[r,r] = 1 / (1 - 2 M / r)
         g[theta,theta] = r^2
         g[phi,phi] = r^2 sin(theta)^2",
    capture = "r < 2 M"
)]
pub struct Schwarzschild;

fn main() {
    let bh = Schwarzschild {
        params: schwarzschild::SchwarzschildParams { M: 1.0 },
    };
    let (r, m) = (10.0, 1.0);
    let gamma = bh.christoffel(&[0.0, r, 1.0, 0.0]);
    // Γ^r_θθ = −(r − 2M).
    assert!(
        (gamma[1][2][2] + (r - 2.0 * m)).abs() < 1e-12,
        "{}",
        gamma[1][2][2]
    );
    assert!(bh.is_captured(&[0.0, 1.5, 1.0, 0.0]));
    assert_eq!(schwarzschild::COORDINATES, ["t", "r", "theta", "phi"]);
}
