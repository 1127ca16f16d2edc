//! The independent-component basis implied by detected symmetries.
//!
//! Invariant: see [`Basis`]. Orbits of the monoterm group give representatives (the least
//! index tuple of each orbit, so the order is lexicographic); linear identities are reduced to
//! echelon form pivoting on the largest representative, which becomes dependent.

use super::sample::sample;
use super::{DetectOptions, Symmetry};
use crate::expr::rational::Q;
use crate::expr::{Arena, NodeId};
use crate::tensor::explicit::{flatten, unflatten, Components};
use crate::tensor::perm::SignedPerm;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::BTreeMap;

/// The independent components of a tensor and how every component is rebuilt from them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Basis {
    /// Number of values per slot.
    pub shape: Vec<usize>,
    /// Independent index tuples, in lexicographic order.
    pub independent: Vec<Vec<usize>>,
    /// Per flat (row-major) position: `(coefficient, independent position)` terms; empty for
    /// a vanishing component (and for those in `weighted`).
    pub rebuild: Vec<Vec<(i64, usize)>>,
    /// Components rebuilt with expression weights (from trace identities): flat position and
    /// `(weight node, independent position)` terms.
    pub weighted: Vec<(usize, Vec<(NodeId, usize)>)>,
}

impl Basis {
    /// The basis of a tensor with no symmetry: every component independent.
    pub fn full(shape: &[usize]) -> Basis {
        let n: usize = shape.iter().product();
        let mut ix = vec![0; shape.len()];
        let independent = (0..n)
            .map(|f| {
                unflatten(shape, f, &mut ix);
                ix.clone()
            })
            .collect();
        Basis {
            shape: shape.to_vec(),
            independent,
            rebuild: (0..n).map(|f| vec![(1, f)]).collect(),
            weighted: vec![],
        }
    }

    /// The basis implied by monoterm symmetries, cyclic identities and known zeros.
    pub fn new(shape: &[usize], sym: &Symmetry) -> Basis {
        monoterm_and_linear(shape, sym)
    }

    /// Number of independent components.
    pub fn len(&self) -> usize {
        self.independent.len()
    }

    /// Whether every component vanishes.
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }

    /// Row-major position of an index tuple.
    pub fn flat(&self, ix: &[usize]) -> usize {
        flatten(&self.shape, ix)
    }

    /// How a component is rebuilt (constant coefficients).
    pub fn lookup(&self, ix: &[usize]) -> &[(i64, usize)] {
        &self.rebuild[self.flat(ix)]
    }

    /// The position of a tuple among the independent components.
    pub fn position(&self, ix: &[usize]) -> Option<usize> {
        self.independent.iter().position(|t| t == ix)
    }

    /// Every component as a node, from the independent components' nodes.
    pub fn rebuild_nodes(&self, arena: &mut Arena, values: &[NodeId]) -> Vec<NodeId> {
        let mut out: Vec<NodeId> = self
            .rebuild
            .iter()
            .map(|terms| {
                let parts: Vec<NodeId> = terms
                    .iter()
                    .map(|&(c, i)| arena.scale(Q::from(c), values[i]))
                    .collect();
                arena.add(&parts)
            })
            .collect();
        for (f, terms) in &self.weighted {
            let parts: Vec<NodeId> = terms
                .iter()
                .map(|&(w, i)| arena.mul(&[w, values[i]]))
                .collect();
            out[*f] = arena.add(&parts);
        }
        out
    }

    /// Every component as a number, from the independent values (`weight` evaluates the
    /// weights of `weighted` components).
    pub fn rebuild_f64(&self, values: &[f64], mut weight: impl FnMut(NodeId) -> f64) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .rebuild
            .iter()
            .map(|terms| terms.iter().map(|&(c, i)| c as f64 * values[i]).sum())
            .collect();
        for (f, terms) in &self.weighted {
            out[*f] = terms.iter().map(|&(w, i)| weight(w) * values[i]).sum();
        }
        out
    }
}

