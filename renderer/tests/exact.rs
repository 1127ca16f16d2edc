//! The analytic truths of `renderer::exact` against independent numerics (known values,
//! Gauss-Legendre quadrature, weak- and strong-deflection series), then the tracer
//! (`renderer::trace::trace`) against them: Schwarzschild sky directions from a static camera,
//! and Carter's constant along Kerr rays.

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use renderer::exact::{carlson_rf, KerrChart, Schwarzschild};
use renderer::geometry::{axpy, dot, lower, scale};
use renderer::scene::CameraSettings;
use renderer::trace::{trace, TraceSettings};
use renderer::{Camera, Fate, Spacetime};
use std::f64::consts::{FRAC_PI_2, PI};

const HOLE: Schwarzschild = Schwarzschild { mass: 1.0 };
const ESCAPE_RADIUS: f64 = 1000.0;

/// `|a - b| <= eps |b|`, printing both on failure.
fn assert_rel(a: f64, b: f64, eps: f64, what: &str) {
    assert!(
        (a - b).abs() <= eps * b.abs(),
        "{what}: {a:.17e} vs {b:.17e}, relative {:.3e} > {eps:.1e}",
        (a - b).abs() / b.abs()
    );
}

#[test]
#[allow(clippy::excessive_precision)] // the reference values as published
fn carlson_rf_known_values() {
    // Carlson (1995) test values; the last two from mpmath at 30 digits.
    for (x, y, z, want) in [
        (1.0, 2.0, 0.0, 1.31102877714605990523),
        (2.0, 3.0, 4.0, 0.58408284167715170669),
        (0.5, 1.0, 0.0, 1.85407467730137191843),
        (1e-3, 1e3, 1.0, 0.152105573222913950475),
        (3.0, 3.0, 3.0, 1.0 / 3f64.sqrt()),
    ] {
        assert_rel(
            carlson_rf(x, y, z),
            want,
            1e-15,
            &format!("R_F({x}, {y}, {z})"),
        );
        // Symmetric in its arguments.
        assert_rel(carlson_rf(z, x, y), want, 1e-15, "permuted");
    }
}

/// Gauss-Legendre nodes and weights on `[-1, 1]` (Newton on `P_n` from Chebyshev guesses).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// `∫_a^b f` by `panels` panels of 24-point Gauss-Legendre.
fn quadrature(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let nodes = gauss_legendre(24);
    let w = (b - a) / panels as f64;
    (0..panels)
        .map(|k| {
            let (lo, hi) = (a + k as f64 * w, a + (k + 1) as f64 * w);
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            nodes
                .iter()
                .map(|&(x, wt)| wt * half * f(mid + half * x))
                .sum::<f64>()
        })
        .sum()
}

/// `P(u) = 1/b^2 - u^2 + 2 M u^3`.
fn p(b: f64, u: f64) -> f64 {
    1.0 / (b * b) - u * u + 2.0 * HOLE.mass * u * u * u
}

/// The largest root of `r^3 - b^2 r + 2 M b^2` by Newton from `r = b` (where the cubic is
/// positive, increasing and convex: the iterates decrease monotonically to the root).
fn periastron_by_newton(b: f64) -> f64 {
    let m = HOLE.mass;
    let mut r = b;
    for _ in 0..200 {
        let next = r - (r * r * r - b * b * r + 2.0 * m * b * b) / (3.0 * r * r - b * b);
        if next.is_nan() || next >= r {
            break;
        }
        r = next;
    }
    r
}

/// `∫_{u_a}^{u0} du / sqrt(P)` up to the turning point `u0 = 1 / r0`, by Gauss-Legendre after
/// `u = u0 - t^2`, which takes the inverse square-root singularity away:
/// `= ∫_0^{sqrt(u0 - u_a)} 2 dt / sqrt(Q(t^2))` with `P(u0 - s) = s Q(s)` and, Taylor being
/// exact for a cubic, `Q(s) = -P'(u0) + P''(u0) s / 2 - P'''(u0) s^2 / 6`.
fn to_turning_point(b: f64, u_a: f64) -> f64 {
    let m = HOLE.mass;
    let u0 = 1.0 / periastron_by_newton(b);
    let (d1, d2, d3) = (6.0 * m * u0 * u0 - 2.0 * u0, 12.0 * m * u0 - 2.0, 12.0 * m);
    let q = |s: f64| -d1 + 0.5 * d2 * s - d3 * s * s / 6.0;
    quadrature(|t| 2.0 / q(t * t).sqrt(), 0.0, (u0 - u_a).sqrt(), 16)
}

