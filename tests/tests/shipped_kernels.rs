//! The compiled kernels of every shipped metric (the generated modules of the `kernels` crate,
//! called through their `Spacetime` structs as the renderer calls them) against truth built
//! numerically from the compiled kernels themselves, at seeded points: strong field, inside the
//! horizon where the chart is regular, near the spin axis, far field; spins up to 0.998 and
//! several charges.
//!
//! - `g_ab g^bc = δ_a^c`;
//! - `metric_derivatives` against eighth-order central differences of `metric`;
//! - `christoffel` against `½ g^ad (∂_b g_dc + ∂_c g_db − ∂_d g_bc)` from `inverse_metric` and
//!   `metric_derivatives`, and from eighth-order central differences of `metric`;
//! - `riemann`, rebuilt from its independent components, against
//!   `R^a_bcd = ∂_c Γ^a_db − ∂_d Γ^a_cb + Γ^a_ce Γ^e_db − Γ^a_de Γ^e_cb` from eighth-order
//!   central differences of `christoffel`, lowered with `metric`;
//! - the vacuum metrics are Ricci-flat; Kerr (both charts) and Schwarzschild (both charts) have
//!   the analytic Kretschmann scalar, and so has Reissner-Nordström; Reissner-Nordström and
//!   Kerr-Newman have the electrovacuum Ricci tensor;
//! - `geodesic_acceleration`, `geodesic_deviation` and `hamiltonian_rhs` are the contractions
//!   they promise of `christoffel`, `riemann` and `inverse_metric` (with its derivatives by
//!   finite differences).
//!
//! Each comparison allows `eps` times a scale: the sum of the magnitudes of the terms the
//! compared value is built from, which is what rounding is relative to, plus, where finite
//! differences or a kernel's own cancellations enter, the size those errors are relative to
//! (see each check). The `eps` are set several times above the worst errors measured: run with
//! `-- --nocapture` to see the worst error of every check and metric, by family of points, and
//! with `SHIPPED_KERNELS_MEASURE=1` to run every check to the end without a bound. The test
//! `every_check_catches_a_one_in_a_million_error` holds each check to failing when one
//! component of the kernel it checks is off by a factor `1 + 1e-6`.

use kernels::Spacetime;
use metricgen_tests::{fd8, kerr_kretschmann, ks_r, riemann_full};

#[path = "shipped_kernels/cases.rs"]
mod cases;

use cases::*;

const EPS_INVERSE: f64 = 2e-14;

fn check_inverse(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let (g, gi) = (st.metric(&case.x), st.inverse_metric(&case.x));
    symmetric(t, case, "g", &g)?;
    symmetric(t, case, "g_inv", &gi)?;
    for a in 0..4 {
        for c in 0..4 {
            let got: f64 = (0..4).map(|b| g[a][b] * gi[b][c]).sum();
            let scale: f64 = (0..4).map(|b| (g[a][b] * gi[b][c]).abs()).sum();
            let want = if a == c { 1.0 } else { 0.0 };
            t.close(case, || format!("(g g⁻¹)_{a}^{c}"), got, want, scale)?;
        }
    }
    Ok(())
}

/// `∂_c g_ab` by finite differences of the compiled metric.
fn dg_fd(st: &dyn Shipped, case: &Case) -> [[[f64; 4]; 4]; 4] {
    let g = |y: &[f64; 4]| -> [f64; 16] { flat2(st.metric(y)) };
    std::array::from_fn(|c| {
        let d = fd8(g, &case.x, c, case.h_metric[c]);
        std::array::from_fn(|a| std::array::from_fn(|b| d[4 * a + b]))
    })
}

fn flat2(m: [[f64; 4]; 4]) -> [f64; 16] {
    std::array::from_fn(|i| m[i / 4][i % 4])
}

const EPS_METRIC_DERIVATIVES: f64 = 1e-10;

fn check_metric_derivatives(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let dg = st.metric_derivatives(&case.x);
    let num = dg_fd(st, case);
    let largest = largest_per_direction(&num);
    for c in 0..4 {
        symmetric(t, case, &format!("dg[{c}]"), &dg[c])?;
        for a in 0..4 {
            for b in 0..4 {
                t.close(
                    case,
                    || format!("∂_{c} g_{a}{b}"),
                    dg[c][a][b],
                    num[c][a][b],
                    largest[c],
                )?;
            }
        }
    }
    Ok(())
}