/// Orbits under the monoterm group, then linear (cyclic) identities eliminated.
pub(super) fn monoterm_and_linear(shape: &[usize], sym: &Symmetry) -> Basis {
    let n: usize = shape.iter().product();
    if sym.zero {
        return Basis {
            shape: shape.to_vec(),
            independent: vec![],
            rebuild: vec![vec![]; n],
            weighted: vec![],
        };
    }
    let (comp, reps) = orbits(shape, sym);
    let rows = cyclic_rows(shape, sym, &comp);
    let pivots = reduce(rows);
    assemble(shape, &comp, &reps, &pivots)
}

/// For every component, `Some((sign, representative))` or `None` where it vanishes (by a
/// sign conflict in its orbit or a detected zero), and the representatives (the least flat
/// position of each orbit) in order.
type Orbits = (Vec<Option<(i64, usize)>>, Vec<usize>);

/// The orbits of the components under the monoterm symmetry group.
fn orbits(shape: &[usize], sym: &Symmetry) -> Orbits {
    let n: usize = shape.iter().product();
    let rank = shape.len();
    let group = sym.group();
    let zero: FxHashSet<usize> = sym.zeros.iter().copied().collect();
    // comp[f] = Some((sign, rep flat)) or None (vanishes).
    let mut comp: Vec<Option<(i64, usize)>> = vec![None; n];
    let mut done = vec![false; n];
    let mut reps: Vec<usize> = Vec::new();
    let mut t = vec![0; rank];
    let mut img = vec![0; rank];
    for f in 0..n {
        if done[f] {
            continue;
        }
        unflatten(shape, f, &mut t);
        let mut members: Vec<(usize, i64)> = Vec::new();
        let mut vanish = false;
        for e in &group.elements {
            e.apply_into(&t, &mut img);
            let g = flatten(shape, &img);
            let s = e.sign as i64;
            if let Some(&(_, s0)) = members.iter().find(|m| m.0 == g) {
                if s0 != s {
                    vanish = true;
                }
            } else {
                members.push((g, s));
            }
            if zero.contains(&g) {
                vanish = true;
            }
        }
        for &(g, s) in &members {
            done[g] = true;
            if !vanish {
                comp[g] = Some((s, reps.len()));
            }
        }
        if !vanish {
            // f is the least member: it was not done, and members are visited from f.
            reps.push(f);
        }
    }
    (comp, reps)
}

/// The cyclic identities as linear rows over the representatives, deduplicated.
fn cyclic_rows(
    shape: &[usize],
    sym: &Symmetry,
    comp: &[Option<(i64, usize)>],
) -> Vec<BTreeMap<usize, Q>> {
    let n: usize = shape.iter().product();
    let rank = shape.len();
    let mut t = vec![0; rank];
    let mut img = vec![0; rank];
    let mut rows: Vec<BTreeMap<usize, Q>> = Vec::new();
    let mut seen: FxHashSet<Vec<(usize, i64)>> = FxHashSet::default();
    for tri in &sym.cyclic {
        let c1 = SignedPerm::cycle3(rank, *tri);
        let c2 = c1.then(&c1);
        for f in 0..n {
            unflatten(shape, f, &mut t);
            let mut row: BTreeMap<usize, i64> = BTreeMap::new();
            for p in [None, Some(&c1), Some(&c2)] {
                let g = match p {
                    None => f,
                    Some(p) => {
                        p.apply_into(&t, &mut img);
                        flatten(shape, &img)
                    }
                };
                if let Some((s, r)) = comp[g] {
                    *row.entry(r).or_insert(0) += s;
                }
            }
            row.retain(|_, v| *v != 0);
            if row.is_empty() {
                continue;
            }
            let mut key: Vec<(usize, i64)> = row.into_iter().collect();
            if key[key.len() - 1].1 < 0 {
                for k in &mut key {
                    k.1 = -k.1;
                }
            }
            if seen.insert(key.clone()) {
                rows.push(key.into_iter().map(|(r, v)| (r, Q::from(v))).collect());
            }
        }
    }
    rows
}

