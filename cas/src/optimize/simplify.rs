//! Rewriting roots into equal, cheaper forms before value numbering: rational
//! simplification (common factors cancelled, `cos²` or `sin²` eliminated) and reduction
//! modulo the implicit definitions (`r` of Kerr-Schild Kerr). Both only propose candidates;
//! [`super::roots`] keeps a candidate where the compiled program gets shorter.

use crate::expr::poly::{
    convert, definition_polys, divide_out, exp_of, split_content, to_expr, to_factored_expr,
    trig_pairs, var_factor, Memo, Monomial, Poly, ATOM_BASE, SQRT_BASE,
};
use crate::expr::rational::Q;
use crate::expr::{Arena, Node, NodeId, SymId, SymKind};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

/// Largest polynomial (in terms) that [`simplify_rational`] works with; beyond it the
/// expression is left as it is.
const SIMPLIFY_LIMIT: usize = 400;

/// Rewrites rational expressions as `c · Π fᵢ^eᵢ · N / D`: numerator and denominator are
/// expanded as polynomials in the symbols and the `sin`/`cos` atoms, reduced with
/// `cos² u = 1 − sin² u` (or the reverse: [`RationalSimplifier::new`]'s choice), and divided
/// by every candidate factor that divides them, so that common factors cancel. Candidates
/// are the definitions (`Σ`, `Δ`), the sums that occur in the expression itself, and the
/// factors already found in earlier expressions, which keeps the factorisations of a set of
/// components alike (so they share their factors). This finds what a derivation's structure
/// hides: the Boyer-Lindquist `Γ^t_tr`, derived as a sum of products of inverse-metric and
/// metric-derivative terms, is `M (r² + a²)(r² − a² cos²θ) / (Σ² Δ)`.
pub struct RationalSimplifier {
    pairs: Vec<(u32, u32)>,
    eliminate_cos: bool,
    /// Candidate factors, each with the definition it is a multiple of where it is one:
    /// `(symbol, k)` with the factor equal to `symbol / k`.
    pool: Vec<(Option<(SymId, Q)>, Poly)>,
}

impl RationalSimplifier {
    /// A simplifier for expressions of `arena`, eliminating `cos²` (or `sin²`).
    pub fn new(arena: &Arena, eliminate_cos: bool) -> RationalSimplifier {
        let mut s = RationalSimplifier {
            pairs: trig_pairs(arena),
            eliminate_cos,
            pool: Vec::new(),
        };
        let defs = definition_polys(arena, true, SIMPLIFY_LIMIT);
        for (sym, p) in &defs {
            let p = s.reduce(p);
            s.add_candidate(Some(*sym), p);
        }
        // Sums of a few of a small definition's terms, with either sign, are likely factors
        // too (`r² + a²` and `r² − 2 M r` from `Δ`, `r² − a² cos²θ` from `Σ`).
        for (_, p) in &defs {
            let terms: Vec<(&Monomial, &Q)> = p.terms.iter().collect();
            if terms.len() > 4 {
                continue;
            }
            let n = terms.len();
            for subset in 1u32..(1 << n) {
                if subset.count_ones() < 2 {
                    continue;
                }
                let members: Vec<usize> = (0..n).filter(|i| subset & (1 << i) != 0).collect();
                // The first member keeps its sign; the others take every sign.
                for signs in 0u32..(1 << (members.len() - 1)) {
                    let mut q = Poly::zero();
                    for (k, &i) in members.iter().enumerate() {
                        let flip = k > 0 && signs & (1 << (k - 1)) != 0;
                        let c = if flip {
                            -terms[i].1.clone()
                        } else {
                            terms[i].1.clone()
                        };
                        q.add_term(terms[i].0.clone(), c);
                    }
                    let q = s.reduce(&q);
                    s.add_candidate(None, q);
                }
            }
        }
        s
    }

    fn reduce(&self, p: &Poly) -> Poly {
        self.pairs.iter().fold(p.clone(), |p, &(c, s)| {
            if self.eliminate_cos {
                p.reduce_pythagoras(c, s)
            } else {
                p.reduce_pythagoras(s, c)
            }
        })
    }

    /// `p` reduced with `cos² = 1 − sin²` or with `sin² = 1 − cos²`, whichever has fewer
    /// terms (`r² − a² + a² sin²θ` is written `r² − a² cos²θ`).
    fn shortest(&self, p: &Poly) -> Poly {
        if self.pairs.is_empty() {
            return p.clone();
        }
        let other = self.pairs.iter().fold(p.clone(), |p, &(c, s)| {
            if self.eliminate_cos {
                p.reduce_pythagoras(s, c)
            } else {
                p.reduce_pythagoras(c, s)
            }
        });
        if other.len() < p.len() {
            other
        } else {
            p.clone()
        }
    }

