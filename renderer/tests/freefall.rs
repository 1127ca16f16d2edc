//! The freely falling camera (`renderer::freefall`) against closed-form relativity.
//!
//! References, all derived by hand and written out here (nothing comes from the integrator
//! under test, and the metric used for the checks is the closed-form Kerr-Schild metric below,
//! not the generated kernel):
//! - radial free fall from rest at infinity (`E = 1`) in Schwarzschild: proper time, Kerr-Schild
//!   time and the whole tetrad in closed form ([`radial_free_fall_from_rest_at_infinity`]);
//! - the plunge from the innermost stable circular orbit, `r(ψ) = 6M ψ² / (ψ² + 12)`, with its
//!   proper time in closed form ([`isco_plunge`]);
//! - geodetic precession on circular orbits, `2π (1 - sqrt(1 - 3M/r))` per orbit
//!   ([`geodetic_precession_on_circular_orbits`]);
//! - the shadow seen by a camera falling from rest at infinity: the static observer's (Synge's)
//!   angle, aberrated ([`falling_camera_sees_the_aberrated_shadow`]);
//! - Kerr: energy, axial angular momentum and Carter's constant of a timelike geodesic, and an
//!   orthonormal tetrad ([`kerr_constants_and_an_orthonormal_tetrad`]);
//! - a hole in uniform motion: the radial fall, Lorentz-boosted ([`falling_into_a_moving_hole`]).
//!
//! Units `G = c = 1`, `M = 1`, signature `(-, +, +, +)`. Kerr-Schild Cartesian coordinates
//! `(t, x, y, z)`; for spin 0, `r = sqrt(x² + y² + z²)` is the areal radius and
//! `φ = atan2(y, x)` Schwarzschild's azimuth, while the Kerr-Schild time is
//! `t = t_S + 2M ln(r/2M - 1)` (ingoing: regular at the future horizon).
//!
//! Conservation of `E = -u_t` is exact here, not tolerance-limited: in a stationary spacetime the
//! kernel's `dp_t/dτ` is identically 0, so `p_t` keeps its first value to rounding (measured
//! 3e-16). Checking it to 1e-14 therefore tests that nothing rescales the 4-velocity along the
//! way (the worldline must not be renormalised: its drift `g(u, u) + 1` is a diagnostic,
//! reported per frame); renormalising it after every step moves `E` by 1e-13 to 3e-13 in these
//! tests.

// Tensor components are clearest indexed as in the formulas.
#![allow(clippy::needless_range_loop)]

use kernels::kerr::Kerr;
use kernels::schwarzschild_ks::SchwarzschildKs;
use kernels::shifted::Shifted;
use kernels::Spacetime;
use renderer::exact::KerrChart;
use renderer::freefall::{
    camera_path, camera_path_with, scene_path, CameraPath, PathSettings, StopReason,
};
use renderer::holes::{HoleKernel, PairKernel};
use renderer::scene::{BlackHole, CameraSettings, Frame};
use renderer::trace::{trace, TraceSettings};
use renderer::{Camera, Fate, Scene};
use std::f64::consts::PI;

/// The kernel a scene's hole of mass 1 at rest at the origin with spin 0 is rendered with.
fn schwarzschild() -> Shifted<SchwarzschildKs> {
    match HoleKernel::of(&BlackHole::at_rest(1.0, 0.0, [0.0; 3])) {
        HoleKernel::Schwarzschild(k) => k,
        other => panic!("a hole at rest without spin gets {other:?}"),
    }
}

/// The kernel a scene's hole of mass 1 and spin `a` (along +z) at the origin is rendered with.
fn kerr(a: f64) -> Shifted<Kerr> {
    match HoleKernel::of(&BlackHole::at_rest(1.0, a, [0.0; 3])) {
        HoleKernel::Kerr(k) => k,
        other => panic!("a spinning hole at rest gets {other:?}"),
    }
}

/// The Kerr-Schild metric of Kerr (M = 1, spin `a` along +z) in closed form,
/// `g = η + f l l` with `f = 2 r³ / (r⁴ + a² z²)` and
/// `l = (1, (r x + a y) / (r² + a²), (r y - a x) / (r² + a²), z / r)`, `r` the Boyer-Lindquist
/// radius ([`KerrChart::radius`]).
fn ks_metric(a: f64, x: &[f64; 4]) -> [[f64; 4]; 4] {
    let r = KerrChart { a }.radius(&[x[1], x[2], x[3]]);
    let (xx, y, z) = (x[1], x[2], x[3]);
    let f = 2.0 * r.powi(3) / (r.powi(4) + a * a * z * z);
    let ra = r * r + a * a;
    let l = [1.0, (r * xx + a * y) / ra, (r * y - a * xx) / ra, z / r];
    std::array::from_fn(|i| std::array::from_fn(|j| eta(i, j) + f * l[i] * l[j]))
}

fn eta(i: usize, j: usize) -> f64 {
    match (i, j) {
        (0, 0) => -1.0,
        _ if i == j => 1.0,
        _ => 0.0,
    }
}

fn dot(g: &[[f64; 4]; 4], u: &[f64; 4], v: &[f64; 4]) -> f64 {
    (0..4)
        .map(|i| (0..4).map(|j| g[i][j] * u[i] * v[j]).sum::<f64>())
        .sum()
}

fn lower(g: &[[f64; 4]; 4], v: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| (0..4).map(|j| g[i][j] * v[j]).sum())
}

fn unit(g: &[[f64; 4]; 4], v: [f64; 4]) -> [f64; 4] {
    let n = dot(g, &v, &v).sqrt();
    v.map(|c| c / n)
}

/// `max |g(e_a, e_b) - η_ab|` over a frame's tetrad, in the closed-form metric.
fn orthonormality(a: f64, c: &Camera) -> f64 {
    let g = ks_metric(a, &c.x);
    let legs = [c.e0, c.forward, c.right, c.up];
    let mut worst = 0.0f64;
    for i in 0..4 {
        for j in 0..4 {
            worst = worst.max((dot(&g, &legs[i], &legs[j]) - eta(i, j)).abs());
        }
    }
    worst
}

