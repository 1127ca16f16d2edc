//! Extraction of shared sub-sums and sub-products under associativity and commutativity:
//! operand pairs that occur together in two or more sums (`a+b` in `a+b+c` and `a+b+d`,
//! also scaled: `2a+2b`) or products (`x y` in `x y z` and `w x y`; `x/y` with `y/x`; `x y`
//! with `x² y²`) become one node, most frequent pair first. Only pairs are counted; larger
//! shared subsets arise by repetition, since an extracted pair is an operand like any other.

use super::ir::{Ir, IrGraph, IrId};
use crate::expr::rational::Q;
use rustc_hash::FxHashMap;
use std::collections::BinaryHeap;

impl IrGraph {
    /// Greedy extraction of operand pairs shared by two or more sums, then by two or more
    /// products.
    pub(super) fn extract_pairs(&mut self, outs: &[IrId]) {
        let live = self.live(outs);
        let sums: Vec<usize> = (0..self.nodes.len())
            .filter(|&i| live[i] && matches!(&self.nodes[i], Ir::Sum(_, t) if t.len() > 2))
            .collect();
        self.extract_sum_pairs(&sums);
        let live = self.live(outs);
        let prods: Vec<usize> = (0..self.nodes.len())
            .filter(|&i| live[i] && matches!(&self.nodes[i], Ir::Prod(f) if f.len() > 2))
            .collect();
        self.extract_prod_pairs(&prods);
    }

