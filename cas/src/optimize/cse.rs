//! Common-subexpression elimination past hash-consing, and compilation of expressions into
//! straight-line [`Program`]s.
//!
//! Hash-consing already makes every structurally equal subexpression one node. This module
//! goes further, in the spirit of an expression hierarchy: every subexpression of the roots is
//! numbered once in an intermediate form whose sums are `Σ cᵢ tᵢ` and products `Π tᵢ^eᵢ`
//! with their operands' ids (so occurrence counts and parent-child links are explicit), and then
//!
//! 1. **coefficients are split off terms**, so `2 x y` and `x y` share `x y`, and `-t` is `t`
//!    negated for free;
//! 2. **common factors of sums are pulled out** (`a x + a y = a (x + y)`, also for
//!    denominators: `p/D + q/D = (p + q)/D`), recursively, greedily by the most frequent factor;
//! 3. **shared sub-sums and sub-products are extracted** under associativity and commutativity:
//!    pairs of operands that occur together in two or more sums (`a+b` in `a+b+c` and `a+b+d`,
//!    also scaled: `2a+2b`) or products (`x y` in `x y z` and `w x y`; `x/y` with `y/x`; `x y`
//!    with `x² y²`) become one node, most frequent pair first. Only pairs are ever counted
//!    (the subset-size bound is 2, so the work is quadratic in the operand count of a sum, never
//!    exponential); larger shared subsets arise by repeating the step, since an extracted
//!    pair is an operand like any other, and nothing is counted twice because a pair's
//!    occurrences are removed from the counts when it is extracted;
//! 4. the result is lowered to binary operations with **integer powers built from each other**
//!    (`r⁴ = (r²)²`, `r³ = r² r`, one division per product), hash-consed again, and temporaries
//!    used once are inlined back by the emitter.

use crate::expr::rational::Q;
use crate::expr::{Arena, Func, Node, NodeId, SymId, SymKind};
use crate::optimize::program::{Inst, OpCounts, Program, Reg};
use indexmap::IndexMap;
use rustc_hash::{FxBuildHasher, FxHashMap, FxHashSet};
use std::collections::BinaryHeap;

/// Options for [`compile`].
#[derive(Clone, Debug)]
pub struct CseOptions {
    /// Factor sums and extract shared sub-sums and sub-products (off: plain hash-consing).
    pub enable_cse: bool,
    /// Newton steps appended to implicit definitions (the Kerr-Schild `r`) in the prelude.
    pub refine_implicit: usize,
}

impl Default for CseOptions {
    fn default() -> CseOptions {
        CseOptions {
            enable_cse: true,
            refine_implicit: 0,
        }
    }
}

/// Why expressions could not be compiled.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CompileError {
    /// A symbol that is neither an input nor a definition (an opaque function).
    NoValue(String),
}

impl std::fmt::Display for CompileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CompileError::NoValue(n) => write!(
                f,
                "`{n}` has no explicit form, so it cannot be computed numerically"
            ),
        }
    }
}

impl std::error::Error for CompileError {}

type IrId = u32;

/// The intermediate form: sums and products with explicit operand lists.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Ir {
    Input(usize),
    Const(Q),
    /// `constant + Σ c t`.
    Sum(Q, Vec<(IrId, Q)>),
    /// `Π t^e` with integer exponents.
    Prod(Vec<(IrId, i32)>),
    /// `c · t`.
    Scale(Q, IrId),
    /// `t^f` for a fractional `0 < f < 1`.
    Root(IrId, Q),
    Call(Func, IrId),
}

struct Builder<'a> {
    arena: &'a Arena,
    inputs: FxHashMap<SymId, usize>,
    nodes: Vec<Ir>,
    dedup: FxHashMap<Ir, IrId>,
    prelude: Vec<bool>,
    in_prelude: bool,
    memo: FxHashMap<NodeId, IrId>,
    refine: usize,
}

impl<'a> Builder<'a> {
    fn push(&mut self, ir: Ir) -> IrId {
        if let Some(&id) = self.dedup.get(&ir) {
            if self.in_prelude {
                self.prelude[id as usize] = true;
            }
            return id;
        }
        let id = self.nodes.len() as IrId;
        self.nodes.push(ir.clone());
        self.prelude.push(self.in_prelude);
        self.dedup.insert(ir, id);
        id
    }

