//! Explicit components: tensor expressions expanded in a chart into arrays of arena nodes.
//!
//! Invariant: the components are ordinary nodes of the caller's [`Arena`], the same ones the
//! code generator and the evaluator use. Expansion follows the tree as written: a product is a
//! left-to-right contraction in which a summed index is summed as soon as its second factor
//! arrives, and a negation of it is the sign of its coefficient; a negated sum is the sum,
//! negated. So `1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)` builds, node for node, what a
//! hand-written loop `Σ_d g^ad · ½(∂_b g_dc + ∂_c g_db − ∂_d g_bc)` builds, and `-(1 - 2 M / r)`
//! is `−1 · (1 − 2M/r)`, sharing the sum with `1 / (1 - 2 M / r)`. Derivatives are
//! [`Arena::diff`]'s, memoised per node, so ∂g is shared by every formula that uses it.

pub use super::components::{flatten, unflatten, Bindings, Components};
use super::context::{Context, HeadId, HeadKind, Role};
use super::error::{components, TensorError};
use super::expr::{Idx, TensorExpr, Tree};
use super::indices::free_indices;
use crate::expr::{Arena, NodeId, SymId};
use crate::source::Span;
use rustc_hash::FxHashMap;

/// Expands an expression into all its components (slots in the order of [`TensorExpr::free`]).
///
/// # Example
/// ```
/// use cas::tensor::{expand, Bindings, Components, Context, TensorExpr};
/// use cas::{Arena, SymKind};
/// let mut arena = Arena::new();
/// let coords: Vec<_> = (0..2).map(|i| arena.new_symbol(format!("x{i}"), SymKind::Coord(i))).collect();
/// let ctx = Context::spacetime(2);
/// let bindings = Bindings::new(coords);
/// let e = TensorExpr::parse("d_b x^a", &ctx).unwrap();
/// let c = expand(&mut arena, &ctx, &bindings, &e).unwrap();
/// let one = arena.int(1);
/// assert_eq!(c.get(&[1, 1]), one); // ∂_1 x^1 = 1, with slots (a, b)
/// ```
pub fn expand(
    arena: &mut Arena,
    ctx: &Context,
    bindings: &Bindings,
    e: &TensorExpr,
) -> Result<Components, TensorError> {
    let mut ex = Expander::new(arena, ctx, bindings);
    let mut asg = Asg::default();
    let t = ex.value(e.tree(), &mut asg, false)?;
    let order: Vec<char> = e.free().iter().map(|i| i.letter).collect();
    let data = t.reorder(&order);
    let shape = e.free().iter().map(|i| ctx.kind(i.kind).dim).collect();
    let upper = e.free().iter().map(|i| i.upper).collect();
    Ok(Components::new(shape, upper, data))
}

/// Expands only the components at the given index tuples (in the order of
/// [`TensorExpr::free`]).
pub fn expand_at(
    arena: &mut Arena,
    ctx: &Context,
    bindings: &Bindings,
    e: &TensorExpr,
    tuples: &[Vec<usize>],
) -> Result<Vec<NodeId>, TensorError> {
    let mut ex = Expander::new(arena, ctx, bindings);
    let mut out = Vec::with_capacity(tuples.len());
    for t in tuples {
        let fits = t.len() == e.rank()
            && e.free()
                .iter()
                .zip(t)
                .all(|(i, &v)| v < ctx.kind(i.kind).dim);
        if !fits {
            return Err(components(
                e.span(),
                format!(
                    "index tuple {t:?} does not fit the {} free indices of the expression",
                    e.rank()
                ),
            ));
        }
        let mut asg = Asg::default();
        for (i, &v) in e.free().iter().zip(t) {
            asg.set(i.letter, v);
        }
        let tab = ex.value(e.tree(), &mut asg, false)?;
        out.push(tab.data.first().copied().unwrap_or_else(|| ex.arena.int(0)));
    }
    Ok(out)
}

/// Letter assignments.
#[derive(Clone)]
struct Asg {
    v: [u16; 128],
}

impl Default for Asg {
    fn default() -> Self {
        Asg { v: [u16::MAX; 128] }
    }
}

