//! The expression arena: a hash-consed DAG of canonical nodes.
//!
//! Invariants, established by the constructors and relied on everywhere else:
//! - structurally equal expressions are one node (`Arena::intern` deduplicates);
//! - a node's children always have smaller ids, so id order is a topological order;
//! - every node is in canonical form: sums and products are flattened, their operands sorted
//!   by id, like terms and like factors collected, numbers folded. Hence `x - x`, `x * x^-1`,
//!   `2x - x - x` and `(x y)/(y x)` are built as `0` or `1` directly, with no simplifier pass.
//!
//! Representation (after GiNaC): a sum is `constant + Σ terms`, where each term is a
//! non-numeric, non-sum node (a scaled term `c·m` is a product with coefficient `c`); a
//! product is `coeff · Π base_i^exp_i` with rational exponents.

use crate::expr::rational::Q;
use indexmap::IndexSet;
use rustc_hash::FxBuildHasher;
use std::fmt;

/// Index of a node in an [`Arena`]. Children always have smaller ids.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub(crate) u32);

impl NodeId {
    /// The position of the node in its arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Debug for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "n{}", self.0)
    }
}

/// Index of a symbol in an [`Arena`]'s symbol table.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct SymId(pub(crate) u32);

impl SymId {
    /// The position of the symbol in the symbol table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Elementary functions of one argument. `sqrt` is the power `1/2`, not a call.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Log,
}

impl Func {
    /// The function's name as written in metric files and generated code.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Log => "log",
        }
    }

    /// Looks a function up by name (`sqrt` is not a [`Func`]).
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "log" => Func::Log,
            _ => return None,
        })
    }

    /// Applies the function in f64.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Log => x.ln(),
        }
    }
}

/// One canonical node.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// An exact rational number.
    Num(Q),
    /// A coordinate, parameter, named definition or opaque function (see [`SymKind`]).
    Sym(SymId),
    /// `constant + Σ terms`; terms sorted by id, none numeric, none a sum, no two alike.
    Add(Q, Box<[NodeId]>),
    /// `coeff · Π base^exp`; bases sorted by id, none numeric with an integer exponent,
    /// none a product unless its exponent is fractional, exponents never zero.
    Mul(Q, Box<[(NodeId, Q)]>),
    /// A function call.
    Call(Func, NodeId),
}

/// What a symbol stands for.
#[derive(Clone, Debug)]
pub enum SymKind {
    /// The `i`-th coordinate.
    Coord(usize),
    /// A constant parameter of the metric (`M`, `a`).
    Param,
    /// A named definition `let name = value`. It stays a symbol in derived expressions; its
    /// derivatives come from `value`, or from the implicit relation `relation = 0` if given.
    Def {
        /// The explicit value.
        value: NodeId,
        /// `F` with `F(name, ...) = 0`, used for implicit differentiation and refinement.
        relation: Option<NodeId>,
    },
    /// A function of some coordinates with no explicit form, or one of its partial
    /// derivatives: `base` differentiated `orders[i]` times by coordinate `deps[i]`.
    Opaque {
        /// The underlying function's symbol (itself, for the function proper).
        base: SymId,
        /// Coordinates it depends on.
        deps: Vec<usize>,
        /// Derivative orders per dependency, all zero for the function itself.
        orders: Vec<u32>,
    },
    /// A placeholder introduced by an algorithm (never printed in user output).
    Temp,
}

/// A named symbol.
#[derive(Clone, Debug)]
pub struct Symbol {
    /// Name as written (`r`, `M`, or `f_r` for a derivative of `f`).
    pub name: String,
    /// Meaning.
    pub kind: SymKind,
    /// The symbol's node.
    pub node: NodeId,
}

