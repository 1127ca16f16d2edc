//! The superposed Kerr-Schild binaries of `examples/binary/` are not vacuum, and the CAS says
//! so correctly: one hole alone has Ricci = 0; two have a Ricci tensor that shrinks against
//! the Kretschmann scalar as they move apart; and the CAS's Ricci tensor and Kretschmann scalar
//! agree with those built by 6th-order finite differences of its Christoffel symbols, whose
//! metric is checked against the superposition written out here.
//! The table of `docs/superposition.md` is `cargo run --release -p cas --example
//! superposition_ricci`.
mod superposition;

use cas::derive::InverseMethod;
use superposition::{
    markdown, points, rows, rows_kerr, Curvature, Kern, M4, MASS, SEPARATIONS, SPIN,
};

/// `η_ab`, signature `-+++`.
const ETA: [f64; 4] = [-1.0, 1.0, 1.0, 1.0];

/// The largest `|v|`.
fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn one_hole_alone_is_vacuum() {
    // Either mass zero leaves one Schwarzschild (or Kerr) hole, at s/2 or at -s/2.
    let bin = Kern::load("binary");
    let kerr = Kern::load("binary_kerr");
    for &s in &SEPARATIONS {
        for (m1, m2) in [(MASS, 0.0), (0.0, MASS)] {
            let cases = [
                (
                    "binary",
                    bin.params(&[("M1", m1), ("M2", m2), ("s", s)]),
                    &bin,
                ),
                (
                    "binary_kerr",
                    kerr.params(&[
                        ("M1", m1),
                        ("a1", SPIN),
                        ("M2", m2),
                        ("a2", -SPIN),
                        ("s", s),
                    ]),
                    &kerr,
                ),
            ];
            for (name, p, k) in &cases {
                for point in points(s) {
                    // The same distances from hole 2 when it is the one there.
                    let mut x = point.x(s);
                    if m1 == 0.0 {
                        x[1] = -x[1];
                    }
                    let c = k.curvature(x, p);
                    let sk = c.kretschmann.sqrt();
                    assert!(
                        sk > 1e-5 && sk.is_finite(),
                        "{name} s={s} {point:?}: sqrt K = {sk}"
                    );
                    let worst = c.ricci_max().max(c.ricci_frame).max(c.scalar.abs());
                    assert!(
                        worst <= 1e-13 * sk,
                        "{name} M1={m1} M2={m2} s={s} {point:?}: |Ric| {worst:e} vs sqrt K {sk:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn two_holes_are_not_vacuum_and_less_so_apart() {
    let bin = Kern::load("binary");
    let mut midpoint = Vec::new();
    for &s in &SEPARATIONS {
        let p = bin.params(&[("M1", MASS), ("M2", MASS), ("s", s)]);
        for point in points(s) {
            let c = bin.curvature(point.x(s), &p);
            // Everywhere on the line the Ricci tensor is at least half a percent of the
            // curvature (at d = 50: 0.6% just outside a hole, 3% at the midpoint).
            assert!(
                c.frame_ratio() > 5e-3,
                "s={s} {point:?}: |Ric|_n / sqrt K = {:e}",
                c.frame_ratio()
            );
        }
        let c = bin.curvature(superposition::midpoint(), &p);
        eprintln!(
            "s = {s}: midpoint R = {:e}, sqrt|Ric^2| / sqrt K = {:e}, |Ric|_n / sqrt K = {:e}",
            c.scalar,
            c.ratio(),
            c.frame_ratio()
        );
        assert!(
            c.scalar.abs() > 1e-3 * c.kretschmann.sqrt(),
            "s={s}: R = {}",
            c.scalar
        );
        midpoint.push(c);
    }
    for w in midpoint.windows(2) {
        assert!(w[1].ratio() < 0.8 * w[0].ratio(), "{w:?}");
        assert!(w[1].frame_ratio() < 0.8 * w[0].frame_ratio(), "{w:?}");
    }
    // Outside the pair on its axis the two holes' covectors coincide, (1, 1, 0, 0): the Ricci
    // tensor there is null dust, R_ab = mu l_a l_b, which R and R_ab R^ab do not see.
    let s = 10.0;
    let p = bin.params(&[("M1", MASS), ("M2", MASS), ("s", s)]);
    let x = [0.0, s / 2.0 + 1.5, 0.0, 0.0];
    let c = bin.curvature(x, &p);
    let mu = c.ricci[0][0];
    assert!(mu > 1e-2, "{c:?}");
    let l = [1.0, 1.0, 0.0, 0.0];
    for a in 0..4 {
        for b in 0..4 {
            assert!((c.ricci[a][b] - mu * l[a] * l[b]).abs() < 1e-14, "{c:?}");
        }
    }
    assert!(c.scalar.abs() < 1e-14 && c.ricci_sq.abs() < 1e-14, "{c:?}");
}

#[test]
fn spinning_binary_without_spin_is_the_schwarzschild_binary() {
    let bin = Kern::load("binary");
    let kerr = Kern::load("binary_kerr");
    let s = 10.0;
    let p = bin.params(&[("M1", MASS), ("M2", MASS), ("s", s)]);
    let q = kerr.params(&[
        ("M1", MASS),
        ("a1", 0.0),
        ("M2", MASS),
        ("a2", 0.0),
        ("s", s),
    ]);
    for x in [
        [0.0, 3.5, 0.0, 0.0],
        [0.0, 1.3, 0.7, -0.4],
        [0.7, -2.0, 1.1, 0.6],
    ] {
        let (a, b) = (bin.curvature(x, &p), kerr.curvature(x, &q));
        let scale = a.ricci_max();
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    (a.ricci[i][j] - b.ricci[i][j]).abs() <= 1e-12 * scale,
                    "{x:?}: {a:?} {b:?}"
                );
            }
        }
        assert!((a.kretschmann - b.kretschmann).abs() <= 1e-12 * a.kretschmann);
    }
    // With spin the pair is still not vacuum at the midpoint.
    let q = kerr.params(&[
        ("M1", MASS),
        ("a1", SPIN),
        ("M2", MASS),
        ("a2", SPIN),
        ("s", s),
    ]);
    let c = kerr.curvature(superposition::midpoint(), &q);
    assert!(c.frame_ratio() > 0.1, "{c:?}");
}

// ---------------------------------------------------------------------------------------
// The cross-check: the superposition written out, and the curvature by finite differences.

/// `η + 2 H1 l1 l1 + 2 H2 l2 l2` for holes of masses `m1`, `m2` at `(±s/2, 0, 0)`, written
/// out here independently of the metric file.
fn superposed(x: [f64; 4], m1: f64, m2: f64, s: f64) -> M4 {
    let mut g = [[0.0; 4]; 4];
    for a in 0..4 {
        g[a][a] = ETA[a];
    }
    for (m, cx) in [(m1, s / 2.0), (m2, -s / 2.0)] {
        let d = [x[1] - cx, x[2], x[3]];
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let l = [1.0, d[0] / r, d[1] / r, d[2] / r];
        for a in 0..4 {
            for b in 0..4 {
                g[a][b] += 2.0 * m / r * l[a] * l[b];
            }
        }
    }
    g
}

/// The inverse of a 4x4 matrix by Gauss-Jordan elimination with partial pivoting.
fn invert(m: &M4) -> M4 {
    let mut a = *m;
    let mut inv: M4 = std::array::from_fn(|i| std::array::from_fn(|j| (i == j) as u8 as f64));
    for col in 0..4 {
        let piv = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for j in 0..4 {
            a[col][j] /= d;
            inv[col][j] /= d;
        }
        for i in 0..4 {
            if i != col {
                let f = a[i][col];
                for j in 0..4 {
                    a[i][j] -= f * a[col][j];
                    inv[i][j] -= f * inv[col][j];
                }
            }
        }
    }
    inv
}

/// `∂_c f` at `x` for each coordinate `c` (`[c][component]`), by the 6th-order central
/// difference from `f` at `x ± h e_c`, `x ± 2h e_c`, `x ± 3h e_c`.
fn gradient(f: impl Fn([f64; 4]) -> Vec<f64>, x: [f64; 4], h: f64) -> Vec<Vec<f64>> {
    const W: [(f64, f64); 6] = [
        (-3.0, -1.0),
        (-2.0, 9.0),
        (-1.0, -45.0),
        (1.0, 45.0),
        (2.0, -9.0),
        (3.0, 1.0),
    ];
    (0..4)
        .map(|c| {
            let mut out: Vec<f64> = Vec::new();
            for (k, w) in W {
                let mut y = x;
                y[c] += k * h;
                let v = f(y);
                out.resize(v.len(), 0.0);
                for (o, v) in out.iter_mut().zip(&v) {
                    *o += w * v / (60.0 * h);
                }
            }
            out
        })
        .collect()
}

/// Ricci and the invariants from finite differences of the CAS's `Γ^a_bc` at `x`:
/// `R^a_bcd = ∂_c Γ^a_db − ∂_d Γ^a_cb + Γ^a_ce Γ^e_db − Γ^a_de Γ^e_cb`, lowered with `g`,
/// raised with `g^-1` from [`invert`]; `R_ab` from its own formula,
/// `R_ab = ∂_c Γ^c_ab − ∂_b Γ^c_ac + Γ^c_cd Γ^d_ab − Γ^c_bd Γ^d_ac`.
fn fd_curvature(k: &Kern, x: [f64; 4], p: &[f64], g: &M4) -> (M4, Curvature) {
    // Truncation ~ h^6 (d^7 Γ) and rounding ~ 1e-16 Γ / h are both far below 1e-8 of R_ab.
    let h = 0.02;
    let gam = k.christoffel(x, p);
    let dg = gradient(
        |y| {
            k.christoffel(y, p)
                .iter()
                .flatten()
                .flatten()
                .copied()
                .collect()
        },
        x,
        h,
    );
    // dgam[c][a][b][d] = ∂_c Γ^a_bd.
    let dgam = |c: usize, a: usize, b: usize, d: usize| dg[c][16 * a + 4 * b + d];
    let ricci: M4 = std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            let mut s = 0.0;
            for c in 0..4 {
                s += dgam(c, c, a, b) - dgam(b, c, a, c);
                for d in 0..4 {
                    s += gam[c][c][d] * gam[d][a][b] - gam[c][b][d] * gam[d][a][c];
                }
            }
            s
        })
    });
    let mut up = vec![0.0; 256];
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let mut s = dgam(c, a, d, b) - dgam(d, a, c, b);
                    for e in 0..4 {
                        s += gam[a][c][e] * gam[e][d][b] - gam[a][d][e] * gam[e][c][b];
                    }
                    up[superposition::idx(a, b, c, d)] = s;
                }
            }
        }
    }
    let mut low = vec![0.0; 256];
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    low[superposition::idx(a, b, c, d)] = (0..4)
                        .map(|e| g[a][e] * up[superposition::idx(e, b, c, d)])
                        .sum();
                }
            }
        }
    }
    (ricci, superposition::curvature(&low, &invert(g)))
}