/// The basis: independent representatives, dependent ones expressed through them with
/// integer coefficients, and every component's rebuild terms.
fn assemble(
    shape: &[usize],
    comp: &[Option<(i64, usize)>],
    reps: &[usize],
    pivots: &BTreeMap<usize, BTreeMap<usize, Q>>,
) -> Basis {
    let rank = shape.len();
    // Independent representatives and the expression of dependent ones.
    let mut dependent: FxHashMap<usize, Vec<(i64, usize)>> = FxHashMap::default();
    for (p, row) in pivots {
        let mut terms = Vec::new();
        let mut ok = true;
        for (c, v) in row {
            if c == p {
                continue;
            }
            let neg = -v.clone();
            match neg.to_i64_pair() {
                Some((num, 1)) => terms.push((num, *c)),
                _ => ok = false,
            }
        }
        if ok {
            dependent.insert(*p, terms);
        }
    }
    let mut position = vec![usize::MAX; reps.len()];
    let mut independent = Vec::new();
    for (r, &f) in reps.iter().enumerate() {
        if !dependent.contains_key(&r) {
            position[r] = independent.len();
            let mut ix = vec![0; rank];
            unflatten(shape, f, &mut ix);
            independent.push(ix);
        }
    }
    let expr_of = |r: usize| -> Vec<(i64, usize)> {
        match dependent.get(&r) {
            None => vec![(1, position[r])],
            Some(terms) => terms.iter().map(|&(k, c)| (k, position[c])).collect(),
        }
    };
    let rebuild = comp
        .iter()
        .map(|c| match c {
            None => vec![],
            Some((s, r)) => expr_of(*r).into_iter().map(|(k, i)| (k * s, i)).collect(),
        })
        .collect();
    Basis {
        shape: shape.to_vec(),
        independent,
        rebuild,
        weighted: vec![],
    }
}

/// Fully reduced row echelon form, pivoting on the largest column of each row. Returns pivot
/// column → row (pivot coefficient 1, no other pivot column present).
fn reduce(rows: Vec<BTreeMap<usize, Q>>) -> BTreeMap<usize, BTreeMap<usize, Q>> {
    let mut pivots: BTreeMap<usize, BTreeMap<usize, Q>> = BTreeMap::new();
    for mut row in rows {
        // Eliminate existing pivots.
        loop {
            let hit = row.keys().copied().find(|c| pivots.contains_key(c));
            let Some(c) = hit else { break };
            let k = row[&c].clone();
            let prow = &pivots[&c];
            for (cc, v) in prow {
                let e = row.entry(*cc).or_insert_with(Q::zero);
                *e += &(-(&k * v));
            }
            row.retain(|_, v| !v.is_zero());
        }
        let Some((&p, pv)) = row.iter().next_back() else {
            continue;
        };
        let inv = pv.pow(-1);
        for v in row.values_mut() {
            *v = &*v * &inv;
        }
        // Remove p from the other pivot rows.
        for prow in pivots.values_mut() {
            if let Some(k) = prow.get(&p).cloned() {
                for (cc, v) in &row {
                    let e = prow.entry(*cc).or_insert_with(Q::zero);
                    *e += &(-(&k * v));
                }
                prow.retain(|_, v| !v.is_zero());
            }
        }
        pivots.insert(p, row);
    }
    pivots
}

