//! Superposed Kerr-Schild terms (`kernels::superposition`): one term is that kernel; terms of
//! holes at the same place with the same `a` add to one hole of the summed mass; and for holes
//! apart, every output agrees with numeric truth built independently of the rank-`N` update
//! (the metric inverted by LU decomposition, its derivatives and the Hamiltonian's by
//! sixth-order central differences).
use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::shifted::Shifted;
use kernels::superposition::Superposition;
use kernels::{KerrSchildTerm, Spacetime};
use metricgen_tests::{max_abs, Rng};

fn kerr(m: f64, a: f64) -> Kerr {
    Kerr {
        params: KerrParams { M: m, a },
    }
}

fn schwarzschild(m: f64) -> SchwarzschildKs {
    SchwarzschildKs {
        params: SchwarzschildKsParams { M: m },
    }
}

fn boxed<'a>(t: impl KerrSchildTerm + 'a) -> Box<dyn KerrSchildTerm + 'a> {
    Box::new(t)
}

fn close(label: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = max_abs(want.iter().copied()).max(1e-300);
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= tol * scale,
            "{label}[{i}]: {a} vs {b} (scale {scale:e})"
        );
    }
}

fn flat2(m: &[[f64; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

fn flat3(m: &[[[f64; 4]; 4]; 4]) -> Vec<f64> {
    m.iter().flatten().flatten().copied().collect()
}

/// Points in a shell around the origin, off the axis, and a momentum for each.
fn points(seed: u64, n: usize, rmin: f64, rmax: f64) -> Vec<([f64; 4], [f64; 4])> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let r = rng.range(rmin, rmax);
            let ct = rng.range(-0.9, 0.9);
            let ph = rng.range(0.0, std::f64::consts::TAU);
            let st = (1.0 - ct * ct).sqrt();
            let x = [
                rng.range(-10.0, 10.0),
                r * st * ph.cos(),
                r * st * ph.sin(),
                r * ct,
            ];
            let p = [
                -1.0,
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ];
            (x, p)
        })
        .collect()
}

#[test]
fn one_term_is_its_kernel() {
    for (m, a) in [(1.0, 0.0), (1.0, 0.9), (2.5, 2.4)] {
        let k = kerr(m, a);
        let sup = Superposition::new(vec![boxed(&k)]);
        for (x, p) in points(7, 50, 1.2 * m + 0.5, 40.0 * m) {
            let tol = 2e-14;
            close(
                "metric",
                &flat2(&sup.metric(&x)),
                &flat2(&k.metric(&x)),
                tol,
            );
            close(
                "inverse",
                &flat2(&sup.inverse_metric(&x)),
                &flat2(&k.inverse_metric(&x)),
                tol,
            );
            close(
                "dg",
                &flat3(&sup.metric_derivatives(&x)),
                &flat3(&k.metric_derivatives(&x)),
                tol,
            );
            close(
                "christoffel",
                &flat3(&sup.christoffel(&x)),
                &flat3(&k.christoffel(&x)),
                1e-13,
            );
            let (dx, dp) = sup.hamiltonian_rhs(&x, &p);
            let (dx0, dp0) = k.hamiltonian_rhs(&x, &p);
            close("dx", &dx, &dx0, tol);
            close("dp", &dp, &dp0, 1e-13);
            assert_eq!(sup.is_captured(&x), k.is_captured(&x));
        }
    }
}

#[test]
fn holes_at_one_place_with_one_spin_parameter_add() {
    // H = M r^3 / (r^4 + a^2 z^2) is linear in M and l does not depend on M: two holes of
    // masses 0.4 and 0.6 with the same a are one hole of mass 1.
    for a in [0.0, 0.3] {
        let (k1, k2, k) = (kerr(0.4, a), kerr(0.6, a), kerr(1.0, a));
        let sup = Superposition::new(vec![boxed(&k1), boxed(&k2)]);
        for (x, p) in points(11, 50, 2.5, 50.0) {
            close(
                "metric",
                &flat2(&sup.metric(&x)),
                &flat2(&k.metric(&x)),
                1e-14,
            );
            let (dx, dp) = sup.hamiltonian_rhs(&x, &p);
            let (dx0, dp0) = k.hamiltonian_rhs(&x, &p);
            close("dx", &dx, &dx0, 1e-13);
            close("dp", &dp, &dp0, 1e-12);
        }
    }
    let (s1, s2) = (schwarzschild(0.4), schwarzschild(0.6));
    let sup = Superposition::new(vec![boxed(&s1), boxed(&s2)]);
    let one = schwarzschild(1.0);
    for (x, p) in points(12, 20, 2.5, 50.0) {
        let (dx, dp) = sup.hamiltonian_rhs(&x, &p);
        let (dx0, dp0) = one.hamiltonian_rhs(&x, &p);
        close("dx", &dx, &dx0, 1e-13);
        close("dp", &dp, &dp0, 1e-12);
    }
}