/// The points of the cross-check, with `s = 10` and `M1 = M2 = 1/2`: the midpoint (where the
/// holes' symmetry zeroes most components) and two points off the axis and off the midplane.
const CHECKED: [[f64; 4]; 3] = [[0.0; 4], [0.0, 1.3, 0.7, -0.4], [0.3, -2.0, -1.1, 0.6]];

#[test]
fn the_metric_file_is_the_superposition_and_its_christoffels_are_its_own() {
    let bin = Kern::load("binary");
    // A sum of two Kerr-Schild terms: inverted as a rank-two update of η (Woodbury).
    assert_eq!(bin.inverse_method(), InverseMethod::RankTwo);
    let (m1, m2, s) = (MASS, 0.7 * MASS, 10.0);
    let p = bin.params(&[("M1", m1), ("M2", m2), ("s", s)]);
    for x in CHECKED {
        let g = superposed(x, m1, m2, s);
        let cas = bin.metric(x, &p);
        for a in 0..4 {
            for b in 0..4 {
                assert!(
                    (g[a][b] - cas[a][b]).abs() < 1e-14,
                    "{x:?} g[{a}][{b}]: {g:?} vs {cas:?}"
                );
            }
        }
        // Γ^a_bc = ½ g^ad (∂_b g_dc + ∂_c g_db − ∂_d g_bc) by finite differences of `superposed`.
        let dg = gradient(
            |y| superposed(y, m1, m2, s).iter().flatten().copied().collect(),
            x,
            0.05,
        );
        let gi = invert(&g);
        let gam = bin.christoffel(x, &p);
        let scale = max_abs(gam.iter().flatten().flatten());
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    let fd: f64 = (0..4)
                        .map(|d| {
                            0.5 * gi[a][d]
                                * (dg[b][4 * d + c] + dg[c][4 * d + b] - dg[d][4 * b + c])
                        })
                        .sum();
                    assert!(
                        (fd - gam[a][b][c]).abs() <= 1e-9 * scale,
                        "{x:?} Γ^{a}_{b}{c}: {fd} vs {}",
                        gam[a][b][c]
                    );
                }
            }
        }
        // And the CAS's inverse is the inverse of this metric.
        let cas_gi = bin.inverse_metric(x, &p);
        for a in 0..4 {
            for b in 0..4 {
                assert!((gi[a][b] - cas_gi[a][b]).abs() < 1e-13, "{x:?} g^{a}{b}");
            }
        }
    }
}