/// The azimuth from the camera at `r_c`, angle `psi`, to `ESCAPE_RADIUS`, by quadrature.
fn azimuth_by_quadrature(r_c: f64, psi: f64) -> f64 {
    let b = HOLE.impact_parameter(r_c, psi);
    let (uc, ur) = (1.0 / r_c, 1.0 / ESCAPE_RADIUS);
    if psi <= FRAC_PI_2 {
        quadrature(|u| 1.0 / p(b, u).sqrt(), ur, uc, 16)
    } else {
        to_turning_point(b, uc) + to_turning_point(b, ur)
    }
}

/// Escaping rays: outward and inward (turning), from near the photon sphere to far away, and
/// outward from inside the photon sphere.
const ESCAPING: [(f64, f64); 11] = [
    (100.0, 0.2),
    (100.0, 1.3),
    (100.0, 2.0),
    (100.0, 3.0),
    (20.0, 0.7),
    (20.0, 2.2),
    (20.0, 2.8),
    (6.0, 1.0),
    (6.0, 1.9),
    (2.5, 0.2),
    (2.5, 0.6),
];

#[test]
fn schwarzschild_azimuth_matches_quadrature() {
    for (r_c, psi) in ESCAPING {
        let ray = HOLE.static_ray(r_c, psi);
        assert!(!ray.is_captured(), "r_c {r_c}, psi {psi}");
        let exact = ray.azimuth(ESCAPE_RADIUS).unwrap();
        let numeric = azimuth_by_quadrature(r_c, psi);
        println!(
            "r_c {r_c:5} psi {psi:3}: azimuth {exact:.15}, quadrature differs by {:.1e}",
            (exact - numeric).abs() / numeric
        );
        assert_rel(
            exact,
            numeric,
            1e-12,
            &format!("azimuth at r_c {r_c}, psi {psi}"),
        );
        if psi > FRAC_PI_2 {
            let r0 = ray.periastron().unwrap();
            assert_rel(r0, periastron_by_newton(ray.b), 1e-14, "periastron");
            assert!(r0 < r_c && r0 > 3.0);
        } else {
            assert!(ray.periastron().is_none());
        }
    }
}

#[test]
fn capture_is_the_shadow() {
    for r_c in [2.5, 4.0, 20.0, 100.0] {
        let edge = PI - HOLE.shadow_angle(r_c);
        for (psi, captured) in [(edge - 1e-6, false), (edge + 1e-6, true)] {
            if psi < PI {
                assert_eq!(
                    HOLE.static_ray(r_c, psi).is_captured(),
                    captured,
                    "r_c {r_c}, psi {psi}"
                );
            }
        }
    }
    // Seen from far away, the shadow's angular radius is b_c / r.
    assert_rel(
        HOLE.shadow_angle(1e8),
        3.0 * 3f64.sqrt() * 1e-8,
        1e-7,
        "far shadow",
    );
}

#[test]
fn deflection_tends_to_the_weak_field_series() {
    // alpha = 4 (M/b) + 15 pi / 4 (M/b)^2 + 128 / 3 (M/b)^3 + 3465 pi / 64 (M/b)^4 + ...
    // (Keeton & Petters 2005): the remainder after three terms is 128 / 3 (M/b)^3 to relative
    // order M/b.
    for b in [1e2, 1e3, 1e4, 1e6] {
        let alpha = HOLE.deflection(b).unwrap();
        let eps = HOLE.mass / b;
        assert_rel(alpha, HOLE.weak_deflection(b), 4.0 * eps, &format!("b {b}"));
        if b <= 1e3 {
            let rest = alpha - 4.0 * eps - 15.0 * PI / 4.0 * eps * eps;
            assert_rel(
                rest,
                128.0 / 3.0 * eps.powi(3),
                5.0 * eps,
                &format!("b {b}"),
            );
        }
    }
}