/// `m^-1` by LU decomposition with partial pivoting (independent of the rank-`N` update).
fn lu_inverse(m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut a = *m;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..4 {
        let piv = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, piv);
        inv.swap(c, piv);
        let d = a[c][c];
        for k in 0..4 {
            a[c][k] /= d;
            inv[c][k] /= d;
        }
        for r in 0..4 {
            if r != c {
                let f = a[r][c];
                for k in 0..4 {
                    a[r][k] -= f * a[c][k];
                    inv[r][k] -= f * inv[c][k];
                }
            }
        }
    }
    inv
}

/// Sixth-order central difference of `f` along coordinate `c` at `x`.
fn d6(f: &dyn Fn(&[f64; 4]) -> Vec<f64>, x: &[f64; 4], c: usize, h: f64) -> Vec<f64> {
    let at = |s: f64| {
        let mut y = *x;
        y[c] += s * h;
        f(&y)
    };
    let (p1, m1, p2, m2, p3, m3) = (at(1.0), at(-1.0), at(2.0), at(-2.0), at(3.0), at(-3.0));
    (0..p1.len())
        .map(|i| (45.0 * (p1[i] - m1[i]) - 9.0 * (p2[i] - m2[i]) + (p3[i] - m3[i])) / (60.0 * h))
        .collect()
}

#[test]
fn two_holes_apart_agree_with_numeric_truth() {
    let (k1, k2) = (kerr(3.0, 2.7), kerr(1.5, -0.6));
    let sup = Superposition::new(vec![
        boxed(Shifted {
            inner: &k1,
            offset: [0.0, 0.0, 9.0],
        }),
        boxed(Shifted {
            inner: &k2,
            offset: [4.0, -3.0, -7.0],
        }),
    ]);
    let mut checked = 0;
    for (x, p) in points(13, 200, 0.0, 30.0) {
        // Outside both horizons by a margin, where differences are accurate.
        let d1 = ((x[1]).powi(2) + x[2].powi(2) + (x[3] - 9.0).powi(2)).sqrt();
        let d2 = ((x[1] - 4.0).powi(2) + (x[2] + 3.0).powi(2) + (x[3] + 7.0).powi(2)).sqrt();
        if d1 < 9.0 || d2 < 4.5 {
            continue;
        }
        checked += 1;
        let g = sup.metric(&x);
        let inv = lu_inverse(&g);
        close(
            "inverse",
            &flat2(&sup.inverse_metric(&x)),
            &flat2(&inv),
            1e-13,
        );
        let dg = sup.metric_derivatives(&x);
        for c in 0..4 {
            let fd = d6(&|y| flat2(&sup.metric(y)), &x, c, 1e-2);
            close(&format!("dg[{c}]"), &flat2(&dg[c]), &fd, 1e-9);
        }
        let (dx, dp) = sup.hamiltonian_rhs(&x, &p);
        let raised: Vec<f64> = (0..4)
            .map(|a| (0..4).map(|b| inv[a][b] * p[b]).sum())
            .collect();
        close("dx", &dx, &raised, 1e-13);
        let ham = |y: &[f64; 4]| {
            let gi = lu_inverse(&sup.metric(y));
            let mut h = 0.0;
            for a in 0..4 {
                for b in 0..4 {
                    h += 0.5 * gi[a][b] * p[a] * p[b];
                }
            }
            vec![h]
        };
        for c in 0..4 {
            // The difference's own error, from halving its step, sets the bound (the
            // superposed metric is nearly degenerate in places, where H varies fast).
            let (coarse, fine) = (-d6(&ham, &x, c, 2e-2)[0], -d6(&ham, &x, c, 1e-2)[0]);
            let bound = 1e-10 * dp.iter().map(|v| v.abs()).fold(0.0, f64::max)
                + 4.0 * (coarse - fine).abs();
            assert!(
                (dp[c] - fine).abs() <= bound,
                "dp[{c}] at {x:?}: {} vs {fine} (bound {bound:e})",
                dp[c]
            );
        }
    }
    assert!(checked >= 50, "only {checked} points checked");
}

