//! The boosted and tilted holes of `kernels/metrics/` (`kerr_moving`, `schwarzschild_moving`,
//! `kerr_orbit`, `schwarzschild_orbit`, `kerr_tilted`) against truth computed independently of
//! their files' formulas: Kerr and Schwarzschild at rest (`kerr.metric`,
//! `schwarzschild_ks.metric`), carried numerically in this test by a 4x4 Lorentz boost or a
//! 3x3 rotation as a linear change of coordinates; vacuum Ricci; Kerr's analytic Kretschmann
//! scalar at the rest-frame point; finite differences in time. Every kernel is the optimised
//! program that is emitted, run at seeded points away from the holes and off their axes.
mod frames;

use cas::derive::InverseMethod;
use frames::*;

#[test]
fn parameters_inverse_forms_and_curvature_are_as_documented() {
    let kerr = ["M", "a", "nx", "ny", "nz"];
    let pv = ["px", "py", "pz", "vx", "vy", "vz"];
    let orbit = [
        "cx", "cy", "cz", "rho", "omega", "phase", "ux", "uy", "uz", "wx", "wy", "wz",
    ];
    let cat = |a: &[&str], b: &[&str]| -> Vec<String> {
        a.iter().chain(b).map(|s| s.to_string()).collect()
    };
    for (stem, params, method) in [
        (
            "kerr_moving",
            cat(&kerr, &pv),
            InverseMethod::KerrSchildNull,
        ),
        (
            "schwarzschild_moving",
            cat(&["M"], &pv),
            InverseMethod::KerrSchildNull,
        ),
        (
            "kerr_orbit",
            cat(&kerr, &orbit),
            InverseMethod::ShermanMorrison,
        ),
        (
            "schwarzschild_orbit",
            cat(&["M"], &orbit),
            InverseMethod::ShermanMorrison,
        ),
        (
            "kerr_tilted",
            cat(&kerr, &pv[..3]),
            InverseMethod::KerrSchildNull,
        ),
    ] {
        let k = Kern::load(stem);
        assert_eq!(k.params, params, "{stem}");
        assert_eq!(k.coords, ["t", "x", "y", "z"], "{stem}");
        assert_eq!(k.ks.derivation.inverse_method(), method, "{stem}");
        // Every Christoffel symbol and Riemann component is computed: none was taken for
        // zero by the symmetry detection (which needs finite samples of the Lorentz factor).
        for (f, want) in [("christoffel", 40), ("riemann", 20)] {
            let n = k.ks.get(f).unwrap().components(&k.arena);
            assert_eq!(n, want, "{stem}: {f} computes {n} components");
        }
    }
}

#[test]
fn at_rest_with_the_axis_along_z_they_are_kerr_and_schwarzschild() {
    let kerr = Kern::load("kerr");
    let schw = Kern::load("schwarzschild_ks");
    let moving = Kern::load("kerr_moving");
    let tilted = Kern::load("kerr_tilted");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(1);
    for i in 0..8 {
        let a = [0.0, 0.5, 0.9, 0.998][i % 4];
        let xi = rng.away(Z);
        let x = [rng.range(-5.0, 5.0), xi[0], xi[1], xi[2]];
        let pk = kerr.params(&[("M", M), ("a", a)]);
        let pm = kerr_params(&moving, a, Z, [0.0; 3], [0.0; 3]);
        let pt = tilted_params(&tilted, a, Z, [0.0; 3]);
        for f in ["metric", "metric_derivatives", "christoffel"] {
            let want = kerr.run(f, x, &pk);
            close(
                &format!("kerr_moving {f}"),
                &moving.run(f, x, &pm),
                &want,
                1e-12,
            );
            close(
                &format!("kerr_tilted {f}"),
                &tilted.run(f, x, &pt),
                &want,
                1e-12,
            );
        }
        let ps = schw.params(&[("M", M)]);
        let pm = schwarzschild_params(&smoving, [0.0; 3], [0.0; 3]);
        for f in ["metric", "metric_derivatives", "christoffel"] {
            let want = schw.run(f, x, &ps);
            let got = smoving.run(f, x, &pm);
            close(&format!("schwarzschild_moving {f}"), &got, &want, 1e-12);
        }
    }
}

