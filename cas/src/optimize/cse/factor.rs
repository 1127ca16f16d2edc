//! Factoring of sums: common factors are pulled out of sums recursively, greedily by the
//! most frequent factor (`a x + a y + z = a (x + y) + z`, also for denominators:
//! `p/D + q/D = (p + q)/D`).

use super::ir::{Ir, IrGraph, IrId};
use crate::expr::rational::Q;
use indexmap::IndexMap;
use rustc_hash::FxBuildHasher;

impl IrGraph {
    /// Pulls common factors out of sums: `a x + a y + z = a (x + y) + z`.
    pub(super) fn factor_sums(&mut self, outs: &[IrId]) {
        let live = self.live(outs);
        let sums: Vec<IrId> = (0..self.nodes.len() as IrId)
            .filter(|&i| live[i as usize] && matches!(self.nodes[i as usize], Ir::Sum(..)))
            .collect();
        for s in sums {
            let Ir::Sum(c, terms) = self.nodes[s as usize].clone() else {
                continue;
            };
            let pre = self.prelude[s as usize];
            let new_terms = self.factor_terms(terms, pre);
            self.nodes[s as usize] = Ir::Sum(c, new_terms);
        }
    }

    /// The factors of a term: its own for a product, else the term to the power one.
    fn factors_of(&self, t: IrId) -> Vec<(IrId, i32)> {
        match &self.nodes[t as usize] {
            Ir::Prod(fs) => fs.clone(),
            _ => vec![(t, 1)],
        }
    }

    /// `terms` with common factors pulled out, most frequent first, recursively.
    fn factor_terms(&mut self, mut terms: Vec<(IrId, Q)>, pre: bool) -> Vec<(IrId, Q)> {
        loop {
            if terms.len() < 2 {
                return terms;
            }
            // Count, per (base, sign of exponent), in how many terms it occurs.
            let mut count: IndexMap<(IrId, bool), usize, FxBuildHasher> = IndexMap::default();
            for (t, _) in &terms {
                for (b, e) in self.factors_of(*t) {
                    *count.entry((b, e > 0)).or_default() += 1;
                }
            }
            let best = count
                .iter()
                .filter(|(_, &n)| n >= 2)
                .max_by_key(|(&(b, pos), &n)| (n, pos, std::cmp::Reverse(b)));
            let Some((&(base, positive), _)) = best else {
                return terms;
            };
            // Pull out the smallest power of the base that the group shares.
            let sign = terms
                .iter()
                .filter_map(|(t, _)| {
                    self.factors_of(*t)
                        .into_iter()
                        .find(|f| f.0 == base && (f.1 > 0) == positive)
                        .map(|f| f.1)
                })
                .min_by_key(|e| e.unsigned_abs())
                .unwrap_or(if positive { 1 } else { -1 });
            let mut inner = Vec::new();
            let mut rest = Vec::new();
            for (t, c) in terms {
                let mut fs = self.factors_of(t);
                if let Some(f) = fs.iter_mut().find(|f| f.0 == base && (f.1 > 0) == positive) {
                    f.1 -= sign;
                    fs.retain(|f| f.1 != 0);
                    let reduced = self.make_prod(fs, pre);
                    inner.push((reduced, c));
                } else {
                    rest.push((t, c));
                }
            }
            let inner = self.factor_terms(inner, pre);
            // Normalise the inner sum's overall coefficient out (keeps `2a x + 2a y` sharing).
            let k = inner[0].1.clone();
            let inv = k.pow(-1);
            let scaled: Vec<(IrId, Q)> = inner.into_iter().map(|(t, c)| (t, &c * &inv)).collect();
            let (constant, scaled) = split_constant(self, scaled);
            let inner_sum = self.make_sum(constant, scaled, pre);
            let prod = self.make_prod(vec![(base, sign), (inner_sum, 1)], pre);
            rest.push((prod, k));
            terms = rest;
        }
    }
}

/// Moves constant terms (`Const` operands) of a term list into a separate constant.
fn split_constant(g: &IrGraph, terms: Vec<(IrId, Q)>) -> (Q, Vec<(IrId, Q)>) {
    let mut c = Q::zero();
    let mut rest = Vec::with_capacity(terms.len());
    for (t, k) in terms {
        match &g.nodes[t as usize] {
            Ir::Const(q) => c += &(q * &k),
            _ => rest.push((t, k)),
        }
    }
    (c, rest)
}
