//! Hard cases: where ray tracers break. Each case asserts no NaN, conserved quantities within
//! bounds that scale with the tolerance, the same fate across tolerances and, where theory
//! knows it, the shadow where theory puts it.
//!
//! Conserved along every Kerr photon (Kerr-Schild Cartesian coordinates, spin along +z):
//! `E = p_t` (of the backward-traced ray), `L_z = x p_y - y p_x`, Carter's `Q`
//! ([`renderer::exact::KerrChart::constants`]) and the null constraint `H = 1/2 g^ab p_a p_b = 0`.

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::Spacetime;
use renderer::exact::KerrChart;
use renderer::geometry::hamiltonian;
use renderer::scene::{CameraSettings, Frame};
use renderer::trace::{trace, trace_state, TraceSettings, Traced};
use renderer::{Camera, Fate, SceneError};

const TOLERANCES: [f64; 3] = [1e-8, 1e-10, 1e-12];

fn kerr(a: f64) -> Kerr {
    Kerr {
        params: KerrParams { M: 1.0, a },
    }
}

fn schwarzschild() -> SchwarzschildKs {
    SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    }
}

fn settings(tol: f64, escape_radius: f64) -> TraceSettings {
    TraceSettings::new(tol, 200_000, escape_radius, [0.0; 3], 1.0)
}

/// Boyer-Lindquist `r` of a Kerr-Schild point.
fn radius(a: f64, x: &[f64]) -> f64 {
    KerrChart { a }.radius(&[x[1], x[2], x[3]])
}

/// `(E, L_z, Q)` of a photon at `x` with covariant momentum `p` in Kerr of spin `a`.
fn constants(a: f64, x: &[f64; 4], p: &[f64; 4]) -> (f64, f64, f64) {
    let k = KerrChart { a }.constants(x, p);
    // E of the backward-traced ray: +p_t.
    (-k.energy, k.angular_momentum, k.carter)
}

/// What a case checks of one traced ray, returned for comparison across tolerances.
#[derive(Clone, Copy, Debug)]
struct Checked {
    fate: Fate,
    direction: Option<[f64; 3]>,
}

/// Traces `(x0, p0)` in Kerr of spin `a` at tolerance `tol`, asserting no NaN, no undecided
/// fate and, for escaping rays, `E`, `L_z`, `Q` and the null constraint within `c * tol` of
/// their scales.
fn check_kerr_ray<S: Spacetime>(
    st: &S,
    a: f64,
    x0: [f64; 4],
    p0: [f64; 4],
    s: &TraceSettings,
    what: &str,
) -> Checked {
    let t: Traced = trace(st, x0, p0, s);
    assert!(
        t.fate == Fate::Escaped || t.fate == Fate::Captured,
        "{what}: fate {:?} after {} steps",
        t.fate,
        t.steps
    );
    let tol = s.tolerance;
    let (e0, lz0, q0) = constants(a, &x0, &p0);
    // The camera-frame energy is 1: rounding is relative to that, or to |p|^2 if larger.
    let p2: f64 = p0.iter().map(|c| c * c).sum::<f64>().max(1.0);
    assert!(
        hamiltonian(st, &x0, &p0).abs() < 1e-13 * p2,
        "{what}: not null: H = {:e}, |p|^2 = {p2:e}",
        hamiltonian(st, &x0, &p0)
    );
    assert!(
        t.max_constraint < 1e4 * tol,
        "{what}: null constraint {} at tolerance {tol}",
        t.max_constraint
    );
    let mut direction = None;
    if let Some(c) = &t.crossing {
        let (e, lz, q) = constants(a, &c.x, &c.p);
        let scale = e0 * e0 + lz0 * lz0 + q0.abs();
        assert!((e - e0).abs() <= 1e-13 * e0, "{what}: E {e0} -> {e}");
        assert!(
            (lz - lz0).abs() < 1e4 * tol * scale.sqrt(),
            "{what}: L_z {lz0} -> {lz} at tolerance {tol}"
        );
        assert!(
            (q - q0).abs() < 1e4 * tol * scale,
            "{what}: Q {q0} -> {q} at tolerance {tol}"
        );
        assert!(hamiltonian(st, &c.x, &c.p).abs() < 1e4 * tol * e0 * e0);
        direction = Some(c.direction());
    }
    Checked {
        fate: t.fate,
        direction,
    }
}

