//! Shared helpers for the cross-crate tests: loading the shipped metrics, deriving their
//! curvature and evaluating it exactly at rational points, seeded points, Kerr formulas,
//! finite differences, and the full Riemann tensor from a generated module's independent
//! components.

use cas::derive::Derivation;
use cas::{load_file, Lowered};
use cas::{Arena, NodeId};
use std::path::PathBuf;

/// Path of a metric shipped in `kernels/metrics/`.
pub fn metric_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../kernels/metrics")
        .join(format!("{name}.metric"))
}

/// A loaded metric with its curvature derived, and all component nodes at hand.
pub struct Derived {
    /// The arena.
    pub arena: Arena,
    /// The lowered metric.
    pub lowered_metric: cas::Metric,
    /// The derivation (the one the kernels are built from).
    pub derivation: Derivation,
    /// `R_ab`.
    pub ricci: Vec<Vec<NodeId>>,
    /// `K`.
    pub kretschmann: NodeId,
}

/// Loads and derives a shipped metric.
pub fn derive(name: &str) -> Derived {
    let Lowered { mut arena, metric } =
        load_file(&metric_path(name)).unwrap_or_else(|e| panic!("{e}"));
    let mut derivation = Derivation::new(&mut arena, &metric).unwrap_or_else(|e| panic!("{e}"));
    let ricci = derivation
        .ricci(&mut arena)
        .unwrap_or_else(|e| panic!("{e}"))
        .components(&mut arena)
        .data;
    let ricci = ricci.chunks(4).map(|r| r.to_vec()).collect();
    let kretschmann = derivation
        .kretschmann(&mut arena)
        .unwrap_or_else(|e| panic!("{e}"));
    Derived {
        arena,
        lowered_metric: metric,
        derivation,
        ricci,
        kretschmann,
    }
}