/// Spatial radius `|x|`.
fn radius(x: &[f64; 4]) -> f64 {
    (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt()
}

fn assert_close(what: &str, got: f64, want: f64, eps: f64) {
    let err = (got - want).abs();
    assert!(
        err <= eps,
        "{what}: got {got}, want {want}, |diff| = {err:e} > {eps:e}"
    );
}

/// A camera at `x` with 4-velocity `u` and the axes `forward`, `right`, `up` (given, not
/// rebuilt: the tests choose them to match their references).
fn camera(a: f64, x: [f64; 4], u: [f64; 4], axes: [[f64; 4]; 3]) -> Camera {
    Camera {
        x,
        g: ks_metric(a, &x),
        e0: u,
        forward: axes[0],
        right: axes[1],
        up: axes[2],
    }
}

/// The checks common to every frame: the time stamp `k dt` and, in the closed-form metric, the
/// tetrad orthonormal and `E = -u_t` as at the start (to rounding: see the module
/// documentation); returns the largest `|g(u,u) + 1|` and orthonormality error.
fn common_checks(a: f64, path: &CameraPath, dt: f64, energy: f64) -> (f64, f64) {
    let (mut norm, mut ortho) = (0.0f64, 0.0f64);
    for (k, fr) in path.frames.iter().enumerate() {
        assert_eq!(fr.proper_time, k as f64 * dt, "frame {k}'s proper time");
        let c = &fr.camera;
        let g = ks_metric(a, &c.x);
        let e = -lower(&g, &c.e0)[0];
        assert_close(&format!("frame {k}: E"), e, energy, 1e-14);
        let n = dot(&g, &c.e0, &c.e0) + 1.0;
        assert_close(
            &format!("frame {k}: reported g(u,u)+1"),
            fr.norm_error,
            n,
            1e-14,
        );
        norm = norm.max(n.abs());
        ortho = ortho.max(orthonormality(a, c));
        assert!(
            (fr.orthonormality_error - orthonormality(a, c)).abs() < 1e-14,
            "frame {k}: reported orthonormality"
        );
    }
    (norm, ortho)
}

/// Radial free fall from rest at infinity (`E = 1`) in Schwarzschild, from `r0 = 20 M`, with the
/// camera built as a scene builds it: static frame, `velocity = -sqrt(2M/r0)` along x (the
/// speed of the `E = 1` observer relative to the static one: `E = γ sqrt(1 - 2M/r) = 1`).
///
/// References (`v = sqrt(2M/r)`, the infall speed relative to the static observer):
/// - `dr/dτ = -v`, so `r^{3/2} = r0^{3/2} - (3/2) sqrt(2M) τ`: the proper time from `r0` to `r`
///   is `(2/3) (r0^{3/2} - r^{3/2}) / sqrt(2M)`, in particular to the horizon `r = 2M`.
/// - Kerr-Schild time: `dt/dτ = 1/f - (2M/r)/f · v = (1 - v³)/(1 - v²) = (1 + v + v²)/(1 + v)`
///   (`f = 1 - 2M/r`; the `ln` term of `t - t_S` cancels the horizon's pole), integrated in `v`
///   (`dr = -4M dv / v³`): `t(v) = 4M (-1/(3 v³) - 1/v + ln((1 + v)/v)) + const`.
/// - The tetrad on the x axis: `u = ((1 + v + v²)/(1 + v), -v, 0, 0)` (then `u_t = -1`,
///   `u_x = -v/(1 + v)`), the inward radial axis orthogonal to it
///   `forward = (v/(1 + v), -1, 0, 0)` (unit: `g(n, n) = n_x²` there), and the transverse axes
///   `∂_y`, `∂_z` (unit on the axis and parallel along a radial geodesic: `(1/r) ∂_θ` is).
///
/// Checked at every frame, at tolerance 1e-10 (measured errors in brackets): `r(τ)` to 3e-9
/// relative (7.9e-10), `t(τ)` to 2e-8 (5.6e-9), every tetrad component to 1e-8 (7.1e-10), `E`
/// to 1e-14, `|g(u,u) + 1|` and the orthonormality to 3e-9 (9.1e-10); the path stops at the
/// first frame past the horizon (41) with the entry's proper time to 1e-8 (1.6e-9).
#[test]
fn radial_free_fall_from_rest_at_infinity() {
    let st = schwarzschild();
    let r0: f64 = 20.0;
    let settings = CameraSettings {
        position: [r0, 0.0, 0.0],
        velocity: [-(2.0 / r0).sqrt(), 0.0, 0.0],
        frame: Frame::Static,
        ..CameraSettings::default()
    };
    let first = Camera::new(&st, &settings).unwrap();
    let tol = 1e-10;
    let dt = 1.0;
    let tau_of = |r: f64| (2.0 / 3.0) * (r0.powf(1.5) - r.powf(1.5)) / 2f64.sqrt();
    let r_of = |tau: f64| (r0.powf(1.5) - 1.5 * 2f64.sqrt() * tau).powf(2.0 / 3.0);
    let t_of = |v: f64| 4.0 * (-1.0 / (3.0 * v.powi(3)) - 1.0 / v + ((1.0 + v) / v).ln());
    let path = camera_path(&st, &first, dt, 45, tol).unwrap();
    // 40.83 M of proper time to the horizon: frames 0..=40, then the stop.
    let tau_h = tau_of(2.0);
    let stop = path.stop.expect("the camera falls through the horizon");
    assert_eq!(stop.reason, StopReason::Captured);
    assert_eq!(stop.frame, 41);
    assert_eq!(path.frames.len(), 41);
    assert_close("proper time at the horizon", stop.proper_time, tau_h, 1e-8);
    let (norm, ortho) = common_checks(0.0, &path, dt, 1.0);
    let (mut er, mut et, mut ee) = (0.0f64, 0.0f64, 0.0f64);
    let v0 = (2.0 / r0).sqrt();
    for (k, fr) in path.frames.iter().enumerate() {
        let c = &fr.camera;
        let tau = k as f64 * dt;
        let r = r_of(tau);
        let rel = (radius(&c.x) - r).abs() / r;
        er = er.max(rel);
        assert!(rel < 3e-9, "frame {k}: r = {} vs {r}", radius(&c.x));
        assert!(
            c.x[1] > 0.0 && c.x[2] == 0.0 && c.x[3] == 0.0,
            "frame {k}: off the axis"
        );
        let v = (2.0 / r).sqrt();
        let dtk = (c.x[0] - (t_of(v) - t_of(v0))).abs();
        et = et.max(dtk);
        assert!(
            dtk < 2e-8,
            "frame {k}: t = {} vs {}",
            c.x[0],
            t_of(v) - t_of(v0)
        );
        let want = [
            [(1.0 + v + v * v) / (1.0 + v), -v, 0.0, 0.0],
            [v / (1.0 + v), -1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for (leg, w) in [c.e0, c.forward, c.right, c.up].iter().zip(&want) {
            for i in 0..4 {
                ee = ee.max((leg[i] - w[i]).abs());
                assert!((leg[i] - w[i]).abs() < 1e-8, "frame {k}: {leg:?} vs {w:?}");
            }
        }
    }
    assert!(
        norm < 3e-9 && ortho < 3e-9,
        "g(u,u)+1 {norm:e}, orthonormality {ortho:e}"
    );
    eprintln!(
        "radial fall: r {er:.1e} rel, t {et:.1e}, tetrad {ee:.1e}, |g(u,u)+1| {norm:.1e}, \
         orthonormality {ortho:.1e}, horizon at tau {:.12} vs {tau_h:.12}; {} steps",
        stop.proper_time, path.steps
    );
}

/// The 4-velocity is not renormalised, at any tolerance: at a loose one (1e-6) the radial fall
/// of [`radial_free_fall_from_rest_at_infinity`] takes 7 steps, its frames (read off the
/// continuous extension between them) are off `g(u, u) = -1` by up to 6.8e-6, which is what
/// each frame reports, and `r(τ)` by 8.3e-6 relative (bound 3e-5); yet `E = -u_t` stays exact
/// to rounding (bound 1e-14), since the kernel's `dp_t/dτ` is identically 0 and nothing
/// rescales the momentum (a rescaling to `g(u, u) = -1` after every step moves it by 2e-13
/// here).
#[test]
fn the_drift_of_the_4_velocity_is_reported_not_corrected() {
    let st = schwarzschild();
    let r0: f64 = 20.0;
    let settings = CameraSettings {
        position: [r0, 0.0, 0.0],
        velocity: [-(2.0 / r0).sqrt(), 0.0, 0.0],
        ..CameraSettings::default()
    };
    let first = Camera::new(&st, &settings).unwrap();
    let dt = 1.0;
    let path = camera_path(&st, &first, dt, 40, 1e-6).unwrap();
    assert!(path.stop.is_none());
    let (norm, _) = common_checks(0.0, &path, dt, 1.0);
    let mut er = 0.0f64;
    for (k, fr) in path.frames.iter().enumerate() {
        let r = (r0.powf(1.5) - 1.5 * 2f64.sqrt() * k as f64 * dt).powf(2.0 / 3.0);
        er = er.max((radius(&fr.camera.x) - r).abs() / r);
    }
    eprintln!(
        "tolerance 1e-6: |g(u,u)+1| up to {norm:.1e}, r {er:.1e} rel, E exact; {} steps",
        path.steps
    );
    assert!(er < 3e-5, "r off by {er:e}");
    assert!(norm < 1e-4, "g(u,u)+1 = {norm:e}");
}

/// The ISCO plunge in Schwarzschild: `E² = 8/9`, `L = 2 sqrt(3) M`.
///
/// With `u = 1/r`, `(du/dφ)² = (E² - 1)/L² + 2Mu/L² - u² + 2Mu³ = 2 (u - 1/6)³`, and with `ψ` the
/// azimuth still to go, `u = 1/6 + 2/ψ²`: `du/dψ = -4/ψ³ = -sqrt(2) (u - 1/6)^{3/2}`, so
/// `r(ψ) = 6M ψ²/(ψ² + 12)`, ψ decreasing as the orbit advances (`r → 6M` as `ψ → ∞`, `r → 0` at
/// `ψ = 0`). Proper time: `dφ/dτ = L u²`, so `dτ = -6 sqrt(3) ψ⁴/(ψ² + 12)² dψ` and
/// `τ(ψ) = 6 sqrt(3) (F(ψ0) - F(ψ))` with `F(ψ) = ψ - (3α/2) atan(ψ/α) + α² ψ / (2 (ψ² + α²))`,
/// `α = 2 sqrt(3)`. Radial velocity `dr/dτ = -sqrt(E² - (1 - 2/r)(1 + L²/r²)) = -sqrt(24 (u - 1/6)³)`.
///
/// Start exactly on the family at `r0 = 5.7 M` (`ψ0 = sqrt(12 r0 / (6 - r0))` = 15.1 rad, 2.4
/// turns to go) on the +x axis moving toward +y, converted to Kerr-Schild:
/// `u^t = E/f + (2M/r)/f u^r`, `u^x = u^r`, `u^y = r dφ/dτ = L/r`.
///
/// The orbit is ill-conditioned, as every orbit near the marginally stable one: an error `ε` in
/// `E²` or `L²` adds `~ε` to `(du/dφ)² = 2 w³` (`w = u - 1/6`, 8.8e-3 at the start), so the errors
/// of the integration are amplified by up to `~1/w³` ~ 1e6 at the start (from 5.9 M it is 5e7):
/// measured at tolerance 1e-10 / 1e-11 / 1e-12, `r(τ)` is off by 3e-7 / 2e-8 / 1.6e-9 relative,
/// the horizon's proper time by 3e-6 / 2.4e-7 / 1.8e-8, while `L_z` stays within 4e-9 / 3e-10 /
/// 2e-11. The test runs at 1e-12.
///
/// Checked at every frame, with bounds about 3 times the measured errors: `r` against the
/// azimuth swept (unwrapped `atan2(y, x)`: the orbit's shape, `r(φ)`) to 5e-9 relative, `r`
/// and the azimuth against `τ`'s `ψ` to 2e-8 relative and 4e-8 rad, `L_z = x u_y - y u_x` to
/// 2e-10, `E` to 1e-14, `|g(u,u) + 1|` to 1e-10; the stop at the horizon `ψ = sqrt(6)` with
/// its proper time to 2e-7.
#[test]
fn isco_plunge() {
    let st = schwarzschild();
    let (e, l) = ((8.0f64 / 9.0).sqrt(), 2.0 * 3f64.sqrt());
    let r0: f64 = 5.7;
    let psi0 = (12.0 * r0 / (6.0 - r0)).sqrt();
    let alpha = 2.0 * 3f64.sqrt();
    let big_f = |psi: f64| {
        psi - 1.5 * alpha * (psi / alpha).atan()
            + alpha * alpha * psi / (2.0 * (psi * psi + alpha * alpha))
    };
    let tau_of = |psi: f64| 6.0 * 3f64.sqrt() * (big_f(psi0) - big_f(psi));
    // ψ(τ) by bisection (τ decreases in ψ).
    let psi_of = |tau: f64| {
        let (mut lo, mut hi) = (0.0, psi0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if tau_of(mid) > tau {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let f = 1.0 - 2.0 / r0;
    let w = 1.0 / r0 - 1.0 / 6.0;
    let ur = -(24.0 * w.powi(3)).sqrt();
    let u = [e / f + (2.0 / r0) / f * ur, ur, l / r0, 0.0];
    let x = [0.0, r0, 0.0, 0.0];
    let g = ks_metric(0.0, &x);
    assert_close("g(u,u) of the start", dot(&g, &u, &u), -1.0, 1e-14);
    // Axes: any orthonormal triad (radial, azimuthal, z) orthogonal to u, by Gram-Schmidt
    // (`v + g(v, u) u` is orthogonal to the unit timelike `u`).
    let (ex, ey) = ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]);
    let cx = dot(&g, &ex, &u);
    let fwd = unit(&g, std::array::from_fn(|i| ex[i] + cx * u[i]));
    let (cu, cf) = (dot(&g, &ey, &u), dot(&g, &ey, &fwd));
    let right = unit(&g, std::array::from_fn(|i| ey[i] + cu * u[i] - cf * fwd[i]));
    let first = camera(0.0, x, u, [fwd, right, [0.0, 0.0, 0.0, 1.0]]);
    let dt = 2.5;
    let tol = 1e-12;
    let path = camera_path(&st, &first, dt, 200, tol).unwrap();
    let tau_h = tau_of(6f64.sqrt());
    let stop = path.stop.expect("the plunge ends in the hole");
    assert_eq!(stop.reason, StopReason::Captured);
    assert_eq!(path.frames.len(), (tau_h / dt).floor() as usize + 1);
    assert_eq!(stop.frame, path.frames.len());
    assert_close("proper time at the horizon", stop.proper_time, tau_h, 2e-7);
    let (norm, ortho) = common_checks(0.0, &path, dt, e);
    let (mut er, mut ephi, mut el, mut eshape) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut swept = 0.0;
    let mut last = 0.0f64;
    for (k, fr) in path.frames.iter().enumerate() {
        let c = &fr.camera;
        let phi = c.x[2].atan2(c.x[1]);
        swept += (phi - last + PI).rem_euclid(2.0 * PI) - PI;
        last = phi;
        let psi = psi_of(k as f64 * dt);
        let r = 6.0 * psi * psi / (psi * psi + 12.0);
        er = er.max((radius(&c.x) - r).abs() / r);
        ephi = ephi.max((swept - (psi0 - psi)).abs());
        let p = lower(&ks_metric(0.0, &c.x), &c.e0);
        let lz = c.x[1] * p[2] - c.x[2] * p[1];
        el = el.max((lz - l).abs());
        assert!(c.x[3] == 0.0, "frame {k} left the plane");
        let psi_s = psi0 - swept;
        eshape =
            eshape.max((radius(&c.x) - 6.0 * psi_s * psi_s / (psi_s * psi_s + 12.0)).abs() / r);
    }
    eprintln!(
        "isco plunge: {} frames, r(phi) {eshape:.1e} rel, r(tau) {er:.1e} rel, azimuth {ephi:.1e} rad, L_z {el:.1e}, \
         |g(u,u)+1| {norm:.1e}, orthonormality {ortho:.1e}, horizon at tau {:.10} vs {tau_h:.10}, \
         {} steps",
        path.frames.len(),
        stop.proper_time,
        path.steps
    );
    assert!(eshape < 5e-9, "r(phi) off by {eshape:e} relative");
    assert!(er < 2e-8, "r(tau) off by {er:e} relative");
    assert!(ephi < 4e-8, "azimuth off by {ephi:e}");
    assert!(el < 2e-10, "L_z off by {el:e}");
    assert!(
        norm < 1e-10 && ortho < 1e-10,
        "g(u,u)+1 {norm:e}, orthonormality {ortho:e}"
    );
}

/// The comoving radial and azimuthal axes of the circular-orbit observer `u` at `x` (on the
/// orbit, in the plane z = 0): the unit vectors orthogonal to `u` in the planes of `(∂_t, ∂_r)`
/// and of `(∂_t, ∂_φ)` (both orthogonal to each other: `g_rφ = g_tφ = 0` in Kerr-Schild
/// Schwarzschild), the latter along the motion.
fn comoving_axes(x: &[f64; 4], u: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    let g = ks_metric(0.0, x);
    let r = radius(x);
    let dt = [1.0, 0.0, 0.0, 0.0];
    let along = |d: [f64; 4]| {
        let c = -dot(&g, &d, u) / dot(&g, &dt, u);
        unit(&g, [d[0] + c, d[1], d[2], d[3]])
    };
    let radial = along([0.0, x[1] / r, x[2] / r, 0.0]);
    let azimuthal = along([0.0, -x[2] / r, x[1] / r, 0.0]);
    (radial, azimuthal)
}

/// Parallel transport on circular geodesics at r = 10 M and 20 M: geodetic precession.
///
/// The circular orbit: `Ω = dφ/dt = sqrt(M/r³)`, `u^t = 1/sqrt(1 - 3M/r)` (Schwarzschild and
/// Kerr-Schild alike, `u^r = 0`), one turn in proper time `τ_1 = 2π/Ω · sqrt(1 - 3M/r)`.
/// A transported spatial vector, seen on the comoving radial/azimuthal axes
/// ([`comoving_axes`]), turns against the orbit by `sqrt(1 - 3M/r) φ` (Hartle, *Gravity*, ch. 14,
/// geodetic precession: `s^r̂ ∝ cos(Ω' t)`, `Ω' = sqrt(1 - 3M/r) Ω`). After exactly one turn the camera is back at the
/// same point with the same `u` (the metric does not depend on `t`), the comoving axes are the
/// first ones again, so the axes have turned by `2π - 2π sqrt(1 - 3M/r)` relative to where they
/// started, in the orbit's sense: the geodetic angle `2π (1 - sqrt(1 - 3M/r))` (1.0263 rad at
/// 10 M, 0.4904 at 20 M), not the orbital angle 2π (which a camera whose axes kept pointing at
/// the hole would show).
///
/// Checked at tolerance 1e-12, 16 frames per turn: at every frame the position against
/// `φ = Ω u^t τ` to 1e-8 r and the angle of the transported forward axis on the comoving axes
/// (`atan2` of its components) against `-sqrt(1 - 3M/r) φ` to 1e-9 rad (measured 4.8e-11 at
/// 10 M, 1.9e-11 at 20 M), up staying `∂_z`; after one turn, the angle between the final and the
/// first forward (and right) axes against the geodetic angle to 1e-9 rad (measured 2.4e-11,
/// 3.5e-12).
#[test]
fn geodetic_precession_on_circular_orbits() {
    let st = schwarzschild();
    for r in [10.0f64, 20.0] {
        let s = (1.0 - 3.0 / r).sqrt();
        let omega = r.powf(-1.5);
        let ut = 1.0 / s;
        let x = [0.0, r, 0.0, 0.0];
        let u = [ut, 0.0, r * omega * ut, 0.0];
        let (radial, azimuthal) = comoving_axes(&x, &u);
        let first = camera(0.0, x, u, [radial, azimuthal, [0.0, 0.0, 0.0, 1.0]]);
        let per_turn = 16;
        let tau1 = 2.0 * PI / omega * s;
        let dt = tau1 / per_turn as f64;
        let path = camera_path(&st, &first, dt, per_turn + 1, 1e-12).unwrap();
        assert!(path.stop.is_none(), "{:?}", path.stop);
        common_checks(0.0, &path, dt, (1.0 - 2.0 / r) * ut);
        let mut worst = 0.0f64;
        for (k, fr) in path.frames.iter().enumerate() {
            let c = &fr.camera;
            let g = ks_metric(0.0, &c.x);
            let phi = omega * ut * k as f64 * dt;
            let want_x = [r * phi.cos(), r * phi.sin(), 0.0];
            for i in 0..3 {
                assert!(
                    (c.x[i + 1] - want_x[i]).abs() < 1e-8 * r,
                    "r = {r} frame {k}: {:?}",
                    c.x
                );
            }
            let (rad, azi) = comoving_axes(&c.x, &c.e0);
            let angle = dot(&g, &c.forward, &azi).atan2(dot(&g, &c.forward, &rad));
            let want = -s * phi;
            let err = ((angle - want + PI).rem_euclid(2.0 * PI) - PI).abs();
            worst = worst.max(err);
            assert!(err < 1e-9, "r = {r} frame {k}: angle {angle} vs {want}");
            for i in 0..4 {
                assert!(
                    (c.up[i] - eta(3, i)).abs() < 1e-12,
                    "r = {r}: up {:?}",
                    c.up
                );
            }
        }
        let end = &path.frames[per_turn].camera;
        let g = ks_metric(0.0, &end.x);
        let geodetic = 2.0 * PI * (1.0 - s);
        let turned = |v: &[f64; 4], a: &[f64; 4], b: &[f64; 4]| dot(&g, v, b).atan2(dot(&g, v, a));
        let fwd = turned(&end.forward, &first.forward, &first.right);
        let right = turned(&end.right, &first.right, &first.forward.map(|c| -c));
        eprintln!(
            "circular orbit r = {r}: turned by {fwd:.12} (forward), {right:.12} (right) vs \
             geodetic {geodetic:.12}: {:.1e} rad; along the orbit {worst:.1e}; {} steps",
            (fwd - geodetic).abs().max((right - geodetic).abs()),
            path.steps
        );
        assert_close("forward turned by", fwd, geodetic, 1e-9);
        assert_close("right turned by", right, geodetic, 1e-9);
    }
}

/// A camera falling from rest at infinity sees the shadow through aberration.
///
/// The static observer at `r` sees the shadow's edge at `α_s` from the direction to the hole,
/// `sin α_s = 3 sqrt(3) M sqrt(1 - 2M/r) / r` (Synge; `α_s = 90°` at the photon sphere). The
/// falling observer moves toward the hole at `v = sqrt(2M/r)` relative to it; for an observer
/// moving with speed `v`, a direction at angle `θ` from the velocity in the static frame is seen
/// at `θ'` with `cos θ' = (cos θ + v) / (1 + v cos θ)` (directions crowd toward the motion, as in
/// `tests/aberration.rs`): the hole is straight ahead, so
/// `cos α_f = (cos α_s + v) / (1 + v cos α_s)`, a smaller shadow: 24.21° at 6 M (`α_s = 45°`,
/// `v = 1/sqrt(3)`), 35.26° at 3 M (`α_s = 90°`, `v = sqrt(2/3)`, `cos α_f = sqrt(2/3)`).
///
/// The camera starts as a scene builds it at `r0` with `r0^{3/2} = 2·6^{3/2} - 3^{3/2}`, so that
/// frames 1 and 2 are at 6 M and 3 M exactly (equal proper times `(2/3) Δ(r^{3/2}) / sqrt(2)`,
/// see [`radial_free_fall_from_rest_at_infinity`]). From those frames' cameras the shadow's edge
/// is bisected with the renderer's tracer in the forward-right and forward-up planes, to 1e-11
/// rad, and must match `α_f` within 1e-9 rad (measured 8e-11).
#[test]
fn falling_camera_sees_the_aberrated_shadow() {
    let st = schwarzschild();
    let r0 = (2.0 * 6f64.powf(1.5) - 3f64.powf(1.5)).powf(2.0 / 3.0);
    let settings = CameraSettings {
        position: [r0, 0.0, 0.0],
        velocity: [-(2.0 / r0).sqrt(), 0.0, 0.0],
        ..CameraSettings::default()
    };
    let first = Camera::new(&st, &settings).unwrap();
    let dt = (2.0 / 3.0) * (r0.powf(1.5) - 6f64.powf(1.5)) / 2f64.sqrt();
    let path = camera_path(&st, &first, dt, 3, 1e-12).unwrap();
    assert!(path.stop.is_none());
    let s = TraceSettings::new(1e-10, 200_000, 1000.0, [0.0; 3], 1.0);
    for (fr, r, degrees) in [
        (&path.frames[1], 6.0f64, 24.20),
        (&path.frames[2], 3.0, 35.26),
    ] {
        let c = &fr.camera;
        assert_close("camera radius", radius(&c.x), r, 1e-9 * r);
        let v = (2.0 / r).sqrt();
        let cos_s = (1.0 - (27.0f64.sqrt() * (1.0 - 2.0 / r).sqrt() / r).powi(2))
            .max(0.0)
            .sqrt();
        let want = ((cos_s + v) / (1.0 + v * cos_s)).acos();
        assert!(
            (want.to_degrees() - degrees).abs() < 0.01,
            "{}",
            want.to_degrees()
        );
        let fate = |n: [f64; 3]| trace(&st, c.x, c.covariant(&c.ray(&n)), &s).fate;
        for (what, plane) in [("right", 1), ("up", 2)] {
            let dir = |chi: f64| {
                let mut n = [chi.cos(), 0.0, 0.0];
                n[plane] = chi.sin();
                n
            };
            let (mut lo, mut hi) = (0.0, PI);
            assert_eq!(fate(dir(lo)), Fate::Captured);
            assert_eq!(fate(dir(hi)), Fate::Escaped);
            while hi - lo > 1e-11 {
                let mid = 0.5 * (lo + hi);
                match fate(dir(mid)) {
                    Fate::Captured => lo = mid,
                    Fate::Escaped => hi = mid,
                    other => panic!("r = {r}: {other:?} at {mid}"),
                }
            }
            let edge = 0.5 * (lo + hi);
            eprintln!(
                "falling camera at r = {r}: edge {what} {:.10} deg vs {:.10}: {:.1e} rad",
                edge.to_degrees(),
                want.to_degrees(),
                (edge - want).abs()
            );
            assert_close(&format!("r = {r}: edge {what}"), edge, want, 1e-9);
        }
    }
}

/// Kerr, spin 0.9: a camera on an inclined, eccentric bound orbit (built by a scene's rule: the
/// Kerr-Schild normal observer at (6, 1, 4) M boosted by (-0.1, 0.45, 0.15)) for 300 M of proper
/// time, 60 frames.
///
/// Along a timelike geodesic of Kerr (Kerr-Schild Cartesian, spin along +z), conserved exactly:
/// `E = -u_t`, `L_z = x u_y - y u_x` and Carter's
/// `Q = u_θ² + cos²θ (a² (1 - E²) + L_z²/sin²θ)` (the photon's `Q` of
/// [`KerrChart::constants`] plus `a² cos²θ` for unit mass; `u_θ = u_i ∂x^i/∂θ`, the same in
/// Kerr-Schild and Boyer-Lindquist since the charts' `t` and `φ` differ by functions of `r`).
/// Parallel transport keeps the tetrad orthonormal, `g(e_a, e_b) = η_ab`, in the closed-form
/// metric.
///
/// Checked at every frame: `E` to 1e-14, `L_z` and `Q` to 1e-9 of their scale,
/// `|g(e_a, e_b) - η_ab| <= 1e-9`.
#[test]
fn kerr_constants_and_an_orthonormal_tetrad() {
    let a = 0.9;
    let st = kerr(a);
    let settings = CameraSettings {
        position: [6.0, 1.0, 4.0],
        velocity: [0.165, 0.407, 0.110],
        frame: Frame::Normal,
        ..CameraSettings::default()
    };
    let first = Camera::new(&st, &settings).unwrap();
    let chart = KerrChart { a };
    let constants = |c: &Camera| {
        let p = lower(&ks_metric(a, &c.x), &c.e0);
        let k = chart.constants(&c.x, &p);
        let r = chart.radius(&[c.x[1], c.x[2], c.x[3]]);
        let cos2 = (c.x[3] / r).powi(2);
        (k.energy, k.angular_momentum, k.carter + a * a * cos2)
    };
    let (e0, l0, q0) = constants(&first);
    assert!(e0 < 1.0, "a bound orbit: E = {e0}");
    let dt = 5.0;
    let path = camera_path(&st, &first, dt, 61, 1e-11).unwrap();
    assert!(path.stop.is_none(), "{:?}", path.stop);
    let (norm, ortho) = common_checks(a, &path, dt, e0);
    let (mut el, mut eq) = (0.0f64, 0.0f64);
    let (mut r_min, mut r_max) = (f64::INFINITY, 0.0f64);
    let scale = 1.0 + l0 * l0 + q0.abs();
    for fr in &path.frames {
        let (_, l, q) = constants(&fr.camera);
        el = el.max((l - l0).abs() / scale.sqrt());
        eq = eq.max((q - q0).abs() / scale);
        let r = chart.radius(&[fr.camera.x[1], fr.camera.x[2], fr.camera.x[3]]);
        r_min = r_min.min(r);
        r_max = r_max.max(r);
    }
    eprintln!(
        "kerr 0.9: E {e0:.6}, L_z {l0:.6}, Q {q0:.6}, r in [{r_min:.3}, {r_max:.3}]: L_z {el:.1e}, \
         Q {eq:.1e}, |g(u,u)+1| {norm:.1e}, orthonormality {ortho:.1e}; {} steps",
        path.steps
    );
    assert!(q0 > 1.0, "an inclined orbit: Q = {q0}");
    assert!(el < 1e-9 && eq < 1e-9, "L_z {el:e}, Q {eq:e}");
    assert!(
        norm < 1e-9 && ortho < 1e-9,
        "g(u,u)+1 {norm:e}, orthonormality {ortho:e}"
    );
}

/// A hole moving at `V = 0.6` along +x (`schwarzschild_moving`, a time-dependent metric) and a
/// camera falling into it from rest at infinity, radially along -y in the hole's rest frame,
/// from 20 M.
///
/// The scene's coordinates are the Lorentz boost of the hole's rest-frame Kerr-Schild ones
/// (`t' = γ (t - V x)`, `x' = γ (x - V t)`, `y' = y`, `z' = z`; `γ = 1.25`), and the camera
/// starts at `t = t' = 0` on the y axis, so in the rest frame it is the fall of
/// [`radial_free_fall_from_rest_at_infinity`] turned onto the y axis: `y' = r(τ)`, `x' = 0`,
/// `t'(τ) = T(v(τ)) - T(v0)`, with tetrad `u' = ((1 + v + v²)/(1 + v), 0, -v, 0)`,
/// `forward' = (v/(1 + v), 0, -1, 0)` and the transverse `∂_x'`, `∂_z`. In scene coordinates:
/// `t = γ t'`, `x = γ V t'`, `y = r`, and each leg `w'` becomes `(γ (w'^t + V w'^x),
/// γ (w'^x + V w'^t), w'^y, w'^z)`.
///
/// Checked at every frame (tolerance 1e-10; measured in brackets): the event to 2e-8 (9e-9),
/// every tetrad component to 1e-8 (1.1e-9), the reported `|g(u,u) + 1|` and orthonormality (in
/// the kernel's metric) to 3e-9 (1.2e-9); the stop after frame 40 with the horizon's proper
/// time (the rest frame's, 40.83 M) to 1e-8 (1e-9).
#[test]
fn falling_into_a_moving_hole() {
    let big_v: f64 = 0.6;
    let gamma = 1.0 / (1.0 - big_v * big_v).sqrt();
    let hole = BlackHole {
        velocity: Some([big_v, 0.0, 0.0]),
        ..BlackHole::at_rest(1.0, 0.0, [0.0; 3])
    };
    let st = match HoleKernel::of(&hole) {
        HoleKernel::SchwarzschildMoving(k) => k,
        other => panic!("a moving hole without spin gets {other:?}"),
    };
    let r0: f64 = 20.0;
    let boost = |w: [f64; 4]| {
        [
            gamma * (w[0] + big_v * w[1]),
            gamma * (w[1] + big_v * w[0]),
            w[2],
            w[3],
        ]
    };
    let legs = |v: f64| {
        [
            boost([(1.0 + v + v * v) / (1.0 + v), 0.0, -v, 0.0]),
            boost([v / (1.0 + v), 0.0, -1.0, 0.0]),
            boost([0.0, 1.0, 0.0, 0.0]),
            [0.0, 0.0, 0.0, 1.0],
        ]
    };
    let v0 = (2.0 / r0).sqrt();
    let [u, fwd, right, up] = legs(v0);
    let x = [0.0, 0.0, r0, 0.0];
    let first = Camera {
        x,
        g: st.metric(&x),
        e0: u,
        forward: fwd,
        right,
        up,
    };
    let dt = 1.0;
    let path = camera_path(&st, &first, dt, 45, 1e-10).unwrap();
    let stop = path.stop.expect("the camera falls in");
    assert_eq!((stop.frame, stop.reason), (41, StopReason::Captured));
    let tau_h = (2.0 / 3.0) * (r0.powf(1.5) - 2f64.powf(1.5)) / 2f64.sqrt();
    assert_close("proper time at the horizon", stop.proper_time, tau_h, 1e-8);
    let t_of = |v: f64| 4.0 * (-1.0 / (3.0 * v.powi(3)) - 1.0 / v + ((1.0 + v) / v).ln());
    let (mut ex, mut ee, mut diag) = (0.0f64, 0.0f64, 0.0f64);
    for (k, fr) in path.frames.iter().enumerate() {
        assert_eq!(fr.proper_time, k as f64 * dt);
        let c = &fr.camera;
        let r = (r0.powf(1.5) - 1.5 * 2f64.sqrt() * k as f64 * dt).powf(2.0 / 3.0);
        let v = (2.0 / r).sqrt();
        let t_rest = t_of(v) - t_of(v0);
        let want = [gamma * t_rest, gamma * big_v * t_rest, r, 0.0];
        for i in 0..4 {
            ex = ex.max((c.x[i] - want[i]).abs());
            assert!(
                (c.x[i] - want[i]).abs() < 2e-8,
                "frame {k}: {:?} vs {want:?}",
                c.x
            );
        }
        for (leg, w) in [c.e0, c.forward, c.right, c.up].iter().zip(&legs(v)) {
            for i in 0..4 {
                ee = ee.max((leg[i] - w[i]).abs());
                assert!((leg[i] - w[i]).abs() < 1e-8, "frame {k}: {leg:?} vs {w:?}");
            }
        }
        diag = diag.max(fr.norm_error.abs()).max(fr.orthonormality_error);
    }
    eprintln!(
        "moving hole: event {ex:.1e}, tetrad {ee:.1e}, reported drift {diag:.1e}, horizon at \
         tau {:.12} vs {tau_h:.12}; {} steps",
        stop.proper_time, path.steps
    );
    assert!(diag < 3e-9, "reported drift {diag:e}");
}

/// [`scene_path`] integrates in the kernel [`renderer::render_scene`] would render the scene
/// with, from the scene's camera, at the scene's tolerance: for one hole at rest it is
/// [`camera_path`] with that kernel and the scene's camera, bit for bit, and for two holes at
/// rest [`camera_path_with`] in their pair kernel (about their centre of mass, their total mass
/// the length scale); without holes a
/// straight line; scene and path errors come back as scene errors naming the field.
#[test]
fn scene_path_follows_the_scene() {
    let camera = CameraSettings {
        position: [20.0, 0.0, 0.0],
        velocity: [-0.1f64.sqrt(), 0.0, 0.0],
        ..CameraSettings::default()
    };
    let mut scene = Scene {
        camera: camera.clone(),
        black_holes: vec![BlackHole::at_rest(1.0, 0.0, [0.0; 3])],
        ..Scene::default()
    };
    scene.integrator.tolerance = 1e-10;
    let got = scene_path(&scene, 1.0, 45).unwrap();
    let st = schwarzschild();
    let want = camera_path(&st, &Camera::new(&st, &camera).unwrap(), 1.0, 45, 1e-10).unwrap();
    assert_eq!(got.stop, want.stop);
    assert_eq!(got.frames.len(), want.frames.len());
    for (a, b) in got.frames.iter().zip(&want.frames) {
        assert_eq!(a.camera.x, b.camera.x);
        assert_eq!(a.camera.forward, b.camera.forward);
    }
    let stop = got.stop.unwrap();
    let message = renderer::freefall::FreefallError::Stopped(stop).to_string();
    assert!(
        message.contains("capture region") && message.contains("frame 41"),
        "{message}"
    );

    // Two holes at rest: their pair kernel, as render_scene uses.
    let holes = vec![
        BlackHole::at_rest(1.0, 0.0, [0.0, 8.0, 0.0]),
        BlackHole::at_rest(0.5, 0.0, [0.0, -8.0, 0.0]),
    ];
    let pair = Scene {
        black_holes: holes.clone(),
        ..scene.clone()
    };
    let got = scene_path(&pair, 2.0, 6).unwrap();
    let Some(PairKernel::Schwarzschild(st)) = PairKernel::of(&holes[0], &holes[1]) else {
        panic!("two holes at rest without spin get a pair kernel");
    };
    let settings = PathSettings {
        length_scale: 1.5,
        centre: pair.escape_sphere().0,
        ..PathSettings::new(2.0, 6, 1e-10)
    };
    let first = Camera::new(&st, &camera).unwrap();
    let want = camera_path_with(&st, &first, &settings).unwrap();
    assert!(got.stop.is_none() && want.stop.is_none());
    for (a, b) in got.frames.iter().zip(&want.frames) {
        assert_eq!(a.camera.x, b.camera.x);
        assert_eq!(a.camera.up, b.camera.up);
    }

    let flat = Scene {
        camera: camera.clone(),
        ..Scene::default()
    };
    let path = scene_path(&flat, 2.0, 4).unwrap();
    assert!(path.stop.is_none());
    let last = &path.frames[3].camera;
    let gamma = 1.0 / 0.9f64.sqrt();
    assert_close("flat: t", last.x[0], 6.0 * gamma, 1e-12);
    assert_close(
        "flat: x",
        last.x[1],
        20.0 - 6.0 * gamma * 0.1f64.sqrt(),
        1e-12,
    );

    let e = scene_path(&scene, -1.0, 3).unwrap_err().to_string();
    assert!(e.contains("animation.dt"), "{e}");
    let inside = Scene {
        camera: CameraSettings {
            position: [1.5, 0.0, 0.0],
            ..camera
        },
        ..scene
    };
    let e = scene_path(&inside, 1.0, 3).unwrap_err().to_string();
    assert!(e.contains("camera.position"), "{e}");
}

/// A `motion = "geodesic"` scene renders each frame from the falling camera's own event and
/// transported axes: a camera dropped from rest at infinity (E = 1, met at 20 M with the
/// static observer's infall speed √(2M/r)) sees at 6 M the shadow its aberration predicts,
/// 24.20°, not the 45° a static camera there sees.
#[test]
fn a_geodesic_scene_renders_from_the_falling_camera() {
    use renderer::frames::render_frame;
    use renderer::{Fate, RenderOptions, Scene, Sky};
    let (r0, r) = (20.0f64, 6.0f64);
    let tau = 2.0 / 3.0 * (r0.powf(1.5) - r.powf(1.5)) / 2f64.sqrt();
    let v = (2.0 / r0).sqrt();
    let (w, fov) = (241u32, 70.0f64);
    let scene = Scene::from_toml(&format!(
        "[image]\nwidth = {w}\nheight = 1\nfov_deg = {fov}\n\
         [camera]\nposition = [{r0}, 0.0, 0.0]\nvelocity = [-{v}, 0.0, 0.0]\nmotion = \"geodesic\"\n\
         [animation]\nframes = 3\ndt = {}\n\
         [integrator]\ntolerance = 1e-10\n[[black_hole]]\nmass = 1.0\n",
        tau / 2.0
    ))
    .unwrap();
    let frame = scene.frame(2).unwrap();
    assert!((frame.proper_time - tau).abs() < 1e-12);
    let fc = frame.scene.camera_frame.clone().unwrap();
    let at = (fc.x[1].powi(2) + fc.x[2].powi(2) + fc.x[3].powi(2)).sqrt();
    assert!((at - r).abs() < 1e-7, "frame 2 at r = {at}");
    let (out, record) =
        render_frame(&scene, 2, &Sky::Procedural, &RenderOptions::default()).unwrap();
    assert_eq!(out.camera, fc);
    assert_eq!(record.camera_event, fc.x);
    assert_eq!(record.proper_time, frame.proper_time);
    let captured: Vec<u32> = (0..w)
        .filter(|&i| out.ray(i, 0).fate == Fate::Captured)
        .collect();
    let (first, last) = (captured[0], *captured.last().unwrap());
    assert_eq!(captured.len() as u32, last - first + 1, "one interval");
    // The shadow's half-width from its edge pixels' boundaries.
    let half = (0.5 * fov.to_radians()).tan();
    let angle = |edge: f64| {
        ((edge / w as f64 * 2.0 - 1.0) * half)
            .atan()
            .abs()
            .to_degrees()
    };
    let (lo, hi) = (angle(first as f64), angle(last as f64 + 1.0));
    let step = angle(w as f64 / 2.0 + 1.0);
    let want = 24.2034;
    assert!(
        (lo - want).abs() <= step && (hi - want).abs() <= step,
        "shadow edges at {lo:.3}° and {hi:.3}°, want {want}° (pixel {step:.3}°)"
    );
}