/// The arena of canonical nodes and the symbol table they refer to.
#[derive(Clone, Default)]
pub struct Arena {
    nodes: IndexSet<Node, FxBuildHasher>,
    symbols: Vec<Symbol>,
    pub(crate) diff_memo: rustc_hash::FxHashMap<(NodeId, SymId), NodeId>,
    pub(crate) sym_diff: rustc_hash::FxHashMap<(SymId, SymId), NodeId>,
    pub(crate) implicits: rustc_hash::FxHashMap<SymId, crate::expr::diff::Implicit>,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Arena {
        Arena::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The id of the `i`-th node (ids are dense: `0..len()`).
    pub fn node_id(&self, i: usize) -> NodeId {
        assert!(i < self.len(), "node index out of range");
        NodeId(i as u32)
    }

    /// The node behind an id.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The symbol table.
    pub fn symbols(&self) -> &[Symbol] {
        &self.symbols
    }

    /// One symbol.
    pub fn symbol(&self, s: SymId) -> &Symbol {
        &self.symbols[s.index()]
    }

    /// Looks a symbol up by name.
    pub fn symbol_by_name(&self, name: &str) -> Option<SymId> {
        self.symbols
            .iter()
            .position(|s| s.name == name)
            .map(|i| SymId(i as u32))
    }

    /// If `id` is a symbol's node, that symbol.
    pub fn as_sym(&self, id: NodeId) -> Option<SymId> {
        match self.node(id) {
            Node::Sym(s) => Some(*s),
            _ => None,
        }
    }

    /// If `id` is a number, its value.
    pub fn as_num(&self, id: NodeId) -> Option<&Q> {
        match self.node(id) {
            Node::Num(q) => Some(q),
            _ => None,
        }
    }

    /// Whether `id` is the number zero.
    pub fn is_zero(&self, id: NodeId) -> bool {
        matches!(self.node(id), Node::Num(q) if q.is_zero())
    }

    fn intern(&mut self, node: Node) -> NodeId {
        let (i, _) = self.nodes.insert_full(node);
        NodeId(u32::try_from(i).expect("expression arena exceeds 2^32 nodes"))
    }

    /// Declares a new symbol and returns it.
    pub fn new_symbol(&mut self, name: impl Into<String>, kind: SymKind) -> SymId {
        let s = SymId(self.symbols.len() as u32);
        let node = self.intern(Node::Sym(s));
        self.symbols.push(Symbol {
            name: name.into(),
            kind,
            node,
        });
        s
    }

    /// Replaces a symbol's meaning (used to attach an implicit relation after the fact).
    pub fn set_symbol_kind(&mut self, s: SymId, kind: SymKind) {
        self.symbols[s.index()].kind = kind;
    }

    /// A symbol's node.
    pub fn sym(&self, s: SymId) -> NodeId {
        self.symbols[s.index()].node
    }

    /// An exact number.
    pub fn num(&mut self, q: Q) -> NodeId {
        self.intern(Node::Num(q))
    }

    /// An integer.
    pub fn int(&mut self, n: i64) -> NodeId {
        self.num(Q::from(n))
    }

    /// The sum of `terms`, in canonical form.
    pub fn add(&mut self, terms: &[NodeId]) -> NodeId {
        let mut constant = Q::zero();
        // Like terms keyed by their factor list (the term without its coefficient).
        let mut like: indexmap::IndexMap<Box<[(NodeId, Q)]>, Q, FxBuildHasher> =
            indexmap::IndexMap::default();
        let mut stack: Vec<(NodeId, Q)> = terms.iter().map(|&t| (t, Q::one())).collect();
        stack.reverse();
        while let Some((t, scale)) = stack.pop() {
            match self.node(t) {
                Node::Num(q) => constant += &(q * &scale),
                Node::Add(c, ts) => {
                    constant += &(c * &scale);
                    for &u in ts.iter().rev() {
                        stack.push((u, scale.clone()));
                    }
                }
                Node::Mul(c, fs) => {
                    let k = c * &scale;
                    *like.entry(fs.clone()).or_insert_with(Q::zero) += &k;
                }
                _ => {
                    *like
                        .entry(Box::new([(t, Q::one())]))
                        .or_insert_with(Q::zero) += &scale;
                }
            }
        }
        // A scaled sum `c·S` stays one term (keeping the structure that CSE shares), unless one
        // of its terms meets a term of this sum: then it is distributed, so that `x - x` is
        // zero when `x` is itself a sum, as it is for symbols.
        loop {
            let mut expand: Option<Box<[(NodeId, Q)]>> = None;
            for (key, _) in like.iter() {
                if key.len() != 1 || !key[0].1.is_one() {
                    continue;
                }
                if let Node::Add(_, inner) = self.node(key[0].0) {
                    let meets = inner.iter().any(|&t| {
                        let k: Box<[(NodeId, Q)]> = match self.node(t) {
                            Node::Mul(_, fs) => fs.clone(),
                            _ => Box::new([(t, Q::one())]),
                        };
                        like.contains_key(&k)
                    });
                    if meets {
                        expand = Some(key.clone());
                        break;
                    }
                }
            }
            let Some(key) = expand else { break };
            let c = like.shift_remove(&key).unwrap_or_else(Q::zero);
            let Node::Add(k0, inner) = self.node(key[0].0).clone() else {
                break;
            };
            constant += &(&k0 * &c);
            for &t in inner.iter() {
                let (k, f): (Q, Box<[(NodeId, Q)]>) = match self.node(t) {
                    Node::Mul(m, fs) => (m * &c, fs.clone()),
                    _ => (c.clone(), Box::new([(t, Q::one())])),
                };
                *like.entry(f).or_insert_with(Q::zero) += &k;
            }
        }
        let mut out: Vec<NodeId> = Vec::with_capacity(like.len());
        for (fs, c) in like {
            if !c.is_zero() {
                out.push(self.mul_canonical(c, fs));
            }
        }
        out.sort_unstable();
        match (out.len(), constant.is_zero()) {
            (0, _) => self.num(constant),
            (1, true) => out[0],
            _ => self.intern(Node::Add(constant, out.into_boxed_slice())),
        }
    }

    /// Builds `c · Π fs` from an already canonical factor list.
    fn mul_canonical(&mut self, c: Q, fs: Box<[(NodeId, Q)]>) -> NodeId {
        if c.is_zero() {
            return self.num(c);
        }
        if fs.is_empty() {
            return self.num(c);
        }
        if c.is_one() && fs.len() == 1 && fs[0].1.is_one() {
            return fs[0].0;
        }
        self.intern(Node::Mul(c, fs))
    }

    /// The product of `factors`, in canonical form.
    pub fn mul(&mut self, factors: &[NodeId]) -> NodeId {
        let pairs: Vec<(NodeId, Q)> = factors.iter().map(|&f| (f, Q::one())).collect();
        self.mul_pow(Q::one(), &pairs)
    }

    /// `coeff · Π base^exp`, in canonical form. This is the general product-and-power
    /// constructor; [`Arena::mul`] and [`Arena::pow`] call it.
    pub fn mul_pow(&mut self, coeff: Q, factors: &[(NodeId, Q)]) -> NodeId {
        let mut c = coeff;
        let mut like: indexmap::IndexMap<NodeId, Q, FxBuildHasher> = indexmap::IndexMap::default();
        let mut stack: Vec<(NodeId, Q)> = factors.to_vec();
        while let Some((b, e)) = stack.pop() {
            if e.is_zero() || c.is_zero() {
                continue;
            }
            match self.node(b) {
                Node::Num(q) => {
                    if q.is_zero() {
                        if e.is_negative() {
                            // 0^-n: keep it symbolic so evaluation yields inf, not a silent 0.
                            *like.entry(b).or_insert_with(Q::zero) += &e;
                        } else {
                            c = Q::zero();
                        }
                    } else if let Some(i) = e.to_i32().filter(|i| i.unsigned_abs() <= 1024) {
                        c *= &q.pow(i);
                    } else if let Some(root) = q.exact_pow(&e) {
                        c *= &root;
                    } else {
                        *like.entry(b).or_insert_with(Q::zero) += &e;
                    }
                }
                Node::Mul(k, fs) if e.is_integer() => {
                    let i = e.to_i32().expect("integer exponent out of range");
                    c *= &k.pow(i);
                    for (bb, ee) in fs.iter() {
                        stack.push((*bb, ee * &e));
                    }
                }
                Node::Mul(k, fs) if fs.len() == 1 && k.is_one() && combinable(&fs[0].1, &e) => {
                    stack.push((fs[0].0, &fs[0].1 * &e));
                }
                _ => *like.entry(b).or_insert_with(Q::zero) += &e,
            }
        }
        if c.is_zero() {
            return self.num(c);
        }
        let mut fs: Vec<(NodeId, Q)> = Vec::with_capacity(like.len());
        let mut refold = false;
        for (b, e) in like {
            if e.is_zero() {
                continue;
            }
            if matches!(self.as_num(b), Some(q) if !q.is_zero())
                && (e.is_integer() || e.abs() >= Q::one())
            {
                refold = true;
            }
            fs.push((b, e));
        }
        if refold {
            // Numeric bases whose exponents summed to something foldable (2^(1/2) 2^(1/2)).
            let mut keep = Vec::with_capacity(fs.len());
            for (b, e) in fs {
                let q = self.as_num(b).filter(|q| !q.is_zero()).cloned();
                match q {
                    Some(q) if e.is_integer() => c *= &q.pow(e.to_i32().unwrap_or(0)),
                    Some(q) if e.abs() >= Q::one() => {
                        let whole = e.trunc();
                        c *= &q.pow(whole.to_i32().unwrap_or(0));
                        keep.push((b, &e - &whole));
                    }
                    _ => keep.push((b, e)),
                }
            }
            fs = keep;
        }
        fs.sort_unstable_by_key(|p| p.0);
        self.mul_canonical(c, fs.into_boxed_slice())
    }

    /// `base^exp` for a rational exponent.
    pub fn pow(&mut self, base: NodeId, exp: Q) -> NodeId {
        self.mul_pow(Q::one(), &[(base, exp)])
    }

    /// `base^n` for an integer exponent.
    pub fn powi(&mut self, base: NodeId, n: i64) -> NodeId {
        self.pow(base, Q::from(n))
    }

    /// `sqrt(x)`, the power `1/2`.
    pub fn sqrt(&mut self, x: NodeId) -> NodeId {
        self.pow(x, Q::new(1, 2))
    }

    /// `-x`.
    pub fn neg(&mut self, x: NodeId) -> NodeId {
        self.scale(Q::from(-1), x)
    }

    /// `c · x`.
    pub fn scale(&mut self, c: Q, x: NodeId) -> NodeId {
        self.mul_pow(c, &[(x, Q::one())])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `a / b`.
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.mul_pow(Q::one(), &[(a, Q::one()), (b, Q::from(-1))])
    }

    /// A function call, with the obvious exact values folded.
    pub fn call(&mut self, f: Func, x: NodeId) -> NodeId {
        if self.is_zero(x) {
            match f {
                Func::Sin | Func::Tan => return self.int(0),
                Func::Cos | Func::Exp => return self.int(1),
                Func::Log => {}
            }
        }
        if f == Func::Log && matches!(self.as_num(x), Some(q) if q.is_one()) {
            return self.int(0);
        }
        if f == Func::Log {
            if let Node::Call(Func::Exp, y) = self.node(x) {
                return *y;
            }
        }
        if f == Func::Exp {
            if let Node::Call(Func::Log, y) = self.node(x) {
                return *y;
            }
        }
        self.intern(Node::Call(f, x))
    }

    /// The direct children of a node, in order.
    pub fn children(&self, id: NodeId) -> Vec<NodeId> {
        match self.node(id) {
            Node::Num(_) | Node::Sym(_) => vec![],
            Node::Add(_, ts) => ts.to_vec(),
            Node::Mul(_, fs) => fs.iter().map(|p| p.0).collect(),
            Node::Call(_, x) => vec![*x],
        }
    }

    /// All nodes reachable from `roots` (definitions' values included), in id order.
    pub fn reachable(&self, roots: &[NodeId]) -> Vec<NodeId> {
        let mut seen = vec![false; self.len()];
        let mut stack: Vec<NodeId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            match self.node(id) {
                Node::Sym(s) => {
                    if let SymKind::Def { value, .. } = &self.symbol(*s).kind {
                        stack.push(*value);
                    }
                }
                _ => stack.extend(self.children(id)),
            }
        }
        (0..self.len())
            .filter(|&i| seen[i])
            .map(|i| NodeId(i as u32))
            .collect()
    }

