//! Curvature of the shipped metrics against analytic truth at seeded points: vacuum Ricci,
//! Kerr's Kretschmann scalar, electrovacuum Ricci, and Christoffels against finite differences.

use metricgen_tests::{derive, kerr_kretschmann, ks_point, ks_r, max_abs, Derived, Rng, Values};
use std::f64::consts::PI;

/// One seeded point: chart coordinates, parameters, and the spheroidal (r, cos θ) for checks.
struct Point {
    x: [f64; 4],
    params: Vec<f64>,
    r: f64,
    cos_th: f64,
    label: &'static str,
}

/// 240 points: strong field (r <= 4M), inside the horizon, near the axis, far field; spins
/// 0.5, 0.9 and 0.998 for Kerr (0 for Schwarzschild). `cartesian` selects Kerr-Schild x, y, z
/// over Boyer-Lindquist-like (r, θ, φ).
fn points(spinning: bool, cartesian: bool, seed: u64) -> Vec<Point> {
    let mut rng = Rng::new(seed);
    let spins = if spinning {
        vec![0.5, 0.9, 0.998]
    } else {
        vec![0.0]
    };
    let mut out = Vec::new();
    for k in 0..240 {
        let a = spins[k % spins.len()];
        let m: f64 = 1.0;
        let r_plus = m + (m * m - a * a).sqrt();
        let (label, r, th) = match k % 4 {
            0 => (
                "strong field",
                rng.range(r_plus + 0.05, 4.0),
                rng.range(0.1, PI - 0.1),
            ),
            1 => (
                "inside horizon",
                rng.range(0.45 * r_plus, 0.97 * r_plus),
                rng.range(0.2, PI - 0.2),
            ),
            2 => {
                let th = rng.range(1e-7, 3e-6);
                let th = if rng.uniform() < 0.5 { th } else { PI - th };
                ("near axis", rng.range(0.5, 30.0), th)
            }
            _ => (
                "far field",
                rng.range(4.0, 200.0),
                rng.range(0.05, PI - 0.05),
            ),
        };
        let ph = rng.range(-PI, PI);
        let x = if cartesian {
            ks_point(a, r, th, ph)
        } else {
            [0.0, r, th, ph]
        };
        let params = if spinning { vec![m, a] } else { vec![m] };
        out.push(Point {
            x,
            params,
            r,
            cos_th: th.cos(),
            label,
        });
    }
    out
}

fn riemann_max(v: &Values) -> f64 {
    max_abs(v.riemann.iter().flatten().flatten().flatten().copied())
}

fn check_vacuum(name: &str, spinning: bool, cartesian: bool) {
    let d = derive(name);
    let pts = points(spinning, cartesian, 7);
    assert!(pts.len() >= 200);
    let mut worst: (f64, &str) = (0.0, "");
    for p in &pts {
        if !cartesian {
            // Spherical charts: every point is also checked exactly, at a nearby rational point.
            check_exact_at(&d, p, spinning);
            // The axis and the horizons (Δ = 0) are coordinate singularities of these charts:
            // components such as R_θφθφ ∝ sin²θ come out of sums of O(1) terms, so f64 cannot
            // resolve them at θ ~ 1e-6 or at Δ ~ 1e-3. There the exact check stands alone.
            let a = if spinning { p.params[1] } else { 0.0 };
            let delta = p.r * p.r - 2.0 * p.params[0] * p.r + a * a;
            if p.label == "near axis" || delta.abs() < 1e-2 * p.r * p.r {
                continue;
            }
        }
        let v = d.values(p.x, &p.params);
        let scale = riemann_max(&v);
        let ric = max_abs(v.ricci.iter().flatten().copied());
        assert!(
            scale.is_finite() && scale > 0.0,
            "{name}: bad Riemann at {:?}",
            p.x
        );
        let rel = ric / scale;
        if rel > worst.0 {
            worst = (rel, p.label);
        }
        assert!(
            rel < 1e-9,
            "{name}: Ricci/Riemann = {rel:e} at {:?} ({})",
            p.x,
            p.label
        );
        if spinning || name.starts_with("schwarzschild") {
            let a = if spinning { p.params[1] } else { 0.0 };
            // Kerr-Schild points carry the spheroidal r; recompute it from x as a check.
            let r = if cartesian { ks_r(a, &p.x) } else { p.r };
            let c = if cartesian { p.x[3] / r } else { p.cos_th };
            let k = kerr_kretschmann(p.params[0], a, r, c);
            let kr = (v.kretschmann - k).abs() / k.abs();
            assert!(
                kr < 1e-10,
                "{name}: Kretschmann {} vs analytic {k} (rel {kr:e}) at {:?} ({})",
                v.kretschmann,
                p.x,
                p.label
            );
        }
    }
    eprintln!("{name}: worst Ricci/Riemann {:e} ({})", worst.0, worst.1);
}

