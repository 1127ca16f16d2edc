//! The shipped metrics as `Spacetime` structs with their Riemann kernel, the seeded points
//! every check runs at, and the tally that keeps each check's worst error.

use kernels::Spacetime;
use metricgen_tests::{ks_point, Rng};
use std::f64::consts::PI;

pub(crate) type R4 = [[[[f64; 4]; 4]; 4]; 4];

/// A shipped metric's compiled kernels at fixed parameters: its `Spacetime` struct, plus the
/// Riemann kernel, which the trait does not carry.
pub(crate) trait Shipped: Spacetime {
    fn riemann(&self, x: &[f64; 4]) -> Vec<f64>;
    fn riemann_indices(&self) -> &'static [[usize; 4]];
}

macro_rules! shipped {
    ($module:ident, $st:ident) => {
        impl Shipped for kernels::$module::$st {
            fn riemann(&self, x: &[f64; 4]) -> Vec<f64> {
                kernels::$module::riemann(x, &self.params).to_vec()
            }
            fn riemann_indices(&self) -> &'static [[usize; 4]] {
                &kernels::$module::RIEMANN_INDICES
            }
        }
    };
}
shipped!(kerr, Kerr);
shipped!(kerr_bl, KerrBl);
shipped!(kerr_newman, KerrNewman);
shipped!(minkowski, Minkowski);
shipped!(reissner_nordstrom, ReissnerNordstrom);
shipped!(schwarzschild, Schwarzschild);
shipped!(schwarzschild_ks, SchwarzschildKs);

/// Every module in `kernels/metrics/`.
pub(crate) const METRICS: [&str; 7] = [
    "kerr",
    "kerr_bl",
    "kerr_newman",
    "minkowski",
    "reissner_nordstrom",
    "schwarzschild",
    "schwarzschild_ks",
];
pub(crate) const VACUUM: [&str; 5] = [
    "kerr",
    "kerr_bl",
    "minkowski",
    "schwarzschild",
    "schwarzschild_ks",
];

pub(crate) fn spacetime(metric: &str, m: f64, a: f64, q: f64) -> Box<dyn Shipped> {
    use kernels::*;
    match metric {
        "kerr" => Box::new(kerr::Kerr {
            params: kerr::KerrParams { M: m, a },
        }),
        "kerr_bl" => Box::new(kerr_bl::KerrBl {
            params: kerr_bl::KerrBlParams { M: m, a },
        }),
        "kerr_newman" => Box::new(kerr_newman::KerrNewman {
            params: kerr_newman::KerrNewmanParams { M: m, a, Q: q },
        }),
        "minkowski" => Box::new(minkowski::Minkowski {
            params: minkowski::MinkowskiParams {},
        }),
        "reissner_nordstrom" => Box::new(reissner_nordstrom::ReissnerNordstrom {
            params: reissner_nordstrom::ReissnerNordstromParams { M: m, Q: q },
        }),
        "schwarzschild" => Box::new(schwarzschild::Schwarzschild {
            params: schwarzschild::SchwarzschildParams { M: m },
        }),
        "schwarzschild_ks" => Box::new(schwarzschild_ks::SchwarzschildKs {
            params: schwarzschild_ks::SchwarzschildKsParams { M: m },
        }),
        _ => panic!("no kernels for {metric}"),
    }
}

/// Relative finite-difference step: `h = STEP × L` for the distance `L` over which the metric
/// changes at the point. Eighth-order truncation is then about `(4!)² STEP⁸ ≈ 6e-14` of the
/// derivative (for `1/L`-like dependence), rounding about `ε / STEP ≈ 2e-14` of `|f| / L`.
pub(crate) const STEP: f64 = 0.01;

/// One seeded point of one metric.
pub(crate) struct Case {
    pub(crate) metric: &'static str,
    pub(crate) st: Box<dyn Shipped>,
    pub(crate) x: [f64; 4],
    pub(crate) label: &'static str,
    pub(crate) m: f64,
    pub(crate) a: f64,
    pub(crate) q: f64,
    /// The spheroidal (Boyer-Lindquist) `r` and `cos θ` of the point.
    pub(crate) r: f64,
    pub(crate) c: f64,
    /// Finite-difference steps per coordinate for the metric, and for the inverse metric and
    /// the Christoffel symbols, which (in spherical charts) have poles on the axis.
    pub(crate) h_metric: [f64; 4],
    pub(crate) h: [f64; 4],
    /// How much a spherical chart's axis amplifies rounding at the point, `(0.02 / sin θ)²`
    /// (or 1): components such as `R_θφθφ ∝ sin²θ` have absolute, not relative, rounding
    /// errors, which the inverse metric's `1/sin²θ` then multiplies.
    pub(crate) axis: f64,
    /// A tangent, a deviation vector and a covariant momentum.
    pub(crate) k: [f64; 4],
    pub(crate) j: [f64; 4],
    pub(crate) p: [f64; 4],
}

