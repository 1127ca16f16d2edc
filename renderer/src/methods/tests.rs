//! Unit tests of the study's integrators.

use super::*;

/// The Kepler problem `q'' = -q / |q|^3` in the plane, as `(q, p)`.
fn kepler(y: &[f64; 4]) -> [f64; 4] {
    let r2 = y[0] * y[0] + y[1] * y[1];
    let r3 = r2 * r2.sqrt();
    [y[2], y[3], -y[0] / r3, -y[1] / r3]
}

/// Periapsis of the orbit of eccentricity `e` and semi-major axis 1 (period `2 pi`).
fn kepler_start(e: f64) -> [f64; 4] {
    [1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt()]
}

/// The error after one period in `n` fixed steps.
fn period_error(method: Method, e: f64, n: usize) -> f64 {
    let h = std::f64::consts::TAU / n as f64;
    let mut f = kepler;
    let y0 = kepler_start(e);
    let (mut y, mut fy) = (y0, kepler(&y0));
    for _ in 0..n {
        (y, fy) = fixed_step(method, &mut f, &y, &fy, h).unwrap();
    }
    (0..4).map(|i| (y[i] - y0[i]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn convergence_orders() {
    // Step counts in each method's asymptotic range, above rounding error (DOP853 reaches
    // 1e-13 after 70 steps of the circular orbit; on eccentric ones it is still
    // pre-asymptotic there).
    for (method, e, ns, range) in [
        (
            Method::Dopri5,
            0.2,
            &[141, 200, 283, 400, 800][..],
            4.9..5.2,
        ),
        (Method::Dop853, 0.0, &[20, 25, 35, 50][..], 7.8..8.3),
        (Method::Rk4, 0.2, &[400, 800, 1600, 3200][..], 3.95..4.15),
    ] {
        let errs: Vec<f64> = ns.iter().map(|&n| period_error(method, e, n)).collect();
        let orders: Vec<f64> = errs
            .windows(2)
            .zip(ns.windows(2))
            .map(|(w, n)| (w[0] / w[1]).ln() / (n[1] as f64 / n[0] as f64).ln())
            .collect();
        println!("{method}: measured orders {orders:.3?}");
        for order in &orders {
            assert!(
                range.contains(order),
                "{method}: measured orders {orders:?} from errors {errs:?}"
            );
        }
    }
}

#[test]
fn names_round_trip() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>(), Ok(m));
        assert_eq!(m.to_string(), m.name());
    }
    let err = "rk45".parse::<Method>().unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown integration method `rk45`; expected dopri5, dop853 or rk4"
    );
}

#[test]
fn dop853_tableau_is_consistent() {
    // Row sums are the nodes c (checked against c_2 = a_21 and c_12 = 1), the weights sum
    // to 1, and the error weights annihilate constants.
    let sum = |row: &[(usize, f64)]| row.iter().map(|&(_, a)| a).sum::<f64>();
    assert!((sum(tableau::A[11]) - 1.0).abs() < 1e-14);
    assert!((sum(&tableau::B) - 1.0).abs() < 1e-14);
    assert!((sum(&tableau::BHH) - 1.0).abs() < 1e-14);
    assert!(sum(&tableau::ER).abs() < 1e-14);
    // The quadrature of the weights is 8th order: sum b_j c_j^k = 1 / (k + 1).
    let c: Vec<f64> = tableau::A.iter().map(|r| sum(r)).collect();
    for k in 0..8 {
        let q: f64 = tableau::B.iter().map(|&(j, b)| b * c[j].powi(k)).sum();
        assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-13, "k = {k}: {q}");
    }
}

#[test]
fn fixed_steps_cost_what_they_say() {
    for m in Method::ALL {
        let mut n = 0u64;
        let mut f = |y: &[f64; 4]| {
            n += 1;
            kepler(y)
        };
        let y = kepler_start(0.3);
        let fy = kepler(&y);
        fixed_step(m, &mut f, &y, &fy, 0.01).unwrap();
        assert_eq!(n, m.evaluations_per_step(), "{m}");
    }
}

#[test]
fn non_finite_steps_fail() {
    let mut f = |y: &[f64; 1]| [if y[0] > 1.5 { f64::NAN } else { 1.0 }];
    for m in Method::ALL {
        assert_eq!(
            fixed_step(m, &mut f, &[1.0], &[1.0], 1.0).unwrap_err(),
            StepFailure::NonFinite,
            "{m}"
        );
    }
}