/// Solves the trace identities for some independent components, with metric weights.
pub(super) fn solve_traces(
    arena: &mut Arena,
    c: &Components,
    sym: &Symmetry,
    basis: &mut Basis,
    g: &Components,
    gi: &Components,
    opts: &DetectOptions,
) {
    let m = basis.len();
    if m == 0 {
        return;
    }
    let rows = trace_rows(arena, c, sym, basis, g, gi);
    if rows.is_empty() {
        return;
    }
    // Numeric values of the weights at a random point, for pivoting.
    let roots: Vec<NodeId> = rows.iter().flatten().copied().collect();
    let s = sample(
        arena,
        &roots,
        &DetectOptions {
            points: 1,
            exact: false,
            ..opts.clone()
        },
    );
    let Some(vals) = s.vals.first() else { return };
    let cols = m;
    let num: Vec<Vec<f64>> = rows
        .iter()
        .enumerate()
        .map(|(r, _)| (0..cols).map(|k| vals[r * cols + k]).collect())
        .collect();
    let (sym_rows, pivot_cols) = eliminate(arena, rows, num, cols);
    if pivot_cols.is_empty() {
        return;
    }
    let (free_cols, new_pos, solved) = solve_pivots(arena, &sym_rows, &pivot_cols, cols);
    rewrite_basis(arena, basis, &solved, &free_cols, &new_pos);
}

/// The trace identities as rows of weight nodes over the independent components.
fn trace_rows(
    arena: &mut Arena,
    c: &Components,
    sym: &Symmetry,
    basis: &Basis,
    g: &Components,
    gi: &Components,
) -> Vec<Vec<NodeId>> {
    let n = g.shape.first().copied().unwrap_or(0);
    let m = basis.len();
    let mut rows: Vec<Vec<NodeId>> = Vec::new();
    let zero = arena.int(0);
    let mut seen: FxHashSet<Vec<NodeId>> = FxHashSet::default();
    for &(i, j) in &sym.traces {
        for f in 0..c.len() {
            let t = c.index(f);
            if t[i] != 0 || t[j] != 0 {
                continue;
            }
            let mut acc: Vec<Vec<NodeId>> = vec![Vec::new(); m];
            for k in 0..n {
                for l in 0..n {
                    let w = match (c.upper[i], c.upper[j]) {
                        (false, false) => gi.data[k * n + l],
                        (true, true) => g.data[k * n + l],
                        _ if k == l => arena.int(1),
                        _ => continue,
                    };
                    if arena.is_zero(w) {
                        continue;
                    }
                    let mut u = t.clone();
                    u[i] = k;
                    u[j] = l;
                    for &(coef, ind) in &basis.rebuild[flatten(&c.shape, &u)] {
                        let term = arena.scale(Q::from(coef), w);
                        acc[ind].push(term);
                    }
                }
            }
            let row: Vec<NodeId> = acc.iter().map(|v| arena.add(v)).collect();
            if row.iter().all(|&x| x == zero) {
                continue;
            }
            if seen.insert(row.clone()) {
                rows.push(row);
            }
        }
    }
    rows
}

/// Gaussian elimination of the weight rows, pivoted on their numeric values `num` and
/// carried out symbolically: the reduced rows and the `(row, column)` pivots.
fn eliminate(
    arena: &mut Arena,
    rows: Vec<Vec<NodeId>>,
    mut num: Vec<Vec<f64>>,
    cols: usize,
) -> (Vec<Vec<NodeId>>, Vec<(usize, usize)>) {
    let zero = arena.int(0);
    let mut sym_rows: Vec<Vec<NodeId>> = rows;
    // Gaussian elimination, numerically pivoted, symbolically carried out.
    let mut pivot_cols: Vec<(usize, usize)> = Vec::new(); // (row, col)
    let mut used_rows = vec![false; num.len()];
    let scale = num.iter().flatten().fold(0.0f64, |a, &b| a.max(b.abs()));
    for col in (0..cols).rev() {
        let mut best: Option<usize> = None;
        for r in 0..num.len() {
            if used_rows[r] {
                continue;
            }
            let better = match best {
                None => true,
                Some(b) => num[r][col].abs() > num[b][col].abs(),
            };
            if num[r][col].abs() > 1e-8 * scale && better {
                best = Some(r);
            }
        }
        let Some(pr) = best else { continue };
        used_rows[pr] = true;
        pivot_cols.push((pr, col));
        // Eliminate col from the other rows: row_r -= (a_rc / a_pc) row_p.
        let p_num = num[pr].clone();
        let p_sym = sym_rows[pr].clone();
        let inv = arena.powi(p_sym[col], -1);
        for r in 0..num.len() {
            if r == pr || num[r][col] == 0.0 && sym_rows[r][col] == zero {
                continue;
            }
            let f = num[r][col] / p_num[col];
            let fs = arena.mul(&[sym_rows[r][col], inv]);
            for k in 0..cols {
                num[r][k] -= f * p_num[k];
                let prod = arena.mul(&[fs, p_sym[k]]);
                sym_rows[r][k] = arena.sub(sym_rows[r][k], prod);
            }
            num[r][col] = 0.0;
            sym_rows[r][col] = zero;
        }
        if pivot_cols.len() >= cols {
            break;
        }
    }
    (sym_rows, pivot_cols)
}

