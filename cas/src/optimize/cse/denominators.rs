//! Sharing of divisions: dividing by a base through the square root the program already
//! divides by, and finding the bases that several products divide by (whose reciprocal the
//! lowering may compute once).

use super::ir::{merge_factors, Ir, IrGraph, IrId};
use crate::expr::rational::Q;
use rustc_hash::{FxHashMap, FxHashSet};

impl IrGraph {
    /// Where a program divides by `√b` anyway, divides by `b` as `(√b)²` too
    /// (`b^-n = (1/√b)^(2n)`: multiplications by a reciprocal already computed instead of
    /// another division).
    pub(super) fn divide_by_roots(&mut self, outs: &[IrId]) {
        let live = self.live(outs);
        let mut inverted_root: FxHashMap<IrId, IrId> = FxHashMap::default();
        for (i, ir) in self.nodes.iter().enumerate() {
            if let (true, Ir::Prod(fs)) = (live[i], ir) {
                for &(b, e) in fs {
                    if let (true, Ir::Root(base, f)) = (e < 0, &self.nodes[b as usize]) {
                        if *f == Q::new(1, 2) {
                            inverted_root.insert(*base, b);
                        }
                    }
                }
            }
        }
        if inverted_root.is_empty() {
            return;
        }
        self.root_of = inverted_root.clone();
        for i in 0..self.nodes.len() {
            if !live[i] {
                continue;
            }
            let Ir::Prod(fs) = &self.nodes[i] else {
                continue;
            };
            if !fs
                .iter()
                .any(|(b, e)| *e < 0 && inverted_root.contains_key(b))
            {
                continue;
            }
            let nf = fs
                .iter()
                .map(|&(b, e)| match inverted_root.get(&b) {
                    Some(&root) if e < 0 => (root, 2 * e),
                    _ => (b, e),
                })
                .collect();
            self.nodes[i] = Ir::Prod(merge_factors(nf));
        }
    }

    /// Bases that occur with a negative exponent in two or more live products.
    pub(super) fn shared_denominators(&self, outs: &[IrId]) -> FxHashSet<IrId> {
        let live = self.live(outs);
        let mut count: FxHashMap<IrId, u32> = FxHashMap::default();
        for (i, ir) in self.nodes.iter().enumerate() {
            if let (true, Ir::Prod(fs)) = (live[i], ir) {
                for &(b, e) in fs {
                    if e < 0 {
                        *count.entry(b).or_default() += 1;
                    }
                }
            }
        }
        count
            .into_iter()
            .filter(|&(_, n)| n >= 2)
            .map(|(b, _)| b)
            .collect()
    }
}