/// Traces every ray at every tolerance of [`TOLERANCES`] and asserts the same fate each time,
/// and sky directions that agree to `1e3 * tol` (against the tightest run) scaled by how
/// unstable the ray is (`amplify`).
fn across_tolerances<S: Spacetime>(
    st: &S,
    a: f64,
    rays: &[([f64; 4], [f64; 4])],
    escape_radius: f64,
    amplify: f64,
    what: &str,
) -> Vec<Checked> {
    let runs: Vec<Vec<Checked>> = TOLERANCES
        .iter()
        .map(|&tol| {
            rays.iter()
                .enumerate()
                .map(|(i, &(x, p))| {
                    check_kerr_ray(
                        st,
                        a,
                        x,
                        p,
                        &settings(tol, escape_radius),
                        &format!("{what} #{i}"),
                    )
                })
                .collect()
        })
        .collect();
    let best = runs.last().unwrap();
    for (run, tol) in runs.iter().zip(TOLERANCES) {
        for (i, (c, b)) in run.iter().zip(best).enumerate() {
            assert_eq!(c.fate, b.fate, "{what} #{i}: fate at tolerance {tol}");
            if let (Some(d), Some(e)) = (c.direction, b.direction) {
                let err = (0..3).map(|k| (d[k] - e[k]).powi(2)).sum::<f64>().sqrt();
                assert!(
                    err < 1e3 * tol * amplify,
                    "{what} #{i}: sky direction moves by {err} between tolerances {tol} and 1e-12"
                );
            }
        }
    }
    best.clone()
}

/// A camera of `st` at `position` looking at the hole, with `velocity` and `frame`.
fn camera<S: Spacetime>(st: &S, position: [f64; 3], velocity: [f64; 3], frame: Frame) -> Camera {
    Camera::new(
        st,
        &CameraSettings {
            position,
            velocity,
            frame,
            ..CameraSettings::default()
        },
    )
    .unwrap()
}

/// The photon of unit camera-frame direction `n`.
fn photon(cam: &Camera, n: [f64; 3]) -> ([f64; 4], [f64; 4]) {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (cam.x, cam.covariant(&cam.ray(&n.map(|c| c / len))))
}

/// Schwarzschild (M = 1), static camera at `r`: a ray at angle `psi` from the direction to the
/// hole is captured iff `psi` is below this angle. Its sine is `3 sqrt(3) sqrt(1 - 2/r) / r`
/// (the photon orbit's impact parameter); outside the photon orbit the shadow is the smaller
/// cone about the inward direction, inside it the larger one (only a cone about the outward
/// direction escapes).
fn critical_from_inward(r: f64) -> f64 {
    let s = (3.0 * 3f64.sqrt() * (1.0 - 2.0 / r).sqrt() / r).min(1.0);
    if r >= 3.0 {
        s.asin()
    } else {
        std::f64::consts::PI - s.asin()
    }
}

#[test]
fn rays_grazing_the_photon_orbit() {
    // Impact parameters within 1e-6 of 3 sqrt(3) M: the rays circle the photon orbit about
    // ln(1e6) / (2 pi) ~ 2 times before they fall in or leave.
    let st = schwarzschild();
    let r = 50.0;
    let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
    let bc = 3.0 * 3f64.sqrt();
    let mut rays = Vec::new();
    let mut expect = Vec::new();
    for rel in [-1e-6, -3e-7, 3e-7, 1e-6] {
        let b = bc * (1.0 + rel);
        let psi = (b * (1.0 - 2.0 / r).sqrt() / r).asin();
        for turn in [0.0f64, 1.0, 2.5] {
            // The same ray in several planes through the line of sight.
            let (s, c) = turn.sin_cos();
            rays.push(photon(&cam, [psi.cos(), psi.sin() * s, psi.sin() * c]));
            expect.push(if rel < 0.0 {
                Fate::Captured
            } else {
                Fate::Escaped
            });
        }
    }
    // Errors grow by e^(2 pi) per revolution near the orbit: ~1e6 over the two revolutions.
    let got = across_tolerances(&st, 0.0, &rays, 1000.0, 1e6, "grazing");
    for (i, (g, e)) in got.iter().zip(&expect).enumerate() {
        assert_eq!(g.fate, *e, "grazing ray #{i}");
    }
}