/// The largest `|∂_c g_ab|` over `a, b` for each `c`: the finite-difference error along `c`
/// (rounding `ε |g| / h`, truncation `∝ h⁸`) is relative to the metric's variation along
/// `c`, not to each component's own derivative, which may be small or zero where another's
/// is not.
fn largest_per_direction(d: &[[[f64; 4]; 4]; 4]) -> [f64; 4] {
    std::array::from_fn(|c| d[c].iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())))
}

/// `½ g^ad (∂_b g_dc + ∂_c g_db − ∂_d g_bc)` and the sum of its terms' magnitudes.
fn christoffel_formula(
    gi: &[[f64; 4]; 4],
    dg: &[[[f64; 4]; 4]; 4],
) -> ([[[f64; 4]; 4]; 4], [[[f64; 4]; 4]; 4]) {
    let mut gamma = [[[0.0; 4]; 4]; 4];
    let mut scale = [[[0.0; 4]; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    gamma[a][b][c] += 0.5 * gi[a][d] * (dg[b][d][c] + dg[c][d][b] - dg[d][b][c]);
                    scale[a][b][c] += 0.5 * (gi[a][d] * dg[b][d][c]).abs()
                        + 0.5 * (gi[a][d] * dg[c][d][b]).abs()
                        + 0.5 * (gi[a][d] * dg[d][b][c]).abs();
                }
            }
        }
    }
    (gamma, scale)
}

const EPS_CHRISTOFFEL_FORMULA: f64 = 1e-13;

fn check_christoffel_formula(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let gamma = st.christoffel(&case.x);
    let (want, scale) =
        christoffel_formula(&st.inverse_metric(&case.x), &st.metric_derivatives(&case.x));
    for a in 0..4 {
        symmetric(t, case, &format!("gamma[{a}]"), &gamma[a])?;
        for b in 0..4 {
            for c in 0..4 {
                t.close(
                    case,
                    || format!("Γ^{a}_{b}{c}"),
                    gamma[a][b][c],
                    want[a][b][c],
                    scale[a][b][c],
                )?;
            }
        }
    }
    Ok(())
}

const EPS_CHRISTOFFEL_FD: f64 = 1e-10;

fn check_christoffel_fd(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let gamma = st.christoffel(&case.x);
    let gi = st.inverse_metric(&case.x);
    let num = dg_fd(st, case);
    let (want, scale) = christoffel_formula(&gi, &num);
    // The finite-difference error of ∂_c g_ab, relative to the largest of them along c,
    // carried through the formula.
    let largest = largest_per_direction(&num);
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                let fd_err: f64 = (0..4)
                    .map(|d| 0.5 * gi[a][d].abs() * (largest[b] + largest[c] + largest[d]))
                    .sum();
                t.close(
                    case,
                    || format!("Γ^{a}_{b}{c}"),
                    gamma[a][b][c],
                    want[a][b][c],
                    scale[a][b][c] + fd_err,
                )?;
            }
        }
    }
    Ok(())
}

/// The compiled Riemann tensor, all indices down.
fn riemann_low(st: &dyn Shipped, x: &[f64; 4]) -> R4 {
    riemann_full(st.riemann_indices(), &st.riemann(x))
}

const EPS_RIEMANN_FD: f64 = 1e-10;

