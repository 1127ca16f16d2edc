//! The compiled kernels, CSE'd and raw, agree with the exact derivation evaluated by the CAS
//! at seeded points (to 1e-12 relative), and the four-lane Hamiltonian kernels with the scalar
//! ones bit for bit. Checks of the compiled kernels against numeric truth built from the
//! compiled kernels themselves (finite differences, contractions, curvature identities) are
//! in `shipped_kernels.rs`.
use cas::derive::kernels::Fill;
use cas::expr::eval::{Env, Evaluator};
use metricgen_tests::{ks_point, max_abs, metric_path, Rng};

/// The CAS's value of a kernel's full output at a point (the exact expressions, evaluated).
fn truth(name: &str, func: &str, inputs: &[f64]) -> Vec<f64> {
    let mut l = cas::load_file(&metric_path(name)).unwrap();
    let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
    let f = ks.get(func).unwrap();
    let syms = ks.inputs(&l.metric, f);
    let mut env = Env::new();
    for (s, v) in syms.iter().zip(inputs) {
        env.set(*s, *v);
    }
    let mut ev = Evaluator::new(&l.arena, env);
    ev.refine_steps = 0;
    let vals: Vec<f64> = f.roots.iter().map(|&r| ev.eval(r)).collect();
    f.fill
        .iter()
        .map(|fl| match fl {
            Fill::Zero => 0.0,
            Fill::Value(i) => vals[*i],
            Fill::Neg(i) => -vals[*i],
        })
        .collect()
}

fn close(label: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = max_abs(want.iter().copied()).max(1e-300);
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= tol * scale,
            "{label}[{i}]: kernel {a} vs {b} (scale {scale:e})"
        );
    }
}

/// Flattening of kernel outputs for comparison.
trait Flat {
    fn flat(self) -> Vec<f64>;
}
impl Flat for [[[f64; 4]; 4]; 4] {
    fn flat(self) -> Vec<f64> {
        flat3(self)
    }
}
impl<const N: usize> Flat for [f64; N] {
    fn flat(self) -> Vec<f64> {
        self.to_vec()
    }
}

