//! Placement of numeric factors in a straight-line program.
//!
//! Derivatives and index contractions scatter small constants through an expression (`2 r`
//! from `∂ r²`, the `½` of the Christoffel symbols, `4` from a squared `2`): after common
//! subexpressions are shared, a good part of the remaining multiplications are by constants.
//! Many of them need not be paid at all. If a register holds `v / σ` instead of `v` for some
//! constant `σ`, products, quotients and negations carry the factor for free, a sum with a
//! constant term absorbs it (`2 − 4x = −4 (x − ½)`), and only an addition of two differently
//! scaled values, a function call or an output needs a multiplication to fix it.
//!
//! [`Program::fold_scales`] chooses one `σ` per register to minimise the operation count:
//! starting from `σ = 1` everywhere (the program as it is), it repeatedly moves single
//! registers to the scale that makes one of their operands or consumers free, while the total
//! falls (coordinate descent on an exact cost model, so the result is never longer than the
//! input). A multiplication that rescales a value for an addition is one register, shared by
//! every addition that needs the value at that scale.

use crate::expr::rational::Q;
use crate::optimize::program::{Inst, Program, Reg};
use rustc_hash::FxHashMap;

/// Visits of the descent to one register at most.
const MAX_VISITS: usize = 8;

/// A rescaled register `(register, |ratio|)` that some instruction needs.
type Need = (u32, Q);

fn unit(q: &Q) -> bool {
    q.abs().is_one()
}

/// `a / b`, or zero when `b` is: only a zero constant has scale zero, and no register may
/// take a scale that is zero (the candidates and natural scales leave zero out).
fn ratio(a: &Q, b: &Q) -> Q {
    if b.is_zero() {
        return Q::zero();
    }
    a * &b.pow(-1)
}

struct Fold<'p> {
    p: &'p Program,
    /// The register holds its value divided by `sigma`.
    sigma: Vec<Q>,
    /// Registers whose scale is not chosen: inputs, prelude, constants (whose `σ` is their
    /// value: they are held as `1`), and instructions on constants only.
    fixed: Vec<bool>,
    /// For each register, the instructions using it (each once) and whether it is an output.
    users: Vec<Vec<usize>>,
    is_output: Vec<bool>,
    /// How many instructions need each rescaled register.
    needs: FxHashMap<Need, u32>,
}

impl<'p> Fold<'p> {
    fn new(p: &'p Program) -> Fold<'p> {
        let n = p.insts.len();
        let konst = |r: &Reg| matches!(p.insts[r.index()], Inst::Const(_));
        let mut sigma = vec![Q::one(); n];
        let mut fixed = vec![false; n];
        let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, inst) in p.insts.iter().enumerate() {
            let pre = p.prelude.get(i).copied().unwrap_or(false);
            let ops = inst.operands();
            match inst {
                Inst::Const(q) => {
                    sigma[i] = q.clone();
                    fixed[i] = true;
                }
                Inst::Input(_) => fixed[i] = true,
                _ if pre || ops.iter().all(konst) => fixed[i] = true,
                _ => {}
            }
            for r in ops {
                if users[r.index()].last() != Some(&i) {
                    users[r.index()].push(i);
                }
            }
        }
        let mut is_output = vec![false; n];
        for r in &p.outputs {
            is_output[r.index()] = true;
        }
        let mut f = Fold {
            p,
            sigma,
            fixed,
            users,
            is_output,
            needs: FxHashMap::default(),
        };
        for j in 0..n {
            for need in f.terms(j).1 {
                *f.needs.entry(need).or_default() += 1;
            }
            if f.is_output[j] {
                for need in f.output_terms(j) {
                    *f.needs.entry(need).or_default() += 1;
                }
            }
        }
        f
    }

    fn is_const(&self, r: Reg) -> bool {
        matches!(self.p.insts[r.index()], Inst::Const(_))
    }

    /// `(r, ρ)` as a need, unless it is free (a constant, or `|ρ| = 1`).
    fn need(&self, r: Reg, rho: Q, out: &mut Vec<Need>) {
        if !self.is_const(r) && !unit(&rho) {
            out.push((r.0, rho.abs()));
        }
    }