impl Case {
    pub(crate) fn at(&self) -> String {
        format!(
            "{} at {:?} ({}; M = {}, a = {}, Q = {}; r = {}, cos θ = {})",
            self.metric, self.x, self.label, self.m, self.a, self.q, self.r, self.c
        )
    }
}

/// The seeded points of one metric: 30 in each of four families.
pub(crate) fn cases_of(metric: &'static str) -> Vec<Case> {
    let mut rng = Rng::new(METRICS.iter().position(|&m| m == metric).unwrap() as u64 + 101);
    let cartesian = matches!(metric, "kerr" | "kerr_newman" | "schwarzschild_ks");
    // (a, Q) pairs, cycled through.
    let params: &[(f64, f64)] = match metric {
        "kerr" | "kerr_bl" => &[(0.0, 0.0), (0.5, 0.0), (0.9, 0.0), (0.998, 0.0)],
        "kerr_newman" => &[
            (0.5, 0.5),
            (0.9, 0.3),
            (0.998, 0.05),
            (0.3, 0.9),
            (0.0, 0.6),
            (0.7, 0.7),
        ],
        "reissner_nordstrom" => &[(0.0, 0.0), (0.0, 0.3), (0.0, 0.6), (0.0, 0.9), (0.0, 0.99)],
        _ => &[(0.0, 0.0)],
    };
    let m = 1.0;
    let mut out = Vec::new();
    for n in 0..120 {
        let (a, q) = params[n % params.len()];
        let disc = m * m - a * a - q * q;
        let (r_plus, r_minus) = (m + disc.sqrt(), m - disc.sqrt());
        let family = n / 30;
        let (label, r, th) = loop {
            let (label, r, th) = match family {
                0 => (
                    "strong field",
                    if cartesian {
                        rng.range(r_plus + 0.05, 10.0)
                    } else {
                        rng.range(2.5, 10.0)
                    },
                    rng.range(0.1, PI - 0.1),
                ),
                1 => (
                    "inside horizon",
                    rng.range(0.45 * r_plus, 0.97 * r_plus),
                    rng.range(0.2, PI - 0.2),
                ),
                2 => {
                    let th = if cartesian {
                        rng.range(1e-7, 3e-6)
                    } else {
                        rng.range(1e-3, 1e-2)
                    };
                    let th = if rng.uniform() < 0.5 { th } else { PI - th };
                    (
                        "near axis",
                        rng.range(if cartesian { 0.5 } else { 2.5 }, 30.0),
                        th,
                    )
                }
                _ => (
                    "far field",
                    rng.range(10.0, 200.0),
                    rng.range(0.05, PI - 0.05),
                ),
            };
            // Spherical charts are singular where Δ = r² − 2Mr + a² + Q² vanishes: stay a
            // tenth of r² away (inside the horizon, where such a chart is regular too).
            let delta = r * r - 2.0 * m * r + a * a + q * q;
            if cartesian || delta.abs() > 0.1 * r * r {
                break (label, r, th);
            }
        };
        let ph = rng.range(-PI, PI);
        let c = th.cos();
        let sigma = r * r + a * a * c * c;
        let (x, h_metric, h, axis) = if metric == "minkowski" {
            let x = [
                rng.range(-5.0, 5.0),
                rng.range(-30.0, 30.0),
                rng.range(-30.0, 30.0),
                rng.range(-30.0, 30.0),
            ];
            (x, [STEP; 4], [STEP; 4], 1.0)
        } else if cartesian {
            // Near the ring singularity (r → 0 at cos θ = 0) the distance to it is about
            // Σ / 2a, far from it about r.
            let l = sigma / (2.0 * r.max(a));
            (ks_point(a, r, th, ph), [STEP * l; 4], [STEP * l; 4], 1.0)
        } else {
            // Poles at the horizons (Δ = 0) and, through Σ = r² + a² cos²θ, at complex θ
            // within about √Σ / a; the inverse metric and the Christoffels also at θ = 0, π.
            let mut lr = r.min(sigma.sqrt()).min((r - r_plus).abs());
            if disc >= 0.0 {
                lr = lr.min((r - r_minus).abs());
            }
            let lth = if a > 0.0 {
                (sigma.sqrt() / a).min(1.0)
            } else {
                1.0
            };
            let axis = (0.02 / th.sin()).powi(2).max(1.0);
            (
                [0.0, r, th, ph],
                [STEP, STEP * lr, STEP * lth, STEP],
                [STEP, STEP * lr, STEP * lth.min(th).min(PI - th), STEP],
                axis,
            )
        };
        let mut v = || {
            [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ]
        };
        let (mut k, j, p) = (v(), v(), v());
        k[0] = 1.0;
        out.push(Case {
            metric,
            st: spacetime(metric, m, a, q),
            x,
            label: if metric == "minkowski" {
                "anywhere"
            } else {
                label
            },
            m,
            a,
            q,
            r,
            c,
            h_metric,
            h,
            axis,
            k,
            j,
            p,
        });
    }
    out
}