    fn constant(&mut self, q: Q) -> IrId {
        self.push(Ir::Const(q))
    }

    fn convert(&mut self, id: NodeId) -> Result<IrId, CompileError> {
        if let Some(&r) = self.memo.get(&id) {
            return Ok(r);
        }
        let r = match self.arena.node(id) {
            Node::Num(q) => self.constant(q.clone()),
            Node::Sym(s) => {
                if let Some(&k) = self.inputs.get(s) {
                    self.push(Ir::Input(k))
                } else {
                    match &self.arena.symbol(*s).kind {
                        SymKind::Def { value, relation } => {
                            if relation.is_some() {
                                let was = std::mem::replace(&mut self.in_prelude, true);
                                let v = self.convert(*value)?;
                                let v = self.refine_implicit(*s, v)?;
                                self.in_prelude = was;
                                v
                            } else {
                                self.convert(*value)?
                            }
                        }
                        _ => return Err(CompileError::NoValue(self.arena.symbol(*s).name.clone())),
                    }
                }
            }
            Node::Add(c, ts) => {
                let mut terms = Vec::with_capacity(ts.len());
                for &t in ts.iter() {
                    terms.push(self.term(t)?);
                }
                self.sum(c.clone(), terms)
            }
            Node::Mul(c, fs) => {
                let p = self.product(fs)?;
                if c.is_one() {
                    p
                } else {
                    self.push(Ir::Scale(c.clone(), p))
                }
            }
            Node::Call(f, x) => {
                let x = self.convert(*x)?;
                self.push(Ir::Call(*f, x))
            }
        };
        self.memo.insert(id, r);
        Ok(r)
    }

    /// Newton steps `r ← r − F(r)/F'(r)` on an implicit definition's relation.
    fn refine_implicit(&mut self, s: SymId, mut v: IrId) -> Result<IrId, CompileError> {
        if self.refine == 0 {
            return Ok(v);
        }
        let Some(imp) = self.arena.implicits.get(&s).copied() else {
            return Ok(v);
        };
        for _ in 0..self.refine {
            // Evaluate F and F' with the placeholder bound to the current value.
            let mut sub = Builder {
                arena: self.arena,
                inputs: self.inputs.clone(),
                nodes: std::mem::take(&mut self.nodes),
                dedup: std::mem::take(&mut self.dedup),
                prelude: std::mem::take(&mut self.prelude),
                in_prelude: true,
                memo: FxHashMap::default(),
                refine: 0,
            };
            let held = self.arena.sym(imp.held);
            sub.memo.insert(held, v);
            let f = sub.convert(imp.relation)?;
            let df = sub.convert(imp.d_relation)?;
            let q = sub.push(Ir::Prod(vec![(f, 1), (df, -1)]));
            let step = sub.push(Ir::Scale(Q::from(-1), q));
            v = sub.sum(Q::zero(), vec![(v, Q::one()), (step, Q::one())]);
            self.nodes = sub.nodes;
            self.dedup = sub.dedup;
            self.prelude = sub.prelude;
        }
        Ok(v)
    }

    fn sum(&mut self, c: Q, mut terms: Vec<(IrId, Q)>) -> IrId {
        terms.sort_by_key(|t| t.0);
        if c.is_zero() && terms.len() == 1 {
            let (t, k) = terms.pop().expect("one term");
            return if k.is_one() {
                t
            } else {
                self.push(Ir::Scale(k, t))
            };
        }
        self.push(Ir::Sum(c, terms))
    }

    /// A sum's term: coefficient split off a scaled product.
    fn term(&mut self, t: NodeId) -> Result<(IrId, Q), CompileError> {
        match self.arena.node(t) {
            Node::Mul(c, fs) if !c.is_one() => Ok((self.product(fs)?, c.clone())),
            _ => Ok((self.convert(t)?, Q::one())),
        }
    }

    fn product(&mut self, fs: &[(NodeId, Q)]) -> Result<IrId, CompileError> {
        let mut factors: Vec<(IrId, i32)> = Vec::with_capacity(fs.len());
        for (b, e) in fs {
            let base = self.convert(*b)?;
            let whole = e.trunc();
            let frac = e - &whole;
            if let Some(n) = whole.to_i32() {
                match &self.nodes[base as usize] {
                    // `(√x)^n = x^(n/2) · √x^(n mod 2)`: the square of a root is its radicand,
                    // already computed (and exact).
                    Ir::Root(x, h) if *h == Q::new(1, 2) && n >= 2 => {
                        let x = *x;
                        factors.push((x, n / 2));
                        if n % 2 != 0 {
                            factors.push((base, 1));
                        }
                    }
                    _ if n != 0 => factors.push((base, n)),
                    _ => {}
                }
            }
            if !frac.is_zero() {
                let root = self.push(Ir::Root(base, frac.abs()));
                factors.push((root, if frac.is_negative() { -1 } else { 1 }));
            }
        }
        Ok(self.prod(factors))
    }