    fn output_terms(&self, r: usize) -> Vec<Need> {
        let mut v = Vec::new();
        self.need(Reg(r as u32), self.sigma[r].clone(), &mut v);
        v
    }

    /// Instruction `j`'s own operation count at the current scales, and the rescaled
    /// registers it needs. Mirrors [`Fold::emit`] exactly.
    fn terms(&self, j: usize) -> (u32, Vec<Need>) {
        let mut needs = Vec::new();
        if self.fixed[j] {
            return (0, needs);
        }
        let s = |r: &Reg| &self.sigma[r.index()];
        let sj = &self.sigma[j];
        let flag = |q: &Q| u32::from(!unit(q));
        let own = match &self.p.insts[j] {
            Inst::Mul(a, b) => {
                let rho = ratio(&(s(a) * s(b)), sj);
                u32::from(!self.is_const(*a) && !self.is_const(*b)) + flag(&rho)
            }
            Inst::Div(a, b) => {
                let rho = ratio(s(a), &(s(b) * sj));
                u32::from(!self.is_const(*b)) + flag(&rho)
            }
            Inst::Neg(a) => flag(&ratio(s(a), sj)),
            Inst::Add(a, b) | Inst::Sub(a, b) => {
                let (ra, rb) = (ratio(s(a), sj), ratio(s(b), sj));
                if !self.is_const(*a) && !self.is_const(*b) && ra.abs() == rb.abs() && !unit(&ra) {
                    2
                } else {
                    self.need(*a, ra, &mut needs);
                    self.need(*b, rb, &mut needs);
                    1
                }
            }
            Inst::Sqrt(a) => match exact_sqrt(s(a)) {
                Some(root) => 1 + flag(&ratio(&root, sj)),
                None => {
                    self.need(*a, s(a).clone(), &mut needs);
                    1 + flag(&sj.pow(-1))
                }
            },
            Inst::Powf(a, _) | Inst::Call(_, a) => {
                self.need(*a, s(a).clone(), &mut needs);
                1 + flag(&sj.pow(-1))
            }
            Inst::Input(_) | Inst::Const(_) => 0,
        };
        (own, needs)
    }

    /// Scales worth trying for register `j`: those that make one of its operands or users
    /// free, and 1.
    fn candidates(&self, j: usize) -> Vec<Q> {
        let s = |r: &Reg| self.sigma[r.index()].clone();
        let mut c = vec![Q::one()];
        match &self.p.insts[j] {
            Inst::Mul(a, b) => c.push(&s(a) * &s(b)),
            Inst::Div(a, b) => c.push(ratio(&s(a), &s(b))),
            Inst::Neg(a) => c.push(s(a)),
            Inst::Add(a, b) | Inst::Sub(a, b) => {
                c.push(s(a));
                c.push(s(b));
            }
            Inst::Sqrt(a) => c.extend(exact_sqrt(&s(a))),
            _ => {}
        }
        let me = Reg(j as u32);
        for &u in &self.users[j] {
            let su = self.sigma[u].clone();
            match &self.p.insts[u] {
                Inst::Mul(a, b) => {
                    let other = if *a == me { b } else { a };
                    c.push(ratio(&su, &s(other)));
                }
                Inst::Div(a, b) if *a == me => c.push(&su * &s(b)),
                Inst::Div(a, _) => c.push(ratio(&s(a), &su)),
                Inst::Neg(_) => c.push(su),
                Inst::Add(a, b) | Inst::Sub(a, b) => {
                    c.push(su);
                    let other = if *a == me { b } else { a };
                    c.push(s(other));
                }
                Inst::Sqrt(_) => c.push(&su * &su),
                _ => {}
            }
        }
        let mut c: Vec<Q> = c
            .into_iter()
            .map(|q| q.abs())
            .filter(|q| !q.is_zero())
            .collect();
        c.sort();
        c.dedup();
        c
    }