/// The CAS's right-hand side for the sum of two terms (derived from the rank-two inverse
/// without differentiating it) against Hamilton's equations by finite differences of
/// `H = ½ g^ab p_a p_b`, with `g` the superposition written out here and inverted by LU.
#[test]
fn the_two_term_hamiltonian_is_hamiltons_equations() {
    let hamiltonian = |y: [f64; 4], k: [f64; 4], m1: f64, m2: f64, s: f64| -> f64 {
        let gi = invert(&superposed(y, m1, m2, s));
        let mut h = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                h += 0.5 * gi[a][b] * k[a] * k[b];
            }
        }
        h
    };
    for kern in ["binary", "binary_kerr"] {
        let bin = Kern::load(kern);
        let spin = kern == "binary_kerr";
        for (m1, m2, s) in [(MASS, 0.7 * MASS, 10.0), (MASS, MASS, 3.0)] {
            let p = if spin {
                bin.params(&[("M1", m1), ("M2", m2), ("s", s), ("a1", 0.0), ("a2", 0.0)])
            } else {
                bin.params(&[("M1", m1), ("M2", m2), ("s", s)])
            };
            for x in CHECKED {
                let k = [-1.0, 0.3, -0.8, 0.5];
                let rhs = bin.hamiltonian_rhs(x, &p, k);
                let h = 1e-4;
                for a in 0..4 {
                    let shift = |v: [f64; 4], d: f64| {
                        let mut w = v;
                        w[a] += d;
                        w
                    };
                    // Fourth-order central differences.
                    let fd = |f: &dyn Fn(f64) -> f64| {
                        (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
                    };
                    let dhdp = fd(&|d| hamiltonian(x, shift(k, d), m1, m2, s));
                    let dhdx = fd(&|d| hamiltonian(shift(x, d), k, m1, m2, s));
                    assert!(
                        (rhs[a] - dhdp).abs() <= 1e-9,
                        "{kern} {x:?}: dx^{a}/dλ {} vs {dhdp}",
                        rhs[a]
                    );
                    assert!(
                        (rhs[4 + a] + dhdx).abs() <= 1e-9,
                        "{kern} {x:?}: dp_{a}/dλ {} vs {}",
                        rhs[4 + a],
                        -dhdx
                    );
                }
            }
        }
    }
}