#[test]
fn deflection_diverges_logarithmically_at_the_photon_sphere() {
    // alpha = -ln(b / b_c - 1) + ln(216 (7 - 4 sqrt 3)) - pi + O((b - b_c) ln(b - b_c))
    // (Bozza 2002).
    let bc = HOLE.critical_impact_parameter();
    let constant = (216.0 * (7.0 - 4.0 * 3f64.sqrt())).ln() - PI;
    let mut last = None;
    for k in 2..=8 {
        let eps = 10f64.powi(-k);
        let alpha = HOLE.deflection(bc * (1.0 + eps)).unwrap();
        // The O(eps ln eps) remainder (measured: 2.5 eps at 1e-2, 5 eps at 1e-6), plus rounding:
        // b - b_c is known to ~1e-16 b_c and the two turning points merge as sqrt(b - b_c), so
        // alpha carries an error ~1e-15 / eps.
        let bound = eps * (1.0 + 0.5 * eps.ln().abs()) + 2e-15 / eps;
        assert!(
            (alpha + eps.ln() - constant).abs() < bound,
            "eps {eps}: alpha {alpha}, alpha + ln eps = {}, want {constant} to {bound:.1e}",
            alpha + eps.ln()
        );
        if let Some(prev) = last {
            // Each decade closer adds ln 10 to the deflection (to the remainders of both).
            let step: f64 = alpha - prev;
            assert!(
                (step - 10f64.ln()).abs() < 11.0 * bound,
                "eps {eps}: a decade adds {step}"
            );
        }
        last = Some(alpha);
    }
    assert!(HOLE.deflection(bc * (1.0 - 1e-9)).is_none());
}

/// A photon leaving a static observer at `x` at local angle `psi` from the outward radial
/// direction toward the coordinate direction `t` (Euclidean, orthogonal to `x`), as the
/// renderer traces it: `k = -u + cos(psi) e_r + sin(psi) e_t` with the observer's orthonormal
/// radial and tangential legs, lowered with the metric.
fn static_photon<S: Spacetime>(st: &S, x: [f64; 3], t: [f64; 3], psi: f64) -> ([f64; 4], [f64; 4]) {
    let x4 = [0.0, x[0], x[1], x[2]];
    let g = st.metric(&x4);
    let u = [1.0 / (-g[0][0]).sqrt(), 0.0, 0.0, 0.0];
    let unit = |v: [f64; 4]| scale(1.0 / dot(&g, &v, &v).sqrt(), &v);
    let er = unit(axpy(
        &[0.0, x[0], x[1], x[2]],
        dot(&g, &[0.0, x[0], x[1], x[2]], &u),
        &u,
    ));
    let t4 = [0.0, t[0], t[1], t[2]];
    let et = axpy(&t4, dot(&g, &t4, &u), &u);
    let et = unit(axpy(&et, -dot(&g, &et, &er), &er));
    let k = axpy(&axpy(&scale(-1.0, &u), psi.cos(), &er), psi.sin(), &et);
    (x4, lower(&g, &k))
}

fn unit3(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / n)
}

fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    s.atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
}

#[test]
fn tracer_sky_directions_match_the_exact_orbits() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    let settings = TraceSettings::new(1e-10, 1_000_000, ESCAPE_RADIUS, [0.0; 3], 1.0);
    // A camera off the axes, with a tangential direction orthogonal to its position.
    let dir = unit3([0.6, -0.48, 0.64]);
    let e_t = unit3([0.48, 0.6, 0.0]);
    let mut worst = 0.0f64;
    for (r_c, psi) in ESCAPING.into_iter().chain([(20.0, 2.85), (100.0, 3.08)]) {
        let ray = HOLE.static_ray(r_c, psi);
        let (x0, p0) = static_photon(&st, dir.map(|c| c * r_c), e_t, psi);
        let t = trace(&st, x0, p0, &settings);
        assert_eq!(t.fate, Fate::Escaped, "r_c {r_c}, psi {psi}");
        let c = t.crossing.unwrap();
        let want = ray.sky_direction(ESCAPE_RADIUS, &dir, &e_t).unwrap();
        let err = angle(&c.direction(), &want);
        // Where it crossed: the azimuth alone.
        let (s, co) = ray.azimuth(ESCAPE_RADIUS).unwrap().sin_cos();
        let at = std::array::from_fn(|i| co * dir[i] + s * e_t[i]);
        let pos_err = angle(&unit3([c.x[1], c.x[2], c.x[3]]), &at);
        println!("r_c {r_c:5} psi {psi:4}: sky {err:.2e} rad, position {pos_err:.2e} rad");
        assert!(
            err < 1e-8,
            "r_c {r_c}, psi {psi}: sky direction off by {err:.3e} rad"
        );
        assert!(
            pos_err < 1e-8,
            "r_c {r_c}, psi {psi}: crossing off by {pos_err:.3e} rad"
        );
        worst = worst.max(err);
    }
    println!("worst sky-direction error {worst:.2e} rad");
}