fn flat2(m: [[f64; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}
fn flat3(m: [[[f64; 4]; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().flatten().copied().collect()
}

macro_rules! check_kernels {
    ($test:ident, $name:literal, $module:ident, $params:expr, $point:expr, raw: [$($rawfn:ident),*]) => {
        #[test]
        fn $test() {
            use kernels::$module as k;
            let mut rng = Rng::new(17);
            for _ in 0..25 {
                let (x, pv): ([f64; 4], Vec<f64>) = $point(&mut rng);
                let params = $params(&pv);
                let mut inputs = x.to_vec();
                inputs.extend(&pv);
                let kv: [f64; 4] = [1.0, rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
                let jv: [f64; 4] = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
                let with = |extra: &[&[f64; 4]]| {
                    let mut v = inputs.clone();
                    for e in extra {
                        v.extend(e.iter());
                    }
                    v
                };
                close("metric", &flat2(k::metric(&x, &params)), &truth($name, "metric", &inputs), 1e-12);
                close("inverse_metric", &flat2(k::inverse_metric(&x, &params)), &truth($name, "inverse_metric", &inputs), 1e-12);
                close("metric_derivatives", &flat3(k::metric_derivatives(&x, &params)), &truth($name, "metric_derivatives", &inputs), 1e-12);
                close("christoffel", &flat3(k::christoffel(&x, &params)), &truth($name, "christoffel", &inputs), 1e-12);
                close("geodesic_acceleration", &k::geodesic_acceleration(&x, &params, &kv), &truth($name, "geodesic_acceleration", &with(&[&kv])), 1e-12);
                let (dx, dp) = k::hamiltonian_rhs(&x, &params, &jv);
                let ham: Vec<f64> = dx.iter().chain(&dp).copied().collect();
                close("hamiltonian_rhs", &ham, &truth($name, "hamiltonian_rhs", &with(&[&jv])), 1e-12);
                close("riemann", &k::riemann(&x, &params), &truth($name, "riemann", &inputs), 1e-12);
                close("geodesic_deviation", &k::geodesic_deviation(&x, &params, &kv, &jv), &truth($name, "geodesic_deviation", &with(&[&kv, &jv])), 1e-12);
                // The raw expression trees compute the same numbers.
                {
                    use kernels::raw::$module as raw;
                    close("raw metric", &flat2(raw::metric(&x, &params)), &flat2(k::metric(&x, &params)), 1e-12);
                    close("raw inverse_metric", &flat2(raw::inverse_metric(&x, &params)), &flat2(k::inverse_metric(&x, &params)), 1e-12);
                    close("raw metric_derivatives", &flat3(raw::metric_derivatives(&x, &params)), &flat3(k::metric_derivatives(&x, &params)), 1e-12);
                    close("raw geodesic_acceleration", &raw::geodesic_acceleration(&x, &params, &kv), &k::geodesic_acceleration(&x, &params, &kv), 1e-12);
                    let (rx, rp) = raw::hamiltonian_rhs(&x, &params, &jv);
                    let raw_ham: Vec<f64> = rx.iter().chain(&rp).copied().collect();
                    close("raw hamiltonian_rhs", &raw_ham, &ham, 1e-12);
                    $( close(concat!("raw ", stringify!($rawfn)), &Flat::flat(raw::$rawfn(&x, &params)), &Flat::flat(k::$rawfn(&x, &params)), 1e-12); )*
                }
            }
        }
    };
}

fn kerr_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let a = rng.range(0.0, 0.998);
    let x = ks_point(
        a,
        rng.range(1.5, 30.0),
        rng.range(0.2, 2.9),
        rng.range(-3.1, 3.1),
    );
    (x, vec![1.0, a])
}
fn bl_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let a = rng.range(0.0, 0.998);
    (
        [
            0.0,
            rng.range(2.5, 30.0),
            rng.range(0.2, 2.9),
            rng.range(-3.1, 3.1),
        ],
        vec![1.0, a],
    )
}

check_kernels!(kerr_kernels, "kerr", kerr, |p: &[f64]| kernels::kerr::KerrParams { M: p[0], a: p[1] }, kerr_point, raw: [christoffel]);
check_kernels!(kerr_bl_kernels, "kerr_bl", kerr_bl, |p: &[f64]| kernels::kerr_bl::KerrBlParams { M: p[0], a: p[1] }, bl_point, raw: [christoffel, riemann]);

fn schwarzschild_ks_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    (
        ks_point(
            0.0,
            rng.range(2.5, 30.0),
            rng.range(0.2, 2.9),
            rng.range(-3.1, 3.1),
        ),
        vec![1.0],
    )
}
fn schwarzschild_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    (
        [
            0.0,
            rng.range(2.5, 30.0),
            rng.range(0.2, 2.9),
            rng.range(-3.1, 3.1),
        ],
        vec![1.0],
    )
}
fn kerr_newman_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let a = rng.range(0.0, 0.8);
    let x = ks_point(
        a,
        rng.range(2.0, 30.0),
        rng.range(0.2, 2.9),
        rng.range(-3.1, 3.1),
    );
    (x, vec![1.0, a, rng.range(0.0, 0.5)])
}
fn rn_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    (
        [
            0.0,
            rng.range(2.5, 30.0),
            rng.range(0.2, 2.9),
            rng.range(-3.1, 3.1),
        ],
        vec![1.0, rng.range(0.0, 0.9)],
    )
}