/// Largest absolute entry of an iterator.
pub fn max_abs(it: impl IntoIterator<Item = f64>) -> f64 {
    it.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// A tiny deterministic generator (PCG-style) so seeded points are reproducible everywhere.
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Rng {
        Rng(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Kerr's Kretschmann scalar in terms of the spheroidal `r` and `c = cos θ`.
pub fn kerr_kretschmann(m: f64, a: f64, r: f64, c: f64) -> f64 {
    let (a2, c2) = (a * a, c * c);
    48.0 * m
        * m
        * (r.powi(6) - 15.0 * a2 * r.powi(4) * c2 + 15.0 * a2 * a2 * r * r * c2 * c2
            - a2.powi(3) * c2.powi(3))
        / (r * r + a2 * c2).powi(6)
}

/// Kerr-Schild Cartesian point from spheroidal `(r, θ, φ)`: `x + i y = (r + i a) sin θ e^{iφ}`.
pub fn ks_point(a: f64, r: f64, th: f64, ph: f64) -> [f64; 4] {
    let (s, c) = th.sin_cos();
    [
        0.0,
        (r * ph.cos() - a * ph.sin()) * s,
        (r * ph.sin() + a * ph.cos()) * s,
        r * c,
    ]
}

/// The Kerr-Schild `r` of a Cartesian point.
pub fn ks_r(a: f64, x: &[f64; 4]) -> f64 {
    let r2 = x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    let w = (r2 - a * a) / 2.0;
    let rr = w + (w * w + a * a * x[3] * x[3]).sqrt();
    // Polish by Newton on r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0.
    let mut r = rr.sqrt();
    for _ in 0..3 {
        let f = r.powi(4) - (r2 - a * a) * r * r - a * a * x[3] * x[3];
        let df = 4.0 * r.powi(3) - 2.0 * (r2 - a * a) * r;
        if df != 0.0 {
            r -= f / df;
        }
    }
    r
}

/// Exact evaluation of a spherical-chart metric's quantities at a rational point whose polar
/// angle has rational sine and cosine: `sin θ = 2t/(1+t²)`, `cos θ = (1-t²)/(1+t²)`.
pub struct ExactPoint {
    /// Coordinates `t, r, φ`-style values for every coordinate symbol except the angle.
    pub coords: Vec<cas::Q>,
    /// Index of the polar-angle coordinate.
    pub angle: usize,
    /// `tan(θ/2)`.
    pub half_tan: cas::Q,
    /// Parameters in declaration order.
    pub params: Vec<cas::Q>,
}

impl Derived {
    /// An exact evaluator at an [`ExactPoint`]; `None` values mean "not rational".
    pub fn exact(&self, p: &ExactPoint) -> cas::expr::eval::ExactEvaluator<'_> {
        use cas::{Func, Node, Q};
        let one = Q::one();
        let t2 = &p.half_tan * &p.half_tan;
        let mut den = t2.clone();
        den += &one;
        let inv_den = den.pow(-1);
        let sin = &(&Q::from(2) * &p.half_tan) * &inv_den;
        let mut num = -t2;
        num += &one;
        let cos = &num * &inv_den;
        let th = self.arena.sym(self.lowered_metric.coords[p.angle]);
        let mut calls = rustc_hash::FxHashMap::default();
        for i in 0..self.arena.len() {
            let id = self.arena.node_id(i);
            match self.arena.node(id) {
                Node::Call(Func::Sin, x) if *x == th => {
                    calls.insert(id, sin.clone());
                }
                Node::Call(Func::Cos, x) if *x == th => {
                    calls.insert(id, cos.clone());
                }
                _ => {}
            }
        }
        let mut syms = rustc_hash::FxHashMap::default();
        for (k, c) in self.lowered_metric.coords.iter().enumerate() {
            if k != p.angle {
                syms.insert(*c, p.coords[k].clone());
            }
        }
        for (s, v) in self.lowered_metric.params.iter().zip(&p.params) {
            syms.insert(*s, v.clone());
        }
        cas::expr::eval::ExactEvaluator::new(&self.arena, syms, calls)
    }
}

/// Eighth-order central difference of `f` along coordinate `c` with step `h`: truncation
/// `O(h⁸ f⁽⁹⁾)`, rounding about `2 ε |f| / h`.
pub fn fd8<const N: usize>(
    f: impl Fn(&[f64; 4]) -> [f64; N],
    x: &[f64; 4],
    c: usize,
    h: f64,
) -> [f64; N] {
    let w = [4.0 / 5.0, -1.0 / 5.0, 4.0 / 105.0, -1.0 / 280.0];
    let mut out = [0.0; N];
    for (k, wk) in w.iter().enumerate() {
        let s = (k + 1) as f64 * h;
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += s;
        xm[c] -= s;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..N {
            out[i] += wk * (fp[i] - fm[i]) / h;
        }
    }
    out
}

/// The full `R_abcd` from a generated module's `riemann` (its independent components, in the
/// order of the module's `RIEMANN_INDICES`), as the generated documentation defines it: each
/// listed component with its images under `R_abcd = −R_bacd = −R_abdc = R_cdab`; of the three
/// components with four different indices (`R_0123`, `R_0231`, `R_0312`), one missing from the
/// list follows from the other two by `R_a[bcd] = 0`; every other component not listed is zero.
///
/// Panics where the list leaves the rebuild ambiguous (two of those three missing and one
/// listed), or lists a component that the symmetries make zero.
pub fn riemann_full(indices: &[[usize; 4]], values: &[f64]) -> [[[[f64; 4]; 4]; 4]; 4] {
    assert_eq!(indices.len(), values.len(), "one value per listed index");
    type Full<T> = [[[[T; 4]; 4]; 4]; 4];
    fn put(r: &mut Full<f64>, listed: &mut Full<bool>, [a, b, c, d]: [usize; 4], v: f64) {
        assert!(
            a != b && c != d,
            "R_{a}{b}{c}{d} listed, zero by antisymmetry"
        );
        for ([p, q, s, t], sign) in [
            ([a, b, c, d], 1.0),
            ([b, a, c, d], -1.0),
            ([a, b, d, c], -1.0),
            ([b, a, d, c], 1.0),
        ] {
            for [i, j, k, l] in [[p, q, s, t], [s, t, p, q]] {
                assert!(
                    !listed[i][j][k][l] || r[i][j][k][l] == sign * v,
                    "R_{a}{b}{c}{d} listed twice"
                );
                listed[i][j][k][l] = true;
                r[i][j][k][l] = sign * v;
            }
        }
    }
    let mut r = [[[[0.0; 4]; 4]; 4]; 4];
    let mut listed = [[[[false; 4]; 4]; 4]; 4];
    for (&ix, &v) in indices.iter().zip(values) {
        put(&mut r, &mut listed, ix, v);
    }
    let cyclic = [[0, 1, 2, 3], [0, 2, 3, 1], [0, 3, 1, 2]];
    let missing: Vec<usize> = (0..3)
        .filter(|&k| {
            let [a, b, c, d] = cyclic[k];
            !listed[a][b][c][d]
        })
        .collect();
    match missing.len() {
        0 | 3 => {}
        1 => {
            let k = missing[0];
            let value = |[a, b, c, d]: [usize; 4]| r[a][b][c][d];
            let v = -(value(cyclic[(k + 1) % 3]) + value(cyclic[(k + 2) % 3]));
            put(&mut r, &mut listed, cyclic[k], v);
        }
        _ => panic!("RIEMANN_INDICES lists one of R_0123, R_0231, R_0312 without a second"),
    }
    r
}
