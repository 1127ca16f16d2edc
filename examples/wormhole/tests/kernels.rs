//! The wormhole's generated kernels, checked numerically: Christoffels against finite
//! differences of the generated metric and against their closed forms, the throat, and the
//! isotropic chart against the spherical one.

use kernels::Spacetime;
use wormhole::{
    rho, wormhole::WormholeParams, wormhole_iso::WormholeIsoParams, Wormhole, WormholeIso,
};

const B0: f64 = 1.3;

fn sph() -> Wormhole {
    Wormhole {
        params: WormholeParams { b0: B0 },
    }
}

fn iso() -> WormholeIso {
    WormholeIso {
        params: WormholeIsoParams { b0: B0 },
    }
}

fn assert_close(a: f64, b: f64, eps: f64, what: &str) {
    assert!(
        (a - b).abs() <= eps * (1.0 + b.abs()),
        "{what}: {a} vs {b}, |a-b| = {:e}, eps {eps:e}",
        (a - b).abs()
    );
}

/// ∂_c g_ab by 4th-order central differences of the generated `metric`.
fn dg_fd<S: Spacetime>(st: &S, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
    let h = 1e-3;
    let mut dg = [[[0.0; 4]; 4]; 4];
    for c in 0..4 {
        let at = |s: f64| {
            let mut y = *x;
            y[c] += s * h;
            st.metric(&y)
        };
        let (m2, m1, p1, p2) = (at(-2.0), at(-1.0), at(1.0), at(2.0));
        for a in 0..4 {
            for b in 0..4 {
                dg[c][a][b] = (m2[a][b] - 8.0 * m1[a][b] + 8.0 * p1[a][b] - p2[a][b]) / (12.0 * h);
            }
        }
    }
    dg
}

/// Points on both sides of the throat and on it, away from the axis.
fn points() -> Vec<[f64; 4]> {
    let mut v = Vec::new();
    for l in [-7.0, -1.1, -0.2, 0.0, 0.3, 2.5, 9.0] {
        for theta in [0.4, 1.5, 2.6] {
            v.push([0.7, l, theta, -1.2]);
        }
    }
    v
}

#[test]
fn christoffels_match_finite_differences_of_the_metric() {
    let st = sph();
    for x in points() {
        let (g_inv, dg, gamma) = (st.inverse_metric(&x), dg_fd(&st, &x), st.christoffel(&x));
        let exact_dg = st.metric_derivatives(&x);
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    assert_close(
                        exact_dg[c][a][b],
                        dg[c][a][b],
                        1e-9,
                        &format!("∂_{c} g_{a}{b} at {x:?}"),
                    );
                    let fd: f64 = (0..4)
                        .map(|d| 0.5 * g_inv[a][d] * (dg[b][d][c] + dg[c][d][b] - dg[d][b][c]))
                        .sum();
                    assert_close(gamma[a][b][c], fd, 1e-9, &format!("Γ^{a}_{b}{c} at {x:?}"));
                }
            }
        }
    }
}

#[test]
fn christoffels_have_their_closed_forms() {
    let st = sph();
    for x in points() {
        let [_, l, th, _] = x;
        let r2 = B0 * B0 + l * l;
        let gamma = st.christoffel(&x);
        assert_close(gamma[1][2][2], -l, 1e-13, "Γ^l_θθ = -l");
        assert_close(
            gamma[1][3][3],
            -l * th.sin().powi(2),
            1e-13,
            "Γ^l_φφ = -l sin²θ",
        );
        assert_close(gamma[2][1][2], l / r2, 1e-13, "Γ^θ_lθ = l/(b0²+l²)");
        assert_close(gamma[3][1][3], l / r2, 1e-13, "Γ^φ_lφ");
        assert_close(gamma[2][3][3], -th.sin() * th.cos(), 1e-13, "Γ^θ_φφ");
        assert_close(gamma[3][2][3], th.cos() / th.sin(), 1e-13, "Γ^φ_θφ");
        assert_eq!(
            gamma[0], [[0.0; 4]; 4],
            "nothing moves t: the spacetime is static and ultrastatic"
        );
    }
}

