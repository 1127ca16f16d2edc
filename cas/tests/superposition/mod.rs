//! The superposed Kerr-Schild binaries of `examples/binary/` evaluated with the CAS: the
//! optimised programs of the `metric`, `inverse_metric`, `christoffel` and `riemann` kernels
//! (what `metricgen eval` runs), the Ricci tensor and the invariants contracted from them; the
//! points on the line through the holes and the table of `docs/superposition.md`.
//!
//! Shared by `tests/superposition_ricci.rs` and `examples/superposition_ricci.rs`.
#![allow(dead_code)]

use cas::derive::kernels::{Fill, Kernels};
use cas::optimize::cse::{compile, CseOptions};
use cas::optimize::program::Program;
use std::path::{Path, PathBuf};

pub type M4 = [[f64; 4]; 4];

/// The separations of the table, in units of the total mass `M1 + M2 = 1`.
pub const SEPARATIONS: [f64; 3] = [10.0, 20.0, 50.0];
/// Each hole's mass: the total mass is 1, as in the renderer's binaries.
pub const MASS: f64 = 0.5;

/// `examples/binary/NAME.metric`.
pub fn metric_path(stem: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/binary")
        .join(format!("{stem}.metric"))
}

/// A metric file's kernels, with the optimised programs of the functions used here.
pub struct Kern {
    pub name: String,
    params: Vec<String>,
    ks: Kernels,
    programs: Vec<(&'static str, Program, Vec<Fill>)>,
}

const FUNCTIONS: [&str; 5] = [
    "metric",
    "inverse_metric",
    "christoffel",
    "riemann",
    "hamiltonian_rhs",
];

impl Kern {
    pub fn load(stem: &str) -> Kern {
        let path = metric_path(stem);
        let l = cas::load_file(&path).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let mut arena = l.arena;
        let ks = cas::kernels(&mut arena, &l.metric).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let programs = FUNCTIONS
            .iter()
            .map(|&name| {
                let f = ks.get(name).unwrap();
                let inputs = ks.inputs(&l.metric, f);
                let p = compile(&arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
                (name, p, f.fill.clone())
            })
            .collect();
        Kern {
            name: stem.into(),
            params: l
                .metric
                .params
                .iter()
                .map(|&s| arena.symbol(s).name.clone())
                .collect(),
            ks,
            programs,
        }
    }

    /// The parameter vector in the file's order, from `(name, value)` pairs naming each
    /// parameter exactly once.
    pub fn params(&self, set: &[(&str, f64)]) -> Vec<f64> {
        assert_eq!(set.len(), self.params.len(), "{}: {set:?}", self.name);
        self.params
            .iter()
            .map(|p| {
                set.iter()
                    .find(|(n, _)| n == p)
                    .unwrap_or_else(|| panic!("{}: no value for {p}", self.name))
                    .1
            })
            .collect()
    }

    /// A function's full output, row-major, at the point `x` with the parameters `p`.
    pub fn run(&self, name: &str, x: [f64; 4], p: &[f64]) -> Vec<f64> {
        let (_, prog, fill) = self.programs.iter().find(|(n, _, _)| *n == name).unwrap();
        let mut inputs = x.to_vec();
        inputs.extend(p);
        let v = prog.eval(&inputs);
        fill.iter()
            .map(|f| match f {
                Fill::Zero => 0.0,
                Fill::Value(i) => v[*i],
                Fill::Neg(i) => -v[*i],
            })
            .collect()
    }

    /// `hamiltonian_rhs` at `x` with the parameters `p` and the covariant momentum `k`:
    /// `(dx^a/dλ, dp_a/dλ)`.
    pub fn hamiltonian_rhs(&self, x: [f64; 4], p: &[f64], k: [f64; 4]) -> Vec<f64> {
        let mut q = p.to_vec();
        q.extend(k);
        self.run("hamiltonian_rhs", x, &q)
    }

    /// How the CAS inverted the metric.
    pub fn inverse_method(&self) -> cas::derive::InverseMethod {
        self.ks.derivation.inverse_method()
    }

    pub fn metric(&self, x: [f64; 4], p: &[f64]) -> M4 {
        m4(&self.run("metric", x, p))
    }

    pub fn inverse_metric(&self, x: [f64; 4], p: &[f64]) -> M4 {
        m4(&self.run("inverse_metric", x, p))
    }

    /// `Γ^a_bc` as `[a][b][c]`.
    pub fn christoffel(&self, x: [f64; 4], p: &[f64]) -> [M4; 4] {
        let v = self.run("christoffel", x, p);
        std::array::from_fn(|a| {
            std::array::from_fn(|b| std::array::from_fn(|c| v[16 * a + 4 * b + c]))
        })
    }

    /// `R_abcd`, every component (row-major), rebuilt from the independent ones the kernel
    /// returns.
    pub fn riemann(&self, x: [f64; 4], p: &[f64]) -> Vec<f64> {
        let stored = self.run("riemann", x, p);
        self.ks.riemann_basis.rebuild[..256]
            .iter()
            .map(|terms| terms.iter().map(|&(s, i)| s as f64 * stored[i]).sum())
            .collect()
    }

    /// Ricci and the invariants at `x`, contracted from the CAS's `R_abcd` and `g^ab`.
    pub fn curvature(&self, x: [f64; 4], p: &[f64]) -> Curvature {
        curvature(&self.riemann(x, p), &self.inverse_metric(x, p))
    }
}

pub fn m4(v: &[f64]) -> M4 {
    std::array::from_fn(|a| std::array::from_fn(|b| v[4 * a + b]))
}

pub fn idx(a: usize, b: usize, c: usize, d: usize) -> usize {
    ((a * 4 + b) * 4 + c) * 4 + d
}

/// Raises slot `slot` of a rank-4 tensor (row-major) with `g^ab`.
fn raise(t: &[f64], gi: &M4, slot: usize) -> Vec<f64> {
    let mut out = vec![0.0; 256];
    for (flat, o) in out.iter_mut().enumerate() {
        let mut ix = [flat >> 6, (flat >> 4) & 3, (flat >> 2) & 3, flat & 3];
        let a = ix[slot];
        let mut s = 0.0;
        for e in 0..4 {
            ix[slot] = e;
            s += gi[a][e] * t[idx(ix[0], ix[1], ix[2], ix[3])];
        }
        *o = s;
    }
    out
}

/// The Ricci tensor and the invariants at one point.
#[derive(Clone, Debug)]
pub struct Curvature {
    /// `R_bd = g^ac R_abcd`.
    pub ricci: M4,
    /// `R = g^bd R_bd`.
    pub scalar: f64,
    /// `R_ab R^ab`.
    pub ricci_sq: f64,
    /// `K = R_abcd R^abcd`.
    pub kretschmann: f64,
    /// `|R_ab|_n = sqrt(R_ab R_cd h^ac h^bd)`, `h^ab = g^ab + 2 n^a n^b`: the root of the sum
    /// of the squares of the Ricci components in an orthonormal frame of the observer `n`
    /// normal to the slices `t = const` (any spatial triad gives the same sum). Unlike
    /// `R_ab R^ab` it is zero only where `R_ab` is.
    pub ricci_frame: f64,
}

impl Curvature {
    /// `sqrt|R_ab R^ab|`.
    pub fn ricci_size(&self) -> f64 {
        self.ricci_sq.abs().sqrt()
    }