#[test]
fn tracer_fates_match_the_shadow() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    let settings = TraceSettings::new(1e-10, 1_000_000, ESCAPE_RADIUS, [0.0; 3], 1.0);
    for r_c in [6.0, 20.0, 100.0] {
        let edge = PI - HOLE.shadow_angle(r_c);
        for psi in [edge - 1e-4, edge + 1e-4] {
            let (x0, p0) = static_photon(&st, [0.0, 0.0, r_c], [1.0, 0.0, 0.0], psi);
            let t = trace(&st, x0, p0, &settings);
            let want = if HOLE.static_ray(r_c, psi).is_captured() {
                Fate::Captured
            } else {
                Fate::Escaped
            };
            assert_eq!(t.fate, want, "r_c {r_c}, psi {psi}");
        }
    }
}

#[test]
fn kerr_theta_derivative_matches_finite_differences() {
    let chart = KerrChart { a: 0.9 };
    for (r, theta, phi) in [
        (3.0, 0.4, 0.3),
        (10.0, 1.2, -2.0),
        (1.9, 2.5, 4.0),
        (50.0, 1.56, 1.0),
    ] {
        let x = chart.cartesian(r, theta, phi);
        // The map and its inverse, and r solves the quartic.
        let back = chart.spheroidal(&x);
        assert_rel(back[0], r, 1e-14, "r");
        assert_rel(back[1], theta, 1e-14, "theta");
        let dphi = (back[2] - phi).rem_euclid(std::f64::consts::TAU);
        assert!(
            dphi.min(std::f64::consts::TAU - dphi) < 1e-13,
            "phi {} vs {phi}",
            back[2]
        );
        let (a2, rho2) = (0.81, x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        let quartic = r.powi(4) - (rho2 - a2) * r * r - a2 * x[2] * x[2];
        assert!(quartic.abs() < 1e-12 * r.powi(4));
        let h = 1e-5;
        let (xp, xm) = (
            chart.cartesian(r, theta + h, phi),
            chart.cartesian(r, theta - h, phi),
        );
        let d = chart.dx_dtheta(&x);
        for i in 0..3 {
            let fd = (xp[i] - xm[i]) / (2.0 * h);
            assert!(
                (d[i] - fd).abs() < 1e-8 * r,
                "component {i}: {} vs {fd}",
                d[i]
            );
        }
    }
}

#[test]
fn carter_constant_without_spin_is_the_total_angular_momentum() {
    // At a = 0, Q = L^2 - L_z^2 with L = x × p.
    let chart = KerrChart { a: 0.0 };
    let x = [0.0, 3.0, -4.0, 7.0];
    let p = [0.9, 0.3, 0.5, -0.2];
    let c = chart.constants(&x, &p);
    let l = [
        x[2] * p[3] - x[3] * p[2],
        x[3] * p[1] - x[1] * p[3],
        x[1] * p[2] - x[2] * p[1],
    ];
    assert_rel(c.carter, l[0] * l[0] + l[1] * l[1], 1e-13, "Q");
    assert_rel(c.angular_momentum, l[2], 1e-15, "L_z");
    assert_eq!(c.energy, -0.9);
}

const KERR: Kerr = Kerr {
    params: KerrParams { M: 1.0, a: 0.9 },
};

/// `|a - b|` within `eps` of `scale`.
fn assert_conserved(a: f64, b: f64, scale: f64, eps: f64, what: &str) {
    assert!(
        (a - b).abs() <= eps * scale,
        "{what}: {a:.15e} -> {b:.15e}, change {:.3e} of {scale:.3e}",
        (a - b).abs()
    );
}

#[test]
fn carter_constant_is_conserved_along_kerr_rays() {
    let chart = KerrChart { a: 0.9 };
    let settings = TraceSettings::new(1e-10, 1_000_000, ESCAPE_RADIUS, [0.0; 3], 1.0);
    let cam = Camera::new(
        &KERR,
        &CameraSettings {
            position: [20.0, 4.0, 9.0],
            ..CameraSettings::default()
        },
    )
    .unwrap();
    let mut worst = 0.0f64;
    let mut escaped = 0;
    for k in 0..12 {
        let a = k as f64 / 12.0 * std::f64::consts::TAU;
        for s in [0.3, 0.4, 0.6, 1.0] {
            let n = [1.0, s * a.cos(), s * a.sin()];
            let len = (1.0 + s * s).sqrt();
            let k = cam.ray(&n.map(|c| c / len));
            let p0 = cam.covariant(&k);
            let t = trace(&KERR, cam.x, p0, &settings);
            let Some(c) = t.crossing else { continue };
            escaped += 1;
            let (start, end) = (chart.constants(&cam.x, &p0), chart.constants(&c.x, &c.p));
            // The natural scale of Q: L_z^2 + Q + a^2 E^2 (all three terms are this size).
            let scale =
                start.angular_momentum.powi(2) + start.carter.abs() + 0.81 * start.energy.powi(2);
            assert_conserved(start.carter, end.carter, scale, 1e-7, "Q");
            assert_conserved(start.energy, end.energy, start.energy.abs(), 1e-9, "E");
            let l_scale = scale.sqrt();
            assert_conserved(
                start.angular_momentum,
                end.angular_momentum,
                l_scale,
                1e-8,
                "L_z",
            );
            worst = worst.max((start.carter - end.carter).abs() / scale);
        }
    }
    println!("{escaped} escaped rays, worst relative change of Q {worst:.2e}");
    assert!(escaped > 30);
}

#[test]
fn a_ray_of_known_carter_constant() {
    // On the equator cos(theta) = 0 and dz/dtheta = -r, so Q = r^2 p_z^2 exactly: start there
    // with p_z = sqrt(Q) / r, p_t from the null condition (the past-directed root).
    let chart = KerrChart { a: 0.9 };
    let settings = TraceSettings::new(1e-10, 1_000_000, ESCAPE_RADIUS, [0.0; 3], 1.0);
    for (x1, y1, px, py, q) in [
        (15.0, 2.0, 0.8, 0.3, 12.0f64),
        (8.0, -5.0, 0.1, -0.6, 30.0),
        (6.0, 0.0, -0.5, 0.4, 2.0),
    ] {
        let x = [0.0, x1, y1, 0.0];
        let r = chart.radius(&[x1, y1, 0.0]);
        let pz = q.sqrt() / r;
        let gi = KERR.inverse_metric(&x);
        let sp = [0.0, px, py, pz];
        // g^tt p_t^2 + 2 p_t g^ti p_i + g^ij p_i p_j = 0.
        let (qa, qb) = (
            gi[0][0],
            2.0 * (1..4).map(|i| gi[0][i] * sp[i]).sum::<f64>(),
        );
        let qc: f64 = (1..4)
            .flat_map(|i| (1..4).map(move |j| (i, j)))
            .map(|(i, j)| gi[i][j] * sp[i] * sp[j])
            .sum();
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        let p = [(-qb - disc) / (2.0 * qa), px, py, pz];
        let p = if (0..4).map(|b| gi[0][b] * p[b]).sum::<f64>() < 0.0 {
            p
        } else {
            [(-qb + disc) / (2.0 * qa), px, py, pz]
        };
        assert!(
            (0..4).map(|b| gi[0][b] * p[b]).sum::<f64>() < 0.0,
            "past-directed"
        );
        let start = chart.constants(&x, &p);
        assert_rel(start.carter, q, 1e-14, "Q at the start");
        let t = trace(&KERR, x, p, &settings);
        assert_eq!(t.fate, Fate::Escaped, "ray from ({x1}, {y1})");
        let c = t.crossing.unwrap();
        assert!(c.x[3].abs() > 1.0, "the ray leaves the equatorial plane");
        let end = chart.constants(&c.x, &c.p);
        assert_rel(
            end.carter,
            q,
            1e-7,
            &format!("Q at the escape sphere, ray from ({x1}, {y1})"),
        );
    }
}
