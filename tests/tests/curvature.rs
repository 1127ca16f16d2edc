//! Curvature of the shipped spherical-chart vacuum metrics (Schwarzschild, Boyer-Lindquist
//! Kerr), exactly: at rational points near seeded ones, including the axis and the horizons,
//! where these charts are singular and f64 cannot resolve the curvature, the derived Ricci
//! tensor is exactly zero and the Kretschmann scalar exactly Kerr's. The compiled kernels of
//! every shipped metric are checked numerically in `shipped_kernels.rs`.

use metricgen_tests::{derive, Derived, Rng};
use std::f64::consts::PI;

/// One seeded point: chart coordinates, parameters, and `cos θ`.
struct Point {
    x: [f64; 4],
    params: Vec<f64>,
    cos_th: f64,
}

/// 240 points: strong field (r <= 4M), inside the horizon, near the axis, far field; spins
/// 0.5, 0.9 and 0.998 for Kerr (0 for Schwarzschild), in Boyer-Lindquist-like (r, θ, φ).
fn points(spinning: bool, seed: u64) -> Vec<Point> {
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
        // Strong field, inside the horizon, near the axis, far field.
        let (r, th) = match k % 4 {
            0 => (rng.range(r_plus + 0.05, 4.0), rng.range(0.1, PI - 0.1)),
            1 => (
                rng.range(0.45 * r_plus, 0.97 * r_plus),
                rng.range(0.2, PI - 0.2),
            ),
            2 => {
                let th = rng.range(1e-7, 3e-6);
                let th = if rng.uniform() < 0.5 { th } else { PI - th };
                (rng.range(0.5, 30.0), th)
            }
            _ => (rng.range(4.0, 200.0), rng.range(0.05, PI - 0.05)),
        };
        let ph = rng.range(-PI, PI);
        let params = if spinning { vec![m, a] } else { vec![m] };
        out.push(Point {
            x: [0.0, r, th, ph],
            params,
            cos_th: th.cos(),
        });
    }
    out
}

/// Every point of a spherical chart, checked exactly at a nearby rational point.
fn check_vacuum_exactly(name: &str, spinning: bool) {
    let d = derive(name);
    let pts = points(spinning, 7);
    assert!(pts.len() >= 200);
    for p in &pts {
        check_exact_at(&d, p, spinning);
    }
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
fn schwarzschild_is_vacuum_exactly() {
    check_vacuum_exactly("schwarzschild", false);
}

#[test]
fn kerr_boyer_lindquist_is_vacuum_with_analytic_kretschmann_exactly() {
    check_vacuum_exactly("kerr_bl", true);
}