#[test]
fn the_throat_is_where_the_spheres_are_smallest() {
    let st = sph();
    let area = |l: f64| st.metric(&[0.0, l, 1.0, 0.0])[2][2];
    assert_close(area(0.0), B0 * B0, 1e-15, "g_θθ at the throat");
    for l in [1e-4, 0.01, 0.5, 3.0] {
        assert!(
            area(l) > area(0.0) && area(-l) > area(0.0),
            "g_θθ({l}) > g_θθ(0)"
        );
        assert_close(area(l), area(-l), 1e-15, "the two sides are mirror images");
    }
    // ∂_l g_θθ changes sign at l = 0 and vanishes there; a radial geodesic feels no force.
    let d = |l: f64| st.metric_derivatives(&[0.0, l, 1.0, 0.0])[1][2][2];
    assert_eq!(d(0.0), 0.0);
    assert!(d(-0.1) < 0.0 && d(0.1) > 0.0);
    assert_eq!(
        st.geodesic_acceleration(&[0.0, 0.0, 1.0, 0.0], &[1.0, 1.0, 0.0, 0.0]),
        [0.0; 4]
    );
}

#[test]
fn the_isotropic_chart_is_the_same_spacetime() {
    let (s, c) = (sph(), iso());
    for x in points() {
        let [t, l, th, ph] = x;
        // x_iso(x_sph) and its Jacobian J[i][a] = ∂x_iso^i / ∂x_sph^a, by central differences.
        let map = |y: &[f64; 4]| {
            let r = rho(B0, y[1]);
            [
                y[0],
                r * y[2].sin() * y[3].cos(),
                r * y[2].sin() * y[3].sin(),
                r * y[2].cos(),
            ]
        };
        let xi = map(&[t, l, th, ph]);
        let mut j = [[0.0; 4]; 4];
        for a in 0..4 {
            let h = 1e-5;
            let (mut p, mut m) = (x, x);
            p[a] += h;
            m[a] -= h;
            let (fp, fm) = (map(&p), map(&m));
            for i in 0..4 {
                j[i][a] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let (gi, gs) = (c.metric(&xi), s.metric(&x));
        for a in 0..4 {
            for b in 0..4 {
                let pulled: f64 = (0..4)
                    .flat_map(|i| (0..4).map(move |k| (i, k)))
                    .map(|(i, k)| j[i][a] * gi[i][k] * j[k][b])
                    .sum();
                assert_close(pulled, gs[a][b], 1e-8, &format!("g_{a}{b} at {x:?}"));
            }
        }
        // The far side is the ball inside the throat sphere rho = b0/2; deep in it, captured.
        assert_eq!(rho(B0, 0.0), B0 / 2.0);
        assert_eq!(l < 0.0, rho(B0, l) < B0 / 2.0);
    }
    assert!(c.is_captured(&[0.0, 0.0, 0.0, rho(B0, -401.0 * B0)]));
    assert!(!c.is_captured(&[0.0, 0.0, 0.0, rho(B0, -399.0 * B0)]));
}

#[test]
fn a_tiny_render_shows_both_skies() {
    // Looking straight at the throat: the centre goes through, the corners do not.
    let view = wormhole::View {
        image: renderer::scene::ImageSettings {
            width: 9,
            height: 9,
            fov_deg: 90.0,
            ..Default::default()
        },
        tolerance: 1e-7,
        ..Default::default()
    };
    let sides = wormhole::trace_view(&view).unwrap();
    assert!(
        matches!(sides[4 * 9 + 4], wormhole::Side::Far(_)),
        "{:?}",
        sides[40]
    );
    assert!(
        matches!(sides[0], wormhole::Side::Near(_)),
        "{:?}",
        sides[0]
    );
    // The ray through the image centre is radial: it keeps its angles (theta, phi) through the
    // throat, so it reaches the far side's infinity at the camera's own angular position.
    if let wormhole::Side::Far(d) = sides[40] {
        let inc = view.inclination_deg.to_radians();
        let (n, toward) = (
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
            [inc.sin(), 0.0, inc.cos()],
        );
        let cos = (d[0] * toward[0] + d[1] * toward[1] + d[2] * toward[2]) / n;
        assert!(cos > 0.999, "centre ray ends in direction {d:?}");
    }
}