    /// The change in total operation count if register `j` took scale `new`; applies it when
    /// `apply`.
    fn delta(&mut self, j: usize, new: &Q, apply: bool) -> i64 {
        let mut affected: Vec<usize> = vec![j];
        affected.extend(self.users[j].iter().copied());
        let collect = |f: &Fold, own: &mut i64, needs: &mut Vec<Need>, sign: i64| {
            for &k in &affected {
                let (o, n) = f.terms(k);
                *own += sign * i64::from(o);
                needs.extend(n);
            }
            if f.is_output[j] {
                needs.extend(f.output_terms(j));
            }
        };
        let mut own = 0i64;
        let (mut old_needs, mut new_needs) = (Vec::new(), Vec::new());
        collect(self, &mut own, &mut old_needs, -1);
        let old = std::mem::replace(&mut self.sigma[j], new.clone());
        collect(self, &mut own, &mut new_needs, 1);
        let mut diff: FxHashMap<Need, i64> = FxHashMap::default();
        for k in old_needs {
            *diff.entry(k).or_default() -= 1;
        }
        for k in new_needs {
            *diff.entry(k).or_default() += 1;
        }
        let mut d = own;
        for (k, v) in &diff {
            let before = i64::from(self.needs.get(k).copied().unwrap_or(0));
            d += i64::from(before + v > 0) - i64::from(before > 0);
        }
        if apply {
            for (k, v) in diff {
                let e = self.needs.entry(k).or_default();
                *e = (i64::from(*e) + v) as u32;
            }
        } else {
            self.sigma[j] = old;
        }
        d
    }

    /// The scale that makes register `j`'s own result free (its factors carried on).
    fn natural(&self, j: usize) -> Option<Q> {
        let s = |r: &Reg| self.sigma[r.index()].clone();
        let q = match &self.p.insts[j] {
            Inst::Mul(a, b) => &s(a) * &s(b),
            Inst::Div(a, b) => ratio(&s(a), &s(b)),
            Inst::Neg(a) => s(a),
            Inst::Add(a, b) | Inst::Sub(a, b) if self.is_const(*a) => s(b),
            Inst::Add(a, b) | Inst::Sub(a, b) if self.is_const(*b) => s(a),
            Inst::Add(a, b) | Inst::Sub(a, b) if s(a).abs() == s(b).abs() => s(a),
            Inst::Sqrt(a) => exact_sqrt(&s(a))?,
            _ => return None,
        };
        (!q.is_zero()).then(|| q.abs())
    }

    /// Coordinate descent: each register in turn takes the scale that lowers the total most;
    /// a register may also take its natural scale at no change in cost, so that a factor can
    /// travel up a chain of products to where it is absorbed (the best state seen is kept).
    /// Registers are revisited only when a neighbour changed, each at most
    /// [`MAX_VISITS`] times.
    fn descend(&mut self) {
        let n = self.p.insts.len();
        let mut total = 0i64;
        let mut best_total = 0i64;
        let mut best = self.sigma.clone();
        let mut queue: std::collections::VecDeque<usize> =
            (0..n).filter(|&j| !self.fixed[j]).collect();
        let mut queued = vec![false; n];
        for &j in &queue {
            queued[j] = true;
        }
        let mut visits = vec![0usize; n];
        while let Some(j) = queue.pop_front() {
            queued[j] = false;
            visits[j] += 1;
            if visits[j] > MAX_VISITS {
                continue;
            }
            let current = self.sigma[j].clone();
            let natural = self.natural(j);
            let mut pick: Option<(i64, Q)> = None;
            for c in self.candidates(j) {
                if c == current {
                    continue;
                }
                let d = self.delta(j, &c, false);
                let sideways = d == 0 && natural.as_ref() == Some(&c);
                let better = match &pick {
                    None => d < 0 || sideways,
                    Some((bd, _)) => d < *bd,
                };
                if better {
                    pick = Some((d, c));
                }
            }
            let Some((d, c)) = pick else { continue };
            self.delta(j, &c, true);
            total += d;
            if total < best_total {
                best_total = total;
                best.clone_from(&self.sigma);
            }
            let operands = self.p.insts[j].operands();
            for k in operands
                .iter()
                .map(|r| r.index())
                .chain(self.users[j].iter().copied())
            {
                if !self.fixed[k] && !queued[k] {
                    queued[k] = true;
                    queue.push_back(k);
                }
            }
        }
        self.sigma = best;
    }