/// The fused two-hole kernels (`kerr_pair`, `schwarzschild_pair`: one metric file each, the
/// CAS's rank-two inverse and right-hand side) are the superposition of the two holes' own
/// kernels, which the test above checks against numeric truth.
#[test]
fn pair_kernels_are_the_sum_of_their_two_terms() {
    use kernels::kerr_pair::{KerrPair, KerrPairParams};
    use kernels::schwarzschild_pair::{SchwarzschildPair, SchwarzschildPairParams};
    let (p1, p2) = ([0.0, 0.0, 9.0], [4.0, -3.0, -7.0]);
    let shifted = |k, offset| boxed(Shifted { inner: k, offset });
    let kerr_sum = Superposition::new(vec![
        shifted(kerr(3.0, 2.7), p1),
        shifted(kerr(1.5, -0.6), p2),
    ]);
    let kerr_pair = KerrPair {
        params: KerrPairParams {
            M1: 3.0,
            a1: 2.7,
            px1: p1[0],
            py1: p1[1],
            pz1: p1[2],
            M2: 1.5,
            a2: -0.6,
            px2: p2[0],
            py2: p2[1],
            pz2: p2[2],
        },
    };
    let schwarzschild_sum = Superposition::new(vec![
        boxed(Shifted {
            inner: schwarzschild(3.0),
            offset: p1,
        }),
        boxed(Shifted {
            inner: schwarzschild(1.5),
            offset: p2,
        }),
    ]);
    let schwarzschild_pair = SchwarzschildPair {
        params: SchwarzschildPairParams {
            M1: 3.0,
            px1: p1[0],
            py1: p1[1],
            pz1: p1[2],
            M2: 1.5,
            px2: p2[0],
            py2: p2[1],
            pz2: p2[2],
        },
    };
    let pairs: [(&dyn Spacetime, &Superposition); 2] = [
        (&kerr_pair, &kerr_sum),
        (&schwarzschild_pair, &schwarzschild_sum),
    ];
    let (mut inside, mut outside) = (0, 0);
    // Points all around, and points within 1.2 M of each hole's centre (inside or near its
    // horizon, where the capture rules must agree too).
    let mut pts = points(29, 200, 0.0, 30.0);
    for (i, (centre, m)) in [(p1, 3.0), (p2, 1.5)].into_iter().enumerate() {
        for (x, p) in points(31 + i as u64, 40, 0.1, 1.2 * m) {
            pts.push((
                [x[0], x[1] + centre[0], x[2] + centre[1], x[3] + centre[2]],
                p,
            ));
        }
    }
    for (pair, sum) in pairs {
        for &(x, p) in &pts {
            if sum.is_captured(&x) {
                inside += 1;
            } else {
                outside += 1;
            }
            assert_eq!(pair.is_captured(&x), sum.is_captured(&x), "{x:?}");
            close(
                "metric",
                &flat2(&pair.metric(&x)),
                &flat2(&sum.metric(&x)),
                1e-13,
            );
            close(
                "inverse",
                &flat2(&pair.inverse_metric(&x)),
                &flat2(&sum.inverse_metric(&x)),
                1e-11,
            );
            close(
                "christoffel",
                &flat3(&pair.christoffel(&x)),
                &flat3(&sum.christoffel(&x)),
                1e-10,
            );
            let (dx, dp) = pair.hamiltonian_rhs(&x, &p);
            let (sx, sp) = sum.hamiltonian_rhs(&x, &p);
            let both = |a: [f64; 4], b: [f64; 4]| -> Vec<f64> { a.into_iter().chain(b).collect() };
            close("hamiltonian_rhs", &both(dx, dp), &both(sx, sp), 1e-11);
        }
    }
    assert!(
        inside >= 60 && outside >= 300,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn four_lanes_give_the_scalar_bits() {
    let (k1, k2) = (kerr(1.0, 0.7), schwarzschild(0.5));
    let one = Superposition::new(vec![boxed(k1)]);
    let two = Superposition::new(vec![
        boxed(k1),
        boxed(Shifted {
            inner: k2,
            offset: [6.0, 1.0, -2.0],
        }),
    ]);
    let three = Superposition::new(vec![
        boxed(k1),
        boxed(Shifted {
            inner: k2,
            offset: [6.0, 1.0, -2.0],
        }),
        boxed(Shifted {
            inner: k1,
            offset: [-9.0, 3.0, 2.0],
        }),
    ]);
    let pts = points(21, 40, 3.0, 30.0);
    for sup in [&one, &two, &three] {
        for c in pts.chunks_exact(4) {
            let x: [[f64; 4]; 4] = std::array::from_fn(|l| c[l].0);
            let p: [[f64; 4]; 4] = std::array::from_fn(|l| c[l].1);
            let four = sup.hamiltonian_rhs_x4(&x, &p);
            for l in 0..4 {
                let (dx, dp) = sup.hamiltonian_rhs(&x[l], &p[l]);
                assert_eq!(four[l].0.map(f64::to_bits), dx.map(f64::to_bits));
                assert_eq!(four[l].1.map(f64::to_bits), dp.map(f64::to_bits));
            }
        }
    }
}
