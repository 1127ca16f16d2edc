//! Which form of each kernel function's roots is compiled: the roots as derived, or equal
//! forms from [`super::simplify`] where they compile to fewer operations. Every trial is a
//! full compile with [`compile`], so the choice is measured, not estimated.

use super::cse::{compile, CseOptions};
use super::simplify::{reduce_implicit, RationalSimplifier};
use crate::derive::kernels::{Kernels, Shape};
use crate::expr::{Arena, NodeId, SymId};
use crate::model::Metric;

/// Chooses the roots of every function of `ks` (the raw variant keeps the roots as derived):
/// the Christoffel symbols' rational simplification, then the reduction modulo the implicit
/// definitions for all functions.
pub fn choose_roots(arena: &mut Arena, metric: &Metric, mut ks: Kernels) -> Kernels {
    let mut base_inputs = metric.coords.clone();
    base_inputs.extend(&metric.params);
    if let Some(f) = ks.functions.iter_mut().find(|f| f.name == "christoffel") {
        let simplified = simplified_roots(arena, f.roots.clone(), &base_inputs);
        if simplified != f.roots {
            f.simplify_to(simplified);
        }
    }
    with_implicit_reductions(arena, metric, ks)
}

/// Every function's roots [reduced modulo the implicit definitions](super::simplify::reduce_implicit),
/// if that makes the two small functions `metric` and `hamiltonian_rhs` compile to fewer
/// operations together (a division weighing four). The reduction helps or hurts a metric's
/// functions alike (Kerr-Schild Kerr: all shorter; Kerr-Newman, whose `H` has a second
/// term: all longer), so the small ones decide for all, at the price of four compiles.
fn with_implicit_reductions(arena: &mut Arena, metric: &Metric, mut ks: Kernels) -> Kernels {
    let reduced: Vec<Option<Vec<NodeId>>> = ks
        .functions
        .iter()
        .map(|f| {
            if matches!(f.shape, Shape::Bool(_) | Shape::FirstOf(_)) {
                return None;
            }
            let r = reduce_implicit(arena, &f.roots);
            (r != f.roots).then_some(r)
        })
        .collect();
    let mut gain: i64 = 0;
    let mut probed = false;
    for (f, r) in ks.functions.iter().zip(&reduced) {
        let (Some(r), true) = (r, matches!(f.name, "metric" | "hamiltonian_rhs")) else {
            continue;
        };
        let inputs = ks.inputs(metric, f);
        let cost = |roots: &[NodeId]| {
            compile(arena, roots, &inputs, &CseOptions::default())
                .map(|p| p.weighted_cost() as i64)
                .unwrap_or(i64::MAX / 4)
        };
        gain += cost(&f.roots) - cost(r);
        probed = true;
    }
    if probed && gain > 0 {
        for (f, r) in ks.functions.iter_mut().zip(reduced) {
            if let Some(r) = r {
                f.simplify_to(r);
            }
        }
    }
    ks
}

/// Largest function (expression nodes, definitions not expanded) whose roots
/// [`simplified_roots`] tries to improve.
const SIMPLIFY_BUDGET_NODES: usize = 150;

/// The roots, each replaced by one of its [rational simplifications](super::simplify::RationalSimplifier)
/// (eliminating `cos²` or `sin²`) where that makes the whole set compile shorter: fewer
/// operations with a division weighing four, then fewer operations. Greedy, one root at a
/// time, until no single change helps.
fn simplified_roots(arena: &mut Arena, roots: Vec<NodeId>, inputs: &[SymId]) -> Vec<NodeId> {
    let cost = |arena: &Arena, roots: &[NodeId]| {
        compile(arena, roots, inputs, &CseOptions::default())
            .map(|p| {
                let (b, pre) = p.counts();
                (p.weighted_cost(), b.total() + pre.total())
            })
            .unwrap_or((u64::MAX, u64::MAX))
    };
    // Every trial is a full compile: only worth it for small functions.
    if arena.reachable(&roots).len() > SIMPLIFY_BUDGET_NODES {
        return roots;
    }
    let mut options: Vec<Vec<NodeId>> = roots.iter().map(|&r| vec![r]).collect();
    for eliminate_cos in [true, false] {
        let mut simplifier = RationalSimplifier::new(arena, eliminate_cos);
        for (i, &r) in roots.iter().enumerate() {
            if let Some(s) = simplifier.simplify(arena, r) {
                if !options[i].contains(&s) {
                    options[i].push(s);
                }
            }
        }
    }
    if options.iter().all(|o| o.len() == 1) {
        return roots;
    }
    // Start from the roots as derived, or from every root in one simplified form, and keep
    // the best result of the descent.
    let mut starts = vec![roots.clone()];
    for k in 1..3 {
        starts.push(
            options
                .iter()
                .map(|o| o.get(k).copied().unwrap_or(o[0]))
                .collect(),
        );
    }
    let mut best: Option<((u64, u64), Vec<NodeId>)> = None;
    for start in starts {
        let (c, out) = descend_roots(arena, start, &options, &cost);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, out));
        }
    }
    best.map_or(roots, |b| b.1)
}

/// The cost of compiling a set of roots: operations with a division as four, operations.
type RootsCost<'a> = dyn Fn(&Arena, &[NodeId]) -> (u64, u64) + 'a;

/// Greedy descent over which option each root takes.
fn descend_roots(
    arena: &Arena,
    mut out: Vec<NodeId>,
    options: &[Vec<NodeId>],
    cost: &RootsCost<'_>,
) -> ((u64, u64), Vec<NodeId>) {
    let mut current = cost(arena, &out);
    for _ in 0..4 {
        let mut improved = false;
        for i in 0..out.len() {
            for &candidate in &options[i] {
                if candidate == out[i] {
                    continue;
                }
                let old = std::mem::replace(&mut out[i], candidate);
                let c = cost(arena, &out);
                if c < current {
                    current = c;
                    improved = true;
                } else {
                    out[i] = old;
                }
            }
        }
        if !improved {
            break;
        }
    }
    (current, out)
}
