//! Lowering of the intermediate form to the binary instructions of a
//! [`Program`](crate::optimize::program::Program): integer powers built from each other
//! (`r⁴ = (r²)²`, `r³ = r² r`), one division per product, negations folded into additions
//! and subtractions, and every instruction hash-consed.

use super::ir::{Ir, IrGraph, IrId};
use crate::expr::rational::Q;
use crate::optimize::program::{Inst, Reg};
use indexmap::IndexMap;
use rustc_hash::{FxBuildHasher, FxHashMap, FxHashSet};

/// Lowering of the intermediate form to binary instructions, hash-consed.
pub(super) struct Lowerer<'g> {
    ir: &'g IrGraph,
    pub(super) insts: Vec<Inst>,
    pub(super) prelude: Vec<bool>,
    dedup: FxHashMap<Inst, Reg>,
    memo: FxHashMap<IrId, Reg>,
    powers: FxHashMap<(Reg, u32), Reg>,
    in_prelude: bool,
    /// Bases whose negative powers are taken as powers of their reciprocal, `b^-n = (1/b)^n`
    /// (one division for all the products that divide by `b`).
    pub(super) recip: FxHashSet<IrId>,
}

impl<'g> Lowerer<'g> {
    pub(super) fn new(ir: &'g IrGraph) -> Lowerer<'g> {
        Lowerer {
            ir,
            insts: Vec::new(),
            prelude: Vec::new(),
            dedup: FxHashMap::default(),
            memo: FxHashMap::default(),
            powers: FxHashMap::default(),
            in_prelude: false,
            recip: FxHashSet::default(),
        }
    }

    fn emit(&mut self, inst: Inst) -> Reg {
        let inst = inst.canonical();
        if let Some(&r) = self.dedup.get(&inst) {
            return r;
        }
        let r = Reg(self.insts.len() as u32);
        self.insts.push(inst.clone());
        self.prelude.push(self.in_prelude);
        self.dedup.insert(inst, r);
        r
    }

    fn as_neg(&self, r: Reg) -> Option<Reg> {
        match self.insts[r.index()] {
            Inst::Neg(x) => Some(x),
            _ => None,
        }
    }

    fn as_const(&self, r: Reg) -> Option<&Q> {
        match &self.insts[r.index()] {
            Inst::Const(q) => Some(q),
            _ => None,
        }
    }

    fn neg(&mut self, a: Reg) -> Reg {
        if let Some(x) = self.as_neg(a) {
            return x;
        }
        if let Some(q) = self.as_const(a).cloned() {
            return self.emit(Inst::Const(-q));
        }
        self.emit(Inst::Neg(a))
    }

    fn add(&mut self, a: Reg, b: Reg) -> Reg {
        if let Some(q) = self.as_const(b).filter(|q| q.is_negative()).cloned() {
            let k = self.emit(Inst::Const(-q));
            return self.sub(a, k);
        }
        if let Some(q) = self.as_const(a).filter(|q| q.is_negative()).cloned() {
            let k = self.emit(Inst::Const(-q));
            return self.sub(b, k);
        }
        match (self.as_neg(a), self.as_neg(b)) {
            (Some(x), Some(y)) => {
                let s = self.add(x, y);
                self.neg(s)
            }
            (None, Some(y)) => self.emit(Inst::Sub(a, y)),
            (Some(x), None) => self.emit(Inst::Sub(b, x)),
            (None, None) => self.emit(Inst::Add(a, b)),
        }
    }

    fn sub(&mut self, a: Reg, b: Reg) -> Reg {
        match self.as_neg(b) {
            Some(y) => self.add(a, y),
            None => match self.as_neg(a) {
                Some(x) => {
                    let s = self.add(x, b);
                    self.neg(s)
                }
                None => self.emit(Inst::Sub(a, b)),
            },
        }
    }

    fn mul(&mut self, a: Reg, b: Reg) -> Reg {
        if let Some(q) = self.as_const(a) {
            if q.is_one() {
                return b;
            }
            if *q == Q::from(-1) {
                return self.neg(b);
            }
        }
        if let Some(q) = self.as_const(b) {
            if q.is_one() {
                return a;
            }
            if *q == Q::from(-1) {
                return self.neg(a);
            }
        }
        match (self.as_neg(a), self.as_neg(b)) {
            (Some(x), Some(y)) => self.mul(x, y),
            (Some(x), None) => {
                let m = self.mul(x, b);
                self.neg(m)
            }
            (None, Some(y)) => {
                let m = self.mul(a, y);
                self.neg(m)
            }
            (None, None) => self.emit(Inst::Mul(a, b)),
        }
    }

    fn div(&mut self, a: Reg, b: Reg) -> Reg {
        match (self.as_neg(a), self.as_neg(b)) {
            (Some(x), Some(y)) => self.div(x, y),
            (Some(x), None) => {
                let m = self.div(x, b);
                self.neg(m)
            }
            (None, Some(y)) => {
                let m = self.div(a, y);
                self.neg(m)
            }
            (None, None) => self.emit(Inst::Div(a, b)),
        }
    }

    fn scale(&mut self, c: &Q, a: Reg) -> Reg {
        if c.is_one() {
            return a;
        }
        if *c == Q::from(-1) {
            return self.neg(a);
        }
        if c.is_negative() {
            let k = self.emit(Inst::Const(c.abs()));
            let m = self.mul(k, a);
            return self.neg(m);
        }
        let k = self.emit(Inst::Const(c.clone()));
        self.mul(k, a)
    }

    /// `b^n` for `n >= 1`, reusing lower powers of the same base.
    fn power(&mut self, b: Reg, n: u32) -> Reg {
        if n == 1 {
            return b;
        }
        if let Some(&r) = self.powers.get(&(b, n)) {
            return r;
        }
        let r = if n % 2 == 0 {
            let h = self.power(b, n / 2);
            self.mul(h, h)
        } else {
            let h = self.power(b, n - 1);
            self.mul(h, b)
        };
        self.powers.insert((b, n), r);
        r
    }

    pub(super) fn lower(&mut self, id: IrId) -> Reg {
        if let Some(&r) = self.memo.get(&id) {
            return r;
        }
        let was = self.in_prelude;
        self.in_prelude = self.ir.prelude[id as usize];
        let r = match self.ir.nodes[id as usize].clone() {
            Ir::Input(k) => self.emit(Inst::Input(k)),
            Ir::Const(q) => self.emit(Inst::Const(q)),
            Ir::Scale(c, t) => {
                let t = self.lower(t);
                self.scale(&c, t)
            }
            Ir::Root(t, f) => {
                let t = self.lower(t);
                if f == Q::new(1, 2) {
                    self.emit(Inst::Sqrt(t))
                } else {
                    self.emit(Inst::Powf(t, f))
                }
            }
            Ir::Call(f, t) => {
                let t = self.lower(t);
                self.emit(Inst::Call(f, t))
            }
            Ir::Prod(fs) => self.lower_prod(fs),
            Ir::Sum(c, terms) => {
                // Group terms by coefficient magnitude: Σ_m m (Σ pos − Σ neg).
                let mut groups: IndexMap<Q, (Vec<Reg>, Vec<Reg>), FxBuildHasher> =
                    IndexMap::default();
                for (t, k) in terms {
                    let r = self.lower(t);
                    let g = groups.entry(k.abs()).or_default();
                    if k.is_negative() {
                        g.1.push(r)
                    } else {
                        g.0.push(r)
                    }
                }
                let mut parts: Vec<Reg> = Vec::new();
                for (m, (pos, neg)) in groups {
                    let p = self.chain_add(pos);
                    let n = self.chain_add(neg);
                    let v = match (p, n) {
                        (Some(p), Some(n)) => self.sub(p, n),
                        (Some(p), None) => p,
                        (None, Some(n)) => self.neg(n),
                        (None, None) => continue,
                    };
                    parts.push(self.scale(&m, v));
                }
                if !c.is_zero() {
                    parts.push(self.emit(Inst::Const(c)));
                }
                self.chain_add(parts)
                    .unwrap_or_else(|| self.emit(Inst::Const(Q::zero())))
            }
        };
        self.in_prelude = was;
        self.memo.insert(id, r);
        r
    }

    /// A product: numerator over denominator, one division (or none).
    fn lower_prod(&mut self, fs: Vec<(IrId, i32)>) -> Reg {
        let mut num: Vec<Reg> = Vec::new();
        let mut den: Vec<Reg> = Vec::new();
        for (b, e) in fs {
            let (b, e) = match self.ir.root_of.get(&b) {
                Some(&root) if e < 0 => (root, 2 * e),
                _ => (b, e),
            };
            // An inverted quotient `(u / v)^-n` is `(v / u)^n`: no reciprocal of a quotient.
            if let (true, Ir::Prod(q)) = (e < 0, &self.ir.nodes[b as usize]) {
                if q.len() == 2 && q.iter().filter(|f| f.1 < 0).count() == 1 {
                    let flipped: Vec<(IrId, i32)> = q.iter().map(|&(u, f)| (u, -f)).collect();
                    let r = self.lower_prod(flipped);
                    num.push(self.power(r, e.unsigned_abs()));
                    continue;
                }
            }
            let br = self.lower(b);
            if e < 0 && self.recip.contains(&b) {
                let one = self.emit(Inst::Const(Q::one()));
                let inv = self.emit(Inst::Div(one, br));
                num.push(self.power(inv, e.unsigned_abs()));
                continue;
            }
            let p = self.power(br, e.unsigned_abs());
            if e > 0 {
                num.push(p)
            } else {
                den.push(p)
            }
        }
        let n = self.chain_mul(num);
        match (n, self.chain_mul(den)) {
            (Some(n), Some(d)) => self.div(n, d),
            (Some(n), None) => n,
            (None, Some(d)) => {
                let one = self.emit(Inst::Const(Q::one()));
                self.div(one, d)
            }
            (None, None) => self.emit(Inst::Const(Q::one())),
        }
    }

    fn chain_mul(&mut self, mut v: Vec<Reg>) -> Option<Reg> {
        v.sort();
        let mut it = v.into_iter();
        let first = it.next()?;
        Some(it.fold(first, |acc, r| self.mul(acc, r)))
    }

    fn chain_add(&mut self, mut v: Vec<Reg>) -> Option<Reg> {
        // Positive operands first so that negated ones become subtractions.
        v.sort_by_key(|r| (self.as_neg(*r).is_some(), *r));
        let mut it = v.into_iter();
        let first = it.next()?;
        Some(it.fold(first, |acc, r| self.add(acc, r)))
    }
}