    /// The program with the chosen scales.
    fn emit(&self) -> Program {
        let p = self.p;
        let n = p.insts.len();
        let mut b = Emitter::default();
        // `held[i]`: the register holding value_i / σ_i; `None` for a constant (held as 1).
        let mut held: Vec<Option<Reg>> = Vec::with_capacity(n);
        let s = |r: &Reg| &self.sigma[r.index()];
        for (j, inst) in p.insts.iter().enumerate() {
            b.pre = p.prelude.get(j).copied().unwrap_or(false);
            let sj = &self.sigma[j];
            let h = |r: &Reg, held: &[Option<Reg>], b: &mut Emitter| -> Reg {
                held[r.index()].unwrap_or_else(|| b.one())
            };
            let r = if let Inst::Const(_) = inst {
                None
            } else if self.fixed[j] {
                let exact = |r: &Reg, b: &mut Emitter| b.scaled(held[r.index()], s(r));
                let o = match inst {
                    Inst::Add(x, y) => Inst::Add(exact(x, &mut b), exact(y, &mut b)),
                    Inst::Sub(x, y) => Inst::Sub(exact(x, &mut b), exact(y, &mut b)),
                    Inst::Mul(x, y) => Inst::Mul(exact(x, &mut b), exact(y, &mut b)),
                    Inst::Div(x, y) => Inst::Div(exact(x, &mut b), exact(y, &mut b)),
                    Inst::Neg(x) => Inst::Neg(exact(x, &mut b)),
                    Inst::Sqrt(x) => Inst::Sqrt(exact(x, &mut b)),
                    Inst::Powf(x, q) => Inst::Powf(exact(x, &mut b), q.clone()),
                    Inst::Call(f, x) => Inst::Call(*f, exact(x, &mut b)),
                    other => other.clone(),
                };
                Some(b.emit(o))
            } else {
                Some(match inst {
                    Inst::Mul(x, y) => {
                        let base = match (held[x.index()], held[y.index()]) {
                            (Some(hx), Some(hy)) => Some(b.emit(Inst::Mul(hx, hy))),
                            (Some(v), None) | (None, Some(v)) => Some(v),
                            (None, None) => None,
                        };
                        b.scaled(base, &ratio(&(s(x) * s(y)), sj))
                    }
                    Inst::Div(x, y) => {
                        let base = match held[y.index()] {
                            Some(hy) => {
                                let num = h(x, &held, &mut b);
                                Some(b.emit(Inst::Div(num, hy)))
                            }
                            None => held[x.index()],
                        };
                        b.scaled(base, &ratio(s(x), &(s(y) * sj)))
                    }
                    Inst::Neg(x) => b.scaled(held[x.index()], &-ratio(s(x), sj)),
                    Inst::Add(x, y) | Inst::Sub(x, y) => {
                        let minus = matches!(inst, Inst::Sub(..));
                        let (rx, mut ry) = (ratio(s(x), sj), ratio(s(y), sj));
                        if minus {
                            ry = -ry;
                        }
                        let both = held[x.index()].is_some() && held[y.index()].is_some();
                        if both && rx.abs() == ry.abs() && !unit(&rx) {
                            let (hx, hy) = (h(x, &held, &mut b), h(y, &held, &mut b));
                            let same = rx == ry;
                            let base = if same {
                                b.add(hx, hy)
                            } else {
                                let ny = b.neg(hy);
                                b.add(hx, ny)
                            };
                            b.scaled(Some(base), &rx)
                        } else {
                            let tx = b.scaled(held[x.index()], &rx);
                            let ty = b.scaled(held[y.index()], &ry);
                            b.add(tx, ty)
                        }
                    }
                    Inst::Sqrt(x) => match exact_sqrt(s(x)) {
                        Some(root) => {
                            let hx = h(x, &held, &mut b);
                            let r = b.emit(Inst::Sqrt(hx));
                            b.scaled(Some(r), &ratio(&root, sj))
                        }
                        None => {
                            let e = b.scaled(held[x.index()], s(x));
                            let r = b.emit(Inst::Sqrt(e));
                            b.scaled(Some(r), &sj.pow(-1))
                        }
                    },
                    Inst::Powf(x, q) => {
                        let e = b.scaled(held[x.index()], s(x));
                        let r = b.emit(Inst::Powf(e, q.clone()));
                        b.scaled(Some(r), &sj.pow(-1))
                    }
                    Inst::Call(f, x) => {
                        let e = b.scaled(held[x.index()], s(x));
                        let r = b.emit(Inst::Call(*f, e));
                        b.scaled(Some(r), &sj.pow(-1))
                    }
                    Inst::Input(_) | Inst::Const(_) => unreachable!("fixed registers"),
                })
            };
            held.push(r);
        }
        b.pre = false;
        let outputs = p
            .outputs
            .iter()
            .map(|o| b.scaled(held[o.index()], s(o)))
            .collect();
        let mut out = Program {
            insts: b.insts,
            outputs,
            prelude: b.prelude,
        };
        out.dead_code_elimination();
        out
    }
}