    /// Extracts operand pairs (with their coefficient ratio) shared by two or more of `sums`.
    fn extract_sum_pairs(&mut self, sums: &[usize]) {
        type Key = (IrId, IrId, Q);
        let key_of = |a: &(IrId, Q), b: &(IrId, Q)| -> (Key, Q) {
            let (a, b) = if a.0 < b.0 { (a, b) } else { (b, a) };
            ((a.0, b.0, &b.1 * &a.1.pow(-1)), a.1.clone())
        };
        let mut count: FxHashMap<Key, usize> = FxHashMap::default();
        let mut holders: FxHashMap<Key, Vec<usize>> = FxHashMap::default();
        let mut heap: BinaryHeap<(usize, std::cmp::Reverse<(IrId, IrId)>, KeyQ)> =
            BinaryHeap::new();
        for &s in sums {
            let Ir::Sum(_, t) = &self.nodes[s] else {
                continue;
            };
            for i in 0..t.len() {
                for j in i + 1..t.len() {
                    let (k, _) = key_of(&t[i], &t[j]);
                    *count.entry(k.clone()).or_default() += 1;
                    holders.entry(k).or_default().push(s);
                }
            }
        }
        for (k, &n) in &count {
            if n >= 2 {
                heap.push((n, std::cmp::Reverse((k.0, k.1)), KeyQ(k.2.clone())));
            }
        }
        while let Some((n, std::cmp::Reverse((a, b)), KeyQ(ratio))) = heap.pop() {
            let key = (a, b, ratio.clone());
            if count.get(&key).copied().unwrap_or(0) != n || n < 2 {
                continue;
            }
            let pre = holders[&key].iter().all(|&s| self.prelude[s]);
            let pair = self.push(
                Ir::Sum(Q::zero(), vec![(a, Q::one()), (b, ratio.clone())]),
                pre,
            );
            let hs = holders.get(&key).cloned().unwrap_or_default();
            let mut done = Vec::new();
            for s in hs {
                if done.contains(&s) {
                    continue;
                }
                done.push(s);
                let Ir::Sum(c, t) = self.nodes[s].clone() else {
                    continue;
                };
                let ia = t.iter().position(|x| x.0 == a);
                let ib = t.iter().position(|x| x.0 == b);
                let (Some(ia), Some(ib)) = (ia, ib) else {
                    continue;
                };
                let (kk, ca) = key_of(&t[ia], &t[ib]);
                if kk != key {
                    continue;
                }
                // Remove old pair counts of this sum.
                for i in 0..t.len() {
                    for j in i + 1..t.len() {
                        let (k, _) = key_of(&t[i], &t[j]);
                        if let Some(v) = count.get_mut(&k) {
                            *v -= 1;
                        }
                    }
                }
                let mut nt: Vec<(IrId, Q)> = t
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != ia && *i != ib)
                    .map(|(_, x)| x.clone())
                    .collect();
                nt.push((pair, ca));
                nt.sort_by_key(|x| x.0);
                for i in 0..nt.len() {
                    for j in i + 1..nt.len() {
                        let (k, _) = key_of(&nt[i], &nt[j]);
                        let v = count.entry(k.clone()).or_default();
                        *v += 1;
                        holders.entry(k.clone()).or_default().push(s);
                        if *v >= 2 {
                            heap.push((*v, std::cmp::Reverse((k.0, k.1)), KeyQ(k.2)));
                        }
                    }
                }
                self.nodes[s] = Ir::Sum(c, nt);
            }
        }
    }

    /// Extracts factor pairs (with their exponent ratio) shared by two or more of `prods`.
    fn extract_prod_pairs(&mut self, prods: &[usize]) {
        // Key: bases and exponents divided by their gcd, first exponent positive.
        type Key = (IrId, i32, IrId, i32);
        fn key_of(a: (IrId, i32), b: (IrId, i32)) -> (Key, i32) {
            let (a, b) = if a.0 < b.0 { (a, b) } else { (b, a) };
            let g = gcd(a.1.unsigned_abs(), b.1.unsigned_abs()) as i32;
            let s = if a.1 < 0 { -1 } else { 1 };
            ((a.0, a.1 / (g * s), b.0, b.1 / (g * s)), g * s)
        }
        let mut count: FxHashMap<Key, usize> = FxHashMap::default();
        let mut holders: FxHashMap<Key, Vec<usize>> = FxHashMap::default();
        for &p in prods {
            let Ir::Prod(f) = &self.nodes[p] else {
                continue;
            };
            for i in 0..f.len() {
                for j in i + 1..f.len() {
                    let (k, _) = key_of(f[i], f[j]);
                    *count.entry(k).or_default() += 1;
                    holders.entry(k).or_default().push(p);
                }
            }
        }
        let mut heap: BinaryHeap<(usize, std::cmp::Reverse<Key>)> = count
            .iter()
            .filter(|(_, &n)| n >= 2)
            .map(|(k, &n)| (n, std::cmp::Reverse(*k)))
            .collect();
        while let Some((n, std::cmp::Reverse(key))) = heap.pop() {
            if count.get(&key).copied().unwrap_or(0) != n || n < 2 {
                continue;
            }
            let pre = holders[&key].iter().all(|&s| self.prelude[s]);
            let pair = self.push(Ir::Prod(vec![(key.0, key.1), (key.2, key.3)]), pre);
            let hs = holders.get(&key).cloned().unwrap_or_default();
            let mut done = Vec::new();
            for p in hs {
                if done.contains(&p) {
                    continue;
                }
                done.push(p);
                let Ir::Prod(f) = self.nodes[p].clone() else {
                    continue;
                };
                let ia = f.iter().position(|x| x.0 == key.0);
                let ib = f.iter().position(|x| x.0 == key.2);
                let (Some(ia), Some(ib)) = (ia, ib) else {
                    continue;
                };
                let (kk, mult) = key_of(f[ia], f[ib]);
                if kk != key {
                    continue;
                }
                for i in 0..f.len() {
                    for j in i + 1..f.len() {
                        let (k, _) = key_of(f[i], f[j]);
                        if let Some(v) = count.get_mut(&k) {
                            *v -= 1;
                        }
                    }
                }
                let mut nf: Vec<(IrId, i32)> = f
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != ia && *i != ib)
                    .map(|(_, x)| *x)
                    .collect();
                nf.push((pair, mult));
                nf.sort();
                for i in 0..nf.len() {
                    for j in i + 1..nf.len() {
                        let (k, _) = key_of(nf[i], nf[j]);
                        let v = count.entry(k).or_default();
                        *v += 1;
                        holders.entry(k).or_default().push(p);
                        if *v >= 2 {
                            heap.push((*v, std::cmp::Reverse(k)));
                        }
                    }
                }
                self.nodes[p] = Ir::Prod(nf);
            }
        }
    }
}

/// An ordered wrapper so rationals can sit in a heap entry.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord)]
struct KeyQ(Q);

/// The greatest common divisor, at least one.
fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}
