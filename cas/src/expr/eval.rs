//! Evaluation of expressions in `f64`.
//!
//! Definitions are evaluated once from their values. A definition with an implicit relation
//! `F(s, …) = 0` is then refined by Newton steps on `F`, so that the value stays accurate where
//! its explicit formula cancels badly (the Kerr-Schild `r` near the equatorial disk).

use crate::expr::{Arena, Node, NodeId, SymId, SymKind};

/// Values for the free symbols (coordinates, parameters, opaque functions), by symbol.
#[derive(Clone, Debug, Default)]
pub struct Env {
    values: Vec<Option<f64>>,
}

impl Env {
    /// An empty environment.
    pub fn new() -> Env {
        Env::default()
    }

    /// Sets a symbol's value.
    pub fn set(&mut self, s: SymId, v: f64) -> &mut Env {
        if self.values.len() <= s.index() {
            self.values.resize(s.index() + 1, None);
        }
        self.values[s.index()] = Some(v);
        self
    }

    /// A symbol's value, if set.
    pub fn get(&self, s: SymId) -> Option<f64> {
        self.values.get(s.index()).copied().flatten()
    }
}

/// A memoising evaluator over one arena and one environment.
pub struct Evaluator<'a> {
    arena: &'a Arena,
    env: Env,
    vals: Vec<f64>,
    done: Vec<bool>,
    /// Newton refinement steps for implicit definitions (0 disables refinement).
    pub refine_steps: usize,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `env`. Unset free symbols evaluate to NaN.
    pub fn new(arena: &'a Arena, env: Env) -> Evaluator<'a> {
        Evaluator {
            arena,
            env,
            vals: vec![0.0; arena.len()],
            done: vec![false; arena.len()],
            refine_steps: 3,
        }
    }

    /// The value of `id`.
    pub fn eval(&mut self, id: NodeId) -> f64 {
        if self.done[id.index()] {
            return self.vals[id.index()];
        }
        let a = self.arena;
        let v = match a.node(id) {
            Node::Num(q) => q.to_f64(),
            Node::Sym(s) => self.symbol(*s),
            Node::Add(c, ts) => {
                let mut acc = c.to_f64();
                for &t in ts.iter() {
                    acc += self.eval(t);
                }
                acc
            }
            Node::Mul(c, fs) => {
                let mut acc = c.to_f64();
                for (b, e) in fs.iter() {
                    let x = self.eval(*b);
                    acc *= match e.to_i32() {
                        Some(i) => x.powi(i),
                        None if *e == crate::expr::rational::Q::new(1, 2) => x.sqrt(),
                        None if *e == crate::expr::rational::Q::new(-1, 2) => 1.0 / x.sqrt(),
                        None => x.powf(e.to_f64()),
                    };
                }
                acc
            }
            Node::Call(f, x) => {
                let x = self.eval(*x);
                f.apply(x)
            }
        };
        self.vals[id.index()] = v;
        self.done[id.index()] = true;
        v
    }

    fn symbol(&mut self, s: SymId) -> f64 {
        let a = self.arena;
        match &a.symbol(s).kind {
            SymKind::Def { value, relation } => {
                let mut v = self.eval(*value);
                if relation.is_some() && self.refine_steps > 0 {
                    if let Some(imp) = a.implicits.get(&s) {
                        v = self.refine(v, imp.relation, imp.d_relation, imp.held);
                    }
                }
                v
            }
            _ => self.env.get(s).unwrap_or(f64::NAN),
        }
    }

    /// Newton steps on `f(held) = 0` from `v`, accepted only while they shrink.
    fn refine(&mut self, mut v: f64, f: NodeId, df: NodeId, held: SymId) -> f64 {
        let nodes = self.arena.reachable(&[f, df]);
        let mut last = f64::INFINITY;
        for _ in 0..self.refine_steps {
            for &n in &nodes {
                self.done[n.index()] = false;
            }
            self.env.set(held, v);
            let (fv, dv) = (self.eval(f), self.eval(df));
            let step = fv / dv;
            if !step.is_finite() || step.abs() >= last || step.abs() > 1e-3 * v.abs().max(1e-300) {
                break;
            }
            last = step.abs();
            v -= step;
            if step == 0.0 {
                break;
            }
        }
        for &n in &nodes {
            self.done[n.index()] = false;
        }
        v
    }
}

/// Evaluates several roots at once.
pub fn eval_all(arena: &Arena, env: &Env, roots: &[NodeId]) -> Vec<f64> {
    let mut ev = Evaluator::new(arena, env.clone());
    roots.iter().map(|&r| ev.eval(r)).collect()
}

/// Exact evaluation in rational arithmetic, for identity testing at exact points.
///
/// `syms` gives rational values to free symbols; `calls` gives values to function-call nodes
/// (e.g. `sin θ = 2t/(1+t²)`, `cos θ = (1-t²)/(1+t²)` at a rational `t`, which makes every
/// expression in `sin θ, cos θ` rational). Definitions are evaluated from their values.
/// Returns `None` where the value is not rational (an irrational root, an unknown call,
/// division by zero).
pub struct ExactEvaluator<'a> {
    arena: &'a Arena,
    syms: rustc_hash::FxHashMap<SymId, crate::expr::rational::Q>,
    calls: rustc_hash::FxHashMap<NodeId, crate::expr::rational::Q>,
    memo: rustc_hash::FxHashMap<NodeId, Option<crate::expr::rational::Q>>,
}

impl<'a> ExactEvaluator<'a> {
    /// An exact evaluator with the given symbol and call values.
    pub fn new(
        arena: &'a Arena,
        syms: rustc_hash::FxHashMap<SymId, crate::expr::rational::Q>,
        calls: rustc_hash::FxHashMap<NodeId, crate::expr::rational::Q>,
    ) -> ExactEvaluator<'a> {
        ExactEvaluator {
            arena,
            syms,
            calls,
            memo: Default::default(),
        }
    }

    /// The exact value of `id`, if rational.
    pub fn eval(&mut self, id: NodeId) -> Option<crate::expr::rational::Q> {
        use crate::expr::rational::Q;
        if let Some(v) = self.memo.get(&id) {
            return v.clone();
        }
        if let Some(v) = self.calls.get(&id) {
            return Some(v.clone());
        }
        let a = self.arena;
        let v: Option<Q> = match a.node(id) {
            Node::Num(q) => Some(q.clone()),
            Node::Sym(s) => match &a.symbol(*s).kind {
                SymKind::Def { value, .. } => self.eval(*value),
                _ => self.syms.get(s).cloned(),
            },
            Node::Add(c, ts) => {
                let mut acc = c.clone();
                let mut ok = true;
                for &t in ts.iter() {
                    match self.eval(t) {
                        Some(v) => acc += &v,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                ok.then_some(acc)
            }
            Node::Mul(c, fs) => {
                let mut acc = Some(c.clone());
                for (b, e) in fs.iter() {
                    let x = self.eval(*b);
                    acc = match (acc, x) {
                        (Some(acc), Some(x)) => {
                            let p = match e.to_i32() {
                                Some(i) if !(x.is_zero() && i < 0) => Some(x.pow(i)),
                                Some(_) => None,
                                None => x.exact_pow(e),
                            };
                            p.map(|p| &acc * &p)
                        }
                        _ => None,
                    };
                }
                acc
            }
            Node::Call(..) => None,
        };
        self.memo.insert(id, v.clone());
        v
    }
}