    fn prod(&mut self, mut factors: Vec<(IrId, i32)>) -> IrId {
        factors.sort();
        // Merge equal bases.
        let mut merged: Vec<(IrId, i32)> = Vec::with_capacity(factors.len());
        for (b, e) in factors {
            match merged.last_mut() {
                Some(last) if last.0 == b => last.1 += e,
                _ => merged.push((b, e)),
            }
        }
        merged.retain(|f| f.1 != 0);
        match merged.as_slice() {
            [] => self.constant(Q::one()),
            [(b, 1)] => *b,
            _ => self.push(Ir::Prod(merged)),
        }
    }
}

/// Compiles `roots` into a program whose inputs are `inputs` (in order).
pub fn compile(
    arena: &Arena,
    roots: &[NodeId],
    inputs: &[SymId],
    opts: &CseOptions,
) -> Result<Program, CompileError> {
    let mut b = Builder {
        arena,
        inputs: inputs.iter().enumerate().map(|(i, &s)| (s, i)).collect(),
        nodes: Vec::new(),
        dedup: FxHashMap::default(),
        prelude: Vec::new(),
        in_prelude: false,
        memo: FxHashMap::default(),
        refine: opts.refine_implicit,
    };
    let mut outs: Vec<IrId> = roots
        .iter()
        .map(|&r| b.convert(r))
        .collect::<Result<_, _>>()?;
    let mut ir = IrGraph {
        nodes: b.nodes,
        prelude: b.prelude,
        root_of: FxHashMap::default(),
    };
    if opts.enable_cse {
        ir.normalize(&outs);
        ir.dedup(&mut outs);
        ir.normalize(&outs);
        ir.factor_sums(&outs);
        ir.normalize(&outs);
        ir.dedup(&mut outs);
        ir.normalize(&outs);
        ir.extract_pairs(&outs);
        ir.dedup(&mut outs);
        ir.divide_by_roots(&outs);
    }
    let lower = |recip: FxHashSet<IrId>| {
        let mut low = Lowerer::new(&ir);
        low.recip = recip;
        let outputs: Vec<Reg> = outs.iter().map(|&o| low.lower(o)).collect();
        let mut p = Program {
            insts: low.insts,
            outputs,
            prelude: low.prelude,
        };
        if opts.enable_cse {
            p.share_reciprocals();
        }
        p.dead_code_elimination();
        p
    };
    let plain = lower(FxHashSet::default());
    if !opts.enable_cse {
        return Ok(plain);
    }
    // Also lower with the reciprocal of every base that two or more products divide by, and
    // keep whichever program is cheaper, a division weighing as four operations (a division
    // takes several times the latency and throughput of a multiplication).
    let shared = lower(ir.shared_denominators(&outs));
    let cost = |p: &Program| {
        let (body, pre) = p.counts();
        (p.weighted_cost(), body.div + pre.div)
    };
    // Numeric factors are placed in the winner only (the placement is the slowest step).
    let mut best = if cost(&shared) < cost(&plain) {
        shared
    } else {
        plain
    };
    best.fold_scales();
    best.dead_code_elimination();
    Ok(best)
}

/// The operation count of the roots as plain expression trees: every use of a subexpression
/// counted again (definitions inlined), except implicit definitions, which are computed once
/// in the prelude. This is what code without any sharing would cost.
pub fn raw_counts(
    arena: &Arena,
    roots: &[NodeId],
    inputs: &[SymId],
) -> Result<OpCounts, CompileError> {
    let p = compile(
        arena,
        roots,
        inputs,
        &CseOptions {
            enable_cse: false,
            refine_implicit: 0,
        },
    )?;
    // Tree cost per register: own cost plus the tree cost of each operand use, except prelude
    // registers, which cost nothing to use.
    let mut cost: Vec<OpCounts> = Vec::with_capacity(p.insts.len());
    for (i, inst) in p.insts.iter().enumerate() {
        let mut c = OpCounts::of(inst);
        if p.prelude[i] {
            cost.push(OpCounts::default());
            continue;
        }
        for r in inst.operands() {
            c += cost[r.index()];
        }
        cost.push(c);
    }
    let mut total = OpCounts::default();
    for r in &p.outputs {
        total += cost[r.index()];
    }
    Ok(total)
}