check_kernels!(schwarzschild_ks_kernels, "schwarzschild_ks", schwarzschild_ks, |p: &[f64]| kernels::schwarzschild_ks::SchwarzschildKsParams { M: p[0] }, schwarzschild_ks_point, raw: [christoffel]);
check_kernels!(schwarzschild_kernels, "schwarzschild", schwarzschild, |p: &[f64]| kernels::schwarzschild::SchwarzschildParams { M: p[0] }, schwarzschild_point, raw: [christoffel, riemann]);
check_kernels!(kerr_newman_kernels, "kerr_newman", kerr_newman, |p: &[f64]| kernels::kerr_newman::KerrNewmanParams { M: p[0], a: p[1], Q: p[2] }, kerr_newman_point, raw: []);
check_kernels!(reissner_nordstrom_kernels, "reissner_nordstrom", reissner_nordstrom, |p: &[f64]| kernels::reissner_nordstrom::ReissnerNordstromParams { M: p[0], Q: p[1] }, rn_point, raw: [christoffel, riemann]);

/// Every kernel of a module without raw variants (the boosted holes) against the CAS.
macro_rules! check_cse_kernels {
    ($test:ident, $name:literal, $module:ident, $params:expr, $point:expr) => {
        check_cse_kernels!($test, $name, $module, $params, $point, term);
    };
    ($test:ident, $name:literal, $module:ident, $params:expr, $point:expr, $($term:ident)?) => {
        #[test]
        fn $test() {
            use kernels::$module as k;
            let mut rng = Rng::new(19);
            for _ in 0..12 {
                let (x, pv): ([f64; 4], Vec<f64>) = $point(&mut rng);
                let params = $params(&pv);
                let mut inputs = x.to_vec();
                inputs.extend(&pv);
                let kv: [f64; 4] = [
                    1.0,
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ];
                let jv: [f64; 4] = [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ];
                let with = |extra: &[&[f64; 4]]| {
                    let mut v = inputs.clone();
                    for e in extra {
                        v.extend(e.iter());
                    }
                    v
                };
                close(
                    "metric",
                    &flat2(k::metric(&x, &params)),
                    &truth($name, "metric", &inputs),
                    1e-12,
                );
                close(
                    "inverse_metric",
                    &flat2(k::inverse_metric(&x, &params)),
                    &truth($name, "inverse_metric", &inputs),
                    1e-12,
                );
                close(
                    "metric_derivatives",
                    &flat3(k::metric_derivatives(&x, &params)),
                    &truth($name, "metric_derivatives", &inputs),
                    1e-12,
                );
                close(
                    "christoffel",
                    &flat3(k::christoffel(&x, &params)),
                    &truth($name, "christoffel", &inputs),
                    1e-12,
                );
                let (dx, dp) = k::hamiltonian_rhs(&x, &params, &jv);
                let ham: Vec<f64> = dx.iter().chain(&dp).copied().collect();
                close(
                    "hamiltonian_rhs",
                    &ham,
                    &truth($name, "hamiltonian_rhs", &with(&[&jv])),
                    1e-12,
                );
                close(
                    "riemann",
                    &k::riemann(&x, &params),
                    &truth($name, "riemann", &inputs),
                    1e-12,
                );
                close(
                    "geodesic_deviation",
                    &k::geodesic_deviation(&x, &params, &kv, &jv),
                    &truth($name, "geodesic_deviation", &with(&[&kv, &jv])),
                    1e-12,
                );
                $(
                    // A single Kerr-Schild term: its scale and covector too.
                    let $term: Vec<f64> = k::kerr_schild_term(&x, &params)
                        .iter()
                        .flatten()
                        .copied()
                        .collect();
                    close(
                        "kerr_schild_term",
                        &$term,
                        &truth($name, "kerr_schild_term", &inputs),
                        1e-12,
                    );
                )?
            }
        }
    };
}