#[test]
fn kerr_tilted_is_kerr_rotated() {
    let kerr = Kern::load("kerr");
    let tilted = Kern::load("kerr_tilted");
    let mut rng = Rng::new(2);
    for i in 0..8 {
        let a = [0.5, 0.9, 0.998, 0.3][i % 4];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        // Any rotation taking z to n, whatever it does about z: Kerr is axisymmetric.
        let r = rotation(n, rng.range(0.0, 6.28));
        let xk = rng.away(Z);
        let xk = [rng.range(-5.0, 5.0), xk[0], xk[1], xk[2]];
        let y = apply(&r, xk);
        let xt = [y[0], y[1] + p[0], y[2] + p[1], y[3] + p[2]];
        let pk = kerr.params(&[("M", M), ("a", a)]);
        let pt = tilted_params(&tilted, a, n, p);
        // x_kerr = R^T (x - p): g_tilted = R g_kerr R^T, and so on.
        let rt = inverse(&r);
        let want = pull_metric(&rt, &kerr.metric(xk, &pk));
        close(
            "metric",
            &flat(&tilted.metric(xt, &pt)),
            &flat(&want),
            1e-12,
        );
        let want = pull_dg(&rt, &kerr.run("metric_derivatives", xk, &pk));
        close(
            "∂g",
            &tilted.run("metric_derivatives", xt, &pt),
            &want,
            1e-12,
        );
        let want = pull_christoffel(&rt, &kerr.run("christoffel", xk, &pk));
        close("Γ", &tilted.run("christoffel", xt, &pt), &want, 1e-12);
    }
}

#[test]
fn moving_holes_are_boosted_holes_at_rest() {
    let kerr = Kern::load("kerr");
    let tilted = Kern::load("kerr_tilted");
    let moving = Kern::load("kerr_moving");
    let schw = Kern::load("schwarzschild_ks");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(3);
    let mut worst = 0.0f64;
    for i in 0..12 {
        let speed = [0.5, 0.9, 0.99, 0.2][i % 4];
        let a = [0.9, 0.5, 0.998, 0.7][i / 3 % 4];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        // Tilted axes, and n = z, where the rest-frame truth is kerr.metric itself.
        let n = if i % 3 == 2 { Z } else { rng.direction() };
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let xi = rng.away(n);
        let x = scene_event(xi, rng.range(-20.0, 20.0), p, v);
        // x' = L (x - (0, p)), so g_ab(x) = L^c_a L^d_b g'_cd(x').
        let l = boost(v);
        let xr = apply(&l, [x[0], x[1] - p[0], x[2] - p[1], x[3] - p[2]]);
        let (rest, pr) = if n == Z {
            (&kerr, kerr.params(&[("M", M), ("a", a)]))
        } else {
            (&tilted, tilted_params(&tilted, a, n, [0.0; 3]))
        };
        let pm = kerr_params(&moving, a, n, p, v);
        let want = pull_metric(&l, &rest.metric(xr, &pr));
        worst = worst.max(close(
            "kerr_moving metric",
            &flat(&moving.metric(x, &pm)),
            &flat(&want),
            1e-12,
        ));
        let want = pull_dg(&l, &rest.run("metric_derivatives", xr, &pr));
        let got = moving.run("metric_derivatives", x, &pm);
        worst = worst.max(close("kerr_moving ∂g", &got, &want, 1e-12));
        let want = pull_christoffel(&l, &rest.run("christoffel", xr, &pr));
        let got = moving.run("christoffel", x, &pm);
        worst = worst.max(close("kerr_moving Γ", &got, &want, 1e-12));

        let ps = schw.params(&[("M", M)]);
        let pm = schwarzschild_params(&smoving, p, v);
        let want = pull_metric(&l, &schw.metric(xr, &ps));
        let got = flat(&smoving.metric(x, &pm));
        worst = worst.max(close(
            "schwarzschild_moving metric",
            &got,
            &flat(&want),
            1e-12,
        ));
        let want = pull_christoffel(&l, &schw.run("christoffel", xr, &ps));
        let got = smoving.run("christoffel", x, &pm);
        worst = worst.max(close("schwarzschild_moving Γ", &got, &want, 1e-12));
    }
    eprintln!("boost: worst error {worst:e} of the largest component");
}

