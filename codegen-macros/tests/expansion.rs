//! The file form in a normal crate: the same numbers as the checked-in module, and the trait.

use codegen_macros::metric;
use kernels::Spacetime;

/// Schwarzschild from the kernels crate's own metric file.
#[metric(file = "../kernels/metrics/schwarzschild.metric")]
pub struct Schwarzschild;

/// Renamed: the metric is `schwarzschild`; this struct is its generated struct re-exported.
mod renamed {
    use codegen_macros::metric;
    #[metric(file = "../kernels/metrics/schwarzschild.metric")]
    pub struct Hole;
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn the_macro_and_metricgen_give_the_same_kernels() {
    let p = schwarzschild::SchwarzschildParams { M: 1.3 };
    let ours = Schwarzschild { params: p };
    let shipped = kernels::schwarzschild::Schwarzschild {
        params: kernels::schwarzschild::SchwarzschildParams { M: 1.3 },
    };
    for x in [
        [0.0, 7.0, 0.4, 1.0],
        [2.0, 3.1, 2.0, -0.5],
        [0.0, 40.0, 1.5, 3.0],
    ] {
        let (a, b) = (ours.christoffel(&x), shipped.christoffel(&x));
        for i in 0..4 {
            for j in 0..4 {
                assert!(close(ours.metric(&x)[i][j], shipped.metric(&x)[i][j]));
                for k in 0..4 {
                    assert!(close(a[i][j][k], b[i][j][k]), "Γ^{i}_{j}{k} at {x:?}");
                }
            }
        }
        assert_eq!(ours.is_captured(&x), shipped.is_captured(&x));
    }
    let hole = renamed::Hole {
        params: renamed::schwarzschild::SchwarzschildParams { M: 1.3 },
    };
    assert_eq!(
        hole.christoffel(&[0.0, 7.0, 0.4, 1.0]),
        ours.christoffel(&[0.0, 7.0, 0.4, 1.0])
    );
}