/// A point 3 to 30 from the hole's position at the point's time, and the hole's mass, spin
/// parameter and unit axis.
fn boosted_point(rng: &mut Rng, hole: impl Fn(f64) -> [f64; 3]) -> ([f64; 4], f64, f64, [f64; 3]) {
    let t = rng.range(-20.0, 20.0);
    let c = hole(t);
    let d = [
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    ];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let r = rng.range(3.0, 30.0);
    let x = [
        t,
        c[0] + r * d[0] / len,
        c[1] + r * d[1] / len,
        c[2] + r * d[2] / len,
    ];
    let n = [
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(0.2, 1.0),
    ];
    let nl = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (
        x,
        1.0,
        rng.range(0.0, 0.99),
        [n[0] / nl, n[1] / nl, n[2] / nl],
    )
}
const P0: [f64; 3] = [1.5, -2.0, 0.5];
const V: [f64; 3] = [0.5, -0.3, 0.6];
fn moving_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, a, n) = boosted_point(rng, |t| [0, 1, 2].map(|i| P0[i] + V[i] * t));
    (
        x,
        vec![
            m, a, n[0], n[1], n[2], P0[0], P0[1], P0[2], V[0], V[1], V[2],
        ],
    )
}
fn schwarzschild_moving_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, _, _) = boosted_point(rng, |t| [0, 1, 2].map(|i| P0[i] + V[i] * t));
    (x, vec![m, P0[0], P0[1], P0[2], V[0], V[1], V[2]])
}
/// An orbit of radius 5 at ω = 0.15 (0.75 c) in the plane spanned by `U` and `W`.
const U: [f64; 3] = [0.6, 0.8, 0.0];
const W: [f64; 3] = [0.0, 0.0, 1.0];
fn orbit_at(t: f64) -> [f64; 3] {
    let ph = 0.15 * t + 0.3;
    [0, 1, 2].map(|i| P0[i] + 5.0 * (ph.cos() * U[i] + ph.sin() * W[i]))
}
fn orbit_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, a, n) = boosted_point(rng, orbit_at);
    let mut p = vec![m, a, n[0], n[1], n[2], P0[0], P0[1], P0[2], 5.0, 0.15, 0.3];
    p.extend(U.iter().chain(&W));
    (x, p)
}
fn schwarzschild_orbit_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, _, _) = boosted_point(rng, orbit_at);
    let mut p = vec![m, P0[0], P0[1], P0[2], 5.0, 0.15, 0.3];
    p.extend(U.iter().chain(&W));
    (x, p)
}
fn tilted_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, a, n) = boosted_point(rng, |_| P0);
    (x, vec![m, a, n[0], n[1], n[2], P0[0], P0[1], P0[2]])
}

check_cse_kernels!(
    kerr_moving_kernels,
    "kerr_moving",
    kerr_moving,
    |p: &[f64]| kernels::kerr_moving::KerrMovingParams {
        M: p[0],
        a: p[1],
        nx: p[2],
        ny: p[3],
        nz: p[4],
        px: p[5],
        py: p[6],
        pz: p[7],
        vx: p[8],
        vy: p[9],
        vz: p[10]
    },
    moving_point
);
check_cse_kernels!(
    schwarzschild_moving_kernels,
    "schwarzschild_moving",
    schwarzschild_moving,
    |p: &[f64]| kernels::schwarzschild_moving::SchwarzschildMovingParams {
        M: p[0],
        px: p[1],
        py: p[2],
        pz: p[3],
        vx: p[4],
        vy: p[5],
        vz: p[6]
    },
    schwarzschild_moving_point
);
check_cse_kernels!(
    kerr_orbit_kernels,
    "kerr_orbit",
    kerr_orbit,
    |p: &[f64]| kernels::kerr_orbit::KerrOrbitParams {
        M: p[0],
        a: p[1],
        nx: p[2],
        ny: p[3],
        nz: p[4],
        cx: p[5],
        cy: p[6],
        cz: p[7],
        rho: p[8],
        omega: p[9],
        phase: p[10],
        ux: p[11],
        uy: p[12],
        uz: p[13],
        wx: p[14],
        wy: p[15],
        wz: p[16]
    },
    orbit_point
);
check_cse_kernels!(
    schwarzschild_orbit_kernels,
    "schwarzschild_orbit",
    schwarzschild_orbit,
    |p: &[f64]| kernels::schwarzschild_orbit::SchwarzschildOrbitParams {
        M: p[0],
        cx: p[1],
        cy: p[2],
        cz: p[3],
        rho: p[4],
        omega: p[5],
        phase: p[6],
        ux: p[7],
        uy: p[8],
        uz: p[9],
        wx: p[10],
        wy: p[11],
        wz: p[12]
    },
    schwarzschild_orbit_point
);
check_cse_kernels!(
    kerr_tilted_kernels,
    "kerr_tilted",
    kerr_tilted,
    |p: &[f64]| kernels::kerr_tilted::KerrTiltedParams {
        M: p[0],
        a: p[1],
        nx: p[2],
        ny: p[3],
        nz: p[4],
        px: p[5],
        py: p[6],
        pz: p[7]
    },
    tilted_point
);

