//! Hard cases: where ray tracers break, each against an answer the tracer did not compute.
//!
//! References (nothing here comes from the integrator under test): Bardeen's critical curve of
//! Kerr (the spherical photon orbits' `xi(r)`, `eta(r)`), the exact equatorial critical photons
//! of Kerr in the closed-form Kerr-Schild metric (written out below, independent of the
//! generated kernel), Synge's formula for Schwarzschild, the exact Schwarzschild orbits of
//! [`renderer::exact`] and the Kerr constants of motion ([`renderer::exact::KerrChart`]).
//!
//! Conserved along every Kerr photon (Kerr-Schild Cartesian coordinates, spin along +z) and
//! checked here: `L_z = x p_y - y p_x` (for Kerr, where frame dragging makes it non-trivial),
//! Carter's `Q` and the null constraint `H = 1/2 g^ab p_a p_b = 0`. Not `E = p_t`: the kernel
//! has `dp_t/dλ = 0` identically, so `E` is conserved by construction and checking it tests
//! nothing.
//!
//! Units `G = c = 1`, `M = 1`, signature `(-, +, +, +)`.

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::Spacetime;
use renderer::exact::{KerrChart, Schwarzschild};
use renderer::geometry::hamiltonian;
use renderer::scene::{CameraSettings, Frame};
use renderer::trace::{trace, trace_many, trace_state, TraceSettings, Traced};
use renderer::{Camera, Fate, SceneError};
use std::f64::consts::PI;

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

/// `(xi, eta) = (L_z / E, Q / E^2)` of the physical photon whose backward-traced ray is `(x, p)`
/// (both ratios are the same for the ray and its time reverse).
fn xi_eta(a: f64, x: &[f64; 4], p: &[f64; 4]) -> (f64, f64) {
    let k = KerrChart { a }.constants(x, p);
    (
        k.angular_momentum / k.energy,
        k.carter / (k.energy * k.energy),
    )
}

/// The Kerr-Schild metric of Kerr (M = 1, spin `a` along +z) and its inverse in closed form,
/// `g = eta + f l l`, `g^-1 = eta - f l^ l^` with `f = 2 r^3 / (r^4 + a^2 z^2)`,
/// `l = (1, (r x + a y) / (r^2 + a^2), (r y - a x) / (r^2 + a^2), z / r)` (null, so the inverse
/// is exact): written out here so that the references below do not use the generated kernel.
fn ks_metric(a: f64, x: &[f64; 4]) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let r = radius(a, x);
    let (xx, y, z) = (x[1], x[2], x[3]);
    let f = 2.0 * r.powi(3) / (r.powi(4) + a * a * z * z);
    let ra = r * r + a * a;
    let l = [1.0, (r * xx + a * y) / ra, (r * y - a * xx) / ra, z / r];
    let lu = [-1.0, l[1], l[2], l[3]];
    let eta = |i: usize, j: usize| {
        if i != j {
            0.0
        } else if i == 0 {
            -1.0
        } else {
            1.0
        }
    };
    let g = std::array::from_fn(|i| std::array::from_fn(|j| eta(i, j) + f * l[i] * l[j]));
    let gi = std::array::from_fn(|i| std::array::from_fn(|j| eta(i, j) - f * lu[i] * lu[j]));
    (g, gi)
}

fn contract(m: &[[f64; 4]; 4], u: &[f64; 4], v: &[f64; 4]) -> f64 {
    (0..4)
        .map(|i| (0..4).map(|j| m[i][j] * u[i] * v[j]).sum::<f64>())
        .sum()
}

fn raise(gi: &[[f64; 4]; 4], p: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| (0..4).map(|j| gi[i][j] * p[j]).sum())
}

/// Asserts, for a traced ray that escaped, Carter's `Q`, (for `a != 0`) `L_z` and the null
/// constraint at the escape sphere within `c tol` of their scales; no NaN, a decided fate, and
/// a null start (rounding). Returns the errors `(dQ, dL_z, H)` relative to their scales.
fn conserved<S: Spacetime>(
    st: &S,
    a: f64,
    x0: &[f64; 4],
    p0: &[f64; 4],
    t: &Traced,
    tol: f64,
    what: &str,
) -> (f64, f64, f64) {
    conserved_within(st, a, x0, p0, t, tol, 1e4, what)
}