fn check_riemann_fd(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let got = riemann_low(st, &case.x);
    let g = st.metric(&case.x);
    let gamma = st.christoffel(&case.x);
    let flat3 = |y: &[f64; 4]| -> [f64; 64] {
        let m = st.christoffel(y);
        std::array::from_fn(|i| m[i / 16][(i / 4) % 4][i % 4])
    };
    // dgamma[c][a][b][d] = ∂_c Γ^a_bd
    let dgamma: [[[[f64; 4]; 4]; 4]; 4] = std::array::from_fn(|c| {
        let d = fd8(flat3, &case.x, c, case.h[c]);
        std::array::from_fn(|a| {
            std::array::from_fn(|b| std::array::from_fn(|e| d[16 * a + 4 * b + e]))
        })
    });
    // As for the metric, the finite-difference error of ∂_c Γ^a_bd is relative to the
    // largest of them along c.
    let largest: [f64; 4] = std::array::from_fn(|c| {
        dgamma[c]
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    });
    // R^e_bcd and the magnitudes of its terms.
    let mut up = [[[[0.0; 4]; 4]; 4]; 4];
    let mut up_scale = [[[[0.0; 4]; 4]; 4]; 4];
    for e in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let mut v = dgamma[c][e][d][b] - dgamma[d][e][c][b];
                    let mut s = dgamma[c][e][d][b].abs()
                        + dgamma[d][e][c][b].abs()
                        + largest[c]
                        + largest[d];
                    for f in 0..4 {
                        v += gamma[e][c][f] * gamma[f][d][b] - gamma[e][d][f] * gamma[f][c][b];
                        s += (gamma[e][c][f] * gamma[f][d][b]).abs()
                            + (gamma[e][d][f] * gamma[f][c][b]).abs();
                    }
                    up[e][b][c][d] = v;
                    up_scale[e][b][c][d] = s;
                }
            }
        }
    }
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let want: f64 = (0..4).map(|e| g[a][e] * up[e][b][c][d]).sum();
                    let scale: f64 = (0..4).map(|e| (g[a][e] * up_scale[e][b][c][d]).abs()).sum();
                    t.close(
                        case,
                        || format!("R_{a}{b}{c}{d}"),
                        got[a][b][c][d],
                        want,
                        scale,
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// The largest `|R^ab_cd|` (one pair raised: a map of bivectors, whose components do not
/// change when a coordinate is rescaled, unlike those of `R_abcd`). Rounding in a kernel's
/// component is relative to the terms it is computed from, which can be of this size where
/// the component itself is small.
fn riemann_size(gi: &[[f64; 4]; 4], r: &R4) -> f64 {
    let mut size = 0.0f64;
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let mut v = 0.0;
                    for e in 0..4 {
                        for f in 0..4 {
                            v += gi[a][e] * gi[b][f] * r[e][f][c][d];
                        }
                    }
                    size = size.max(v.abs());
                }
            }
        }
    }
    size
}

const EPS_VACUUM: f64 = 1e-9;

/// `R^a_b = g^ac R_cb`, `R_cb = g^de R_dceb`, is zero.
fn check_vacuum(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let gi = st.inverse_metric(&case.x);
    let r = riemann_low(st, &case.x);
    let (mixed, scale) = ricci_mixed(&gi, &r);
    let size = riemann_size(&gi, &r);
    for a in 0..4 {
        for b in 0..4 {
            t.close(
                case,
                || format!("R^{a}_{b}"),
                mixed[a][b],
                0.0,
                scale[a][b] + size,
            )?;
        }
    }
    Ok(())
}

/// `K = R_abcd R^abcd` and the magnitudes of its terms.
fn kretschmann(gi: &[[f64; 4]; 4], r: &R4) -> (f64, f64) {
    // Raise one index at a time.
    let mut up = *r;
    for slot in 0..4 {
        let prev = up;
        for i in 0..64 * 4 {
            let mut ix = [i / 64, (i / 16) % 4, (i / 4) % 4, i % 4];
            let e = ix[slot];
            let mut v = 0.0;
            for f in 0..4 {
                ix[slot] = f;
                v += gi[e][f] * prev[ix[0]][ix[1]][ix[2]][ix[3]];
            }
            ix[slot] = e;
            up[ix[0]][ix[1]][ix[2]][ix[3]] = v;
        }
    }
    let (mut k, mut s) = (0.0, 0.0);
    for i in 0..256 {
        let [a, b, c, d] = [i / 64, (i / 16) % 4, (i / 4) % 4, i % 4];
        k += r[a][b][c][d] * up[a][b][c][d];
        s += (r[a][b][c][d] * up[a][b][c][d]).abs();
    }
    (k, s)
}

const EPS_KRETSCHMANN: f64 = 1e-10;

