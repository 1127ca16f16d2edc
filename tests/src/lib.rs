//! Shared helpers for the cross-crate tests: loading the shipped metrics, deriving their
//! curvature, and evaluating it at points.

use cas::derive::Derivation;
use cas::expr::eval::{Env, Evaluator};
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
    /// `Γ^a_bc`, all components.
    pub gamma: Vec<Vec<Vec<NodeId>>>,
    /// `R^a_bcd`, all components.
    pub riemann_up: Vec<Vec<Vec<Vec<NodeId>>>>,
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
    let full = |c: &cas::tensor::Components| -> Vec<NodeId> { c.data.clone() };
    let gamma = full(&derivation.christoffel().components(&mut arena));
    let gamma = nest3(&gamma);
    let riemann_up = derivation
        .riemann_up(&mut arena)
        .unwrap()
        .components(&mut arena)
        .data;
    let riemann_up = nest4(&riemann_up);
    let ricci = derivation
        .ricci(&mut arena)
        .unwrap()
        .components(&mut arena)
        .data;
    let ricci = ricci.chunks(4).map(|r| r.to_vec()).collect();
    let kretschmann = derivation.kretschmann(&mut arena).unwrap();
    Derived {
        arena,
        lowered_metric: metric,
        derivation,
        gamma,
        riemann_up,
        ricci,
        kretschmann,
    }
}

fn nest3(flat: &[NodeId]) -> Vec<Vec<Vec<NodeId>>> {
    flat.chunks(16)
        .map(|m| m.chunks(4).map(|r| r.to_vec()).collect())
        .collect()
}

fn nest4(flat: &[NodeId]) -> Vec<Vec<Vec<Vec<NodeId>>>> {
    flat.chunks(64).map(nest3).collect()
}

/// Numeric values of a derived metric's quantities at one point.
pub struct Values {
    /// `g_ab`.
    pub g: [[f64; 4]; 4],
    /// `g^ab`.
    pub g_inv: [[f64; 4]; 4],
    /// `Γ^a_bc`.
    pub gamma: [[[f64; 4]; 4]; 4],
    /// `R^a_bcd`.
    pub riemann: [[[[f64; 4]; 4]; 4]; 4],
    /// `R_ab`.
    pub ricci: [[f64; 4]; 4],
    /// `K`.
    pub kretschmann: f64,
}

impl Derived {
    /// An evaluator at coordinates `x` and parameters `params` (in declaration order).
    pub fn evaluator(&self, x: [f64; 4], params: &[f64]) -> Evaluator<'_> {
        let mut env = Env::new();
        for (c, v) in self.lowered_metric.coords.iter().zip(x) {
            env.set(*c, v);
        }
        for (p, v) in self.lowered_metric.params.iter().zip(params) {
            env.set(*p, *v);
        }
        Evaluator::new(&self.arena, env)
    }

    /// Every quantity at a point.
    pub fn values(&self, x: [f64; 4], params: &[f64]) -> Values {
        let mut ev = self.evaluator(x, params);
        let mut v = Values {
            g: [[0.0; 4]; 4],
            g_inv: [[0.0; 4]; 4],
            gamma: [[[0.0; 4]; 4]; 4],
            riemann: [[[[0.0; 4]; 4]; 4]; 4],
            ricci: [[0.0; 4]; 4],
            kretschmann: 0.0,
        };
        for a in 0..4 {
            for b in 0..4 {
                v.g[a][b] = ev.eval(self.lowered_metric.g[a][b]);
                v.g_inv[a][b] = ev.eval(self.derivation.inverse.matrix[a][b]);
                v.ricci[a][b] = ev.eval(self.ricci[a][b]);
                for c in 0..4 {
                    v.gamma[a][b][c] = ev.eval(self.gamma[a][b][c]);
                    for d in 0..4 {
                        v.riemann[a][b][c][d] = ev.eval(self.riemann_up[a][b][c][d]);
                    }
                }
            }
        }
        v.kretschmann = ev.eval(self.kretschmann);
        v
    }

    /// Only the metric at a point.
    pub fn metric_at(&self, x: [f64; 4], params: &[f64]) -> [[f64; 4]; 4] {
        let mut ev = self.evaluator(x, params);
        let mut g = [[0.0; 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                g[a][b] = ev.eval(self.lowered_metric.g[a][b]);
            }
        }
        g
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