    /// Whether the expressions `roots` divide by exact zero: a factor `0^e` with `e < 0`, which
    /// the arena keeps symbolic instead of folding to a number. Definitions' values are not
    /// followed (each is checked when it is defined), so the walk visits only the nodes of
    /// `roots` themselves.
    pub fn divides_by_zero(&self, roots: &[NodeId]) -> bool {
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack: Vec<NodeId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            if let Node::Mul(_, fs) = self.node(id) {
                if fs
                    .iter()
                    .any(|(b, e)| e.is_negative() && self.as_num(*b).is_some_and(Q::is_zero))
                {
                    return true;
                }
            }
            stack.extend(self.children(id));
        }
        false
    }

    /// Whether `id` depends on symbol `s` (directly or through definitions).
    pub fn depends_on(&self, id: NodeId, s: SymId) -> bool {
        let target = self.sym(s);
        self.reachable(&[id]).contains(&target)
    }

    /// Prints a node as an s-expression, for diagnostics and snapshots.
    pub fn display(&self, id: NodeId) -> Display<'_> {
        Display { arena: self, id }
    }
}

/// Whether `(b^e1)^e2 = b^(e1 e2)` holds for every real `b` where the left side is real.
fn combinable(e1: &Q, e2: &Q) -> bool {
    e2.is_integer() || e1.numer_is_odd()
}