#[test]
fn near_extremal_spins() {
    for a in [0.998, 0.9999] {
        let st = kerr(a);
        let cam = camera(&st, [100.0, 0.0, 8.0], [0.0; 3], Frame::Static);
        // A cross through the shadow and beyond it, along both image axes.
        let mut rays = Vec::new();
        for k in -12..=12 {
            let s = k as f64 * 0.008;
            rays.push(photon(&cam, [1.0, s, 0.0]));
            rays.push(photon(&cam, [1.0, 0.0, s]));
        }
        let got = across_tolerances(&st, a, &rays, 1000.0, 1e3, &format!("spin {a}"));
        let captured = got.iter().filter(|c| c.fate == Fate::Captured).count();
        assert!(
            captured > 10 && captured < 40,
            "spin {a}: {captured} captured"
        );
    }
}

#[test]
fn cameras_close_to_the_hole() {
    let st = schwarzschild();
    for r in [3.0, 2.1] {
        let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
        let crit = critical_from_inward(r);
        let mut rays = Vec::new();
        let mut expect = Vec::new();
        for k in 1..60 {
            let psi = k as f64 / 60.0 * std::f64::consts::PI;
            if (psi - crit).abs() < 0.01 {
                continue;
            }
            rays.push(photon(&cam, [psi.cos(), psi.sin(), 0.0]));
            expect.push(if psi < crit {
                Fate::Captured
            } else {
                Fate::Escaped
            });
        }
        let got = across_tolerances(&st, 0.0, &rays, 1000.0, 1e3, &format!("r = {r}"));
        for (i, (g, e)) in got.iter().zip(&expect).enumerate() {
            assert_eq!(g.fate, *e, "camera at {r} M, ray #{i}");
        }
    }
    // Kerr spin 0.9: the equatorial ergosphere ends at 2 M. Just outside it the static
    // observer exists; just inside only the normal one does.
    let a = 0.9;
    let st = kerr(a);
    // Boyer-Lindquist r on the equator is at Kerr-Schild distance sqrt(r^2 + a^2).
    let at = |r: f64| [(r * r + a * a).sqrt(), 0.0, 0.0];
    for (r, frame) in [
        (2.1, Frame::Static),
        (2.1, Frame::Normal),
        (1.9, Frame::Normal),
    ] {
        let cam = camera(&st, at(r), [0.0; 3], frame);
        let rays: Vec<_> = (0..24)
            .map(|k| {
                let t = k as f64 / 24.0 * std::f64::consts::TAU;
                photon(&cam, [t.cos(), 0.7 * t.sin(), 0.4])
            })
            .collect();
        let got = across_tolerances(&st, a, &rays, 1000.0, 1e3, &format!("kerr r = {r}"));
        assert!(got.iter().any(|c| c.fate == Fate::Escaped));
        assert!(got.iter().any(|c| c.fate == Fate::Captured));
    }
    let inside = Camera::new(
        &st,
        &CameraSettings {
            position: at(1.9),
            ..CameraSettings::default()
        },
    );
    match inside {
        Err(SceneError::Invalid { field, .. }) => assert_eq!(field, "camera.frame"),
        other => panic!("a static camera inside the ergosphere: {other:?}"),
    }
}