    fn add_candidate(&mut self, sym: Option<SymId>, p: Poly) {
        let (k, m, rest) = split_content(&p);
        let sym = if m.is_empty() { sym } else { None };
        if rest.len() >= 2 && !self.pool.iter().any(|(_, q)| *q == rest) {
            self.pool.push((sym.map(|s| (s, k)), rest));
        }
    }

    /// The pool's factor `i` as an expression.
    fn factor_node(&self, arena: &mut Arena, i: usize) -> NodeId {
        match &self.pool[i].0 {
            Some((sym, k)) => {
                let node = arena.sym(*sym);
                arena.mul_pow(k.pow(-1), &[(node, Q::one())])
            }
            None => {
                let p = self.shortest(&self.pool[i].1);
                to_expr(arena, &p)
            }
        }
    }

    /// The simplified expression, or `None` when `id` is not rational in its symbols and
    /// atoms or grows beyond a fixed size.
    pub fn simplify(&mut self, arena: &mut Arena, id: NodeId) -> Option<NodeId> {
        let mut memo = BTreeMap::new();
        let f = convert(arena, id, &mut memo, true, SIMPLIFY_LIMIT)?;
        let (num, den) = (self.reduce(&f.num), self.reduce(&f.den));
        if num.is_zero() {
            return Some(arena.int(0));
        }
        // The sums of the expression are candidate factors.
        for node in arena.reachable(&[id]) {
            if let Node::Add(..) = arena.node(node) {
                let mut memo = BTreeMap::new();
                if let Some(g) = convert(arena, node, &mut memo, true, 16) {
                    if g.den.len() == 1 {
                        let p = self.reduce(&g.num);
                        self.add_candidate(None, p);
                    }
                }
            }
        }
        // Smallest first, definitions before other sums of the same size.
        self.pool.sort_by_key(|(sym, p)| (p.len(), sym.is_none()));
        Some(self.rebuild(arena, num, den))
    }

    /// `p` written in powers of the definition that shortens it most,
    /// `p = r₀ + D (r₁ + D (r₂ + …))` with remainders `rᵢ` free of `D`'s leading term
    /// (`r⁵ + 2 r³ a² cos²θ + r a⁴ cos⁴θ` is `r Σ²`), or expanded if none does.
    fn horner(&self, arena: &mut Arena, p: &Poly) -> NodeId {
        let mut best: Option<(usize, usize, Vec<Poly>)> = None;
        for (i, (sym, d)) in self.pool.iter().enumerate() {
            if sym.is_none() {
                continue;
            }
            let mut digits = Vec::new();
            let mut rest = p.clone();
            while !rest.is_zero() && digits.len() < 16 {
                let Some((q, r)) = rest.div_rem(d) else {
                    break;
                };
                digits.push(r);
                rest = q;
            }
            if !rest.is_zero() || digits.len() < 2 {
                continue;
            }
            let size: usize = digits.iter().map(Poly::len).sum::<usize>() + digits.len();
            if size < p.len() && best.as_ref().is_none_or(|b| size < b.0) {
                best = Some((size, i, digits));
            }
        }
        let Some((_, i, digits)) = best else {
            let p = self.shortest(p);
            return to_expr(arena, &p);
        };
        let d = self.factor_node(arena, i);
        let mut acc: Option<NodeId> = None;
        for digit in digits.iter().rev() {
            let digit = self.shortest(digit);
            let r = to_factored_expr(arena, &digit);
            acc = Some(match acc {
                None => r,
                Some(a) => {
                    let t = arena.mul(&[d, a]);
                    arena.add(&[r, t])
                }
            });
        }
        acc.expect("two or more digits")
    }

    fn rebuild(&mut self, arena: &mut Arena, num: Poly, den: Poly) -> NodeId {
        let (mut num, mut den) = (num, den);
        let mut exp: Vec<i64> = vec![0; self.pool.len()];
        for (i, (_, d)) in self.pool.iter().enumerate() {
            let k = divide_out(&mut den, d, 64);
            let cancel = divide_out(&mut num, d, k);
            exp[i] = i64::from(cancel) - i64::from(k);
        }
        for (i, (_, d)) in self.pool.iter().enumerate() {
            exp[i] += i64::from(divide_out(&mut num, d, 64));
        }
        let (cn, mn, num) = split_content(&num);
        let (cd, md, den) = split_content(&den);
        let mut var_exp: BTreeMap<u32, i64> = BTreeMap::new();
        for &(v, e) in &mn {
            *var_exp.entry(v).or_default() += i64::from(e);
        }
        for &(v, e) in &md {
            *var_exp.entry(v).or_default() -= i64::from(e);
        }
        let mut factors: Vec<(NodeId, Q)> = Vec::new();
        let used: Vec<(usize, i64)> = exp
            .iter()
            .enumerate()
            .filter(|(_, &e)| e != 0)
            .map(|(i, &e)| (i, e))
            .collect();
        for (i, e) in used {
            let node = self.factor_node(arena, i);
            factors.push((node, Q::from(e)));
        }
        for (&v, &e) in &var_exp {
            if e != 0 {
                factors.push(var_factor(arena, v, e));
            }
        }
        // What is left over joins the pool for the expressions that follow.
        if num.len() >= 2 {
            factors.push((self.horner(arena, &num), Q::one()));
            self.add_candidate(None, num);
        }
        if den.len() >= 2 {
            factors.push((self.horner(arena, &den), Q::from(-1)));
            self.add_candidate(None, den);
        }
        arena.mul_pow(&cn * &cd.pow(-1), &factors)
    }
}