/// An s-expression view of a node.
pub struct Display<'a> {
    arena: &'a Arena,
    id: NodeId,
}

impl fmt::Display for Display<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.arena;
        let sub = |id| Display { arena: a, id };
        match a.node(self.id) {
            Node::Num(q) => write!(f, "{q}"),
            Node::Sym(s) => write!(f, "{}", a.symbol(*s).name),
            Node::Add(c, ts) => {
                write!(f, "(+")?;
                if !c.is_zero() {
                    write!(f, " {c}")?;
                }
                for &t in ts.iter() {
                    write!(f, " {}", sub(t))?;
                }
                write!(f, ")")
            }
            Node::Mul(c, fs) => {
                write!(f, "(*")?;
                if !c.is_one() {
                    write!(f, " {c}")?;
                }
                for (b, e) in fs.iter() {
                    if e.is_one() {
                        write!(f, " {}", sub(*b))?;
                    } else {
                        write!(f, " (^ {} {e})", sub(*b))?;
                    }
                }
                write!(f, ")")
            }
            Node::Call(func, x) => write!(f, "({} {})", func.name(), sub(*x)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Arena, NodeId, NodeId) {
        let mut a = Arena::new();
        let x = a.new_symbol("x", SymKind::Coord(0));
        let y = a.new_symbol("y", SymKind::Coord(1));
        let (x, y) = (a.sym(x), a.sym(y));
        (a, x, y)
    }

    #[test]
    fn canonical_cancellations() {
        let (mut a, x, y) = setup();
        let zero = a.int(0);
        let one = a.int(1);
        assert_eq!(a.sub(x, x), zero);
        let xi = a.powi(x, -1);
        assert_eq!(a.mul(&[x, xi]), one);
        let two_x = a.scale(Q::from(2), x);
        let t = a.sub(two_x, x);
        assert_eq!(a.sub(t, x), zero);
        let xy = a.mul(&[x, y]);
        let yx = a.mul(&[y, x]);
        assert_eq!(xy, yx);
        assert_eq!(a.div(xy, yx), one);
    }

    #[test]
    fn sums_cancel_like_symbols() {
        let (mut a, x, y) = setup();
        let one = a.int(1);
        let s = a.add(&[x, y, one]);
        let d = a.sub(s, s);
        assert!(a.is_zero(d));
        let three = a.scale(Q::from(3), s);
        let t = a.scale(Q::from(-3), x);
        let u = a.scale(Q::from(-3), y);
        let m3 = a.int(-3);
        let z = a.add(&[three, t, u, m3]);
        assert!(a.is_zero(z), "{}", a.display(z));
    }

    #[test]
    fn like_terms_and_factors() {
        let (mut a, x, y) = setup();
        let s1 = a.add(&[x, y, x]);
        let two_x = a.scale(Q::from(2), x);
        let s2 = a.add(&[y, two_x]);
        assert_eq!(s1, s2);
        let p1 = a.mul(&[x, y, x]);
        let x2 = a.powi(x, 2);
        let p2 = a.mul(&[y, x2]);
        assert_eq!(p1, p2);
        let sq = a.sqrt(x);
        let back = a.powi(sq, 2);
        assert_eq!(back, x);
        // (x^2)^(1/2) is |x|, so it must not collapse to x.
        let x2h = a.sqrt(x2);
        assert_ne!(x2h, x);
    }

    #[test]
    fn numbers_fold() {
        let mut a = Arena::new();
        let four = a.int(4);
        let two = a.int(2);
        assert_eq!(a.sqrt(four), two);
        let r2 = a.sqrt(two);
        let p = a.mul(&[r2, r2]);
        assert_eq!(p, two);
        let half = a.num(Q::new(1, 2));
        let s = a.add(&[half, half]);
        assert_eq!(a.as_num(s), Some(&Q::one()));
    }
}
