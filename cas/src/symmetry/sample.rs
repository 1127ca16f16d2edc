//! Numeric and exact evidence: components evaluated at random points with a first-order bound
//! on their rounding error, and once in exact rational arithmetic where that is possible.
//!
//! Invariant: points are dyadic rationals in `[0.55, 1.95]` (or that range halved, see
//! [`sample`]), exact in both `f64` and
//! [`Q`]; a relation holds numerically when `|Σ k v| <= tol · Σ |k| m` at every point, `m` the
//! rounding bound of each value.

use super::{DetectOptions, Evidence};
use crate::expr::eval::{Env, Evaluator, ExactEvaluator};
use crate::expr::rational::Q;
use crate::expr::{Arena, Node, NodeId, SymId, SymKind};
use rustc_hash::FxHashMap;

/// Numeric samples of the components (and of the metric, for traces).
pub(super) struct Samples {
    pub(super) vals: Vec<Vec<f64>>,
    pub(super) mags: Vec<Vec<f64>>,
    pub(super) exact: Option<Vec<Option<Q>>>,
    pub(super) tol: f64,
}

/// The fewest finite sample points that count as evidence: with fewer (the components are
/// not finite at the points tried) nothing is found to vanish or to be related, and every
/// component is computed.
const MIN_POINTS: usize = 3;

impl Samples {
    fn enough(&self) -> bool {
        self.vals.len() >= MIN_POINTS
    }
}

/// Whether `Σ coeff · T[f] = 0`, by exact values where available and by samples.
pub(super) fn relation_sum(s: &Samples, live: &[(usize, i64)]) -> Option<Evidence> {
    let mut evidence = Evidence::Numeric;
    if let Some(ex) = &s.exact {
        let vals: Option<Vec<Q>> = live.iter().map(|&(f, _)| ex[f].clone()).collect();
        if let Some(vals) = vals {
            let mut acc = Q::zero();
            for (v, &(_, k)) in vals.iter().zip(live) {
                acc += &(v * &Q::from(k));
            }
            if !acc.is_zero() {
                return None;
            }
            evidence = Evidence::Exact;
        }
    }
    let fl: Vec<(usize, f64)> = live.iter().map(|&(f, k)| (f, k as f64)).collect();
    numeric_zero(s, &fl).then_some(evidence)
}

/// Whether `Σ k · T[f]` vanishes at every sample within rounding.
pub(super) fn numeric_zero(s: &Samples, terms: &[(usize, f64)]) -> bool {
    if !s.enough() {
        return false;
    }
    for (vals, mags) in s.vals.iter().zip(&s.mags) {
        let mut sum = 0.0;
        let mut bound = 0.0;
        for &(f, k) in terms {
            sum += k * vals[f];
            bound += k.abs() * mags[f];
        }
        if !sum.is_finite() || sum.abs() > s.tol * bound + 1e-300 {
            return false;
        }
    }
    true
}