    /// `sqrt|R_ab R^ab| / sqrt(K)`: zero for a vacuum solution.
    pub fn ratio(&self) -> f64 {
        self.ricci_size() / self.kretschmann.sqrt()
    }

    /// `|R_ab|_n / sqrt(K)`: zero exactly for a vacuum solution.
    pub fn frame_ratio(&self) -> f64 {
        self.ricci_frame / self.kretschmann.sqrt()
    }

    /// The largest `|R_ab|`.
    pub fn ricci_max(&self) -> f64 {
        self.ricci
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// Ricci and the invariants from every `R_abcd` (row-major) and `g^ab`.
pub fn curvature(low: &[f64], gi: &M4) -> Curvature {
    let mut ricci = [[0.0; 4]; 4];
    for b in 0..4 {
        for d in 0..4 {
            for a in 0..4 {
                for c in 0..4 {
                    ricci[b][d] += gi[a][c] * low[idx(a, b, c, d)];
                }
            }
        }
    }
    let up_ricci: M4 = std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            let mut s = 0.0;
            for c in 0..4 {
                for d in 0..4 {
                    s += gi[a][c] * gi[b][d] * ricci[c][d];
                }
            }
            s
        })
    });
    let mut scalar = 0.0;
    let mut ricci_sq = 0.0;
    for a in 0..4 {
        for b in 0..4 {
            scalar += gi[a][b] * ricci[a][b];
            ricci_sq += ricci[a][b] * up_ricci[a][b];
        }
    }
    let mut up = low.to_vec();
    for slot in 0..4 {
        up = raise(&up, gi, slot);
    }
    let kretschmann = low.iter().zip(&up).map(|(a, b)| a * b).sum();
    // The unit normal of t = const: n_a = -alpha delta^t_a, alpha = 1 / sqrt(-g^tt), and
    // n^a = g^ab n_b = -alpha g^at.
    let alpha = 1.0 / (-gi[0][0]).sqrt();
    let n: [f64; 4] = std::array::from_fn(|a| -alpha * gi[a][0]);
    let h: M4 = std::array::from_fn(|a| std::array::from_fn(|b| gi[a][b] + 2.0 * n[a] * n[b]));
    let mut frame = 0.0;
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    frame += ricci[a][b] * ricci[c][d] * h[a][c] * h[b][d];
                }
            }
        }
    }
    Curvature {
        ricci,
        scalar,
        ricci_sq,
        kretschmann,
        ricci_frame: frame.sqrt(),
    }
}