fn check_kretschmann(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let (k, _) = kretschmann(&st.inverse_metric(&case.x), &riemann_low(st, &case.x));
    let (m, a, q) = (case.m, case.a, case.q);
    let (want, scale) = if case.metric == "reissner_nordstrom" {
        // K = (48 M² r² − 96 M Q² r + 56 Q⁴) / r⁸.
        let r = case.x[1];
        let t = [
            48.0 * m * m * r * r,
            -96.0 * m * q * q * r,
            56.0 * q.powi(4),
        ];
        (
            t.iter().sum::<f64>() / r.powi(8),
            t.iter().map(|v| v.abs()).sum::<f64>() / r.powi(8),
        )
    } else {
        // Kerr-Schild points: r from the Kerr-Schild definition and cos θ = z / r, recomputed
        // from the Cartesian point.
        let (r, c) = if matches!(case.metric, "kerr" | "schwarzschild_ks") {
            let r = ks_r(a, &case.x);
            (r, case.x[3] / r)
        } else {
            (case.x[1], case.x[2].cos())
        };
        let (a2, c2) = (a * a, c * c);
        // The numerator's terms in magnitude: r⁶ + 15 a² r⁴ c² + 15 a⁴ r² c⁴ + a⁶ c⁶.
        let abs_terms = 48.0
            * m
            * m
            * (r.powi(6)
                + 15.0 * a2 * r.powi(4) * c2
                + 15.0 * a2 * a2 * r * r * c2 * c2
                + (a2 * c2).powi(3))
            / (r * r + a2 * c2).powi(6);
        (kerr_kretschmann(m, a, r, c), abs_terms)
    };
    t.close(case, || "K".into(), k, want, scale * case.axis)
}

/// The mixed Ricci tensor `R^a_b = g^ac g^ef R_ecfb` and the magnitudes of its terms.
fn ricci_mixed(gi: &[[f64; 4]; 4], r: &R4) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let mut low = [[0.0; 4]; 4];
    let mut low_s = [[0.0; 4]; 4];
    for c in 0..4 {
        for b in 0..4 {
            for e in 0..4 {
                for f in 0..4 {
                    low[c][b] += gi[e][f] * r[e][c][f][b];
                    low_s[c][b] += (gi[e][f] * r[e][c][f][b]).abs();
                }
            }
        }
    }
    let mut mixed = [[0.0; 4]; 4];
    let mut scale = [[0.0; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                mixed[a][b] += gi[a][c] * low[c][b];
                scale[a][b] += (gi[a][c]).abs() * low_s[c][b];
            }
        }
    }
    (mixed, scale)
}

const EPS_ELECTROVACUUM: f64 = 1e-12;

/// Reissner-Nordström: `R^a_b = Q²/r⁴ diag(−1, −1, 1, 1)` (so `R = 0`).
fn check_reissner_nordstrom(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let gi = st.inverse_metric(&case.x);
    let riemann = riemann_low(st, &case.x);
    let (mixed, scale) = ricci_mixed(&gi, &riemann);
    let size = riemann_size(&gi, &riemann);
    let scale = scale.map(|row| row.map(|s| s + size));
    let (q, r) = (case.q, case.x[1]);
    let lambda = q * q / r.powi(4);
    for a in 0..4 {
        for b in 0..4 {
            let want = match (a == b, a < 2) {
                (false, _) => 0.0,
                (true, true) => -lambda,
                (true, false) => lambda,
            };
            t.close(
                case,
                || format!("R^{a}_{b}"),
                mixed[a][b],
                want,
                scale[a][b],
            )?;
        }
    }
    Ok(())
}