/// Ricci = 0 and the Kretschmann scalar, exactly, at a rational point near the given one.
fn check_exact_at(d: &Derived, p: &Point, spinning: bool) {
    use cas::Q;
    let rat = |x: f64| Q::new((x * 1000.0).round() as i64, 1000);
    // tan(θ/2) rational and close to the point's angle.
    let th = p.cos_th.acos();
    let half = (th / 2.0).tan();
    let half_tan = if half < 1.0 {
        Q::new((half * 1e9).round().max(1.0) as i64, 1_000_000_000)
    } else {
        Q::new(1_000_000_000, (1e9 / half).round().max(1.0) as i64)
    };
    let r = rat(p.x[1]);
    let params: Vec<Q> = p.params.iter().map(|&v| rat(v)).collect();
    let ep = metricgen_tests::ExactPoint {
        coords: vec![Q::zero(), r.clone(), Q::zero(), rat(p.x[3])],
        angle: 2,
        half_tan: half_tan.clone(),
        params: params.clone(),
    };
    let mut ev = d.exact(&ep);
    for b in 0..4 {
        for e in 0..4 {
            let v = ev.eval(d.ricci[b][e]).expect("rational Ricci");
            assert!(v.is_zero(), "Ricci[{b}][{e}] = {v} exactly at {:?}", p.x);
        }
    }
    let k = ev.eval(d.kretschmann).expect("rational Kretschmann");
    // Analytic K with c = cos θ, exactly.
    let t2 = &half_tan * &half_tan;
    let mut den = t2.clone();
    den += &Q::one();
    let mut num = -t2;
    num += &Q::one();
    let c = &num * &den.pow(-1);
    let m = params[0].clone();
    let a = if spinning {
        params[1].clone()
    } else {
        Q::zero()
    };
    let (a2, c2) = (&a * &a, &c * &c);
    let mut poly = r.pow(6);
    poly += &(&(&Q::from(-15) * &a2) * &(&r.pow(4) * &c2));
    poly += &(&(&Q::from(15) * &(&a2 * &a2)) * &(&(&r * &r) * &(&c2 * &c2)));
    poly += &-(&a2.pow(3) * &c2.pow(3));
    let mut sig = &r * &r;
    sig += &(&a2 * &c2);
    let want = &(&(&Q::from(48) * &(&m * &m)) * &poly) * &sig.pow(-6);
    assert_eq!(k, want, "exact Kretschmann at {:?}", p.x);
}

#[test]
fn schwarzschild_is_vacuum() {
    check_vacuum("schwarzschild", false, false);
}

#[test]
fn schwarzschild_kerr_schild_is_vacuum() {
    check_vacuum("schwarzschild_ks", false, true);
}

#[test]
fn kerr_kerr_schild_is_vacuum_with_analytic_kretschmann() {
    check_vacuum("kerr", true, true);
}

#[test]
fn kerr_boyer_lindquist_is_vacuum_with_analytic_kretschmann() {
    check_vacuum("kerr_bl", true, false);
}

#[test]
fn minkowski_is_flat() {
    let d = derive("minkowski");
    let v = d.values([0.3, 1.0, -2.0, 0.5], &[]);
    assert_eq!(riemann_max(&v), 0.0);
    assert_eq!(max_abs(v.gamma.iter().flatten().flatten().copied()), 0.0);
}

/// Reissner-Nordström: `R^a_b = Q²/r⁴ diag(-1, -1, 1, 1)`.
#[test]
fn reissner_nordstrom_ricci_is_electrovacuum() {
    let d = derive("reissner_nordstrom");
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let (m, q) = (1.0, rng.range(0.0, 0.99));
        let r = rng.range(0.3, 50.0);
        let th = rng.range(1e-6, PI - 1e-6);
        let v = d.values([0.0, r, th, 0.7], &[m, q]);
        let scale = riemann_max(&v);
        let want = [-1.0, -1.0, 1.0, 1.0].map(|s| s * q * q / r.powi(4));
        for a in 0..4 {
            for b in 0..4 {
                let mixed: f64 = (0..4).map(|c| v.g_inv[a][c] * v.ricci[c][b]).sum();
                let expect = if a == b { want[a] } else { 0.0 };
                assert!(
                    (mixed - expect).abs() < 1e-9 * scale,
                    "R^{a}_{b} = {mixed} vs {expect} at r={r}, Q={q}"
                );
            }
        }
    }
}