/// Where a point lies on the x axis: hole 1 is at `x = s/2`, hole 2 at `x = -s/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Side {
    /// Between the holes, `x = s/2 - rho`.
    Between,
    /// Beyond hole 1, away from hole 2, `x = s/2 + rho`.
    Outside,
}

/// A point of the table: `rho` from hole 1's centre, on `side`.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    pub rho: f64,
    pub side: Side,
    pub label: &'static str,
}

impl Point {
    pub fn x(&self, s: f64) -> [f64; 4] {
        let x = match self.side {
            Side::Between => s / 2.0 - self.rho,
            Side::Outside => s / 2.0 + self.rho,
        };
        [0.0, x, 0.0, 0.0]
    }
}

/// The table's points for separation `s` (horizon of hole 1 at `rho = 2 M1 = 1`): just outside
/// the horizon and at 3 M on both sides, a quarter and half of the way to hole 2 (the
/// midpoint).
pub fn points(s: f64) -> Vec<Point> {
    let mut v = vec![
        Point {
            rho: 1.5,
            side: Side::Outside,
            label: "1.5 M, outside",
        },
        Point {
            rho: 3.0,
            side: Side::Outside,
            label: "3 M, outside",
        },
        Point {
            rho: 1.5,
            side: Side::Between,
            label: "1.5 M, between",
        },
        Point {
            rho: 3.0,
            side: Side::Between,
            label: "3 M, between",
        },
        Point {
            rho: s / 4.0,
            side: Side::Between,
            label: "d/4, between",
        },
        Point {
            rho: s / 2.0,
            side: Side::Between,
            label: "d/2 (midpoint)",
        },
    ];
    // Outside first, then between from hole 1 toward the midpoint.
    v.sort_by(|a, b| {
        (a.side == Side::Between)
            .cmp(&(b.side == Side::Between))
            .then(a.rho.total_cmp(&b.rho))
    });
    v
}

/// The midpoint between the holes.
pub fn midpoint() -> [f64; 4] {
    [0.0; 4]
}

/// One row of the table.
pub struct Row {
    pub s: f64,
    pub point: Point,
    pub c: Curvature,
}

/// The table's rows for `binary.metric` with `M1 = M2 = MASS`.
pub fn rows(k: &Kern) -> Vec<Row> {
    let mut rows = Vec::new();
    for &s in &SEPARATIONS {
        let p = k.params(&[("M1", MASS), ("M2", MASS), ("s", s)]);
        for point in points(s) {
            rows.push(Row {
                s,
                point,
                c: k.curvature(point.x(s), &p),
            });
        }
    }
    rows
}

/// The spin of each hole of the spinning table, `a_i = 0.9 M_i`.
pub const SPIN: f64 = 0.9 * MASS;

/// The spinning table's rows for `binary_kerr.metric`: `M1 = M2 = MASS`, both spins `SPIN`
/// about +z, at the points of [`points`].
pub fn rows_kerr(k: &Kern) -> Vec<Row> {
    let mut rows = Vec::new();
    for &s in &SEPARATIONS {
        let p = k.params(&[
            ("M1", MASS),
            ("a1", SPIN),
            ("M2", MASS),
            ("a2", SPIN),
            ("s", s),
        ]);
        for point in points(s) {
            rows.push(Row {
                s,
                point,
                c: k.curvature(point.x(s), &p),
            });
        }
    }
    rows
}

/// The markdown table of `rows`.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| d | point (from hole 1) | R | sqrt\\|R_ab R^ab\\| | \\|R_ab\\|_n | sqrt(K) | \
         sqrt\\|R_ab R^ab\\| / sqrt(K) | \\|R_ab\\|_n / sqrt(K) |\n\
         | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.s,
            r.point.label,
            rounded(r.c.scalar, r.c.ricci_frame),
            rounded(r.c.ricci_size(), r.c.ricci_frame),
            sci(r.c.ricci_frame),
            sci(r.c.kretschmann.sqrt()),
            rounded(r.c.ratio(), r.c.frame_ratio()),
            sci(r.c.frame_ratio()),
        ));
    }
    out
}

/// `v` as [`sci`], or `≈ 0` where it is below `1e-6` of `scale` (an invariant that cancels to
/// rounding: `R` and `R_ab R^ab` of a null `R_ab`, whose `sqrt|R_ab R^ab|` is the root of
/// rounding errors, against the Ricci tensor's size `scale`).
pub fn rounded(v: f64, scale: f64) -> String {
    if v.abs() <= 1e-6 * scale {
        "≈ 0".into()
    } else {
        sci(v)
    }
}

/// Four significant digits, in `1.234e-5` form.
pub fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.3e}")
    }
}