/// Kerr-Newman: the Maxwell field of a charged Kerr black hole is non-null with the principal
/// null directions of Kerr as its own, so `R^a_b` has the eigenvalue `−λ` on the plane of the
/// two principal null directions and `+λ` on its orthogonal complement, `λ = Q²/Σ²`,
/// `Σ = r² + a² cos² θ`: `R^a_a = 0`, `R^a_c R^c_b = λ² δ^a_b` (hence
/// `R_ab R^ab = 4 Q⁴/Σ⁴`), and the Kerr-Schild null vector `l^a = η^ab l_b` has
/// `R^a_b l^b = −λ l^a`.
fn check_kerr_newman(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let gi = st.inverse_metric(&case.x);
    let riemann = riemann_low(st, &case.x);
    let (mixed, scale) = ricci_mixed(&gi, &riemann);
    let size = riemann_size(&gi, &riemann);
    let scale = scale.map(|row| row.map(|s| s + size));
    let (a, q) = (case.a, case.q);
    let [_, x, y, z] = case.x;
    let r = ks_r(a, &case.x);
    let sigma = r * r + a * a * z * z / (r * r);
    let lambda = q * q / (sigma * sigma);
    let trace: f64 = (0..4).map(|i| mixed[i][i]).sum();
    let trace_s: f64 = (0..4).map(|i| scale[i][i]).sum();
    t.close(case, || "R^a_a".into(), trace, 0.0, trace_s)?;
    for i in 0..4 {
        for k in 0..4 {
            let sq: f64 = (0..4).map(|c| mixed[i][c] * mixed[c][k]).sum();
            let s: f64 = (0..4)
                .map(|c| scale[i][c] * mixed[c][k].abs() + mixed[i][c].abs() * scale[c][k])
                .sum();
            let want = if i == k { lambda * lambda } else { 0.0 };
            t.close(case, || format!("R^{i}_c R^c_{k}"), sq, want, s)?;
        }
    }
    let l_up = [
        -1.0,
        (r * x + a * y) / (r * r + a * a),
        (r * y - a * x) / (r * r + a * a),
        z / r,
    ];
    for i in 0..4 {
        let got: f64 = (0..4).map(|b| mixed[i][b] * l_up[b]).sum();
        let s: f64 = (0..4).map(|b| (scale[i][b] * l_up[b]).abs()).sum();
        t.close(case, || format!("R^{i}_b l^b"), got, -lambda * l_up[i], s)?;
    }
    Ok(())
}

const EPS_GEODESIC: f64 = 2e-12;

fn check_geodesic_acceleration(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let got = st.geodesic_acceleration(&case.x, &case.k);
    let gamma = st.christoffel(&case.x);
    let k = case.k;
    for a in 0..4 {
        let (mut want, mut scale) = (0.0, 0.0);
        for b in 0..4 {
            for c in 0..4 {
                want -= gamma[a][b][c] * k[b] * k[c];
                scale += (gamma[a][b][c] * k[b] * k[c]).abs();
            }
        }
        t.close(case, || format!("d²x^{a}/dλ²"), got[a], want, scale)?;
    }
    Ok(())
}

const EPS_DEVIATION: f64 = 2e-12;

fn check_geodesic_deviation(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let got = st.geodesic_deviation(&case.x, &case.k, &case.j);
    let r = riemann_low(st, &case.x);
    let gi = st.inverse_metric(&case.x);
    let (k, j) = (case.k, case.j);
    for a in 0..4 {
        let (mut want, mut scale) = (0.0, 0.0);
        for e in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let term = gi[a][e] * r[e][b][c][d] * k[b] * j[c] * k[d];
                        want -= term;
                        scale += term.abs();
                    }
                }
            }
        }
        t.close(case, || format!("D²J^{a}/dλ²"), got[a], want, scale)?;
    }
    Ok(())
}

const EPS_HAMILTONIAN_DX: f64 = 1e-14;

fn check_hamiltonian_dx(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let (dx, _) = st.hamiltonian_rhs(&case.x, &case.p);
    let gi = st.inverse_metric(&case.x);
    let p = case.p;
    for a in 0..4 {
        let want: f64 = (0..4).map(|b| gi[a][b] * p[b]).sum();
        let scale: f64 = (0..4).map(|b| (gi[a][b] * p[b]).abs()).sum();
        t.close(case, || format!("dx^{a}/dλ"), dx[a], want, scale)?;
    }
    Ok(())
}

const EPS_HAMILTONIAN_DP: f64 = 1e-9;