struct IrGraph {
    nodes: Vec<Ir>,
    prelude: Vec<bool>,
    /// Bases whose square root the program divides by: `b → √b`, so that dividing by `b` is
    /// dividing by `(√b)²` ([`IrGraph::divide_by_roots`]).
    root_of: FxHashMap<IrId, IrId>,
}

impl IrGraph {
    fn push(&mut self, ir: Ir, prelude: bool) -> IrId {
        self.nodes.push(ir);
        self.prelude.push(prelude);
        (self.nodes.len() - 1) as IrId
    }

    /// Ids reachable from `outs`.
    fn live(&self, outs: &[IrId]) -> Vec<bool> {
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
    fn use_counts(&self, outs: &[IrId]) -> Vec<u32> {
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

    /// Local rewrites to a fixpoint, so that numeric coefficients meet and fold:
    /// constants leave products (`Π (c t) = c Π t`), scaled terms give their factor to the
    /// sum (`k (c t) = (k c) t`), nested scales multiply, and a sum or scale used only once
    /// is merged into its parent sum (`a + 2 (b + c) = a + 2b + 2c`).
    fn normalize(&mut self, outs: &[IrId]) {
        for _ in 0..8 {
            let uses = self.use_counts(outs);
            let mut changed = false;
            for i in 0..self.nodes.len() {
                if uses[i] == 0 {
                    continue;
                }
                let pre = self.prelude[i];
                match self.nodes[i].clone() {
                    Ir::Prod(fs) => {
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
                                    if use_of(&uses, b) == 1
                                        || (e < 0
                                            && inner.len() == 2
                                            && inner.iter().any(|f| f.1 < 0)) =>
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
                            changed = true;
                        }
                    }
                    Ir::Scale(c, t) => match self.nodes[t as usize].clone() {
                        Ir::Scale(d, u) => {
                            self.nodes[i] = Ir::Scale(&c * &d, u);
                            changed = true;
                        }
                        Ir::Prod(_) if use_of(&uses, t) == 1 => {
                            if let Some(np) = self.absorb_constant(t, &c, &uses) {
                                self.nodes[i] = self.nodes[np as usize].clone();
                                changed = true;
                            }
                        }
                        Ir::Sum(k, terms) if use_of(&uses, t) == 1 => {
                            let terms = terms.into_iter().map(|(u, q)| (u, &q * &c)).collect();
                            self.nodes[i] = Ir::Sum(&k * &c, terms);
                            changed = true;
                        }
                        _ => {}
                    },
                    Ir::Sum(k, terms) if k.is_zero() && terms.len() == 1 => {
                        let (t, q) = terms[0].clone();
                        self.nodes[i] = if q.is_one() {
                            self.nodes[t as usize].clone()
                        } else {
                            Ir::Scale(q, t)
                        };
                        changed = true;
                    }
                    Ir::Sum(k, terms) => {
                        let mut nk = k.clone();
                        let mut nt: Vec<(IrId, Q)> = Vec::with_capacity(terms.len());
                        let mut any = false;
                        for (t, q) in terms {
                            match self.nodes[t as usize].clone() {
                                Ir::Scale(c, u) => {
                                    nt.push((u, &q * &c));
                                    any = true;
                                }
                                Ir::Prod(_) if q.abs() != Q::one() && use_of(&uses, t) == 1 => {
                                    match self.absorb_constant(t, &q.abs(), &uses) {
                                        Some(np) => {
                                            nt.push((
                                                np,
                                                if q.is_negative() {
                                                    Q::from(-1)
                                                } else {
                                                    Q::one()
                                                },
                                            ));
                                            any = true;
                                        }
                                        None => nt.push((t, q)),
                                    }
                                }
                                Ir::Sum(k2, inner) if use_of(&uses, t) == 1 => {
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
                                    if q.is_one() {
                                        self.nodes[t as usize].clone()
                                    } else {
                                        Ir::Scale(q, t)
                                    }
                                }
                                _ => Ir::Sum(nk, merged),
                            };
                            let _ = pre;
                            changed = true;
                        }
                    }
                    _ => {}
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// Multiplies the single-use product `p` by `c` in place by scaling one of its factors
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

    /// Global value numbering of the live graph: every node's operands are replaced by their
    /// representatives and put in canonical order (sums by operand, coefficients of equal
    /// operands added; products by base, exponents added), and nodes that are then equal
    /// become one. A sum whose first operand has a negative coefficient is made the negation
    /// of the sum with that coefficient positive (`-a + b` is `-(a - b)`), so that a sum and
    /// its negative are one node (the negation is free: it folds into the parent). Rewrites
    /// `outs` to the representatives.
    fn dedup(&mut self, outs: &mut [IrId]) {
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

    /// Where a program divides by `√b` anyway, divides by `b` as `(√b)²` too
    /// (`b^-n = (1/√b)^(2n)`: multiplications by a reciprocal already computed instead of
    /// another division).
    fn divide_by_roots(&mut self, outs: &[IrId]) {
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
    fn shared_denominators(&self, outs: &[IrId]) -> FxHashSet<IrId> {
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

    /// Pulls common factors out of sums: `a x + a y + z = a (x + y) + z`.
    fn factor_sums(&mut self, outs: &[IrId]) {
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

    fn factors_of(&self, t: IrId) -> Vec<(IrId, i32)> {
        match &self.nodes[t as usize] {
            Ir::Prod(fs) => fs.clone(),
            _ => vec![(t, 1)],
        }
    }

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

    fn make_prod(&mut self, mut fs: Vec<(IrId, i32)>, pre: bool) -> IrId {
        fs.sort();
        match fs.as_slice() {
            [] => self.push(Ir::Const(Q::one()), pre),
            [(b, 1)] => *b,
            _ => self.push(Ir::Prod(fs), pre),
        }
    }

    fn make_sum(&mut self, c: Q, mut terms: Vec<(IrId, Q)>, pre: bool) -> IrId {
        terms.sort_by_key(|t| t.0);
        if c.is_zero() && terms.len() == 1 && terms[0].1.is_one() {
            return terms[0].0;
        }
        if terms.is_empty() {
            return self.push(Ir::Const(c), pre);
        }
        self.push(Ir::Sum(c, terms), pre)
    }

    /// Greedy extraction of operand pairs shared by two or more sums, then by two or more
    /// products.
    fn extract_pairs(&mut self, outs: &[IrId]) {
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

/// A node's use count; nodes created after the count was taken count as shared.
fn use_of(uses: &[u32], id: IrId) -> u32 {
    uses.get(id as usize).copied().unwrap_or(u32::MAX)
}

/// Sorts terms and adds the coefficients of equal operands, dropping zero coefficients.
fn merge_terms(mut ts: Vec<(IrId, Q)>) -> Vec<(IrId, Q)> {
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
fn merge_factors(mut fs: Vec<(IrId, i32)>) -> Vec<(IrId, i32)> {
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

/// An ordered wrapper so rationals can sit in a heap entry.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord)]
struct KeyQ(Q);

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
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

fn children(ir: &Ir) -> Vec<IrId> {
    match ir {
        Ir::Input(_) | Ir::Const(_) => vec![],
        Ir::Sum(_, t) => t.iter().map(|x| x.0).collect(),
        Ir::Prod(f) => f.iter().map(|x| x.0).collect(),
        Ir::Scale(_, t) | Ir::Root(t, _) | Ir::Call(_, t) => vec![*t],
    }
}

/// Lowering of the intermediate form to binary instructions, hash-consed.
struct Lowerer<'g> {
    ir: &'g IrGraph,
    insts: Vec<Inst>,
    prelude: Vec<bool>,
    dedup: FxHashMap<Inst, Reg>,
    memo: FxHashMap<IrId, Reg>,
    powers: FxHashMap<(Reg, u32), Reg>,
    in_prelude: bool,
    /// Bases whose negative powers are taken as powers of their reciprocal, `b^-n = (1/b)^n`
    /// (one division for all the products that divide by `b`).
    recip: FxHashSet<IrId>,
}

impl<'g> Lowerer<'g> {
    fn new(ir: &'g IrGraph) -> Lowerer<'g> {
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

    fn lower(&mut self, id: IrId) -> Reg {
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