/// Kerr-Newman: trace-free Ricci with `R_ab R^ab = 4 Q⁴ / Σ⁴`, `Σ = r² + a² cos² θ`.
#[test]
fn kerr_newman_ricci_is_electrovacuum() {
    let d = derive("kerr_newman");
    let mut rng = Rng::new(13);
    for k in 0..200 {
        let (m, a): (f64, f64) = (1.0, [0.5, 0.9, 0.998][k % 3]);
        let qmax = (1.0 - a * a).sqrt();
        let q = rng.range(0.1, 0.99) * qmax.max(0.05);
        let r = rng.range(0.5, 40.0);
        let th = rng.range(0.05, PI - 0.05);
        let x = ks_point(a, r, th, rng.range(-PI, PI));
        let v = d.values(x, &[m, a, q]);
        let mut trace = 0.0;
        let mut sq = 0.0;
        let mut mixed = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                mixed[i][j] = (0..4).map(|c| v.g_inv[i][c] * v.ricci[c][j]).sum();
            }
        }
        for i in 0..4 {
            trace += mixed[i][i];
            for j in 0..4 {
                sq += mixed[i][j] * mixed[j][i];
            }
        }
        let sigma = r * r + a * a * th.cos().powi(2);
        let want = 4.0 * q.powi(4) / sigma.powi(4);
        let scale = riemann_max(&v);
        assert!(trace.abs() < 1e-9 * scale, "Ricci scalar {trace} at r={r}");
        assert!(
            (sq.sqrt() - want.sqrt()).abs() < 1e-9 * scale,
            "R_ab R^ab = {sq} vs {want} at r={r} th={th} a={a} Q={q}"
        );
        assert!(
            (sq - want).abs() < 1e-6 * want,
            "R_ab R^ab = {sq} vs {want} at r={r} th={th} a={a} Q={q}"
        );
    }
}

/// Γ^a_bc from the derivation against Γ from 8th-order central differences of the metric.
fn check_christoffel_fd(d: &Derived, x: [f64; 4], params: &[f64], h: f64) -> f64 {
    let v = d.values(x, params);
    let coef = [4.0 / 5.0, -1.0 / 5.0, 4.0 / 105.0, -1.0 / 280.0];
    let mut dg = [[[0.0; 4]; 4]; 4];
    for c in 0..4 {
        let mut acc = [[0.0; 4]; 4];
        for (k, w) in coef.iter().enumerate() {
            let s = (k + 1) as f64 * h;
            let mut xp = x;
            let mut xm = x;
            xp[c] += s;
            xm[c] -= s;
            let gp = d.metric_at(xp, params);
            let gm = d.metric_at(xm, params);
            for a in 0..4 {
                for b in 0..4 {
                    acc[a][b] += w * (gp[a][b] - gm[a][b]) / h;
                }
            }
        }
        dg[c] = acc;
    }
    let mut worst: f64 = 0.0;
    let scale = max_abs(v.gamma.iter().flatten().flatten().copied()).max(1e-300);
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                let fd: f64 = (0..4)
                    .map(|e| 0.5 * v.g_inv[a][e] * (dg[b][e][c] + dg[c][e][b] - dg[e][b][c]))
                    .sum();
                worst = worst.max((fd - v.gamma[a][b][c]).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn christoffels_match_finite_differences() {
    let mut rng = Rng::new(5);
    for (name, spinning, cartesian) in [
        ("kerr", true, true),
        ("kerr_bl", true, false),
        ("schwarzschild", false, false),
        ("schwarzschild_ks", false, true),
        ("kerr_newman", true, true),
        ("reissner_nordstrom", false, false),
    ] {
        let d = derive(name);
        for _ in 0..20 {
            let a = if spinning { rng.range(0.0, 0.95) } else { 0.0 };
            let r = rng.range(2.5, 12.0);
            let th = rng.range(0.3, PI - 0.3);
            let ph = rng.range(-PI, PI);
            let x = if cartesian {
                ks_point(a, r, th, ph)
            } else {
                [0.0, r, th, ph]
            };
            let params: Vec<f64> = match name {
                "kerr_newman" => vec![1.0, a, 0.2],
                "reissner_nordstrom" => vec![1.0, 0.4],
                _ if spinning => vec![1.0, a],
                _ => vec![1.0],
            };
            let err = check_christoffel_fd(&d, x, &params, 1e-2);
            assert!(
                err < 1e-9,
                "{name}: Christoffel vs finite differences {err:e} at {x:?}"
            );
        }
    }
}