/// `dp_a/dλ = −½ ∂_a g^bc p_b p_c`, with `∂_a g^bc` by finite differences of the compiled
/// inverse metric.
fn check_hamiltonian_dp(st: &dyn Shipped, case: &Case, t: &mut Tally) -> Result<(), String> {
    let (_, dp) = st.hamiltonian_rhs(&case.x, &case.p);
    let p = case.p;
    let ginv = |y: &[f64; 4]| -> [f64; 16] { flat2(st.inverse_metric(y)) };
    for a in 0..4 {
        let d = fd8(ginv, &case.x, a, case.h[a]);
        // The finite-difference error is relative to the largest |∂_a g^bc|.
        let largest = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut want, mut scale) = (0.0, 0.0);
        for b in 0..4 {
            for c in 0..4 {
                want -= 0.5 * d[4 * b + c] * p[b] * p[c];
                scale += 0.5 * (d[4 * b + c].abs() + largest) * (p[b] * p[c]).abs();
            }
        }
        t.close(case, || format!("dp_{a}/dλ"), dp[a], want, scale)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The tests.

#[test]
fn every_shipped_metric_is_checked() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../kernels/metrics");
    let mut shipped: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "metric"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    shipped.sort();
    // The boosted and tilted holes take a unit axis, a velocity below c and an orthonormal
    // orbit plane, which the seeded (M, a, Q) cases here do not give: their compiled kernels
    // are checked against the CAS in `kernels.rs` and as sums in `superposition.rs`, their
    // formulas against Kerr boosted and rotated numerically in `cas/tests/boosted.rs`.
    // The two-hole sums are not vacuum; they are checked against the sum of their terms in
    // `superposition.rs` and against Hamilton's equations in `cas/tests/superposition_ricci.rs`.
    let boosted = [
        "kerr_moving",
        "kerr_orbit",
        "kerr_pair",
        "kerr_tilted",
        "schwarzschild_moving",
        "schwarzschild_orbit",
        "schwarzschild_pair",
    ];
    let mut listed: Vec<&str> = METRICS.iter().chain(&boosted).copied().collect();
    listed.sort();
    assert_eq!(
        shipped, listed,
        "add new metrics to METRICS (and to VACUUM or their own Ricci check)"
    );
}

#[test]
fn metric_times_inverse_metric_is_the_identity() {
    run("g g⁻¹ = I", EPS_INVERSE, &METRICS, check_inverse);
}

#[test]
fn metric_derivatives_match_finite_differences_of_the_metric() {
    run(
        "metric_derivatives vs finite differences",
        EPS_METRIC_DERIVATIVES,
        &METRICS,
        check_metric_derivatives,
    );
}

#[test]
fn christoffel_matches_its_formula_in_the_metric_derivatives() {
    run(
        "christoffel vs its formula",
        EPS_CHRISTOFFEL_FORMULA,
        &METRICS,
        check_christoffel_formula,
    );
}

#[test]
fn christoffel_matches_finite_differences_of_the_metric() {
    run(
        "christoffel vs finite differences",
        EPS_CHRISTOFFEL_FD,
        &METRICS,
        check_christoffel_fd,
    );
}

#[test]
fn riemann_matches_finite_differences_of_christoffel() {
    run(
        "riemann vs finite differences",
        EPS_RIEMANN_FD,
        &METRICS,
        check_riemann_fd,
    );
}

#[test]
fn vacuum_metrics_are_ricci_flat() {
    run("vacuum Ricci", EPS_VACUUM, &VACUUM, check_vacuum);
}

#[test]
fn kretschmann_scalars_are_analytic() {
    run(
        "Kretschmann",
        EPS_KRETSCHMANN,
        &[
            "kerr",
            "kerr_bl",
            "schwarzschild",
            "schwarzschild_ks",
            "reissner_nordstrom",
        ],
        check_kretschmann,
    );
}

#[test]
fn reissner_nordstrom_ricci_is_electrovacuum() {
    run(
        "Reissner-Nordström Ricci",
        EPS_ELECTROVACUUM,
        &["reissner_nordstrom"],
        check_reissner_nordstrom,
    );
}

#[test]
fn kerr_newman_ricci_is_electrovacuum() {
    run(
        "Kerr-Newman Ricci",
        EPS_ELECTROVACUUM,
        &["kerr_newman"],
        check_kerr_newman,
    );
}

#[test]
fn geodesic_acceleration_contracts_christoffel() {
    run(
        "geodesic_acceleration",
        EPS_GEODESIC,
        &METRICS,
        check_geodesic_acceleration,
    );
}