/// Rewrites expressions modulo implicit definitions given by a square root: a definition
/// `r = √V` (with a relation, like the Kerr-Schild `r`) means `r² = V`, and a root `w = √W`
/// means `w² = W`. Every sum of the expressions is reduced with those (definitions without a
/// relation inlined) and replaced where that makes it a monomial, or a monomial times `r²`
/// (division by `V` done exactly in the field extension by `w`, with the conjugate
/// `V̄ = V(−w)`). For Kerr-Schild Kerr, with `s = R² − a²` and `w = √(s²/4 + a² z²)`, this finds
/// `r² − s/2 = w` and `r⁴ + a² z² = 2 r² w`, so `H = M r³/(r⁴ + a² z²) = M r / (2w)`: a
/// division less, and one that no longer waits for `r`. Expressions without such definitions
/// are returned as they are.
pub fn reduce_implicit(arena: &mut Arena, roots: &[NodeId]) -> Vec<NodeId> {
    let mut rels: BTreeMap<u32, Poly> = BTreeMap::new();
    let mut defined: Vec<(SymId, Poly)> = Vec::new();
    for (i, sym) in arena.symbols().iter().enumerate() {
        let SymKind::Def {
            value,
            relation: Some(_),
        } = sym.kind
        else {
            continue;
        };
        let Node::Mul(c, fs) = arena.node(value) else {
            continue;
        };
        let [(radicand, e)] = &fs[..] else {
            continue;
        };
        if !c.is_one() || *e != Q::new(1, 2) {
            continue;
        }
        let mut memo = BTreeMap::new();
        let Some(f) = convert(arena, *radicand, &mut memo, true, REDUCE_LIMIT) else {
            continue;
        };
        if !f.den.is_constant() {
            continue;
        }
        let v = f.num.scale(&f.den.constant_value().pow(-1));
        rels.insert(i as u32, v.clone());
        defined.push((SymId(i as u32), v));
    }
    if defined.is_empty() {
        return roots.to_vec();
    }
    let mut ctx = Reducer {
        rels,
        defined,
        memo: FxHashMap::default(),
        conv: BTreeMap::new(),
    };
    roots.iter().map(|&r| ctx.rewrite(arena, r)).collect()
}

/// Largest polynomial [`reduce_implicit`] works with, in terms.
const REDUCE_LIMIT: usize = 24;

struct Reducer {
    /// `var² = poly` for defined symbols and square-root atoms.
    rels: BTreeMap<u32, Poly>,
    /// Definitions `r = √V` with their `V`.
    defined: Vec<(SymId, Poly)>,
    memo: FxHashMap<NodeId, NodeId>,
    /// Polynomial conversions, shared by all the sums.
    conv: Memo,
}

impl Reducer {
    fn rewrite(&mut self, arena: &mut Arena, id: NodeId) -> NodeId {
        if let Some(&r) = self.memo.get(&id) {
            return r;
        }
        let r = match arena.node(id).clone() {
            Node::Num(_) => id,
            Node::Sym(s) => match arena.symbol(s).kind {
                SymKind::Def {
                    value,
                    relation: None,
                } => self.rewrite(arena, value),
                _ => id,
            },
            Node::Add(c, ts) => {
                let mut terms: Vec<NodeId> = ts.iter().map(|&t| self.rewrite(arena, t)).collect();
                terms.push(arena.num(c));
                let e = arena.add(&terms);
                self.simplify_sum(arena, e).unwrap_or(e)
            }
            Node::Mul(c, fs) => {
                let fs: Vec<(NodeId, Q)> = fs
                    .iter()
                    .map(|(b, e)| (self.rewrite(arena, *b), e.clone()))
                    .collect();
                arena.mul_pow(c, &fs)
            }
            Node::Call(f, x) => {
                let x = self.rewrite(arena, x);
                arena.call(f, x)
            }
        };
        self.memo.insert(id, r);
        r
    }