/// The worst error seen by one check, and the comparison itself.
pub(crate) struct Tally {
    pub(crate) check: &'static str,
    pub(crate) eps: f64,
    pub(crate) worst: f64,
    pub(crate) at: String,
    pub(crate) by_label: Vec<(&'static str, f64)>,
}

impl Tally {
    pub(crate) fn new(check: &'static str, eps: f64) -> Tally {
        Tally {
            check,
            eps,
            worst: 0.0,
            at: String::new(),
            by_label: Vec::new(),
        }
    }

    /// `got` equals `want` to within `eps × scale` (exactly, where the scale is zero).
    pub(crate) fn close(
        &mut self,
        case: &Case,
        what: impl FnOnce() -> String,
        got: f64,
        want: f64,
        scale: f64,
    ) -> Result<(), String> {
        let err = (got - want).abs();
        let rel = if err == 0.0 { 0.0 } else { err / scale };
        if !(rel <= self.eps) {
            return Err(format!(
                "{}: {} of {}: kernel {got:e}, truth {want:e}, |a−b| = {err:e} = {rel:e} × scale {scale:e} > eps {:e}",
                self.check,
                what(),
                case.at(),
                self.eps
            ));
        }
        match self.by_label.iter_mut().find(|(l, _)| *l == case.label) {
            Some((_, w)) => *w = w.max(rel),
            None => self.by_label.push((case.label, rel)),
        }
        if rel > self.worst {
            self.worst = rel;
            self.at = format!("{} ({})", what(), case.at());
        }
        Ok(())
    }
}

pub(crate) type Check = fn(&dyn Shipped, &Case, &mut Tally) -> Result<(), String>;

/// Runs a check at every point of the given metrics, panicking at the first failure, and
/// prints the worst error per metric.
pub(crate) fn run(check: &'static str, eps: f64, metrics: &[&'static str], f: Check) {
    let eps = if std::env::var_os("SHIPPED_KERNELS_MEASURE").is_some() {
        f64::INFINITY
    } else {
        eps
    };
    for &metric in metrics {
        let mut t = Tally::new(check, eps);
        for case in cases_of(metric) {
            f(&*case.st, &case, &mut t).unwrap_or_else(|e| panic!("{e}"));
        }
        eprintln!(
            "{check}, {metric}: worst |a−b| = {:.1e} × scale (eps {eps:e}) at {}",
            t.worst, t.at
        );
        for (l, w) in &t.by_label {
            eprintln!("    {l}: {w:.1e}");
        }
    }
}

pub(crate) fn symmetric(
    t: &mut Tally,
    case: &Case,
    what: &str,
    m: &[[f64; 4]; 4],
) -> Result<(), String> {
    for a in 0..4 {
        for b in 0..a {
            // Exactly: the kernels compute one triangle and copy it.
            t.close(
                case,
                || format!("{what}[{a}][{b}] − {what}[{b}][{a}]"),
                m[a][b],
                m[b][a],
                0.0,
            )?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The checks.