fn exact_sqrt(q: &Q) -> Option<Q> {
    if q.is_negative() {
        return None;
    }
    q.exact_pow(&Q::new(1, 2))
}

/// A hash-consed instruction list that folds negations into additions.
#[derive(Default)]
struct Emitter {
    insts: Vec<Inst>,
    prelude: Vec<bool>,
    dedup: FxHashMap<Inst, Reg>,
    pre: bool,
}

impl Emitter {
    fn emit(&mut self, inst: Inst) -> Reg {
        let inst = inst.canonical();
        if let Some(&r) = self.dedup.get(&inst) {
            return r;
        }
        let r = Reg(self.insts.len() as u32);
        self.insts.push(inst.clone());
        self.prelude.push(self.pre);
        self.dedup.insert(inst, r);
        r
    }

    fn one(&mut self) -> Reg {
        self.emit(Inst::Const(Q::one()))
    }

    fn neg(&mut self, a: Reg) -> Reg {
        match &self.insts[a.index()] {
            Inst::Neg(x) => *x,
            Inst::Const(q) => {
                let q = -q.clone();
                self.emit(Inst::Const(q))
            }
            _ => self.emit(Inst::Neg(a)),
        }
    }

    /// `s · held` (`held = None` is the constant 1): one multiplication unless `|s| = 1`.
    fn scaled(&mut self, held: Option<Reg>, s: &Q) -> Reg {
        let Some(a) = held else {
            return self.emit(Inst::Const(s.clone()));
        };
        let m = if unit(s) {
            a
        } else {
            let k = self.emit(Inst::Const(s.abs()));
            self.emit(Inst::Mul(k, a))
        };
        if s.is_negative() {
            self.neg(m)
        } else {
            m
        }
    }

    /// A signed operand: `(negative, magnitude register)`.
    fn split(&mut self, r: Reg) -> (bool, Reg) {
        match &self.insts[r.index()] {
            Inst::Neg(x) => (true, *x),
            Inst::Const(q) if q.is_negative() => {
                let q = q.abs();
                (true, self.emit(Inst::Const(q)))
            }
            _ => (false, r),
        }
    }

    /// `x + y`, negations folded into a subtraction; a zero constant dropped.
    fn add(&mut self, x: Reg, y: Reg) -> Reg {
        let zero =
            |e: &Emitter, r: Reg| matches!(&e.insts[r.index()], Inst::Const(q) if q.is_zero());
        if zero(self, y) {
            return x;
        }
        if zero(self, x) {
            return y;
        }
        let ((nx, x), (ny, y)) = (self.split(x), self.split(y));
        match (nx, ny) {
            (false, false) => self.emit(Inst::Add(x, y)),
            (false, true) => self.emit(Inst::Sub(x, y)),
            (true, false) => self.emit(Inst::Sub(y, x)),
            (true, true) => {
                let s = self.emit(Inst::Add(x, y));
                self.neg(s)
            }
        }
    }
}

impl Program {
    /// Moves numeric factors to where they cost nothing (see the [module](crate::scales)
    /// documentation); never lengthens the program.
    pub fn fold_scales(&mut self) {
        let mut fold = Fold::new(self);
        fold.descend();
        let folded = fold.emit();
        if folded.weighted_cost() < self.weighted_cost() {
            *self = folded;
        }
    }
}
