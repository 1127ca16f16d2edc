//! Local rewrites of the intermediate form that let numeric coefficients meet and fold.
//!
//! Run between the global steps of [`compile`](super::compile): constants leave products,
//! scaled terms give their factor to their sum, nested scales multiply, and sums and
//! products used only once merge into their parent, so that value numbering and pair
//! extraction see operands in their simplest shape.

use super::ir::{merge_factors, merge_terms, use_of, Ir, IrGraph, IrId};
use crate::expr::rational::Q;

impl IrGraph {
    /// Local rewrites to a fixpoint, so that numeric coefficients meet and fold:
    /// constants leave products (`Π (c t) = c Π t`), scaled terms give their factor to the
    /// sum (`k (c t) = (k c) t`), nested scales multiply, and a sum or scale used only once
    /// is merged into its parent sum (`a + 2 (b + c) = a + 2b + 2c`).
    pub(super) fn normalize(&mut self, outs: &[IrId]) {
        for _ in 0..8 {
            let uses = self.use_counts(outs);
            let mut changed = false;
            for i in 0..self.nodes.len() {
                if uses[i] == 0 {
                    continue;
                }
                changed |= self.normalize_node(i, &uses);
            }
            if !changed {
                break;
            }
        }
    }

    /// One rewrite of node `i` by its kind; whether it changed.
    fn normalize_node(&mut self, i: usize, uses: &[u32]) -> bool {
        let pre = self.prelude[i];
        match self.nodes[i].clone() {
            Ir::Prod(fs) => self.fold_product(i, fs, uses, pre),
            Ir::Scale(c, t) => self.fold_scale(i, c, t, uses),
            Ir::Sum(k, terms) if k.is_zero() && terms.len() == 1 => {
                let (t, q) = terms[0].clone();
                self.nodes[i] = self.scaled(q, t);
                true
            }
            Ir::Sum(k, terms) => self.fold_sum(i, k, terms, uses),
            _ => false,
        }
    }

    /// `q · t` as a node: `t` itself when `q` is one, else a scale.
    fn scaled(&self, q: Q, t: IrId) -> Ir {
        if q.is_one() {
            self.nodes[t as usize].clone()
        } else {
            Ir::Scale(q, t)
        }
    }

    /// Product `i` with the constants of scaled factors pulled out in front
    /// (`Π (c t) = c Π t`) and single-use products (and inverted quotients) merged in.
    fn fold_product(&mut self, i: usize, fs: Vec<(IrId, i32)>, uses: &[u32], pre: bool) -> bool {
        let mut c = Q::one();
        let mut any = false;
        let mut nf = Vec::with_capacity(fs.len());
        for (b, e) in fs {
            match &self.nodes[b as usize] {
                Ir::Scale(k, t) => {
                    c *= &k.pow(e);
                    nf.push((*t, e));
                    any = true;
                }
                // A product used only here merges into this one, and so
                // does an inverted quotient: `(a / b)^-1 = b / a`.
                Ir::Prod(inner)
                    if use_of(uses, b) == 1
                        || (e < 0 && inner.len() == 2 && inner.iter().any(|f| f.1 < 0)) =>
                {
                    nf.extend(inner.iter().map(|&(u, f)| (u, f * e)));
                    any = true;
                }
                _ => nf.push((b, e)),
            }
        }
        if any {
            let p = self.make_prod(merge_factors(nf), pre);
            self.nodes[i] = if c.is_one() {
                self.nodes[p as usize].clone()
            } else {
                Ir::Scale(c, p)
            };
        }
        any
    }

    /// Scale `i` = `c · t`: nested scales multiply, and a single-use product or sum takes
    /// the constant into itself.
    fn fold_scale(&mut self, i: usize, c: Q, t: IrId, uses: &[u32]) -> bool {
        match self.nodes[t as usize].clone() {
            Ir::Scale(d, u) => {
                self.nodes[i] = Ir::Scale(&c * &d, u);
                true
            }
            Ir::Prod(_) if use_of(uses, t) == 1 => {
                if let Some(np) = self.absorb_constant(t, &c, uses) {
                    self.nodes[i] = self.nodes[np as usize].clone();
                    true
                } else {
                    false
                }
            }
            Ir::Sum(k, terms) if use_of(uses, t) == 1 => {
                let terms = terms.into_iter().map(|(u, q)| (u, &q * &c)).collect();
                self.nodes[i] = Ir::Sum(&k * &c, terms);
                true
            }
            _ => false,
        }
    }