#[test]
fn cameras_near_the_speed_of_light() {
    // Schwarzschild, camera at 10 M moving radially. In the static frame a ray at angle
    // `theta_s` from the inward direction is captured iff theta_s < the critical angle; the
    // camera sees it at `cos theta' = (cos theta_s + v) / (1 + v cos theta_s)` from its
    // velocity (v > 0 inward, v < 0 outward). An earlier program "bounced" rays off the hole
    // here instead of letting them in.
    let st = schwarzschild();
    let r = 10.0;
    let crit = critical_from_inward(r);
    let f = 1.0 - 2.0 / r;
    for v in [0.97, 0.999, -0.97, -0.999] {
        let cam = camera(&st, [r, 0.0, 0.0], [-v, 0.0, 0.0], Frame::Static);
        let gamma = 1.0 / (1.0 - v * v).sqrt();
        let mut rays = Vec::new();
        let mut expect = Vec::new();
        let mut doppler = Vec::new();
        for k in 1..80 {
            let theta_s = k as f64 / 80.0 * std::f64::consts::PI;
            if (theta_s - crit).abs() < 0.005 {
                continue;
            }
            let c = (theta_s.cos() + v) / (1.0 + v * theta_s.cos());
            let s = (1.0 - c * c).max(0.0).sqrt();
            // Forward (the image centre) looks at the hole, inward.
            rays.push(photon(&cam, [c, s, 0.0]));
            expect.push(if theta_s < crit {
                Fate::Captured
            } else {
                Fate::Escaped
            });
            // g = nu_camera / nu_infinity: Doppler factor times the static blueshift.
            doppler.push(gamma * (1.0 + v * theta_s.cos()) / f.sqrt());
        }
        let got = across_tolerances(&st, 0.0, &rays, 1000.0, 1e3, &format!("v = {v}"));
        for (i, (g, e)) in got.iter().zip(&expect).enumerate() {
            assert_eq!(g.fate, *e, "v = {v}, ray #{i}");
        }
        for ((_, p), g) in rays.iter().zip(doppler) {
            // The backward ray's p_t is the photon's energy at infinity over its energy at the
            // camera (1 by construction).
            assert!(
                (1.0 / p[0] - g).abs() < 1e-9 * g,
                "v = {v}: g {} vs {g}",
                1.0 / p[0]
            );
        }
        let captured = got.iter().filter(|c| c.fate == Fate::Captured).count();
        assert!(captured > 0 && captured < got.len());
    }
}