impl Asg {
    fn get(&self, c: char) -> Option<usize> {
        let x = self.v[(c as usize) & 127];
        (x != u16::MAX).then_some(x as usize)
    }
    fn set(&mut self, c: char, v: usize) {
        self.v[(c as usize) & 127] = v as u16;
    }
    fn unset(&mut self, c: char) {
        self.v[(c as usize) & 127] = u16::MAX;
    }
    /// Puts back an assignment read with `get`.
    fn restore(&mut self, c: char, v: Option<usize>) {
        match v {
            Some(v) => self.set(c, v),
            None => self.unset(c),
        }
    }
}

/// Components over some letters, row-major in `letters` order.
struct Table {
    letters: Vec<char>,
    dims: Vec<usize>,
    data: Vec<NodeId>,
}

impl Table {
    fn scalar(id: NodeId) -> Table {
        Table {
            letters: vec![],
            dims: vec![],
            data: vec![id],
        }
    }

    /// The data with letters in `order` (a permutation of `letters`).
    fn reorder(&self, order: &[char]) -> Vec<NodeId> {
        if order == self.letters.as_slice() {
            return self.data.clone();
        }
        let pos: Vec<usize> = order
            .iter()
            .map(|c| self.letters.iter().position(|l| l == c).unwrap_or(0))
            .collect();
        let dims: Vec<usize> = pos.iter().map(|&p| self.dims[p]).collect();
        let n: usize = dims.iter().product();
        let mut out = Vec::with_capacity(n);
        let mut ix = vec![0; dims.len()];
        let mut src = vec![0; self.dims.len()];
        for flat in 0..n {
            unflatten(&dims, flat, &mut ix);
            for (k, &p) in pos.iter().enumerate() {
                src[p] = ix[k];
            }
            out.push(self.data[flatten(&self.dims, &src)]);
        }
        out
    }
}

struct Expander<'a> {
    arena: &'a mut Arena,
    ctx: &'a Context,
    bindings: &'a Bindings,
    free_memo: FxHashMap<*const Tree, Vec<Idx>>,
}