#[test]
fn inverse_metrics_invert() {
    let moving = Kern::load("kerr_moving");
    let smoving = Kern::load("schwarzschild_moving");
    let tilted = Kern::load("kerr_tilted");
    let orbit = Kern::load("kerr_orbit");
    let sorbit = Kern::load("schwarzschild_orbit");
    let mut rng = Rng::new(4);
    for i in 0..6 {
        let speed = [0.5, 0.9, 0.99][i % 3];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let x = scene_event(rng.away(n), rng.range(-20.0, 20.0), p, v);
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-20.0, 20.0);
        let (xo, vo) = o.at(t);
        let dx = separation(rng.away(n), vo);
        let xo = [t, xo[0] + dx[0], xo[1] + dx[1], xo[2] + dx[2]];
        for (k, x, p) in [
            (&moving, x, kerr_params(&moving, 0.9, n, p, v)),
            (&smoving, x, schwarzschild_params(&smoving, p, v)),
            (&tilted, x, tilted_params(&tilted, 0.9, n, p)),
            (&orbit, xo, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, xo, o.params(&sorbit, None)),
        ] {
            let g = k.metric(x, &p);
            let gi = m4(&k.run("inverse_metric", x, &p));
            let scale = g.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
                * gi.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for a in 0..4 {
                for b in 0..4 {
                    let s: f64 = (0..4).map(|c| g[a][c] * gi[c][b]).sum();
                    let want = if a == b { 1.0 } else { 0.0 };
                    assert!(
                        (s - want).abs() < 1e-13 * scale,
                        "{}: (g g^-1)[{a}][{b}] = {s}",
                        k.name
                    );
                }
            }
        }
    }
}

/// Kerr's Kretschmann scalar at the Kerr-Schild `r` and `a cos θ = a ζ / r`.
fn kerr_kretschmann(a: f64, xi: [f64; 3], n: [f64; 3]) -> f64 {
    let zeta = dot(n, xi);
    let w = (dot(xi, xi) - a * a) / 2.0;
    let r = (w + (w * w + a * a * zeta * zeta).sqrt()).sqrt();
    let (r2, c2) = (r * r, (a * zeta / r).powi(2));
    48.0 * M * M * (r2 - c2) * (r2 * r2 - 14.0 * r2 * c2 + c2 * c2) / (r2 + c2).powi(6)
}