/// Two holes at rest at `P0` and `P1`, the point anywhere around them.
const P1: [f64; 3] = [-3.0, 1.0, -1.5];
fn pair_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, a, _) = boosted_point(rng, |_| P0);
    let p = vec![m, a, P0[0], P0[1], P0[2], 0.7, -0.4, P1[0], P1[1], P1[2]];
    (x, p)
}
fn schwarzschild_pair_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let (x, m, _, _) = boosted_point(rng, |_| P0);
    (x, vec![m, P0[0], P0[1], P0[2], 0.7, P1[0], P1[1], P1[2]])
}
fn kerr_pair_params(p: &[f64]) -> kernels::kerr_pair::KerrPairParams {
    kernels::kerr_pair::KerrPairParams {
        M1: p[0],
        a1: p[1],
        px1: p[2],
        py1: p[3],
        pz1: p[4],
        M2: p[5],
        a2: p[6],
        px2: p[7],
        py2: p[8],
        pz2: p[9],
    }
}
fn schwarzschild_pair_params(p: &[f64]) -> kernels::schwarzschild_pair::SchwarzschildPairParams {
    kernels::schwarzschild_pair::SchwarzschildPairParams {
        M1: p[0],
        px1: p[1],
        py1: p[2],
        pz1: p[3],
        M2: p[4],
        px2: p[5],
        py2: p[6],
        pz2: p[7],
    }
}
check_cse_kernels!(
    kerr_pair_kernels,
    "kerr_pair",
    kerr_pair,
    kerr_pair_params,
    pair_point,
);
check_cse_kernels!(
    schwarzschild_pair_kernels,
    "schwarzschild_pair",
    schwarzschild_pair,
    schwarzschild_pair_params,
    schwarzschild_pair_point,
);