#[test]
fn rays_along_the_spin_axis() {
    // Photons with L_z = 0 pass through the axis; with L_z = 1e-6 E they miss it by ~1e-6 M.
    let a = 0.9;
    let st = kerr(a);
    let cam = camera(&st, [40.0, 0.0, 20.0], [0.0; 3], Frame::Static);
    let lz_of = |n: [f64; 3]| {
        let (x, p) = photon(&cam, n);
        (x[1] * p[2] - x[2] * p[1]) / p[0]
    };
    let mut rays = Vec::new();
    for elevation in [-0.4, -0.3, -0.2, -0.15, -0.1, 0.0, 0.1, 0.2, 0.3] {
        for target in [0.0, 1e-6, -1e-6] {
            // Solve L_z(s) = target for the sideways component s (L_z is nearly linear in s).
            let (mut s0, mut s1) = (0.0, 1e-3);
            let (mut l0, mut l1) = (
                lz_of([1.0, s0, elevation]) - target,
                lz_of([1.0, s1, elevation]) - target,
            );
            for _ in 0..20 {
                if l1 == l0 || l1.abs() < 1e-15 {
                    break;
                }
                let s2 = s1 - l1 * (s1 - s0) / (l1 - l0);
                (s0, l0) = (s1, l1);
                s1 = s2;
                l1 = lz_of([1.0, s1, elevation]) - target;
            }
            assert!(l1.abs() < 1e-13, "L_z = {target} not reached: {l1}");
            rays.push(photon(&cam, [1.0, s1, elevation]));
        }
    }
    // The closest approach to the axis, from every point the integrator evaluated.
    let s = settings(1e-10, 1000.0);
    let mut passed_close = 0;
    for (x0, p0) in &rays {
        let mut closest = f64::INFINITY;
        let mut y0 = [0.0; 8];
        y0[..4].copy_from_slice(x0);
        y0[4..].copy_from_slice(p0);
        let (t, _) = trace_state(
            &st,
            |y: &[f64; 8]| {
                if y[1].abs() < 30.0 && y[3].abs() < 30.0 {
                    closest = closest.min(y[1].hypot(y[2]));
                }
                let (dx, dp) =
                    st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
                [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
            },
            y0,
            &s,
        );
        assert_ne!(t.fate, Fate::Nan);
        passed_close += (closest < 0.05) as usize;
    }
    assert!(
        passed_close >= 9,
        "only {passed_close} rays came near the axis"
    );
    let got = across_tolerances(&st, a, &rays, 1000.0, 1e3, "axis");
    assert!(got.iter().any(|c| c.fate == Fate::Escaped));
}

#[test]
fn rays_crossing_the_equator_inside_the_ergosphere() {
    let a = 0.99;
    let st = kerr(a);
    let cam = camera(&st, [30.0, 0.0, 5.0], [0.0; 3], Frame::Static);
    // Rays skimming the prograde (left, -y side moving toward the camera) edge of the shadow.
    let rays: Vec<_> = (0..40)
        .map(|k| photon(&cam, [1.0, -0.05 - 0.003 * k as f64, -0.02]))
        .collect();
    let s = settings(1e-10, 1000.0);
    let mut inside = 0;
    for (x0, p0) in &rays {
        let mut y0 = [0.0; 8];
        y0[..4].copy_from_slice(x0);
        y0[4..].copy_from_slice(p0);
        let mut last_z = y0[3];
        let mut crossed = false;
        let (t, _) = trace_state(
            &st,
            |y: &[f64; 8]| {
                let r = radius(a, y);
                if y[3].signum() != last_z.signum() && r < 2.0 {
                    crossed = true;
                }
                last_z = y[3];
                let (dx, dp) =
                    st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
                [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
            },
            y0,
            &s,
        );
        assert_ne!(t.fate, Fate::Nan);
        inside += (crossed && t.fate == Fate::Escaped) as usize;
    }
    assert!(
        inside >= 2,
        "only {inside} escaping rays crossed the equator inside r = 2M"
    );
    let got = across_tolerances(&st, a, &rays, 1000.0, 1e4, "ergosphere");
    assert!(got.iter().any(|c| c.fate == Fate::Escaped));
}

#[test]
fn distant_camera_and_huge_escape_sphere() {
    // From 1e4 M the Schwarzschild shadow's angular radius is 5.2e-4 rad.
    let st = schwarzschild();
    let r = 1e4;
    let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
    let crit = critical_from_inward(r);
    let mut rays = Vec::new();
    let mut expect = Vec::new();
    for k in 1..40 {
        let psi = crit * k as f64 / 20.0;
        if (psi / crit - 1.0).abs() < 0.01 {
            continue;
        }
        rays.push(photon(&cam, [psi.cos(), 0.0, psi.sin()]));
        expect.push(if psi < crit {
            Fate::Captured
        } else {
            Fate::Escaped
        });
    }
    let got = across_tolerances(&st, 0.0, &rays, 10.0 * r, 1e3, "1e4 M");
    for (i, (g, e)) in got.iter().zip(&expect).enumerate() {
        assert_eq!(g.fate, *e, "camera at 1e4 M, ray #{i}");
    }
    // An escape sphere of 1e6 M: the same sky directions as at 1e3 M up to the bending beyond
    // 1e3 M (~4 M b / R^2 for impact parameter b), in few extra steps.
    let a = 0.9;
    let kerr = kerr(a);
    let cam = camera(&kerr, [100.0, 0.0, 8.0], [0.0; 3], Frame::Static);
    for k in 0..12 {
        let t = k as f64 / 12.0 * std::f64::consts::TAU;
        let (x, p) = photon(&cam, [1.0, 0.15 * t.cos(), 0.15 * t.sin()]);
        let near = trace(&kerr, x, p, &settings(1e-10, 1e3));
        let far = check_kerr_ray(&kerr, a, x, p, &settings(1e-10, 1e6), "R = 1e6");
        let far_t = trace(&kerr, x, p, &settings(1e-10, 1e6));
        assert_eq!(near.fate, Fate::Escaped);
        assert_eq!(far.fate, Fate::Escaped);
        let (d0, d1) = (near.crossing.unwrap().direction(), far.direction.unwrap());
        let err = (0..3).map(|i| (d0[i] - d1[i]).powi(2)).sum::<f64>().sqrt();
        assert!(err < 4.0 * 20.0 / 1e6, "direction moved by {err}");
        assert!(
            far_t.steps < near.steps + 60,
            "{} steps to 1e6 M, {} to 1e3 M",
            far_t.steps,
            near.steps
        );
    }
}