    /// Sum `i`: scaled terms give their factor to the sum, single-use sums and constants
    /// merge into it, and single-use products absorb a term's coefficient where that saves
    /// a multiplication.
    fn fold_sum(&mut self, i: usize, k: Q, terms: Vec<(IrId, Q)>, uses: &[u32]) -> bool {
        let mut nk = k.clone();
        let mut nt: Vec<(IrId, Q)> = Vec::with_capacity(terms.len());
        let mut any = false;
        for (t, q) in terms {
            match self.nodes[t as usize].clone() {
                Ir::Scale(c, u) => {
                    nt.push((u, &q * &c));
                    any = true;
                }
                Ir::Prod(_) if q.abs() != Q::one() && use_of(uses, t) == 1 => {
                    match self.absorb_constant(t, &q.abs(), uses) {
                        Some(np) => {
                            let sign = if q.is_negative() {
                                Q::from(-1)
                            } else {
                                Q::one()
                            };
                            nt.push((np, sign));
                            any = true;
                        }
                        None => nt.push((t, q)),
                    }
                }
                Ir::Sum(k2, inner) if use_of(uses, t) == 1 => {
                    nk += &(&k2 * &q);
                    nt.extend(inner.into_iter().map(|(u, c)| (u, &c * &q)));
                    any = true;
                }
                Ir::Const(c) => {
                    nk += &(&c * &q);
                    any = true;
                }
                _ => nt.push((t, q)),
            }
        }
        if any {
            let mut merged = merge_terms(nt);
            self.nodes[i] = match merged.len() {
                0 => Ir::Const(nk),
                1 if nk.is_zero() => {
                    let (t, q) = merged.pop().expect("one term");
                    self.scaled(q, t)
                }
                _ => Ir::Sum(nk, merged),
            };
        }
        any
    }

    /// that is a single-use sum with exponent 1 (`2 · x (a + b) = x (2a + 2b)`), so the
    /// constant meets the sum's own coefficients instead of costing a multiplication.
    fn absorb_constant(&mut self, p: IrId, c: &Q, uses: &[u32]) -> Option<IrId> {
        let Ir::Prod(fs) = self.nodes[p as usize].clone() else {
            return None;
        };
        let target = fs
            .iter()
            .find(|(b, e)| {
                *e == 1 && use_of(uses, *b) == 1 && matches!(self.nodes[*b as usize], Ir::Sum(..))
            })
            .map(|f| f.0);
        let b = target?;
        let Ir::Sum(k, terms) = self.nodes[b as usize].clone() else {
            return None;
        };
        let scaled: Vec<(IrId, Q)> = terms.iter().map(|(t, q)| (*t, q * c)).collect();
        // Worth it only if the scaled sum needs no more constant multiplications than the
        // sum did plus the one the scale itself costs.
        let groups = |ts: &[(IrId, Q)]| {
            let mut mags: Vec<Q> = ts
                .iter()
                .map(|x| x.1.abs())
                .filter(|m| !m.is_one())
                .collect();
            mags.sort();
            mags.dedup();
            mags.len()
        };
        if groups(&scaled) > groups(&terms) {
            return None;
        }
        // New nodes, never edits in place: use counts may be stale within a pass, and other
        // nodes may still refer to the old ones.
        let pre = self.prelude[p as usize];
        let sum = self.push(Ir::Sum(&k * c, scaled), pre);
        let factors = fs
            .into_iter()
            .map(|(f, e)| (if f == b { sum } else { f }, e))
            .collect();
        Some(self.push(Ir::Prod(factors), pre))
    }
}
