//! Conversion of arena expressions into the intermediate form, hash-consed: every
//! structurally equal subexpression of the roots becomes one numbered node.
//!
//! Sums' coefficients are split off their terms (`2 x y` and `x y` share `x y`), powers
//! become integer exponents with roots as separate nodes, definitions are inlined, and
//! implicit definitions go to the prelude (optionally refined by Newton steps).

use super::ir::{Ir, IrGraph, IrId};
use super::CompileError;
use crate::expr::rational::Q;
use crate::expr::{Arena, Node, NodeId, SymId, SymKind};
use rustc_hash::FxHashMap;

/// Converts arena nodes into [`Ir`] nodes, sharing equal ones.
pub(super) struct Builder<'a> {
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
    /// A builder for a program whose inputs are `inputs` (in order), with `refine` Newton
    /// steps on implicit definitions.
    pub(super) fn new(arena: &'a Arena, inputs: &[SymId], refine: usize) -> Builder<'a> {
        Builder {
            arena,
            inputs: inputs.iter().enumerate().map(|(i, &s)| (s, i)).collect(),
            nodes: Vec::new(),
            dedup: FxHashMap::default(),
            prelude: Vec::new(),
            in_prelude: false,
            memo: FxHashMap::default(),
            refine,
        }
    }

    /// The nodes built so far, for the optimiser's passes.
    pub(super) fn into_graph(self) -> IrGraph {
        IrGraph {
            nodes: self.nodes,
            prelude: self.prelude,
            root_of: FxHashMap::default(),
        }
    }

    /// The node `ir`, shared with an equal one built before.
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

    /// The node of arena node `id` (memoised).
    pub(super) fn convert(&mut self, id: NodeId) -> Result<IrId, CompileError> {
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

    /// The sum `c + Σ terms`, or the one term itself (scaled) when that is all it is.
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

    /// The product of arena factors `fs`: integer powers of their bases, fractional parts as
    /// roots.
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

    /// The product of `factors`, equal bases merged.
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