#[test]
fn geodesic_deviation_contracts_riemann() {
    run(
        "geodesic_deviation",
        EPS_DEVIATION,
        &METRICS,
        check_geodesic_deviation,
    );
}

#[test]
fn hamiltonian_rhs_contracts_the_inverse_metric_and_its_derivatives() {
    run(
        "hamiltonian_rhs dx",
        EPS_HAMILTONIAN_DX,
        &METRICS,
        check_hamiltonian_dx,
    );
    run(
        "hamiltonian_rhs dp",
        EPS_HAMILTONIAN_DP,
        &METRICS,
        check_hamiltonian_dp,
    );
}

// ---------------------------------------------------------------------------------------
// The checks can fail: each rejects its kernel with one component off by a factor 1 + 1e-6.

/// Which kernel output a [`Perturbed`] spacetime changes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Output {
    Metric,
    InverseMetric,
    MetricDerivatives,
    Christoffel,
    Riemann,
    GeodesicAcceleration,
    GeodesicDeviation,
    HamiltonianDx,
    HamiltonianDp,
}

/// A shipped spacetime with one output component (and its mirror image, for the symmetric
/// ones) multiplied by `factor`.
struct Perturbed<'a> {
    inner: &'a dyn Shipped,
    output: Output,
    /// `[a, b, _]` for `g_ab`, `g^ab`; `[c, a, b]` for `∂_c g_ab`; `[a, b, c]` for `Γ^a_bc`;
    /// `[i, _, _]` for the i-th independent Riemann component or a vector's component.
    ix: [usize; 3],
    factor: f64,
}

impl Perturbed<'_> {
    fn matrix(&self, which: Output, mut m: [[f64; 4]; 4], [a, b, _]: [usize; 3]) -> [[f64; 4]; 4] {
        if self.output == which {
            m[a][b] *= self.factor;
            if a != b {
                m[b][a] *= self.factor;
            }
        }
        m
    }
    fn vector(&self, which: Output, mut v: [f64; 4]) -> [f64; 4] {
        if self.output == which {
            v[self.ix[0]] *= self.factor;
        }
        v
    }
}

impl Spacetime for Perturbed<'_> {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.matrix(Output::Metric, self.inner.metric(x), self.ix)
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.matrix(Output::InverseMetric, self.inner.inverse_metric(x), self.ix)
    }
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let mut d = self.inner.metric_derivatives(x);
        if self.output == Output::MetricDerivatives {
            let [c, a, b] = self.ix;
            d[c] = self.matrix(Output::MetricDerivatives, d[c], [a, b, 0]);
        }
        d
    }
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let mut g = self.inner.christoffel(x);
        if self.output == Output::Christoffel {
            let [a, b, c] = self.ix;
            g[a] = self.matrix(Output::Christoffel, g[a], [b, c, 0]);
        }
        g
    }
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        self.vector(
            Output::GeodesicAcceleration,
            self.inner.geodesic_acceleration(x, k),
        )
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let (dx, dp) = self.inner.hamiltonian_rhs(x, p);
        (
            self.vector(Output::HamiltonianDx, dx),
            self.vector(Output::HamiltonianDp, dp),
        )
    }
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        self.vector(
            Output::GeodesicDeviation,
            self.inner.geodesic_deviation(x, k, j),
        )
    }
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.inner.is_captured(x)
    }
}

impl Shipped for Perturbed<'_> {
    fn riemann(&self, x: &[f64; 4]) -> Vec<f64> {
        let mut r = self.inner.riemann(x);
        if self.output == Output::Riemann {
            r[self.ix[0]] *= self.factor;
        }
        r
    }
    fn riemann_indices(&self) -> &'static [[usize; 4]] {
        self.inner.riemann_indices()
    }
}

