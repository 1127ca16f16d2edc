//! The wormhole's generated kernels, checked numerically: Christoffels against finite
//! differences of the generated metric and against their closed forms, the throat, the
//! isotropic chart against the spherical one, the escape conditions; and renders in both
//! charts with both skies.

use kernels::{Chart, Spacetime};
use renderer::{Fate, Sky};
use wormhole::{
    rho, wormhole::WormholeParams, wormhole_iso::WormholeIsoParams, View, Wormhole, WormholeIso,
    ESCAPE_L, FAR, NEAR,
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
        // The far side is the ball inside the throat sphere rho = b0/2.
        assert_eq!(rho(B0, 0.0), B0 / 2.0);
        assert_eq!(l < 0.0, rho(B0, l) < B0 / 2.0);
    }
}

#[test]
fn both_charts_let_rays_go_at_4000_throat_radii_on_either_side() {
    let (s, c) = (sph(), iso());
    assert_eq!((s.chart(), c.chart()), (Chart::Spherical, Chart::Cartesian));
    assert_eq!(wormhole::wormhole::CHART, Chart::Spherical);
    for (l, sky) in [
        (1.001, Some(NEAR)),
        (0.999, None),
        (0.0, None),
        (-0.999, None),
        (-1.001, Some(FAR)),
    ] {
        let l = l * ESCAPE_L * B0;
        assert_eq!(s.escaped(&[0.0, l, 1.0, 2.0]), sky, "l = {l}");
        assert_eq!(c.escaped(&[0.0, 0.0, 0.0, rho(B0, l)]), sky, "l = {l}");
        assert_eq!(c.escaped(&[0.0, rho(B0, l), 0.0, 0.0]), sky, "l = {l}");
        assert!(
            !s.is_captured(&[0.0, l, 1.0, 2.0]) && !c.is_captured(&[0.0, 0.0, 0.0, rho(B0, l)])
        );
    }
}

/// The 9 x 9 view straight at the throat.
fn tiny() -> View {
    View {
        image: renderer::scene::ImageSettings {
            width: 9,
            height: 9,
            fov_deg: 90.0,
            ..Default::default()
        },
        tolerance: 1e-7,
        ..Default::default()
    }
}

fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let n = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let cos = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (n(a) * n(b));
    cos.clamp(-1.0, 1.0).acos()
}

#[test]
fn a_tiny_render_shows_both_skies() {
    // Looking straight at the throat: the centre goes through, the corners do not.
    let view = tiny();
    let out = wormhole::render(&view, Sky::Procedural).unwrap();
    let (centre, corner) = (out.ray(4, 4), out.ray(0, 0));
    assert_eq!(
        (centre.fate, centre.sky),
        (Fate::Escaped, Some(FAR)),
        "{centre:?}"
    );
    assert_eq!(
        (corner.fate, corner.sky),
        (Fate::Escaped, Some(NEAR)),
        "{corner:?}"
    );
    assert_eq!(out.summary.escaped, 81, "{:?}", out.summary);
    // The ray through the image centre is radial: it keeps its angles (theta, phi) through the
    // throat, so it reaches the far side's infinity at the camera's own angular position. In
    // the isotropic chart it moves toward rho = 0 there: its coordinate velocity points the
    // other way, which is why the far sky is looked up at -d.
    let inc = view.inclination_deg.to_radians();
    let d = centre.direction.unwrap();
    assert!(
        angle(&d, &[-inc.sin(), 0.0, -inc.cos()]) < 1e-6,
        "centre ray ends in direction {d:?}"
    );
    // The colours: the far sky through the throat, the near sky around it.
    assert_eq!(out.image.get_pixel(4, 4).0, wormhole::far_sky(&d));
    let d0 = corner.direction.unwrap();
    assert_eq!(out.image.get_pixel(0, 0).0, renderer::sky::procedural(&d0));
}

#[test]
fn the_spherical_chart_draws_the_same_view() {
    let view = View {
        image: renderer::scene::ImageSettings {
            width: 16,
            height: 10,
            fov_deg: 70.0,
            ..Default::default()
        },
        tolerance: 1e-9,
        ..Default::default()
    };
    let iso = wormhole::render(&view, Sky::Procedural).unwrap();
    let sph = wormhole::render_spherical(&view, Sky::Procedural).unwrap();
    let (mut near, mut far) = (0f64, 0f64);
    for (k, (a, b)) in iso.rays.iter().zip(&sph.rays).enumerate() {
        assert_eq!((a.fate, a.sky), (b.fate, b.sky), "pixel {k}");
        let d = angle(&a.direction.unwrap(), &b.direction.unwrap());
        if a.sky == Some(NEAR) {
            near = near.max(d);
        } else {
            far = far.max(d);
        }
    }
    eprintln!("largest direction differences: near sky {near:e} rad, far sky {far:e} rad");
    let s = &iso.summary;
    assert!(
        s.escaped_by_sky[NEAR] > 20 && s.escaped_by_sky[FAR] > 20,
        "{s:?}"
    );
    // The near side: the same place to 1.6e-8 of 4000 b0 (rho and l differ by b0^2 / (4 rho)).
    assert!(near < 1e-6, "{near:e}");
    // The far side: in the isotropic chart the coordinate velocity where the ray escapes is
    // the far side's direction reflected in the plane normal to the position, 2 asin(b / R)
    // from its opposite at distance R = 4000 b0, b < b0 the ray's impact parameter (the
    // spherical chart's is exact).
    assert!(far < 2.0 * (1.0 / ESCAPE_L).asin() + 1e-7, "{far:e}");
}
