//! Every shipped metric, JIT-compiled from its file at run time, agrees with its compiled
//! kernel (`kernels::<stem>`) in every function the renderer uses, at random points.

use kernels::Spacetime;
use metric_jit::{JitSpacetime, SHIPPED};
use rand::{Rng, SeedableRng};

/// A compiled kernel built from parameter values in its `PARAMETERS` order.
type Build = fn(&[f64]) -> Box<dyn Spacetime>;

macro_rules! case {
    ($m:ident, $s:ident, $p:ident, [$($f:ident),*]) => {
        (
            stringify!($m),
            &kernels::$m::PARAMETERS as &[&str],
            (|v: &[f64]| {
                let mut it = v.iter().copied();
                let mut next = || it.next().unwrap_or(0.0);
                let _ = &mut next;
                Box::new(kernels::$m::$s {
                    params: kernels::$m::$p { $($f: next()),* },
                }) as Box<dyn Spacetime>
            }) as Build,
        )
    };
}

/// File stem → compiled module: every file of `kernels/metrics/`.
fn table() -> Vec<(&'static str, &'static [&'static str], Build)> {
    vec![
        case!(kerr, Kerr, KerrParams, [M, a]),
        case!(kerr_bl, KerrBl, KerrBlParams, [M, a]),
        case!(
            kerr_moving,
            KerrMoving,
            KerrMovingParams,
            [M, a, nx, ny, nz, px, py, pz, vx, vy, vz]
        ),
        case!(kerr_newman, KerrNewman, KerrNewmanParams, [M, a, Q]),
        case!(
            kerr_orbit,
            KerrOrbit,
            KerrOrbitParams,
            [M, a, nx, ny, nz, cx, cy, cz, rho, omega, phase, ux, uy, uz, wx, wy, wz]
        ),
        case!(
            kerr_pair,
            KerrPair,
            KerrPairParams,
            [M1, a1, px1, py1, pz1, M2, a2, px2, py2, pz2]
        ),
        case!(
            kerr_tilted,
            KerrTilted,
            KerrTiltedParams,
            [M, a, nx, ny, nz, px, py, pz]
        ),
        case!(minkowski, Minkowski, MinkowskiParams, []),
        case!(
            reissner_nordstrom,
            ReissnerNordstrom,
            ReissnerNordstromParams,
            [M, Q]
        ),
        case!(schwarzschild, Schwarzschild, SchwarzschildParams, [M]),
        case!(
            schwarzschild_ks,
            SchwarzschildKs,
            SchwarzschildKsParams,
            [M]
        ),
        case!(
            schwarzschild_moving,
            SchwarzschildMoving,
            SchwarzschildMovingParams,
            [M, px, py, pz, vx, vy, vz]
        ),
        case!(
            schwarzschild_orbit,
            SchwarzschildOrbit,
            SchwarzschildOrbitParams,
            [M, cx, cy, cz, rho, omega, phase, ux, uy, uz, wx, wy, wz]
        ),
        case!(
            schwarzschild_pair,
            SchwarzschildPair,
            SchwarzschildPairParams,
            [M1, px1, py1, pz1, M2, px2, py2, pz2]
        ),
    ]
}

/// A sensible value for a parameter, by its name.
fn value(name: &str, rng: &mut impl Rng) -> f64 {
    let n = [0.36, 0.48, 0.8];
    let u = [1.0, 0.0, 0.0];
    let w = [0.0, 0.6, 0.8];
    let axis = |s: &str| match s {
        "x" => 0,
        "y" => 1,
        _ => 2,
    };
    match name {
        "M" | "M1" | "M2" => rng.gen_range(0.5..1.5),
        "a" | "a1" | "a2" => rng.gen_range(0.0..0.45),
        "Q" => rng.gen_range(0.0..0.4),
        "rho" => rng.gen_range(3.0..8.0),
        "omega" => rng.gen_range(0.01..0.08),
        "phase" => rng.gen_range(0.0..6.0),
        _ => {
            let (head, tail) = name.split_at(1);
            let tail = tail.trim_end_matches(['1', '2']);
            match head {
                "n" => n[axis(tail)],
                "u" => u[axis(tail)],
                "w" => w[axis(tail)],
                "v" => rng.gen_range(-0.3..0.3),
                "p" | "c" => {
                    // The pair's holes apart, everything else near the origin.
                    let side = if name.ends_with('2') { 4.0 } else { 0.0 };
                    side * (axis(tail) == 0) as u8 as f64 + rng.gen_range(-0.5..0.5)
                }
                _ => rng.gen_range(0.1..1.0),
            }
        }
    }
}

/// ulps between two finite doubles (0 for two NaNs).
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() && b.is_nan() {
        return 0;
    }
    if a == b {
        return 0;
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

#[derive(Default)]
struct Worst {
    ulps: u64,
    rel: f64,
    values: usize,
}

impl Worst {
    fn check(&mut self, what: &str, jit: &[f64], compiled: &[f64]) {
        assert_eq!(jit.len(), compiled.len());
        for (&j, &c) in jit.iter().zip(compiled) {
            self.values += 1;
            let u = ulps(j, c);
            let scale = j.abs().max(c.abs());
            let rel = if u == 0 { 0.0 } else { (j - c).abs() / scale };
            self.ulps = self.ulps.max(u);
            self.rel = self.rel.max(rel);
            assert!(
                u <= 4 || rel <= 1e-14,
                "{what}: JIT {j:e} vs compiled {c:e} ({u} ulps, relative {rel:e})"
            );
        }
    }
}

fn flat2(m: [[f64; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

fn flat3(m: [[[f64; 4]; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().flatten().copied().collect()
}

/// A point away from the holes and the axis: Cartesian within 3 to 25 of the origin, or
/// spherical `(t, r, θ, φ)`.
fn point(spherical: bool, rng: &mut impl Rng) -> [f64; 4] {
    let t = rng.gen_range(-20.0..20.0);
    let r = rng.gen_range(3.0..25.0);
    let th: f64 = rng.gen_range(0.2..3.0);
    let ph: f64 = rng.gen_range(-3.1..3.1);
    if spherical {
        [t, r, th, ph]
    } else {
        [
            t,
            r * th.sin() * ph.cos(),
            r * th.sin() * ph.sin(),
            r * th.cos(),
        ]
    }
}

fn vector(rng: &mut impl Rng) -> [f64; 4] {
    std::array::from_fn(|_| rng.gen_range(-1.0..1.0))
}

#[test]
fn table_covers_every_shipped_metric() {
    let stems: Vec<&str> = table().iter().map(|c| c.0).collect();
    let shipped: Vec<&str> = SHIPPED.iter().map(|s| s.0).collect();
    assert_eq!(stems, shipped);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../kernels/metrics");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "metric").then(|| {
                p.file_stem()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
        })
        .collect();
    files.sort();
    assert_eq!(
        files, shipped,
        "SHIPPED lists every file of kernels/metrics/"
    );
}

#[test]
fn jit_equals_compiled_kernels() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut report = Vec::new();
    for (stem, names, build) in table() {
        let src = metric_jit::shipped(stem).expect("shipped");
        let values: Vec<f64> = names.iter().map(|n| value(n, &mut rng)).collect();
        let params: Vec<(String, f64)> = names
            .iter()
            .map(|n| n.to_string())
            .zip(values.iter().copied())
            .collect();
        let jit = JitSpacetime::from_source(&format!("{stem}.metric"), src, &params)
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        let compiled = build(&values);
        assert_eq!(jit.chart(), compiled.chart(), "{stem}: chart");
        let spherical = jit.chart() == kernels::Chart::Spherical;
        let mut worst = Worst::default();
        for _ in 0..50 {
            let x = point(spherical, &mut rng);
            let (k, j, p) = (vector(&mut rng), vector(&mut rng), vector(&mut rng));
            let w = &mut worst;
            w.check(
                &format!("{stem} metric"),
                &flat2(jit.metric(&x)),
                &flat2(compiled.metric(&x)),
            );
            w.check(
                &format!("{stem} inverse_metric"),
                &flat2(jit.inverse_metric(&x)),
                &flat2(compiled.inverse_metric(&x)),
            );
            w.check(
                &format!("{stem} metric_derivatives"),
                &flat3(jit.metric_derivatives(&x)),
                &flat3(compiled.metric_derivatives(&x)),
            );
            w.check(
                &format!("{stem} christoffel"),
                &flat3(jit.christoffel(&x)),
                &flat3(compiled.christoffel(&x)),
            );
            w.check(
                &format!("{stem} geodesic_acceleration"),
                &jit.geodesic_acceleration(&x, &k),
                &compiled.geodesic_acceleration(&x, &k),
            );
            let (a, b) = jit.hamiltonian_rhs(&x, &p);
            let (c, d) = compiled.hamiltonian_rhs(&x, &p);
            w.check(
                &format!("{stem} hamiltonian_rhs"),
                &[a, b].concat(),
                &[c, d].concat(),
            );
            w.check(
                &format!("{stem} geodesic_deviation"),
                &jit.geodesic_deviation(&x, &k, &j),
                &compiled.geodesic_deviation(&x, &k, &j),
            );
            assert_eq!(
                jit.is_captured(&x),
                compiled.is_captured(&x),
                "{stem} is_captured"
            );
            assert_eq!(jit.escaped(&x), compiled.escaped(&x), "{stem} escaped");
            // Inside the horizon too, where the capture predicate holds.
            let inner = [x[0], 0.3 * x[1], 0.3 * x[2], 0.3 * x[3]];
            let inner = if spherical {
                [x[0], 1.2, x[2], x[3]]
            } else {
                inner
            };
            assert_eq!(
                jit.is_captured(&inner),
                compiled.is_captured(&inner),
                "{stem} is_captured inside"
            );
        }
        // The four-lane right-hand side: bit for bit the scalar one, lane by lane.
        for _ in 0..10 {
            let xs: [[f64; 4]; 4] = std::array::from_fn(|_| point(spherical, &mut rng));
            let ps: [[f64; 4]; 4] = std::array::from_fn(|_| vector(&mut rng));
            let four = jit.hamiltonian_rhs_x4(&xs, &ps);
            for l in 0..4 {
                let one = jit.hamiltonian_rhs(&xs[l], &ps[l]);
                let bits = |v: ([f64; 4], [f64; 4])| {
                    [v.0, v.1]
                        .concat()
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                };
                assert_eq!(
                    bits(four[l]),
                    bits(one),
                    "{stem} hamiltonian_rhs_x4 lane {l}"
                );
            }
            let compiled4 = compiled.hamiltonian_rhs_x4(&xs, &ps);
            for l in 0..4 {
                let (a, b) = four[l];
                let (c, d) = compiled4[l];
                worst.check(
                    &format!("{stem} hamiltonian_rhs_x4"),
                    &[a, b].concat(),
                    &[c, d].concat(),
                );
            }
        }
        report.push(format!(
            "{stem}: {} values, max {} ulps, max relative {:e}",
            worst.values, worst.ulps, worst.rel
        ));
    }
    eprintln!("{}", report.join("\n"));
}
