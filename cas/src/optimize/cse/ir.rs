//! The intermediate form of the optimiser: sums `c + Σ cᵢ tᵢ` and products `Π tᵢ^eᵢ` over
//! numbered operands, so that occurrence counts and parent-child links are explicit.
//!
//! [`IrGraph`] holds the nodes and which of them belong to the prelude; the passes in the
//! sibling files rewrite it in place. The helpers here put operand lists in canonical order.

use crate::expr::rational::Q;
use crate::expr::Func;
use rustc_hash::{FxHashMap, FxHashSet};

/// A node's number in the intermediate form.
pub(super) type IrId = u32;

/// The intermediate form: sums and products with explicit operand lists.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(super) enum Ir {
    /// The program's input number `k`.
    Input(usize),
    /// A rational constant.
    Const(Q),
    /// `constant + Σ c t`.
    Sum(Q, Vec<(IrId, Q)>),
    /// `Π t^e` with integer exponents.
    Prod(Vec<(IrId, i32)>),
    /// `c · t`.
    Scale(Q, IrId),
    /// `t^f` for a fractional `0 < f < 1`.
    Root(IrId, Q),
    /// A function of one operand.
    Call(Func, IrId),
}

/// The numbered nodes of the roots, as the optimiser's passes rewrite them.
pub(super) struct IrGraph {
    /// The nodes, each referring to its operands by number.
    pub(super) nodes: Vec<Ir>,
    /// Whether each node is computed once in the prelude (an implicit definition's value).
    pub(super) prelude: Vec<bool>,
    /// Bases whose square root the program divides by: `b → √b`, so that dividing by `b` is
    /// dividing by `(√b)²` ([`IrGraph::divide_by_roots`]).
    pub(super) root_of: FxHashMap<IrId, IrId>,
}

impl IrGraph {
    /// Appends `ir` as a new node (not shared: value numbering merges equal nodes later).
    pub(super) fn push(&mut self, ir: Ir, prelude: bool) -> IrId {
        self.nodes.push(ir);
        self.prelude.push(prelude);
        (self.nodes.len() - 1) as IrId
    }

    /// Ids reachable from `outs`.
    pub(super) fn live(&self, outs: &[IrId]) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        let mut stack: Vec<IrId> = outs.to_vec();
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut live[i as usize], true) {
                continue;
            }
            stack.extend(children(&self.nodes[i as usize]));
        }
        live
    }

    /// How many live parents (and outputs) use each node.
    pub(super) fn use_counts(&self, outs: &[IrId]) -> Vec<u32> {
        let live = self.live(outs);
        let mut uses = vec![0u32; self.nodes.len()];
        for (i, ir) in self.nodes.iter().enumerate() {
            if live[i] {
                for c in children(ir) {
                    uses[c as usize] += 1;
                }
            }
        }
        // An output counts once however many components it fills (`Γ^a_bc = Γ^a_cb` is one
        // value, not two uses of it).
        let mut seen = FxHashSet::default();
        for &o in outs {
            if seen.insert(o) {
                uses[o as usize] += 1;
            }
        }
        uses
    }

    /// The product of `fs` (sorted): the one base itself for `b¹`, one for no factors.
    pub(super) fn make_prod(&mut self, mut fs: Vec<(IrId, i32)>, pre: bool) -> IrId {
        fs.sort();
        match fs.as_slice() {
            [] => self.push(Ir::Const(Q::one()), pre),
            [(b, 1)] => *b,
            _ => self.push(Ir::Prod(fs), pre),
        }
    }

    /// The sum `c + Σ terms` (sorted): the one operand itself for `0 + 1·t`, a constant for no
    /// terms.
    pub(super) fn make_sum(&mut self, c: Q, mut terms: Vec<(IrId, Q)>, pre: bool) -> IrId {
        terms.sort_by_key(|t| t.0);
        if c.is_zero() && terms.len() == 1 && terms[0].1.is_one() {
            return terms[0].0;
        }
        if terms.is_empty() {
            return self.push(Ir::Const(c), pre);
        }
        self.push(Ir::Sum(c, terms), pre)
    }
}

/// A node's use count; nodes created after the count was taken count as shared.
pub(super) fn use_of(uses: &[u32], id: IrId) -> u32 {
    uses.get(id as usize).copied().unwrap_or(u32::MAX)
}

/// Sorts terms and adds the coefficients of equal operands, dropping zero coefficients.
pub(super) fn merge_terms(mut ts: Vec<(IrId, Q)>) -> Vec<(IrId, Q)> {
    ts.sort_by_key(|x| x.0);
    let mut merged: Vec<(IrId, Q)> = Vec::with_capacity(ts.len());
    for (t, q) in ts {
        match merged.last_mut() {
            Some(last) if last.0 == t => last.1 += &q,
            _ => merged.push((t, q)),
        }
    }
    merged.retain(|x| !x.1.is_zero());
    merged
}

/// Sorts factors and merges equal bases, dropping zero exponents.
pub(super) fn merge_factors(mut fs: Vec<(IrId, i32)>) -> Vec<(IrId, i32)> {
    fs.sort();
    let mut merged: Vec<(IrId, i32)> = Vec::with_capacity(fs.len());
    for (b, e) in fs {
        match merged.last_mut() {
            Some(last) if last.0 == b => last.1 += e,
            _ => merged.push((b, e)),
        }
    }
    merged.retain(|f| f.1 != 0);
    merged
}

/// The operands of a node.
pub(super) fn children(ir: &Ir) -> Vec<IrId> {
    match ir {
        Ir::Input(_) | Ir::Const(_) => vec![],
        Ir::Sum(_, t) => t.iter().map(|x| x.0).collect(),
        Ir::Prod(f) => f.iter().map(|x| x.0).collect(),
        Ir::Scale(_, t) | Ir::Root(t, _) | Ir::Call(_, t) => vec![*t],
    }
}
