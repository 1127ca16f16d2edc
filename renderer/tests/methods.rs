//! The integrators of `renderer::methods` on Schwarzschild and Kerr (spin 0.9) rays from a
//! static camera at 100 M: they agree with each other on fates and sky directions within
//! bounds that scale with their tolerance, the escape crossing lies on the sphere, components
//! that ride along do not disturb the photon, and Dopri5 here is the tracer's own integrator.

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use renderer::methods::{photon_rhs, trace_generic, trace_method, Method};
use renderer::scene::CameraSettings;
use renderer::trace::{trace, TraceSettings, Traced};
use renderer::{Camera, Fate, Spacetime};

const ESCAPE_RADIUS: f64 = 1000.0;

fn settings(tolerance: f64) -> TraceSettings {
    TraceSettings::new(tolerance, 1_000_000, ESCAPE_RADIUS, [0.0; 3], 1.0)
}

/// Photons from a static camera at (100, 0, 0) looking at the hole: a fan of directions at
/// angles 0.025 (inside the shadow, angular radius ~0.052) to 0.8 rad off the axis, none
/// within 0.015 rad of the shadow's edge.
fn fan<S: Spacetime>(st: &S) -> Vec<([f64; 4], [f64; 4])> {
    let cam = Camera::new(st, &CameraSettings::default()).unwrap();
    let mut out = Vec::new();
    for k in 0..6 {
        let a = (k as f64 + 0.3) / 6.0 * std::f64::consts::TAU;
        for s in [0.025f64, 0.075, 0.12, 0.3, 0.8] {
            let t = s.tan();
            let n = [1.0, t * a.cos(), t * a.sin()];
            let len = (1.0 + t * t).sqrt();
            let k = cam.ray(&n.map(|c| c / len));
            out.push((cam.x, cam.covariant(&k)));
        }
    }
    out
}

/// The angle between two directions.
fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    s.atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
}

fn run<S: Spacetime>(st: &S, rays: &[([f64; 4], [f64; 4])], tol: f64, m: Method) -> Vec<Traced> {
    rays.iter()
        .map(|&(x, p)| trace_method(st, x, p, &settings(tol), m))
        .collect()
}

/// The largest sky-direction difference between `a` and `b`, which must agree on every fate.
fn worst_difference(a: &[Traced], b: &[Traced], what: &str) -> f64 {
    let mut worst = 0.0f64;
    for (i, (s, t)) in a.iter().zip(b).enumerate() {
        assert_eq!(s.fate, t.fate, "{what}: ray {i}");
        assert!(
            s.fate == Fate::Escaped || s.fate == Fate::Captured,
            "{what}: ray {i} {:?}",
            s.fate
        );
        if let (Some(c), Some(d)) = (s.crossing, t.crossing) {
            worst = worst.max(angle(&c.direction(), &d.direction()));
        }
    }
    worst
}

/// For each method, its knobs and the bound `k * knob^q` on the sky-direction error: adaptive
/// methods keep it near their tolerance (measured: Dopri5 up to 22 tol at 1e-6, 6 tol at
/// 1e-10; DOP853 at most 2.4 tol); RK4's error goes as the 4th power of its relative step
/// (measured 0.3 c^4 on Kerr, 0.1 c^4 on Schwarzschild).
const STUDY: [(Method, [f64; 3], f64, i32); 3] = [
    (Method::Dopri5, [1e-6, 1e-8, 1e-10], 100.0, 1),
    (Method::Dop853, [1e-6, 1e-8, 1e-10], 10.0, 1),
    (Method::Rk4, [0.04, 0.02, 0.01], 1.0, 4),
];

fn methods_agree<S: Spacetime>(st: &S, name: &str) {
    let rays = fan(st);
    let reference = run(st, &rays, 1e-12, Method::Dop853);
    let escaped = reference.iter().filter(|t| t.fate == Fate::Escaped).count();
    let captured = reference
        .iter()
        .filter(|t| t.fate == Fate::Captured)
        .count();
    assert!(
        escaped >= 20 && captured >= 6,
        "{escaped} escaped, {captured} captured"
    );
    for (method, knobs, k, q) in STUDY {
        for knob in knobs {
            let out = run(st, &rays, knob, method);
            let worst = worst_difference(&out, &reference, &format!("{name} {method} {knob}"));
            let steps: u64 = out.iter().map(|t| t.steps).sum();
            let evals: u64 = out.iter().map(|t| t.rhs_evaluations).sum();
            println!(
                "{name} {method:7} knob {knob:.0e}: worst sky error {worst:.2e} rad, \
                 mean steps {:.0}, mean evaluations {:.0}",
                steps as f64 / rays.len() as f64,
                evals as f64 / rays.len() as f64
            );
            let bound = k * knob.powi(q);
            assert!(
                worst <= bound,
                "{name} {method} at {knob}: sky direction off by {worst:.3e} rad > {bound:.3e}"
            );
        }
    }
    // The two adaptive methods at the tightest tolerance.
    let dopri = run(st, &rays, 1e-12, Method::Dopri5);
    let worst = worst_difference(&dopri, &reference, name);
    println!("{name} dopri5 vs dop853 at 1e-12: {worst:.2e} rad");
    assert!(
        worst < 1e-9,
        "{name}: dopri5 and dop853 at 1e-12 differ by {worst:.3e} rad"
    );
}