#[test]
fn moving_holes_are_vacuum_with_the_kretschmann_scalar_of_their_rest_frame() {
    let moving = Kern::load("kerr_moving");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(5);
    let (mut worst_ricci, mut worst_k) = (0.0f64, 0.0f64);
    for i in 0..8 {
        let speed = [0.5, 0.9, 0.99, 0.0][i % 4];
        let a = [0.9, 0.998, 0.5, 0.7][i / 2 % 4];
        let d = rng.direction();
        let v = [speed * d[0], speed * d[1], speed * d[2]];
        let n = rng.direction();
        let p = [rng.range(-5., 5.), rng.range(-5., 5.), rng.range(-5., 5.)];
        let xi = rng.away(n);
        let x = scene_event(xi, rng.range(-20.0, 20.0), p, v);
        // The rest-frame position again, from the boost of the event.
        let xr = apply(&boost(v), [x[0], x[1] - p[0], x[2] - p[1], x[3] - p[2]]);
        let xr = [xr[1], xr[2], xr[3]];
        assert!(is_away(xr, n));
        for (k, params, kk) in [
            (
                &moving,
                kerr_params(&moving, a, n, p, v),
                kerr_kretschmann(a, xr, n),
            ),
            (
                &smoving,
                schwarzschild_params(&smoving, p, v),
                48.0 * M * M / dot(xr, xr).powi(3),
            ),
        ] {
            let c = k.curvature(x, &params);
            // Against the size of what the sums cancel: at 0.99 c the components are large
            // (the boost's gamma = 7 enters each index) while the invariants are not.
            let e = c.ricci_max() / c.ricci_terms;
            assert!(
                e < 1e-11,
                "{} at v = {speed}: |Ricci| {:e}, {e:e} of its terms",
                k.name,
                c.ricci_max()
            );
            worst_ricci = worst_ricci.max(e);
            // Relative to Schwarzschild's value at that distance (Kerr's K passes through 0),
            // allowing for the rounding of a sum whose terms are far larger than K.
            let scale = 48.0 * M * M / dot(xr, xr).powi(3);
            let e = (c.kretschmann - kk).abs();
            let bound = 1e-12 * scale + 1e-15 * c.kretschmann_terms;
            assert!(
                e < bound,
                "{} at v = {speed}: Kretschmann {} vs {kk}",
                k.name,
                c.kretschmann
            );
            worst_k = worst_k.max(e / bound);
        }
    }
    eprintln!(
        "vacuum: worst |Ricci| {worst_ricci:e} of its terms, Kretschmann error {worst_k:.3} of its bound"
    );
}

#[test]
fn orbits_agree_with_uniform_motion_at_each_instant() {
    let orbit = Kern::load("kerr_orbit");
    let moving = Kern::load("kerr_moving");
    let sorbit = Kern::load("schwarzschild_orbit");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(6);
    for i in 0..8 {
        let speed = [0.5, 0.9, 0.3, 0.99][i % 4];
        let a = [0.9, 0.5][i % 2];
        let n = rng.direction();
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-30.0, 30.0);
        let (xh, v) = o.at(t);
        // A point at scene time t whose rest-frame position is away from the hole.
        let dx = separation(rng.away(n), v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        let p = std::array::from_fn(|j| xh[j] - v[j] * t);
        for (ko, po, km, pm) in [
            (
                &orbit,
                o.params(&orbit, Some((a, n))),
                &moving,
                kerr_params(&moving, a, n, p, v),
            ),
            (
                &sorbit,
                o.params(&sorbit, None),
                &smoving,
                schwarzschild_params(&smoving, p, v),
            ),
        ] {
            let what = format!("{} at t = {t}", ko.name);
            let g = flat(&ko.metric(x, &po));
            close(
                &format!("{what}: metric"),
                &g,
                &flat(&km.metric(x, &pm)),
                1e-12,
            );
            // At a fixed time the two agree everywhere in space, so their spatial derivatives
            // agree too (the time derivatives do not: the orbit's velocity turns).
            let dgo = ko.run("metric_derivatives", x, &po);
            let dgm = km.run("metric_derivatives", x, &pm);
            close(&format!("{what}: ∂_i g"), &dgo[16..], &dgm[16..], 1e-12);
        }
    }
}