impl<'a> Expander<'a> {
    fn new(arena: &'a mut Arena, ctx: &'a Context, bindings: &'a Bindings) -> Expander<'a> {
        Expander {
            arena,
            ctx,
            bindings,
            free_memo: FxHashMap::default(),
        }
    }

    fn free(&mut self, t: &Tree) -> Result<Vec<Idx>, TensorError> {
        let key = t as *const Tree;
        if let Some(f) = self.free_memo.get(&key) {
            return Ok(f.clone());
        }
        let f = free_indices(t, self.ctx)?;
        self.free_memo.insert(key, f.clone());
        Ok(f)
    }

    fn signed(&mut self, x: NodeId, neg: bool) -> NodeId {
        if neg {
            self.arena.neg(x)
        } else {
            x
        }
    }

    fn coordinate(
        &self,
        kind: super::context::KindId,
        v: usize,
        span: Span,
    ) -> Result<SymId, TensorError> {
        let k = self.ctx.kind(kind);
        k.coords
            .as_ref()
            .and_then(|c| c.get(v))
            .and_then(|&i| self.bindings.coords.get(i))
            .copied()
            .ok_or_else(|| {
                components(
                    span,
                    format!(
                        "the chart has no coordinate for value {v} of the index kind `{}`",
                        k.name
                    ),
                )
            })
    }

    /// One component of a head.
    fn component(&mut self, head: HeadId, ix: &[usize], span: Span) -> Result<NodeId, TensorError> {
        let h = self.ctx.head(head);
        Ok(match h.kind {
            HeadKind::Delta => self.arena.int(i64::from(ix[0] == ix[1])),
            HeadKind::Flat => {
                let role = self.ctx.kind(h.slots[0].kind).role;
                let v = if ix[0] != ix[1] {
                    0
                } else if ix[0] == 0 && role == Role::Spacetime {
                    -1
                } else {
                    1
                };
                self.arena.int(v)
            }
            HeadKind::Coordinates if self.bindings.get(head).is_none() => {
                let s = self.coordinate(h.slots[0].kind, ix[0], span)?;
                self.arena.sym(s)
            }
            _ => match self.bindings.get(head) {
                Some(c) => {
                    if c.shape.len() != ix.len() || ix.iter().zip(&c.shape).any(|(i, d)| i >= d) {
                        return Err(components(
                            span,
                            format!(
                                "the components of `{}` do not have the shape of its slots",
                                h.name
                            ),
                        ));
                    }
                    c.get(ix)
                }
                None => {
                    return Err(components(
                        span,
                        format!("tensor `{}` has no components in this chart", h.name),
                    ))
                }
            },
        })
    }

    fn dim(&self, i: &Idx) -> usize {
        self.ctx.kind(i.kind).dim
    }

    /// The components of `t` under the assignment `asg`, negated if `neg`.
    fn value(&mut self, t: &Tree, asg: &mut Asg, neg: bool) -> Result<Table, TensorError> {
        match t {
            Tree::Num(q) => {
                let q = if neg { -q.clone() } else { q.clone() };
                Ok(Table::scalar(self.arena.num(q)))
            }
            Tree::Atom {
                head,
                indices,
                span,
            } => self.atom(*head, indices, *span, asg, neg),
            Tree::Neg(a) => self.value(a, asg, !neg),
            Tree::Sum(terms) => self.sum(terms, asg, neg),
            Tree::Product(factors) => self.product(factors, asg, neg),
            Tree::Pow(b, q) => {
                let mut fresh = Asg::default();
                let x = self.value(b, &mut fresh, false)?.data[0];
                let p = self.arena.pow(x, q.clone());
                Ok(Table::scalar(self.signed(p, neg)))
            }
            Tree::Call(f, a) => {
                let mut fresh = Asg::default();
                let x = self.value(a, &mut fresh, false)?.data[0];
                let c = self.arena.call(*f, x);
                Ok(Table::scalar(self.signed(c, neg)))
            }
            Tree::Deriv { index, arg } => self.derivative(index, arg, asg, neg),
        }
    }

    /// A sum: the terms' components added component by component.
    fn sum(
        &mut self,
        terms: &[(bool, Tree)],
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        // A negated sum is the sum, negated: the arena keeps `-S` one term, so `S` stays
        // shared with every other use of it.
        let mut tables = Vec::with_capacity(terms.len());
        for (sub, term) in terms {
            tables.push(self.value(term, asg, *sub)?);
        }
        if tables.is_empty() {
            return Ok(Table::scalar(self.arena.int(0)));
        }
        Ok(self.add_tables(&tables, neg))
    }

    /// Tables over the same letters added component by component, in the letter order of the
    /// first, each sum negated if `neg`.
    fn add_tables(&mut self, tables: &[Table], neg: bool) -> Table {
        let letters = tables[0].letters.clone();
        let dims = tables[0].dims.clone();
        let aligned: Vec<Vec<NodeId>> = tables.iter().map(|t| t.reorder(&letters)).collect();
        let n = aligned[0].len();
        let mut data = Vec::with_capacity(n);
        let mut parts = Vec::with_capacity(aligned.len());
        for k in 0..n {
            parts.clear();
            parts.extend(aligned.iter().map(|a| a[k]));
            let s = self.arena.add(&parts);
            data.push(self.signed(s, neg));
        }
        Table {
            letters,
            dims,
            data,
        }
    }

    /// A product, with the letters it sums unassigned while its factors are expanded.
    fn product(
        &mut self,
        factors: &[(bool, Tree)],
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        // Letters summed by this product shadow any outer assignment.
        let mut groups = Vec::with_capacity(factors.len());
        for (_, f) in factors {
            groups.push(self.free(f)?);
        }
        let dummies = repeated(&groups);
        let saved: Vec<(char, Option<usize>)> = dummies.iter().map(|&c| (c, asg.get(c))).collect();
        for &c in &dummies {
            asg.unset(c);
        }
        let result = self.multiply(factors, asg, neg);
        for (c, v) in saved {
            asg.restore(c, v);
        }
        result
    }

    /// The factors' tables contracted left to right, starting from the sign.
    fn multiply(
        &mut self,
        factors: &[(bool, Tree)],
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        let sign = self.arena.int(if neg { -1 } else { 1 });
        let mut acc = Table::scalar(sign);
        for (div, f) in factors {
            let t = self.value(f, asg, false)?;
            let t = if *div {
                let x = t.data[0];
                Table::scalar(self.arena.powi(x, -1))
            } else {
                t
            };
            acc = self.contract(&acc, &t);
        }
        Ok(acc)
    }

    /// `∂_index arg`: at the value assigned to the index letter, or over all its values,
    /// summed when `arg` contracts the letter and as a new first letter otherwise.
    fn derivative(
        &mut self,
        index: &Idx,
        arg: &Tree,
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        let fa = self.free(arg)?;
        let contracted = fa.iter().any(|i| i.letter == index.letter);
        let saved = asg.get(index.letter);
        if let (false, Some(v)) = (contracted, saved) {
            return self.derivative_at(index, v, arg, asg, neg);
        }
        let parts = self.derivatives_by_value(index, arg, asg);
        asg.restore(index.letter, saved);
        let parts = parts?;
        if contracted {
            Ok(self.add_tables(&parts, neg))
        } else {
            Ok(self.stack_tables(index, &parts, neg))
        }
    }

    /// `∂_v arg` for the assigned value `v` of the index letter.
    fn derivative_at(
        &mut self,
        index: &Idx,
        v: usize,
        arg: &Tree,
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        let x = self.coordinate(index.kind, v, index.span)?;
        let t = self.value(arg, asg, false)?;
        let data = t
            .data
            .iter()
            .map(|&c| {
                let d = self.arena.diff(c, x);
                self.signed(d, neg)
            })
            .collect();
        Ok(Table {
            letters: t.letters,
            dims: t.dims,
            data,
        })
    }

    /// `∂_v arg` for every value `v` of the index, with the index letter set to `v` while `arg`
    /// is expanded (the caller restores the letter).
    fn derivatives_by_value(
        &mut self,
        index: &Idx,
        arg: &Tree,
        asg: &mut Asg,
    ) -> Result<Vec<Table>, TensorError> {
        let n = self.dim(index);
        let mut parts: Vec<Table> = Vec::with_capacity(n);
        for v in 0..n {
            asg.set(index.letter, v);
            let x = self.coordinate(index.kind, v, index.span)?;
            let t = self.value(arg, asg, false)?;
            let data = t.data.iter().map(|&c| self.arena.diff(c, x)).collect();
            parts.push(Table {
                letters: t.letters,
                dims: t.dims,
                data,
            });
        }
        Ok(parts)
    }

    /// One table per value of `index`, stacked along `index` as the new first letter, each
    /// component negated if `neg`.
    fn stack_tables(&mut self, index: &Idx, parts: &[Table], neg: bool) -> Table {
        let n = self.dim(index);
        let letters = parts[0].letters.clone();
        let dims = parts[0].dims.clone();
        let aligned: Vec<Vec<NodeId>> = parts.iter().map(|t| t.reorder(&letters)).collect();
        let mut out_letters = vec![index.letter];
        out_letters.extend(letters.iter().copied());
        let mut out_dims = vec![n];
        out_dims.extend(dims.iter().copied());
        let mut data = Vec::with_capacity(n * aligned[0].len());
        for a in &aligned {
            for &c in a {
                data.push(self.signed(c, neg));
            }
        }
        Table {
            letters: out_letters,
            dims: out_dims,
            data,
        }
    }

    fn atom(
        &mut self,
        head: HeadId,
        indices: &[Idx],
        span: Span,
        asg: &mut Asg,
        neg: bool,
    ) -> Result<Table, TensorError> {
        // Letters repeated inside the atom are traced over, whatever the outer assignment.
        let mut out_letters: Vec<char> = Vec::new();
        let mut out_dims: Vec<usize> = Vec::new();
        let mut traced: Vec<char> = Vec::new();
        for i in indices {
            let count = indices.iter().filter(|j| j.letter == i.letter).count();
            if count >= 2 {
                if !traced.contains(&i.letter) {
                    traced.push(i.letter);
                }
            } else if asg.get(i.letter).is_none() && !out_letters.contains(&i.letter) {
                out_letters.push(i.letter);
                out_dims.push(self.dim(i));
            }
        }
        let traced_dims: Vec<usize> = traced
            .iter()
            .map(|c| {
                indices
                    .iter()
                    .find(|i| i.letter == *c)
                    .map_or(0, |i| self.dim(i))
            })
            .collect();
        let n: usize = out_dims.iter().product();
        let m: usize = traced_dims.iter().product();
        let mut data = Vec::with_capacity(n);
        let mut oix = vec![0; out_dims.len()];
        let mut tix = vec![0; traced_dims.len()];
        let mut ix = vec![0; indices.len()];
        let mut terms = Vec::new();
        for flat in 0..n {
            unflatten(&out_dims, flat, &mut oix);
            terms.clear();
            for tflat in 0..m {
                unflatten(&traced_dims, tflat, &mut tix);
                for (k, i) in indices.iter().enumerate() {
                    ix[k] = if let Some(p) = traced.iter().position(|c| *c == i.letter) {
                        tix[p]
                    } else if let Some(p) = out_letters.iter().position(|c| *c == i.letter) {
                        oix[p]
                    } else {
                        asg.get(i.letter).unwrap_or(0)
                    };
                }
                let c = self.component(head, &ix, span)?;
                terms.push(c);
            }
            let v = if terms.len() == 1 {
                terms[0]
            } else {
                self.arena.add(&terms)
            };
            data.push(self.signed(v, neg));
        }
        Ok(Table {
            letters: out_letters,
            dims: out_dims,
            data,
        })
    }

    /// `a ⊗ b`, summing over the letters they share.
    fn contract(&mut self, a: &Table, b: &Table) -> Table {
        let shared: Vec<char> = a
            .letters
            .iter()
            .copied()
            .filter(|c| b.letters.contains(c))
            .collect();
        let mut letters = Vec::new();
        let mut dims = Vec::new();
        for (k, &c) in a.letters.iter().enumerate() {
            if !shared.contains(&c) {
                letters.push(c);
                dims.push(a.dims[k]);
            }
        }
        for (k, &c) in b.letters.iter().enumerate() {
            if !shared.contains(&c) {
                letters.push(c);
                dims.push(b.dims[k]);
            }
        }
        let sdims: Vec<usize> = shared
            .iter()
            .map(|c| a.dims[a.letters.iter().position(|l| l == c).unwrap_or(0)])
            .collect();
        // Where each letter of a and b comes from: (result position) or (shared position).
        let src = |t: &Table| -> Vec<(bool, usize)> {
            t.letters
                .iter()
                .map(|c| match shared.iter().position(|s| s == c) {
                    Some(p) => (true, p),
                    None => (false, letters.iter().position(|l| l == c).unwrap_or(0)),
                })
                .collect()
        };
        let (sa, sb) = (src(a), src(b));
        let n: usize = dims.iter().product();
        let m: usize = sdims.iter().product();
        let mut data = Vec::with_capacity(n);
        let mut rix = vec![0; dims.len()];
        let mut six = vec![0; sdims.len()];
        let mut aix = vec![0; a.letters.len()];
        let mut bix = vec![0; b.letters.len()];
        let mut terms = Vec::new();
        for flat in 0..n {
            unflatten(&dims, flat, &mut rix);
            terms.clear();
            for sflat in 0..m {
                unflatten(&sdims, sflat, &mut six);
                for (k, &(s, p)) in sa.iter().enumerate() {
                    aix[k] = if s { six[p] } else { rix[p] };
                }
                for (k, &(s, p)) in sb.iter().enumerate() {
                    bix[k] = if s { six[p] } else { rix[p] };
                }
                let x = a.data[flatten(&a.dims, &aix)];
                let y = b.data[flatten(&b.dims, &bix)];
                if self.arena.is_zero(x) || self.arena.is_zero(y) {
                    continue;
                }
                terms.push(self.arena.mul(&[x, y]));
            }
            let v = match terms.len() {
                0 => self.arena.int(0),
                1 => terms[0],
                _ => self.arena.add(&terms),
            };
            data.push(v);
        }
        Table {
            letters,
            dims,
            data,
        }
    }
}

/// Letters occurring in two of the groups (the summed indices of a product).
fn repeated(groups: &[Vec<Idx>]) -> Vec<char> {
    let mut seen: Vec<char> = Vec::new();
    let mut out = Vec::new();
    for g in groups {
        for i in g {
            if seen.contains(&i.letter) {
                if !out.contains(&i.letter) {
                    out.push(i.letter);
                }
            } else {
                seen.push(i.letter);
            }
        }
    }
    out
}