/// The four-lane `hamiltonian_rhs_x4` of every generated module gives, lane by lane, exactly
/// the bits of the scalar `hamiltonian_rhs` (the same operations in the same order), through
/// the module function and through `Spacetime`, compiled for the baseline instruction set and
/// for AVX2.
macro_rules! check_lanes {
    ($test:ident, $module:ident, $st:ident, $params:expr, $point:expr) => {
        #[test]
        fn $test() {
            use kernels::lanes::{transpose, untranspose};
            use kernels::$module as k;
            use kernels::Spacetime;
            #[inline(always)]
            fn both(
                st: &impl Spacetime,
                x: &[[f64; 4]; 4],
                p: &[[f64; 4]; 4],
            ) -> [[([f64; 4], [f64; 4]); 4]; 2] {
                [
                    std::array::from_fn(|l| st.hamiltonian_rhs(&x[l], &p[l])),
                    st.hamiltonian_rhs_x4(x, p),
                ]
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            unsafe fn both_avx2(
                st: &impl Spacetime,
                x: &[[f64; 4]; 4],
                p: &[[f64; 4]; 4],
            ) -> [[([f64; 4], [f64; 4]); 4]; 2] {
                both(st, x, p)
            }
            let bits = |v: &([f64; 4], [f64; 4])| -> Vec<u64> {
                v.0.iter().chain(&v.1).map(|f| f.to_bits()).collect()
            };
            let mut rng = Rng::new(23);
            for _ in 0..50 {
                // Four different points sharing the parameters (as the renderer's lanes do).
                let (x0, pv) = $point(&mut rng);
                let params = $params(&pv);
                let mut x = [x0; 4];
                for xl in &mut x[1..] {
                    let (xi, _) = $point(&mut rng);
                    *xl = xi;
                }
                let p: [[f64; 4]; 4] =
                    std::array::from_fn(|_| std::array::from_fn(|_| rng.range(-2.0, 2.0)));
                let (dx, dp) = k::hamiltonian_rhs_x4(&transpose(&x), &params, &transpose(&p));
                let (dx, dp) = (untranspose(&dx), untranspose(&dp));
                let st = k::$st { params };
                let mut results = vec![(
                    dx.iter()
                        .zip(&dp)
                        .map(|(a, b)| (*a, *b))
                        .collect::<Vec<_>>(),
                    "module fn",
                )];
                let [scalar, lanes] = both(&st, &x, &p);
                results.push((lanes.to_vec(), "Spacetime::hamiltonian_rhs_x4"));
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the processor has AVX2, checked just above.
                    let [s2, l2] = unsafe { both_avx2(&st, &x, &p) };
                    results.push((s2.to_vec(), "scalar, AVX2"));
                    results.push((l2.to_vec(), "Spacetime::hamiltonian_rhs_x4, AVX2"));
                }
                for (got, what) in &results {
                    for l in 0..4 {
                        assert_eq!(
                            bits(&got[l]),
                            bits(&scalar[l]),
                            "{what}, lane {l} at {:?}, p {:?}: {:?} vs scalar {:?}",
                            x[l],
                            p[l],
                            got[l],
                            scalar[l]
                        );
                    }
                }
            }
        }
    };
}

fn minkowski_point(rng: &mut Rng) -> ([f64; 4], Vec<f64>) {
    let x = [
        rng.range(-5.0, 5.0),
        rng.range(-30.0, 30.0),
        rng.range(-30.0, 30.0),
        rng.range(-30.0, 30.0),
    ];
    (x, vec![])
}

check_lanes!(
    kerr_lanes,
    kerr,
    Kerr,
    |p: &[f64]| kernels::kerr::KerrParams { M: p[0], a: p[1] },
    kerr_point
);
check_lanes!(
    kerr_bl_lanes,
    kerr_bl,
    KerrBl,
    |p: &[f64]| kernels::kerr_bl::KerrBlParams { M: p[0], a: p[1] },
    bl_point
);
check_lanes!(
    kerr_newman_lanes,
    kerr_newman,
    KerrNewman,
    |p: &[f64]| kernels::kerr_newman::KerrNewmanParams {
        M: p[0],
        a: p[1],
        Q: p[2]
    },
    kerr_newman_point
);
check_lanes!(
    schwarzschild_ks_lanes,
    schwarzschild_ks,
    SchwarzschildKs,
    |p: &[f64]| kernels::schwarzschild_ks::SchwarzschildKsParams { M: p[0] },
    schwarzschild_ks_point
);
check_lanes!(
    schwarzschild_lanes,
    schwarzschild,
    Schwarzschild,
    |p: &[f64]| kernels::schwarzschild::SchwarzschildParams { M: p[0] },
    schwarzschild_point
);
check_lanes!(
    reissner_nordstrom_lanes,
    reissner_nordstrom,
    ReissnerNordstrom,
    |p: &[f64]| kernels::reissner_nordstrom::ReissnerNordstromParams { M: p[0], Q: p[1] },
    rn_point
);
check_lanes!(
    kerr_pair_lanes,
    kerr_pair,
    KerrPair,
    kerr_pair_params,
    pair_point
);
check_lanes!(
    schwarzschild_pair_lanes,
    schwarzschild_pair,
    SchwarzschildPair,
    schwarzschild_pair_params,
    schwarzschild_pair_point
);
check_lanes!(
    minkowski_lanes,
    minkowski,
    Minkowski,
    |_: &[f64]| kernels::minkowski::MinkowskiParams {},
    minkowski_point
);