/// Solved pivots: `x_c = Σ_k w_ck x_k` over the free columns; returns the free columns,
/// each old column's new position, and the solution of each pivot column.
type Solution = (
    Vec<usize>,
    Vec<usize>,
    FxHashMap<usize, Vec<(NodeId, usize)>>,
);

fn solve_pivots(
    arena: &mut Arena,
    sym_rows: &[Vec<NodeId>],
    pivot_cols: &[(usize, usize)],
    cols: usize,
) -> Solution {
    let zero = arena.int(0);
    // Each pivot row now reads a_pc x_c + Σ_free a_pk x_k = 0 with no other pivot column.
    let pivot_set: FxHashSet<usize> = pivot_cols.iter().map(|p| p.1).collect();
    let free_cols: Vec<usize> = (0..cols).filter(|k| !pivot_set.contains(k)).collect();
    let mut new_pos = vec![usize::MAX; cols];
    for (i, &k) in free_cols.iter().enumerate() {
        new_pos[k] = i;
    }
    // x_c = Σ_k w_ck x_k over free columns.
    let mut solved: FxHashMap<usize, Vec<(NodeId, usize)>> = FxHashMap::default();
    for &(r, col) in pivot_cols {
        let inv = arena.powi(sym_rows[r][col], -1);
        let mut terms = Vec::new();
        for &k in &free_cols {
            let a = sym_rows[r][k];
            if a == zero {
                continue;
            }
            let w = arena.mul(&[a, inv]);
            let w = arena.neg(w);
            terms.push((w, new_pos[k]));
        }
        solved.insert(col, terms);
    }
    (free_cols, new_pos, solved)
}

/// Rewrites the basis: components that used a solved column get weighted rebuilds.
fn rewrite_basis(
    arena: &mut Arena,
    basis: &mut Basis,
    solved: &FxHashMap<usize, Vec<(NodeId, usize)>>,
    free_cols: &[usize],
    new_pos: &[usize],
) {
    // Rewrite the basis.
    let old = std::mem::take(&mut basis.rebuild);
    let mut rebuild = Vec::with_capacity(old.len());
    let mut weighted = Vec::new();
    for (f, terms) in old.into_iter().enumerate() {
        if terms.iter().any(|(_, i)| solved.contains_key(i)) {
            let mut acc: BTreeMap<usize, Vec<NodeId>> = BTreeMap::new();
            for (coef, i) in terms {
                match solved.get(&i) {
                    None => acc.entry(new_pos[i]).or_default().push(arena.int(coef)),
                    Some(ws) => {
                        for &(w, k) in ws {
                            let t = arena.scale(Q::from(coef), w);
                            acc.entry(k).or_default().push(t);
                        }
                    }
                }
            }
            let mut ws: Vec<(NodeId, usize)> = Vec::new();
            for (k, v) in acc {
                let w = arena.add(&v);
                if !arena.is_zero(w) {
                    ws.push((w, k));
                }
            }
            weighted.push((f, ws));
            rebuild.push(vec![]);
        } else {
            rebuild.push(
                terms
                    .into_iter()
                    .map(|(coef, i)| (coef, new_pos[i]))
                    .collect(),
            );
        }
    }
    basis.independent = free_cols
        .iter()
        .map(|&k| basis.independent[k].clone())
        .collect();
    basis.rebuild = rebuild;
    basis.weighted = weighted;
}