#[test]
fn every_check_catches_a_one_in_a_million_error() {
    use Output::*;
    let bump = 1.0 + 1e-6;
    // (check, its eps, metric, output perturbed, component)
    #[rustfmt::skip]
    let cases: [(&str, f64, Check, &str, Output, [usize; 3]); 22] = [
        ("g g⁻¹ = I", EPS_INVERSE, check_inverse, "kerr", InverseMetric, [1, 2, 0]),
        ("g g⁻¹ = I", EPS_INVERSE, check_inverse, "schwarzschild", Metric, [3, 3, 0]),
        ("metric_derivatives", EPS_METRIC_DERIVATIVES, check_metric_derivatives, "kerr", MetricDerivatives, [1, 0, 2]),
        ("metric_derivatives", EPS_METRIC_DERIVATIVES, check_metric_derivatives, "kerr_bl", MetricDerivatives, [2, 0, 3]),
        ("christoffel formula", EPS_CHRISTOFFEL_FORMULA, check_christoffel_formula, "kerr", Christoffel, [2, 0, 1]),
        ("christoffel fd", EPS_CHRISTOFFEL_FD, check_christoffel_fd, "kerr", Christoffel, [2, 0, 1]),
        ("christoffel fd", EPS_CHRISTOFFEL_FD, check_christoffel_fd, "kerr_bl", Christoffel, [3, 1, 3]),
        ("christoffel fd", EPS_CHRISTOFFEL_FD, check_christoffel_fd, "kerr_newman", Christoffel, [0, 3, 3]),
        ("riemann fd", EPS_RIEMANN_FD, check_riemann_fd, "kerr", Riemann, [5, 0, 0]),
        ("riemann fd", EPS_RIEMANN_FD, check_riemann_fd, "kerr_bl", Riemann, [3, 0, 0]),
        ("riemann fd", EPS_RIEMANN_FD, check_riemann_fd, "reissner_nordstrom", Riemann, [4, 0, 0]),
        ("vacuum", EPS_VACUUM, check_vacuum, "kerr", Riemann, [13, 0, 0]),
        ("vacuum", EPS_VACUUM, check_vacuum, "kerr_bl", Riemann, [6, 0, 0]),
        ("vacuum", EPS_VACUUM, check_vacuum, "schwarzschild_ks", Riemann, [2, 0, 0]),
        ("Kretschmann", EPS_KRETSCHMANN, check_kretschmann, "kerr", Riemann, [0, 0, 0]),
        ("Kretschmann", EPS_KRETSCHMANN, check_kretschmann, "kerr_bl", Riemann, [8, 0, 0]),
        ("Reissner-Nordström", EPS_ELECTROVACUUM, check_reissner_nordstrom, "reissner_nordstrom", Riemann, [1, 0, 0]),
        ("Kerr-Newman", EPS_ELECTROVACUUM, check_kerr_newman, "kerr_newman", Riemann, [9, 0, 0]),
        ("geodesic_acceleration", EPS_GEODESIC, check_geodesic_acceleration, "kerr", GeodesicAcceleration, [2, 0, 0]),
        ("geodesic_deviation", EPS_DEVIATION, check_geodesic_deviation, "kerr_bl", GeodesicDeviation, [1, 0, 0]),
        ("hamiltonian_rhs dx", EPS_HAMILTONIAN_DX, check_hamiltonian_dx, "kerr", HamiltonianDx, [3, 0, 0]),
        ("hamiltonian_rhs dp", EPS_HAMILTONIAN_DP, check_hamiltonian_dp, "kerr_bl", HamiltonianDp, [1, 0, 0]),
    ];
    for (check, eps, f, metric, output, ix) in cases {
        let mut failures = 0;
        let points = cases_of(metric);
        for case in &points {
            let bad = Perturbed {
                inner: &*case.st,
                output,
                ix,
                factor: bump,
            };
            let mut t = Tally::new("perturbed", eps);
            if f(&bad, case, &mut t).is_err() {
                failures += 1;
            }
            // The unperturbed kernels pass at the same point.
            f(&*case.st, case, &mut Tally::new(check, eps)).unwrap_or_else(|e| panic!("{e}"));
        }
        eprintln!("{check} on {metric} with {output:?} {ix:?} × (1 + 1e-6): fails at {failures} of {} points", points.len());
        // Not by accident at one point: at a good share of them (the others are where the
        // component is zero, as Kerr's off-diagonal ones at a = 0, or small).
        assert!(
            3 * failures >= points.len(),
            "{check} on {metric} passes at {} of {} points with {output:?} {ix:?} off by 1e-6",
            points.len() - failures,
            points.len()
        );
    }
}