    /// `p` with every `u^k`, `k ≥ 2`, of a related variable replaced by `u^(k mod 2) · U^(k/2)`.
    fn reduce(&mut self, arena: &Arena, p: &Poly) -> Option<Poly> {
        let mut p = p.clone();
        for _ in 0..8 {
            let mut changed = false;
            let mut out = Poly::zero();
            for (m, c) in &p.terms {
                let mut term = Poly::constant(c.clone());
                let mut rest: Monomial = Vec::new();
                for &(v, e) in m {
                    if e >= 2 && self.relation(arena, v).is_some() {
                        let u = self.relation(arena, v)?.clone();
                        term = term.mul(&u.pow(e / 2));
                        if e % 2 == 1 {
                            rest.push((v, 1));
                        }
                        changed = true;
                    } else {
                        rest.push((v, e));
                    }
                }
                let mono = Poly {
                    terms: [(rest, Q::one())].into_iter().collect(),
                };
                out = out.add(&term.mul(&mono));
                if out.len() > REDUCE_LIMIT {
                    return None;
                }
            }
            p = out;
            if !changed {
                return Some(p);
            }
        }
        Some(p)
    }

    /// The relation `v² = U` of a defined symbol or a square-root atom.
    fn relation(&mut self, arena: &Arena, v: u32) -> Option<&Poly> {
        if !self.rels.contains_key(&v) && (SQRT_BASE..ATOM_BASE).contains(&v) {
            let base = arena.node_id((v - SQRT_BASE) as usize);
            let f = convert(arena, base, &mut self.conv, true, REDUCE_LIMIT)?;
            if !f.den.is_constant() {
                return None;
            }
            let u = f.num.scale(&f.den.constant_value().pow(-1));
            self.rels.insert(v, u);
        }
        self.rels.get(&v)
    }

    /// `n / d` exactly, in the extension by one square-root atom of `d` if it has one.
    fn divide(&mut self, arena: &Arena, n: &Poly, d: &Poly) -> Option<Poly> {
        let atom = d
            .terms
            .keys()
            .flat_map(|m| m.iter().map(|&(v, _)| v))
            .find(|v| (SQRT_BASE..ATOM_BASE).contains(v));
        let Some(w) = atom else {
            return n.exact_div(d);
        };
        let mut conj = Poly::zero();
        for (m, c) in &d.terms {
            let odd = exp_of(m, w) % 2 == 1;
            conj.add_term(m.clone(), if odd { -c.clone() } else { c.clone() });
        }
        let num = self.reduce(arena, &n.mul(&conj))?;
        let norm = self.reduce(arena, &d.mul(&conj))?;
        if norm.degree(w) > 0 {
            return None;
        }
        let q = num.exact_div(&norm)?;
        self.reduce(arena, &q)
    }

    fn simplify_sum(&mut self, arena: &mut Arena, e: NodeId) -> Option<NodeId> {
        let Node::Add(_, ts) = arena.node(e) else {
            return None;
        };
        // Only sums with a term in a power of a defined symbol can reduce (a quick test that
        // spares the polynomial conversion of every other sum).
        let defined = |n: NodeId| {
            arena
                .as_sym(n)
                .is_some_and(|s| self.defined.iter().any(|d| d.0 == s))
        };
        let direct = ts.iter().any(|&t| match arena.node(t) {
            Node::Mul(_, fs) => fs.iter().any(|(b, e)| defined(*b) && e.is_integer()),
            _ => defined(t),
        });
        if !direct {
            return None;
        }
        let terms =
            ts.len() + usize::from(!matches!(arena.node(e), Node::Add(c, _) if c.is_zero()));
        let f = convert(arena, e, &mut self.conv, true, REDUCE_LIMIT)?;
        if !f.den.is_constant() {
            return None;
        }
        let p = f.num.scale(&f.den.constant_value().pow(-1));
        let n = self.reduce(arena, &p)?;
        if n.len() <= 1 {
            return Some(monomial_expr(arena, &n));
        }
        let defined = self.defined.clone();
        for (sym, v) in &defined {
            if let Some(q) = self.divide(arena, &n, v) {
                if q.len() == 1 || q.len() + 1 < terms {
                    let qe = if q.len() == 1 {
                        monomial_expr(arena, &q)
                    } else {
                        to_expr(arena, &q)
                    };
                    let r = arena.sym(*sym);
                    let r2 = arena.powi(r, 2);
                    return Some(arena.mul(&[r2, qe]));
                }
            }
        }
        None
    }
}

/// A polynomial of at most one term as an expression (square-root atoms as roots).
fn monomial_expr(arena: &mut Arena, p: &Poly) -> NodeId {
    let Some((m, c)) = p.terms.iter().next() else {
        return arena.int(0);
    };
    let mut factors: Vec<(NodeId, Q)> = Vec::with_capacity(m.len());
    for &(v, e) in m {
        factors.push(var_factor(arena, v, i64::from(e)));
    }
    arena.mul_pow(c.clone(), &factors)
}