#[test]
fn methods_agree_on_schwarzschild() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    methods_agree(&st, "schwarzschild");
}

#[test]
fn methods_agree_on_kerr() {
    let st = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    methods_agree(&st, "kerr");
}

#[test]
fn escape_crossings_lie_on_the_sphere() {
    let st = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    let rays = fan(&st);
    for m in Method::ALL {
        let knob = if m == Method::Rk4 { 0.02 } else { 1e-8 };
        for (i, t) in run(&st, &rays, knob, m).iter().enumerate() {
            if let Some(c) = t.crossing {
                let r = (c.x[1] * c.x[1] + c.x[2] * c.x[2] + c.x[3] * c.x[3]).sqrt();
                assert!(
                    (r / ESCAPE_RADIUS - 1.0).abs() < 1e-12,
                    "{m} ray {i}: crossing at radius {r}"
                );
                // The velocity is f at the crossing: null there.
                let (dx, _) = st.hamiltonian_rhs(&c.x, &c.p);
                assert_eq!(dx, c.velocity, "{m} ray {i}");
            }
        }
    }
}

#[test]
fn dopri5_is_the_tracers_integrator() {
    let st = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    let s = settings(1e-9);
    for (i, &(x, p)) in fan(&st).iter().enumerate() {
        let ours = trace_method(&st, x, p, &s, Method::Dopri5);
        let theirs = trace(&st, x, p, &s);
        assert_eq!(ours.fate, theirs.fate, "ray {i}");
        assert_eq!(ours.capture, theirs.capture, "ray {i}");
        assert_eq!(
            ours.steps, theirs.steps,
            "ray {i}: same integrator, same steps (if the tracer's starting step changed, \
             trace_generic should follow)"
        );
        if let (Some(c), Some(d)) = (ours.crossing, theirs.crossing) {
            // Only the crossing differs: re-stepping here, the dense output there.
            let a = angle(&c.direction(), &d.direction());
            assert!(a < 1e-9, "ray {i}: {a:.3e} rad");
        }
    }
}

#[test]
fn fields_ride_along_without_disturbing_the_photon() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    let rhs = photon_rhs(&st);
    // A second copy of the photon after the first, with the same right-hand side.
    let f16 = |y: &[f64; 16]| {
        let (a, b) = y.split_at(8);
        let (fa, fb) = (rhs(a.try_into().unwrap()), rhs(b.try_into().unwrap()));
        std::array::from_fn(|i| if i < 8 { fa[i] } else { fb[i - 8] })
    };
    for m in Method::ALL {
        let knob = if m == Method::Rk4 { 0.02 } else { 1e-8 };
        for &(x, p) in fan(&st).iter().take(12) {
            let y8 = [x[0], x[1], x[2], x[3], p[0], p[1], p[2], p[3]];
            let y16: [f64; 16] = std::array::from_fn(|i| y8[i % 8]);
            let a = trace_generic(&st, &rhs, y8, &settings(knob), m);
            let b = trace_generic(&st, f16, y16, &settings(knob), m);
            assert_eq!((a.fate, a.steps), (b.fate, b.steps), "{m}");
            assert_eq!(a.y[..], b.y[..8], "{m}");
            assert_eq!(b.y[..8], b.y[8..], "{m}: the copy rides along exactly");
            assert_eq!(a.rhs_evaluations, b.rhs_evaluations, "{m}");
        }
    }
}

#[test]
fn evaluations_are_counted() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    for m in Method::ALL {
        let knob = if m == Method::Rk4 { 0.02 } else { 1e-8 };
        for &(x, p) in fan(&st).iter() {
            let mut calls = 0u64;
            let rhs = photon_rhs(&st);
            let f = |y: &[f64; 8]| {
                calls += 1;
                rhs(y)
            };
            let y0 = [x[0], x[1], x[2], x[3], p[0], p[1], p[2], p[3]];
            let t = trace_generic(&st, f, y0, &settings(knob), m);
            assert_eq!(t.rhs_evaluations, calls, "{m}");
            assert!(
                t.rhs_evaluations > m.evaluations_per_step() * t.steps,
                "{m}"
            );
            if m == Method::Rk4 {
                // f(y0), 4 per step, 4 per crossing iteration.
                assert_eq!((t.rhs_evaluations - 1) % 4, 0);
            }
        }
    }
}