#[test]
fn orbit_time_derivatives_match_finite_differences() {
    let orbit = Kern::load("kerr_orbit");
    let sorbit = Kern::load("schwarzschild_orbit");
    let mut rng = Rng::new(7);
    let mut worst = 0.0f64;
    for i in 0..6 {
        let speed = [0.5, 0.9, 0.99][i % 3];
        let n = rng.direction();
        let o = Orbit::seeded(&mut rng, speed);
        let t = rng.range(-30.0, 30.0);
        let (xh, v) = o.at(t);
        let dx = separation(rng.away(n), v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        for (k, p) in [
            (&orbit, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, o.params(&sorbit, None)),
        ] {
            // Sixth-order central difference in t, step 1e-3.
            let h = 1e-3;
            let at = |s: f64| flat(&k.metric([t + s * h, x[1], x[2], x[3]], &p));
            let (m3, m2, m1) = (at(-3.0), at(-2.0), at(-1.0));
            let (p1, p2, p3) = (at(1.0), at(2.0), at(3.0));
            let fd: Vec<f64> = (0..16)
                .map(|j| {
                    (45.0 * (p1[j] - m1[j]) - 9.0 * (p2[j] - m2[j]) + (p3[j] - m3[j])) / (60.0 * h)
                })
                .collect();
            let dg = k.run("metric_derivatives", x, &p);
            // Relative to the largest ∂_c g_ab, so that components that vanish at this
            // instant do not demand an impossible relative accuracy.
            let scale = dg.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for j in 0..16 {
                let e = (dg[j] - fd[j]).abs() / scale;
                assert!(
                    e < 1e-8,
                    "{}: ∂_t g[{}][{}] = {} vs finite differences {}",
                    k.name,
                    j / 4,
                    j % 4,
                    dg[j],
                    fd[j]
                );
                worst = worst.max(e);
            }
            // The time derivative is not only the hole's translation: the boost turns. At
            // uniform motion ∂_t g = -v·∇g; on the orbit it is not.
            let drift: Vec<f64> = (0..16)
                .map(|j| -(0..3).map(|c| v[c] * dg[16 * (c + 1) + j]).sum::<f64>())
                .collect();
            let gap = (0..16).fold(0.0f64, |m, j| m.max((dg[j] - drift[j]).abs()));
            assert!(gap > 1e-6 * scale, "{}: ∂_t g is a translation", k.name);
        }
    }
    eprintln!("orbit ∂_t g: worst error {worst:e} of the largest ∂g");
}

#[test]
fn orbits_at_rest_are_kerr_and_schwarzschild_at_rest_and_accelerated_ones_are_not_vacuum() {
    let orbit = Kern::load("kerr_orbit");
    let moving = Kern::load("kerr_moving");
    let sorbit = Kern::load("schwarzschild_orbit");
    let smoving = Kern::load("schwarzschild_moving");
    let mut rng = Rng::new(8);
    for _ in 0..4 {
        let n = rng.direction();
        let mut o = Orbit::seeded(&mut rng, 0.5);
        let t = rng.range(-30.0, 30.0);
        let xi = rng.away(n);
        // omega = 0: the hole sits at X = c + rho (cos(phase) u + sin(phase) w).
        let speed = o.omega * o.rho;
        o.omega = 0.0;
        let (xh, _) = o.at(t);
        let x = [t, xh[0] + xi[0], xh[1] + xi[1], xh[2] + xi[2]];
        for (ko, po, km, pm) in [
            (
                &orbit,
                o.params(&orbit, Some((0.9, n))),
                &moving,
                kerr_params(&moving, 0.9, n, xh, [0.0; 3]),
            ),
            (
                &sorbit,
                o.params(&sorbit, None),
                &smoving,
                schwarzschild_params(&smoving, xh, [0.0; 3]),
            ),
        ] {
            for f in ["metric", "metric_derivatives", "christoffel"] {
                let what = format!("{} at rest: {f}", ko.name);
                close(&what, &ko.run(f, x, &po), &km.run(f, x, &pm), 1e-12);
            }
            let c = ko.curvature(x, &po);
            assert!(
                c.ricci_max() < 1e-11 * c.ricci_terms,
                "{} at rest: Ricci",
                ko.name
            );
        }
        // Turning: the boost changes with time, and the spacetime is no longer vacuum.
        o.omega = speed / o.rho;
        let (xh, v) = o.at(t);
        let dx = separation(xi, v);
        let x = [t, xh[0] + dx[0], xh[1] + dx[1], xh[2] + dx[2]];
        for (k, p) in [
            (&orbit, o.params(&orbit, Some((0.9, n)))),
            (&sorbit, o.params(&sorbit, None)),
        ] {
            let c = k.curvature(x, &p);
            assert!(
                c.ricci_max() > 1e-3 * c.ricci_terms,
                "{} on its orbit: |Ricci| {:e}, {:e} of its terms",
                k.name,
                c.ricci_max(),
                c.ricci_max() / c.ricci_terms
            );
        }
    }
}