#[test]
fn ricci_and_kretschmann_agree_with_finite_differences_of_the_christoffels() {
    let bin = Kern::load("binary");
    let s = 10.0;
    let p = bin.params(&[("M1", MASS), ("M2", MASS), ("s", s)]);
    for x in CHECKED {
        let cas = bin.curvature(x, &p);
        let (ricci, fd) = fd_curvature(&bin, x, &p, &superposed(x, MASS, MASS, s));
        let scale = cas.ricci_max();
        assert!(scale > 1e-3, "{x:?}: {cas:?}");
        let mut worst = 0.0f64;
        for a in 0..4 {
            for b in 0..4 {
                // The Ricci formula and the contraction of the finite-difference Riemann tensor.
                worst = worst
                    .max((ricci[a][b] - cas.ricci[a][b]).abs())
                    .max((fd.ricci[a][b] - cas.ricci[a][b]).abs());
            }
        }
        eprintln!(
            "{x:?}: max |R_ab|: {scale:e}, largest FD difference {worst:e}; K {:e} vs {:e}",
            cas.kretschmann, fd.kretschmann
        );
        assert!(
            worst <= 1e-8 * scale,
            "{x:?}: Ricci off by {worst:e} of {scale:e}"
        );
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(
            rel(fd.kretschmann, cas.kretschmann) <= 1e-8,
            "{x:?}: K {fd:?} vs {cas:?}"
        );
        assert!(
            rel(fd.scalar, cas.scalar) <= 1e-8,
            "{x:?}: R {fd:?} vs {cas:?}"
        );
    }
}

#[test]
fn the_table_here_is_current() {
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/superposition.md"),
    )
    .unwrap();
    for (name, table) in [
        ("binary", markdown(&rows(&Kern::load("binary")))),
        (
            "binary_kerr",
            markdown(&rows_kerr(&Kern::load("binary_kerr"))),
        ),
    ] {
        assert!(
            doc.contains(&table),
            "docs/superposition.md lacks the current {name} table \
             (cargo run --release -p cas --example superposition_ricci):\n{table}"
        );
    }
}