/// [`conserved`] with the running null constraint allowed `running * tol` and the final `Q`,
/// `L_z` and `H` (relative to their scales in `E`) `running * tol / 10`: rays that circle a near-extremal hole's prograde
/// photon orbit, where `|p| >> E`, accumulate more (measured at tolerance 1e-10 after grazing
/// the spin-0.998 orbit: `H / E^2` = 2.8e-6, `L_z` off by 4.9e-8 of its scale).
#[allow(clippy::too_many_arguments)]
fn conserved_within<S: Spacetime>(
    st: &S,
    a: f64,
    x0: &[f64; 4],
    p0: &[f64; 4],
    t: &Traced,
    tol: f64,
    running: f64,
    what: &str,
) -> (f64, f64, f64) {
    assert!(
        t.fate == Fate::Escaped || t.fate == Fate::Captured,
        "{what}: fate {:?} after {} steps",
        t.fate,
        t.steps
    );
    let p2: f64 = p0.iter().map(|c| c * c).sum::<f64>().max(1.0);
    assert!(
        hamiltonian(st, x0, p0).abs() < 1e-13 * p2,
        "{what}: not null"
    );
    assert!(
        t.max_constraint < running * tol,
        "{what}: null constraint {} at tolerance {tol}",
        t.max_constraint
    );
    let Some(c) = &t.crossing else {
        return (0.0, 0.0, 0.0);
    };
    let k0 = KerrChart { a }.constants(x0, p0);
    let k1 = KerrChart { a }.constants(&c.x, &c.p);
    let e2 = k0.energy * k0.energy;
    let scale = e2 + k0.angular_momentum.powi(2) + k0.carter.abs();
    let dq = (k1.carter - k0.carter).abs() / scale;
    let dl = (k1.angular_momentum - k0.angular_momentum).abs() / scale.sqrt();
    let h = hamiltonian(st, &c.x, &c.p).abs() / e2;
    let end = 0.1 * running * tol;
    assert!(
        dq < end,
        "{what}: Q {} -> {} at tolerance {tol}",
        k0.carter,
        k1.carter
    );
    if a != 0.0 {
        assert!(
            dl < end,
            "{what}: L_z {} -> {} at tolerance {tol}",
            k0.angular_momentum,
            k1.angular_momentum
        );
    }
    assert!(
        h < end,
        "{what}: H = {h:e} at the escape sphere, tolerance {tol}"
    );
    (dq, dl, h)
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

/// The photon of camera-frame direction `n` (made unit).
fn photon(cam: &Camera, n: [f64; 3]) -> ([f64; 4], [f64; 4]) {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (cam.x, cam.covariant(&cam.ray(&n.map(|c| c / len))))
}

/// Bisection of `fate(s)` between `lo` (captured) and `hi` (escaped) to `precision`: the edge
/// and the escaped ray's parameter closest to it.
fn bisect(fate: impl Fn(f64) -> Fate, mut lo: f64, mut hi: f64, precision: f64) -> (f64, f64) {
    assert_eq!(
        fate(lo),
        Fate::Captured,
        "bisection start {lo} must be captured"
    );
    assert_eq!(fate(hi), Fate::Escaped, "bisection end {hi} must escape");
    while (hi - lo).abs() > precision {
        let mid = 0.5 * (lo + hi);
        match fate(mid) {
            Fate::Escaped => hi = mid,
            Fate::Captured => lo = mid,
            f => panic!("bisection at {mid}: {f:?}"),
        }
    }
    (0.5 * (lo + hi), hi)
}

/// Bardeen's critical curve (M = 1): the spherical photon orbits of radius `r` in
/// `[r_ph+, r_ph-]`, `r_ph± = 2 (1 + cos(2/3 arccos(∓a)))`, have
/// `xi(r) = (r^2 (3 - r) - a^2 (r + 1)) / (a (r - 1))` and
/// `eta(r) = r^3 (4 a^2 - r (r - 3)^2) / (a^2 (r - 1)^2)`.
struct Critical {
    a: f64,
}

impl Critical {
    fn xi(&self, r: f64) -> f64 {
        let a = self.a;
        (r * r * (3.0 - r) - a * a * (r + 1.0)) / (a * (r - 1.0))
    }
    fn eta(&self, r: f64) -> f64 {
        let a = self.a;
        r.powi(3) * (4.0 * a * a - r * (r - 3.0).powi(2)) / (a * a * (r - 1.0).powi(2))
    }
    /// `(r_ph+, r_ph-)`: prograde and retrograde circular photon orbits.
    fn radii(&self) -> (f64, f64) {
        let f = |s: f64| 2.0 * (1.0 + ((2.0 / 3.0) * (s * self.a).acos()).cos());
        (f(-1.0), f(1.0))
    }
    /// The orbit radius with `xi(r) = xi` (`xi` decreases along `[r_ph+, r_ph-]`).
    fn r_of_xi(&self, xi: f64) -> f64 {
        let (mut lo, mut hi) = self.radii();
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.xi(mid) > xi {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Near-extremal spins (0.998 and 0.9999, the latter's prograde photon orbit 0.03 M outside the
/// horizon), static camera at 1000 M on the equator. The shadow's edge is bisected along the
/// central row (both sides), the central column and the column halfway to the left edge.
///
/// Proves: (1) the rays at the edge carry Bardeen's critical constants: on the row
/// `xi = xi(r_ph±)` exactly (`Q = 0` there by symmetry), and on the columns `(xi, eta)` lies on
/// the curve `eta(r(xi))`, with no distant-observer approximation (the constants are exact
/// at any distance); errors within `1e-6` of the scale `27` (measured: up to 6.4e-7 at the top,
/// 5e-9 to 5e-8 on the row; the edge's own resolution, 1e-10 in the image, is ~1e-7 M): a tracer that captured or released near-critical rays wrongly (freeze rule,
/// loosened capture, wrong frame dragging) moves the edge by far more. (2) The shadow's width,
/// centre offset and height in the camera's image, converted to impact parameters with the
/// static observer's `b = r sin(angle) / sqrt(1 - 2/r)`, match Bardeen's within `2e-3`
/// relative (the conversion is exact for Schwarzschild and good to `O(a/r)` = 1e-3 here;
/// measured: width 2e-9, height 4.3e-4, centre 1.6e-3):
/// this is what a wrong camera frame breaks.
#[test]
fn near_extremal_spins() {
    let r_obs = 1000.0;
    let s = settings(1e-10, 10.0 * r_obs);
    let b_of = |u: f64| r_obs * u.atan().sin() / (1.0 - 2.0 / r_obs).sqrt();
    for a in [0.998, 0.9999] {
        let st = kerr(a);
        let cam = camera(&st, [r_obs, 0.0, 0.0], [0.0; 3], Frame::Static);
        let curve = Critical { a };
        let ray = |u: f64, v: f64| photon(&cam, [1.0, u, v]);
        let fate = |u: f64, v: f64| {
            let (x, p) = ray(u, v);
            trace(&st, x, p, &s).fate
        };
        // What the rays grazing the prograde orbit accumulate (see `conserved_within`): at spin
        // 0.9999 `H / E^2` reaches 1.5e-4 at tolerance 1e-10, a weakness of the error norm
        // (relative to `|p|`, which grows ~1e4 x E next to the horizon), not hidden here.
        let running = if a > 0.999 { 1e8 } else { 1e6 };
        let p = 1e-10;
        let (left, lx) = bisect(|t| fate(-t, 0.0), 0.0, 0.02, p);
        let (right, rx) = bisect(|t| fate(t, 0.0), 0.0, 0.02, p);
        let (up, ux) = bisect(|t| fate(0.0, t), 0.0, 0.02, p);
        let (r1, r2) = curve.radii();
        // The escaped rays just outside each edge: their exact constants.
        let mut worst: f64 = 0.0;
        for (what, (x, pp), want_xi) in [
            ("left", ray(-lx, 0.0), Some(curve.xi(r1))),
            ("right", ray(rx, 0.0), Some(curve.xi(r2))),
            ("top", ray(0.0, ux), None),
        ] {
            let t = trace(&st, x, pp, &s);
            let (dq, dl, h) = conserved_within(&st, a, &x, &pp, &t, s.tolerance, running, what);
            eprintln!(
                "spin {a} {what}: running constraint {:.1e}, at the sky dQ {dq:.1e} dL {dl:.1e} H {h:.1e}",
                t.max_constraint
            );
            let (xi, eta) = xi_eta(a, &x, &pp);
            let err = match want_xi {
                Some(w) => (xi - w).abs().max(eta.abs()),
                None => (eta - curve.eta(curve.r_of_xi(xi))).abs(),
            };
            eprintln!("spin {a} {what}: xi {xi:.9} eta {eta:.9}; off the curve by {err:.2e}");
            worst = worst.max(err);
            assert!(
                err < 1e-6 * 27.0,
                "spin {a} {what}: off Bardeen's curve by {err:e}"
            );
        }
        // Halfway to the left edge, up: a point of the curve with xi != 0.
        let u_half = -0.5 * left;
        let (_, hx) = bisect(|t| fate(u_half, t), 0.0, 0.02, p);
        let (x, pp) = ray(u_half, hx);
        let (xi, eta) = xi_eta(a, &x, &pp);
        let err = (eta - curve.eta(curve.r_of_xi(xi))).abs();
        eprintln!("spin {a} upper left: xi {xi:.9} eta {eta:.9}; off the curve by {err:.2e}");
        assert!(
            err < 1e-6 * 27.0,
            "spin {a} upper left: off the curve by {err:e}"
        );

        // The image: width, offset and height in impact parameters.
        let (al, ar) = (-b_of(left), b_of(right));
        let (wl, wr) = (-curve.xi(r1), -curve.xi(r2));
        let width = (ar - al, wr - wl);
        let centre = (0.5 * (al + ar), 0.5 * (wl + wr));
        let height = (2.0 * b_of(up), {
            let r0 = curve.r_of_xi(0.0);
            2.0 * curve.eta(r0).sqrt()
        });
        for (what, (m, w)) in [("width", width), ("centre", centre), ("height", height)] {
            let rel = ((m - w) / w).abs();
            eprintln!("spin {a} {what}: {m:.6} vs Bardeen {w:.6}: {rel:.2e} relative");
            assert!(rel < 2e-3, "spin {a} {what}: {m} vs Bardeen {w}");
        }
    }
}

/// The exact critical photons of Kerr (spin `a`) in the equatorial plane at the Kerr-Schild
/// point `x` (`y = z = 0`), as backward-traced covariant momenta with `p_t = 1`: `L_z / E` of
/// the photon is Bardeen's `xi(r_ph±)` (the circular photon orbits), so `p_y = -xi / x`,
/// `p_z = 0`, and `p_x` solves the null constraint of the closed-form metric, the root heading
/// toward the orbit (`dr/dλ < 0` for an orbit inside the camera, `> 0` outside).
fn critical_photons(a: f64, x: &[f64; 4]) -> [[f64; 4]; 2] {
    let (_, gi) = ks_metric(a, x);
    let r_c = radius(a, x);
    let (r1, r2) = Critical { a }.radii();
    [r1, r2].map(|r_ph| {
        let xi = Critical { a }.xi(r_ph);
        let (pt, py) = (1.0, -xi / x[1]);
        // g^xx px^2 + 2 (g^xt pt + g^xy py) px + (g^tt pt^2 + 2 g^ty pt py + g^yy py^2) = 0.
        let qa = gi[1][1];
        let qb = 2.0 * (gi[1][0] * pt + gi[1][2] * py);
        let qc = gi[0][0] * pt * pt + 2.0 * gi[0][2] * pt * py + gi[2][2] * py * py;
        let d = (qb * qb - 4.0 * qa * qc).sqrt();
        let roots = [(-qb - d) / (2.0 * qa), (-qb + d) / (2.0 * qa)];
        let want_out = r_ph > r_c;
        let px = roots
            .into_iter()
            .find(|&px| (raise(&gi, &[pt, px, py, 0.0])[1] > 0.0) == want_out)
            .unwrap();
        [pt, px, py, 0.0]
    })
}

/// The escape arc in the camera's equatorial plane (its forward-right plane): bisects the two
/// edges `chi` (angle from forward toward right) on `[0, pi]` and `[0, -pi]`, returns
/// `(chi_right, chi_left, escaped rays just outside each)`.
fn equatorial_edges<S: Spacetime>(
    st: &S,
    cam: &Camera,
    s: &TraceSettings,
    precision: f64,
) -> (f64, f64, [([f64; 4], [f64; 4]); 2]) {
    let ray = |chi: f64| photon(cam, [chi.cos(), chi.sin(), 0.0]);
    let fate = |chi: f64| {
        let (x, p) = ray(chi);
        trace(st, x, p, s).fate
    };
    let (right, rx) = bisect(fate, 0.0, PI, precision);
    let (left, lx) = bisect(fate, 0.0, -PI, precision);
    (right, left, [ray(rx), ray(lx)])
}

/// Cameras close to the hole, where the shadow covers most of the sky.
///
/// Schwarzschild, static cameras at 2.1 M (inside the photon sphere), 3 M and 6 M: the edge,
/// bisected to 1e-11 rad in the camera's forward-right and forward-up planes, against Synge's
/// `sin psi = sqrt(27) sqrt(1 - 2/r) / r` (exact) within 1e-8 rad.
///
/// Kerr spin 0.9, cameras at Boyer-Lindquist r = 2.1 M (static and Kerr-Schild normal frames)
/// and 1.9 M (inside the ergosphere: normal frame only; the static frame is refused): the two
/// edges of the escape arc in the camera's equatorial plane, against the exact equatorial
/// critical photons ([`critical_photons`]: Bardeen's `xi(r_ph±)` in the closed-form metric).
/// The Kerr closed form of the whole shadow at finite distance (Grenzebach, Perlick &
/// Lämmerzahl 2014) is for Carter's frame; in the equatorial plane the same content is exact
/// and simpler: the angle between the two critical photons seen by the camera's observer `u`,
/// `cos arc = 1 + g(k1, k2) / (g(k1, u) g(k2, u))`, with `u` built here from the closed-form
/// metric (static `u ∝ ∂_t`, normal `u^a = -g^{ta} / sqrt(-g^{tt})`).
/// Proves: the angle between the edges measured in the camera's image matches it within 1e-8 rad (a wrong
/// camera frame, a flipped boost or a wrong observer changes it by aberration: ~0.1 rad), and
/// the edge rays' `xi` match `xi(r_ph±)` within 1e-7 (the tracer's capture boundary near the
/// photon orbits, with the hole's frame dragging).
#[test]
fn cameras_close_to_the_hole() {
    let precision = 1e-11;
    let s = settings(1e-10, 1000.0);
    let st = schwarzschild();
    let hole = Schwarzschild { mass: 1.0 };
    for r in [2.1, 3.0, 6.0] {
        let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
        // Captured half-angle about forward (the direction to the hole).
        let want = hole.shadow_angle(r);
        let fate_in = |n: [f64; 3]| {
            let (x, p) = photon(&cam, n);
            trace(&st, x, p, &s).fate
        };
        let (right, _) = bisect(
            |c: f64| fate_in([c.cos(), c.sin(), 0.0]),
            0.0,
            PI,
            precision,
        );
        let (up, _) = bisect(
            |c: f64| fate_in([c.cos(), 0.0, c.sin()]),
            0.0,
            PI,
            precision,
        );
        for (what, m) in [("right", right), ("up", up)] {
            let err = (m - want).abs();
            eprintln!(
                "schwarzschild r = {r}: edge {what} {m:.12} vs Synge {want:.12}: {err:.2e} rad"
            );
            assert!(err < 1e-8, "r = {r} {what}: edge {m} vs Synge {want}");
        }
    }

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
        let (g, gi) = ks_metric(a, &cam.x);
        for i in 0..4 {
            for j in 0..4 {
                assert!((g[i][j] - cam.g[i][j]).abs() < 1e-13, "closed-form metric");
            }
        }
        let u: [f64; 4] = match frame {
            Frame::Static => [1.0 / (-g[0][0]).sqrt(), 0.0, 0.0, 0.0],
            Frame::Normal => {
                let alpha = 1.0 / (-gi[0][0]).sqrt();
                std::array::from_fn(|i| -alpha * gi[0][i])
            }
        };
        let k = critical_photons(a, &cam.x);
        let dot = |p: &[f64; 4], v: &[f64; 4]| (0..4).map(|i| p[i] * v[i]).sum::<f64>();
        let want_arc =
            (1.0 + contract(&gi, &k[0], &k[1]) / (dot(&k[0], &u) * dot(&k[1], &u))).acos();
        let (right, left, edge_rays) = equatorial_edges(&st, &cam, &s, precision);
        // The angle between the two edge directions (acos gives the smaller of the two arcs).
        let captured_arc = right - left;
        let arc = captured_arc.min(2.0 * PI - captured_arc);
        let err = (arc - want_arc).abs();
        eprintln!(
            "kerr r = {r} {frame:?}: edges {right:.10} {left:.10}, arc between edges {arc:.10} (captured arc {captured_arc:.10}) vs exact {want_arc:.10}: {err:.2e} rad"
        );
        assert!(
            err < 1e-8,
            "kerr r = {r} {frame:?}: escape arc {arc} vs {want_arc}"
        );
        let curve = Critical { a };
        let (r1, r2) = curve.radii();
        for ((x, p), want) in edge_rays.iter().zip([curve.xi(r2), curve.xi(r1)]) {
            let t = trace(&st, *x, *p, &s);
            conserved(&st, a, x, p, &t, s.tolerance, "edge");
            let (xi, _) = xi_eta(a, x, p);
            let err = (xi - want).abs();
            eprintln!("  edge xi {xi:.10} vs {want:.10}: {err:.2e}");
            assert!(err < 1e-7, "kerr r = {r}: edge xi {xi} vs {want}");
        }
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

/// Rays grazing the photon sphere of Schwarzschild (static camera at 50 M, impact parameters
/// `b = 3 sqrt(3) (1 + rel)`, `|rel|` = 1e-6 and 3e-7, in three planes through the line of
/// sight): the escaping ones circle the photon orbit ~2 times.
///
/// Proves: fates as theory says (`b < b_c` captured), and the sky directions agree with the
/// exact orbits ([`renderer::exact::StaticRay::sky_direction`]) within a bound that scales with
/// the photon sphere's instability: the azimuth swept grows like `-ln|b - b_c|` (Lyapunov
/// exponent 1 per radian of azimuth, `e^{2 pi}` per orbit), so an error `~tol` made near the
/// orbit is amplified by `e^{N 2 pi} ~ 1/|rel|` after the `N` orbits it takes to leave:
/// `error <= C tol / |rel|`. Measured `C`: 5.6 at tolerance 1e-8, 2.6 at 1e-10, 1.3 at 1e-12
/// (and the error does scale as `1/|rel|` between the two offsets); the bound uses `C = 10`.
/// At 1e-12 that is 3e-5 rad for `rel` = 3e-7 (the old bound: 10 rad).
#[test]
fn rays_grazing_the_photon_orbit() {
    let st = schwarzschild();
    let hole = Schwarzschild { mass: 1.0 };
    let r = 50.0;
    let escape = 1000.0;
    let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
    let bc = hole.critical_impact_parameter();
    let mut worst_c: f64 = 0.0;
    for tol in [1e-8, 1e-10, 1e-12] {
        let s = settings(tol, escape);
        for rel in [-1e-6, -3e-7, 3e-7, 1e-6] {
            let b = bc * (1.0 + rel);
            // Angle from the inward direction; exact.rs measures from the outward one.
            let psi = (b * (1.0 - 2.0 / r).sqrt() / r).asin();
            let exact = hole.static_ray(r, PI - psi);
            for turn in [0.0f64, 1.0, 2.5] {
                let (sn, c) = turn.sin_cos();
                let (x, p) = photon(&cam, [psi.cos(), psi.sin() * sn, psi.sin() * c]);
                let t = trace(&st, x, p, &s);
                conserved(&st, 0.0, &x, &p, &t, tol, "grazing");
                let want_fate = if exact.is_captured() {
                    Fate::Captured
                } else {
                    Fate::Escaped
                };
                assert_eq!(t.fate, want_fate, "grazing rel {rel}, tolerance {tol}");
                assert_eq!(t.fate == Fate::Captured, rel < 0.0);
                let Some(cr) = t.crossing else { continue };
                let want = exact
                    .sky_direction(escape, &[1.0, 0.0, 0.0], &[0.0, sn, c])
                    .unwrap();
                let d = cr.direction();
                let err = (0..3).map(|k| (d[k] - want[k]).powi(2)).sum::<f64>().sqrt();
                let c_meas = err / (tol / rel.abs());
                worst_c = worst_c.max(c_meas);
                eprintln!("grazing tol {tol:e} rel {rel:e} turn {turn}: sky error {err:.2e} rad, C = {c_meas:.3}");
                assert!(
                    err <= 10.0 * tol / rel.abs(),
                    "grazing tol {tol}, rel {rel}: sky direction off by {err} rad"
                );
            }
        }
    }
    eprintln!("grazing: largest C = {worst_c:.3}");
}

/// Schwarzschild, camera at 10 M moving radially at 0.97 and 0.999 c, in and out. A ray at
/// static-frame angle `theta_s` from the inward direction is seen at
/// `cos theta' = (cos theta_s + v) / (1 + v cos theta_s)` (v > 0 inward), captured iff `theta_s`
/// is below Synge's angle. An earlier program "bounced" rays off the hole here.
///
/// Proves: fates as Synge says, and the redshift of each escaped ray from its momentum at the
/// escape sphere, not at the camera: (1) the renderer's `g = 1 / p_t` (a static sky at
/// infinity) against the exact `g = gamma (1 + v cos theta_s) / sqrt(1 - 2/r)` within 1e-9;
/// (2) `g` for the Kerr-Schild normal observer at the escape sphere `R` (falling inward at
/// `2/R` relative to the static one), `g_n = 1 / (-alpha k^t)`, which needs the whole final
/// momentum (`k^t = g^{ta} p_a`), against `g sqrt(1 - 2/R) / (gamma_n (1 - v_n cos chi))` with
/// `chi` the exact escape angle ([`renderer::exact::StaticRay::escape_angle`]), within 1e-9.
#[test]
fn cameras_near_the_speed_of_light() {
    let st = schwarzschild();
    let hole = Schwarzschild { mass: 1.0 };
    let r = 10.0;
    let escape = 1000.0;
    let s = settings(1e-10, escape);
    let crit = hole.shadow_angle(r);
    let f = 1.0 - 2.0 / r;
    let mut worst: (f64, f64) = (0.0, 0.0);
    for v in [0.97, 0.999, -0.97, -0.999] {
        let cam = camera(&st, [r, 0.0, 0.0], [-v, 0.0, 0.0], Frame::Static);
        let gamma = 1.0 / (1.0 - v * v).sqrt();
        let mut rays = Vec::new();
        let mut cases = Vec::new();
        for k in 1..80 {
            let theta_s = k as f64 / 80.0 * PI;
            if (theta_s - crit).abs() < 0.005 {
                continue;
            }
            let c = (theta_s.cos() + v) / (1.0 + v * theta_s.cos());
            let sn = (1.0 - c * c).max(0.0).sqrt();
            rays.push(photon(&cam, [c, sn, 0.0]));
            cases.push(theta_s);
        }
        let got = trace_many(&st, &rays, &s);
        let mut captured = 0;
        for ((t, theta_s), (x0, p0)) in got.iter().zip(&cases).zip(&rays) {
            conserved(&st, 0.0, x0, p0, t, s.tolerance, "fast camera");
            let want = if *theta_s < crit {
                Fate::Captured
            } else {
                Fate::Escaped
            };
            assert_eq!(t.fate, want, "v = {v}, theta_s = {theta_s}");
            let Some(c) = &t.crossing else {
                captured += 1;
                continue;
            };
            let g_exact = gamma * (1.0 + v * theta_s.cos()) / f.sqrt();
            let g = 1.0 / c.p[0];
            let e1 = (g - g_exact).abs() / g_exact;
            let big_r = (c.x[1].powi(2) + c.x[2].powi(2) + c.x[3].powi(2)).sqrt();
            let (_, gi) = ks_metric(0.0, &c.x);
            let kt = raise(&gi, &c.p)[0];
            let alpha = 1.0 / (-gi[0][0]).sqrt();
            let g_n = 1.0 / (-alpha * kt);
            let v_n = 2.0 / big_r;
            let chi = hole
                .static_ray(r, PI - theta_s)
                .escape_angle(big_r)
                .unwrap();
            let g_n_exact = g_exact * (1.0 - 2.0 / big_r).sqrt() * (1.0 - v_n * v_n).sqrt()
                / (1.0 - v_n * chi.cos());
            let e2 = (g_n - g_n_exact).abs() / g_n_exact;
            worst = (worst.0.max(e1), worst.1.max(e2));
            assert!(e1 < 1e-9, "v = {v}: g {g} vs {g_exact}");
            assert!(e2 < 1e-9, "v = {v}: normal-observer g {g_n} vs {g_n_exact}");
        }
        assert!(captured > 0 && captured < got.len());
    }
    eprintln!("redshift: worst relative error {:.2e} (static sky at infinity), {:.2e} (normal observer at R)", worst.0, worst.1);
}

/// The closest approach to the spin axis (`x = y = 0`) of a traced ray: the smallest distance of
/// the tangent line (in the x-y plane) at the right-hand-side evaluation nearest the axis,
/// `|q x w| / |w|` (`q` the x-y position, `w` its velocity), and the ray's result.
fn closest_to_axis<S: Spacetime>(
    st: &S,
    x0: &[f64; 4],
    p0: &[f64; 4],
    s: &TraceSettings,
) -> (f64, f64, f64, Traced) {
    let mut best = (f64::INFINITY, f64::INFINITY, 0.0);
    let mut y0 = [0.0; 8];
    y0[..4].copy_from_slice(x0);
    y0[4..].copy_from_slice(p0);
    let (t, _) = trace_state(
        st,
        |y: &[f64; 8]| {
            let (dx, dp) = st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
            let q = y[1].hypot(y[2]);
            if q < best.0 && y[3].abs() < 30.0 {
                let w = dx[1].hypot(dx[2]);
                best = (q, (y[1] * dx[2] - y[2] * dx[1]).abs() / w, y[3]);
            }
            [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
        },
        y0,
        s,
    );
    (best.0, best.1, best.2, t)
}

/// Rays over the spin axis of a spin-0.9 hole, from a static camera at (40, 0, 20) M: aimed at
/// `L_z = 0` and `L_z = ±1e-7 E` (solved by the secant method on the camera's sideways
/// component to 1e-13), in elevations from below the shadow to above it.
///
/// Proves: the tracer survives the axis (no NaN, decided fate), conserves `L_z` to 1e-9 of the
/// scale, Carter's `Q` and the null constraint; the rays pass within 1e-6 M of the axis as the
/// exact Kerr motion says: for `L_z = 0` the orbit crosses the axis (`Θ(θ) = Q + a^2 E^2
/// cos^2 θ > 0` at `θ = 0`), and for small `L_z` it turns at
/// `sin^2 θ_min = L_z^2 / (Q + a^2 E^2)` (to `O(L_z^4)`), at distance
/// `sqrt(r^2 + a^2) |L_z| / sqrt(Q + a^2 E^2)` (< 1e-7 M here) from the axis. The geometric
/// measurement of the closest approach (the tangent line at the right-hand-side sample nearest
/// the axis, ~1e-2 M away) resolves it only to its own curvature error ~1e-5 M (measured up to
/// 5e-6 M): what is below 1e-6 M rests on `L_z` and `Q` being conserved and the exact relation.
/// Not checked (no exact Kerr orbit integrator in `renderer::exact`): the deflection.
#[test]
fn rays_along_the_spin_axis() {
    let a = 0.9;
    let st = kerr(a);
    let cam = camera(&st, [40.0, 0.0, 20.0], [0.0; 3], Frame::Static);
    let lz_of = |n: [f64; 3]| {
        let (x, p) = photon(&cam, n);
        (x[1] * p[2] - x[2] * p[1]) / p[0]
    };
    let s = settings(1e-12, 1000.0);
    let mut escaped = 0;
    let mut near = 0;
    let mut worst: f64 = 0.0;
    for elevation in [-0.4, -0.3, -0.2, -0.15, -0.1, 0.0, 0.1, 0.2, 0.3] {
        for target in [0.0, 1e-7, -1e-7] {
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
            let (x0, p0) = photon(&cam, [1.0, s1, elevation]);
            let (q, d, z_pass, t) = closest_to_axis(&st, &x0, &p0, &s);
            conserved(&st, a, &x0, &p0, &t, s.tolerance, "axis");
            escaped += (t.fate == Fate::Escaped) as usize;
            let k = KerrChart { a }.constants(&x0, &p0);
            let e = k.energy.abs();
            let (lz, qc) = (k.angular_momentum / e, k.carter / (e * e));
            // The Boyer-Lindquist r where it passes the axis: that of the sample nearest it.
            eprintln!(
                "axis elev {elevation} L_z {lz:.1e}: {:?}, nearest sample {q:.2e} M, tangent {d:.2e} M, Q {qc:.4}",
                t.fate
            );
            if q < 1.0 {
                near += 1;
                // Exact Kerr: the distance at which a photon of these constants turns about the
                // axis, at the Boyer-Lindquist r of the sample nearest the axis.
                let r_pass = radius(a, &[0.0, 0.0, 0.0, z_pass]);
                let d_exact = (r_pass * r_pass + a * a).sqrt() * lz.abs() / (qc + a * a).sqrt();
                assert!(
                    d_exact < 1e-6,
                    "elev {elevation}: exact closest approach {d_exact}"
                );
                assert!(
                    lz.abs() <= 1e-7 * (1.0 + 1e-9),
                    "elev {elevation}: L_z {lz}"
                );
                // The tangent line misses the curved path by ~ kappa q^2 / 2 (q ~ 1e-2 M).
                assert!(
                    (d - d_exact).abs() < 1e-5,
                    "elev {elevation}, L_z {lz}: tangent-line closest approach {d} vs exact {d_exact}"
                );
                worst = worst.max((d - d_exact).abs());
            }
        }
    }
    eprintln!("axis: {near} rays passed the axis; measured closest approach off the exact one by up to {worst:.2e} M; {escaped} escaped");
    assert!(near >= 9);
    assert!(escaped > 0);
}

/// Rays skimming the prograde edge of a spin-0.99 shadow, some of which escape after crossing
/// the equator inside r = 2 M (the ergosphere).
///
/// Proves: such rays exist in the tracer (at least 2), and every escaped ray conserves `L_z`,
/// Carter's `Q` and the null constraint (`1e3 tol` of their scales) through the ergosphere.
#[test]
fn rays_crossing_the_equator_inside_the_ergosphere() {
    let a = 0.99;
    let st = kerr(a);
    let cam = camera(&st, [30.0, 0.0, 5.0], [0.0; 3], Frame::Static);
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
        conserved(&st, a, x0, p0, &t, s.tolerance, "ergosphere");
        inside += (crossed && t.fate == Fate::Escaped) as usize;
    }
    assert!(
        inside >= 2,
        "only {inside} escaping rays crossed the equator inside r = 2M"
    );
}

/// Schwarzschild from 1e4 M (shadow radius 5.2e-4 rad): fates against Synge's angle within 1%
/// of it; and Kerr spin 0.9 with escape spheres of 1e3 M and 1e6 M: the same sky directions up
/// to the bending beyond 1e3 M (`~4 M b / R^2`), in few extra steps.
///
/// Proves: nothing is lost to the huge scales (steps, escape crossing); the conserved
/// quantities hold at 1e6 M.
#[test]
fn distant_camera_and_huge_escape_sphere() {
    let st = schwarzschild();
    let hole = Schwarzschild { mass: 1.0 };
    let r = 1e4;
    let cam = camera(&st, [r, 0.0, 0.0], [0.0; 3], Frame::Static);
    let crit = hole.shadow_angle(r);
    let s = settings(1e-10, 10.0 * r);
    let (edge, _) = bisect(
        |c: f64| {
            let (x, p) = photon(&cam, [c.cos(), 0.0, c.sin()]);
            trace(&st, x, p, &s).fate
        },
        0.0,
        2.0 * crit,
        1e-13,
    );
    let err = (edge - crit).abs() / crit;
    eprintln!("1e4 M: edge {edge:.6e} vs Synge {crit:.6e}: {err:.2e} relative");
    assert!(err < 1e-6, "1e4 M: edge {edge} vs Synge {crit}");
    let a = 0.9;
    let kerr = kerr(a);
    let cam = camera(&kerr, [100.0, 0.0, 8.0], [0.0; 3], Frame::Static);
    for k in 0..12 {
        let t = k as f64 / 12.0 * std::f64::consts::TAU;
        let (x, p) = photon(&cam, [1.0, 0.15 * t.cos(), 0.15 * t.sin()]);
        let near = trace(&kerr, x, p, &settings(1e-10, 1e3));
        let far = trace(&kerr, x, p, &settings(1e-10, 1e6));
        conserved(&kerr, a, &x, &p, &far, 1e-10, "R = 1e6");
        assert_eq!(near.fate, Fate::Escaped);
        assert_eq!(far.fate, Fate::Escaped);
        let (d0, d1) = (
            near.crossing.unwrap().direction(),
            far.crossing.unwrap().direction(),
        );
        let err = (0..3).map(|i| (d0[i] - d1[i]).powi(2)).sum::<f64>().sqrt();
        assert!(err < 4.0 * 20.0 / 1e6, "direction moved by {err}");
        assert!(
            far.steps < near.steps + 60,
            "{} steps to 1e6 M, {} to 1e3 M",
            far.steps,
            near.steps
        );
    }
}
