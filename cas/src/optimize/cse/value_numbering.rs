//! Global value numbering of the intermediate form: after the local rewrites, nodes that
//! have become equal (operands in canonical order, a sum and its negative) are made one.

use super::ir::{children, merge_factors, merge_terms, Ir, IrGraph, IrId};
use crate::expr::rational::Q;
use rustc_hash::FxHashMap;

impl IrGraph {
    /// Global value numbering of the live graph: every node's operands are replaced by their
    /// representatives and put in canonical order (sums by operand, coefficients of equal
    /// operands added; products by base, exponents added), and nodes that are then equal
    /// become one. A sum whose first operand has a negative coefficient is made the negation
    /// of the sum with that coefficient positive (`-a + b` is `-(a - b)`), so that a sum and
    /// its negative are one node (the negation is free: it folds into the parent). Rewrites
    /// `outs` to the representatives.
    pub(super) fn dedup(&mut self, outs: &mut [IrId]) {
        // Post-order from the outputs (children first).
        let n = self.nodes.len();
        let mut order = Vec::with_capacity(n);
        let mut state = vec![0u8; n];
        let mut stack: Vec<(IrId, bool)> = outs.iter().rev().map(|&o| (o, false)).collect();
        while let Some((id, expanded)) = stack.pop() {
            let i = id as usize;
            if expanded {
                if state[i] == 1 {
                    state[i] = 2;
                    order.push(id);
                }
                continue;
            }
            if state[i] != 0 {
                continue;
            }
            state[i] = 1;
            stack.push((id, true));
            for c in children(&self.nodes[i]).into_iter().rev() {
                if state[c as usize] == 0 {
                    stack.push((c, false));
                }
            }
        }
        let mut rep: Vec<IrId> = (0..n as IrId).collect();
        let mut seen: FxHashMap<Ir, IrId> = FxHashMap::default();
        for id in order {
            let i = id as usize;
            let r = |c: IrId| rep[c as usize];
            let node = match &self.nodes[i] {
                Ir::Sum(k, terms) => {
                    let merged =
                        merge_terms(terms.iter().map(|(c, q)| (r(*c), q.clone())).collect());
                    if merged.len() >= 2 && merged[0].1.is_negative() {
                        let neg: Vec<(IrId, Q)> =
                            merged.into_iter().map(|(c, q)| (c, -q)).collect();
                        let inner = Ir::Sum(-k.clone(), neg);
                        let pre = self.prelude[i];
                        let inner_id = match seen.get(&inner) {
                            Some(&e) => {
                                self.prelude[e as usize] |= pre;
                                e
                            }
                            None => {
                                let e = self.push(inner.clone(), pre);
                                seen.insert(inner, e);
                                rep.push(e);
                                e
                            }
                        };
                        Ir::Scale(Q::from(-1), inner_id)
                    } else {
                        Ir::Sum(k.clone(), merged)
                    }
                }
                Ir::Prod(fs) => {
                    Ir::Prod(merge_factors(fs.iter().map(|(c, e)| (r(*c), *e)).collect()))
                }
                Ir::Scale(q, t) => Ir::Scale(q.clone(), r(*t)),
                Ir::Root(t, q) => Ir::Root(r(*t), q.clone()),
                Ir::Call(f, t) => Ir::Call(*f, r(*t)),
                other => other.clone(),
            };
            match seen.get(&node) {
                Some(&e) => {
                    let pre = self.prelude[i];
                    self.prelude[e as usize] |= pre;
                    rep[i] = e;
                }
                None => {
                    self.nodes[i] = node.clone();
                    seen.insert(node, id);
                }
            }
        }
        for o in outs.iter_mut() {
            *o = rep[*o as usize];
        }
    }
}