/// Whether `Σ w_kl T[f_kl]` vanishes at every sample (`None` weight: 1).
pub(super) fn trace_vanishes(s: &Samples, terms: &[(usize, Option<usize>)]) -> bool {
    if !s.enough() {
        return false;
    }
    for (vals, mags) in s.vals.iter().zip(&s.mags) {
        let mut sum = 0.0;
        let mut bound = 0.0;
        for &(f, w) in terms {
            let (wv, wm) = w.map_or((1.0, 1.0), |w| (vals[w], mags[w]));
            sum += wv * vals[f];
            bound += wm * mags[f];
        }
        if !sum.is_finite() || sum.abs() > s.tol * bound + 1e-300 {
            return false;
        }
    }
    true
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// Free symbols reachable from `roots` that need values.
fn free_symbols(arena: &Arena, roots: &[NodeId]) -> Vec<SymId> {
    let mut out = Vec::new();
    for id in arena.reachable(roots) {
        if let Node::Sym(s) = arena.node(id) {
            match arena.symbol(*s).kind {
                SymKind::Def { .. } => {}
                _ => out.push(*s),
            }
        }
    }
    out
}

pub(super) fn sample(arena: &Arena, roots: &[NodeId], opts: &DetectOptions) -> Samples {
    let syms = free_symbols(arena, roots);
    let nodes = arena.reachable(roots);
    let mut rng = Rng(opts.seed);
    let want = opts.points.max(3);
    let mut vals = Vec::new();
    let mut mags = Vec::new();
    let mut exact = None;
    let (mut tries, mut failed) = (0, 0u32);
    while vals.len() < want && tries < want + 40 {
        tries += 1;
        // Dyadic values in [0.55, 1.95], exact in both f64 and Q; after every four points
        // where a value is not finite (a square root of a negative number: `sqrt(1 - v^2)`
        // with every velocity component near 1), the range shrinks by half.
        let shift = (failed / 4).min(8);
        let den = 256i64 << shift;
        let point: Vec<(SymId, i64)> = syms
            .iter()
            .map(|&s| (s, 141 + (rng.next() % 359) as i64))
            .collect();
        let mut env = Env::new();
        for &(s, k) in &point {
            env.set(s, k as f64 / den as f64);
        }
        let (v, m) = evaluate(arena, &nodes, roots, env);
        if v.iter().chain(&m).any(|x| !x.is_finite()) {
            failed += 1;
            continue;
        }
        if exact.is_none() && opts.exact {
            let map: FxHashMap<SymId, Q> =
                point.iter().map(|&(s, k)| (s, Q::new(k, den))).collect();
            let mut ev = ExactEvaluator::new(arena, map, FxHashMap::default());
            exact = Some(roots.iter().map(|&r| ev.eval(r)).collect::<Vec<_>>());
        }
        vals.push(v);
        mags.push(m);
    }
    Samples {
        vals,
        mags,
        exact,
        tol: opts.tolerance,
    }
}

/// Values and first-order rounding bounds of `roots` at a point.
fn evaluate(arena: &Arena, nodes: &[NodeId], roots: &[NodeId], env: Env) -> (Vec<f64>, Vec<f64>) {
    let mut ev = Evaluator::new(arena, env);
    let mut mag: FxHashMap<NodeId, f64> = FxHashMap::default();
    mag.reserve(nodes.len());
    for &id in nodes {
        let v = ev.eval(id);
        let m = match arena.node(id) {
            Node::Num(q) => q.to_f64().abs(),
            Node::Sym(_) => v.abs(),
            Node::Add(c, ts) => {
                c.to_f64().abs()
                    + ts.iter()
                        .map(|t| mag.get(t).copied().unwrap_or(0.0))
                        .sum::<f64>()
            }
            Node::Mul(c, fs) => {
                let mut m = c.to_f64().abs();
                for (b, e) in fs.iter() {
                    let bv = ev.eval(*b).abs();
                    let bm = mag.get(b).copied().unwrap_or(bv);
                    let ef = e.to_f64();
                    if ef > 0.0 {
                        m *= bm.powf(ef);
                    } else {
                        m *= bv.powf(ef) * (ef.abs() * bm / bv).max(1.0);
                    }
                }
                m
            }
            Node::Call(f, x) => {
                let xv = ev.eval(*x);
                let xm = mag.get(x).copied().unwrap_or(xv.abs());
                let d = match f {
                    crate::expr::Func::Sin => xv.cos().abs(),
                    crate::expr::Func::Cos => xv.sin().abs(),
                    crate::expr::Func::Tan => 1.0 / (xv.cos() * xv.cos()),
                    crate::expr::Func::Exp => xv.exp(),
                    crate::expr::Func::Log => 1.0 / xv.abs(),
                };
                v.abs() + d * xm
            }
        };
        mag.insert(id, m.max(v.abs()));
    }
    let vals = roots.iter().map(|&r| ev.eval(r)).collect();
    let mags = roots
        .iter()
        .map(|r| mag.get(r).copied().unwrap_or(0.0))
        .collect();
    (vals, mags)
}
