//! Exact multivariate polynomials and rational functions, used to *prove* identities that
//! canonical forms alone do not see, such as the nullness of the Kerr-Schild vector
//! `η^ab l_a l_b = 0`, which holds only modulo the `such that` relation that defines `r`.
//!
//! An expression is turned into a quotient of polynomials in its free symbols (definitions
//! without a relation are expanded; definitions with one stay variables); the numerator is then
//! reduced by pseudo-division by each relation in its defined variable. A zero remainder proves
//! the identity wherever the denominators and leading coefficients do not vanish.

use crate::expr::rational::Q;
use crate::expr::{Arena, Node, NodeId, SymId, SymKind};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

/// A monomial: `(variable, exponent)` pairs sorted by variable, exponents positive.
pub type Monomial = Vec<(u32, u32)>;

/// A polynomial with exact rational coefficients.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly {
    terms: BTreeMap<Monomial, Q>,
}

/// Largest number of terms a polynomial may grow to before a conversion gives up.
const TERM_LIMIT: usize = 20_000;

impl Poly {
    /// The zero polynomial.
    pub fn zero() -> Poly {
        Poly::default()
    }

    /// A constant.
    pub fn constant(q: Q) -> Poly {
        let mut p = Poly::zero();
        if !q.is_zero() {
            p.terms.insert(Vec::new(), q);
        }
        p
    }

    /// A single variable.
    pub fn var(v: u32) -> Poly {
        let mut p = Poly::zero();
        p.terms.insert(vec![(v, 1)], Q::one());
        p
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    fn add_term(&mut self, m: Monomial, c: Q) {
        use std::collections::btree_map::Entry;
        match self.terms.entry(m) {
            Entry::Vacant(e) => {
                if !c.is_zero() {
                    e.insert(c);
                }
            }
            Entry::Occupied(mut e) => {
                *e.get_mut() += &c;
                if e.get().is_zero() {
                    e.remove();
                }
            }
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Poly) -> Poly {
        let mut r = self.clone();
        for (m, c) in &other.terms {
            r.add_term(m.clone(), c.clone());
        }
        r
    }

    /// `self * c`.
    pub fn scale(&self, c: &Q) -> Poly {
        let mut r = Poly::zero();
        if c.is_zero() {
            return r;
        }
        for (m, k) in &self.terms {
            r.terms.insert(m.clone(), k * c);
        }
        r
    }

    /// `self * other`.
    pub fn mul(&self, other: &Poly) -> Poly {
        let mut r = Poly::zero();
        for (m1, c1) in &self.terms {
            for (m2, c2) in &other.terms {
                r.add_term(mono_mul(m1, m2), c1 * c2);
            }
        }
        r
    }

    /// `self^n`.
    pub fn pow(&self, n: u32) -> Poly {
        let mut r = Poly::constant(Q::one());
        for _ in 0..n {
            r = r.mul(self);
        }
        r
    }

    /// Degree in variable `v`.
    pub fn degree(&self, v: u32) -> u32 {
        self.terms.keys().map(|m| exp_of(m, v)).max().unwrap_or(0)
    }

    /// The coefficient of `v^k`, a polynomial in the other variables.
    pub fn coeff(&self, v: u32, k: u32) -> Poly {
        let mut r = Poly::zero();
        for (m, c) in &self.terms {
            if exp_of(m, v) == k {
                let rest: Monomial = m.iter().copied().filter(|&(u, _)| u != v).collect();
                r.add_term(rest, c.clone());
            }
        }
        r
    }

    /// The pseudo-remainder of `self` by `divisor` as polynomials in `v`:
    /// `lc(divisor)^k · self = q · divisor + rem` with `deg_v(rem) < deg_v(divisor)`.
    pub fn pseudo_rem(&self, divisor: &Poly, v: u32) -> Option<Poly> {
        let dd = divisor.degree(v);
        if dd == 0 {
            return None;
        }
        let lc = divisor.coeff(v, dd);
        let mut r = self.clone();
        while !r.is_zero() && r.degree(v) >= dd {
            let rd = r.degree(v);
            let rc = r.coeff(v, rd);
            // r <- lc·r - rc·v^(rd-dd)·divisor
            let shift = Poly {
                terms: [(vec![(v, rd - dd)], Q::one())].into_iter().collect(),
            };
            let shift = if rd == dd {
                Poly::constant(Q::one())
            } else {
                shift
            };
            r = lc
                .mul(&r)
                .add(&rc.mul(&shift).mul(divisor).scale(&Q::from(-1)));
            if r.len() > TERM_LIMIT {
                return None;
            }
        }
        Some(r)
    }
}

/// `m / d` for a monomial `d` that divides `m`.
fn mono_quotient(m: &Monomial, d: &Monomial) -> Monomial {
    m.iter()
        .filter_map(|&(v, e)| {
            let e = e - exp_of(d, v);
            (e > 0).then_some((v, e))
        })
        .collect()
}

fn exp_of(m: &Monomial, v: u32) -> u32 {
    m.iter().find(|p| p.0 == v).map_or(0, |p| p.1)
}

fn mono_mul(a: &Monomial, b: &Monomial) -> Monomial {
    let mut r = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if j == b.len() || (i < a.len() && a[i].0 < b[j].0) {
            r.push(a[i]);
            i += 1;
        } else if i == a.len() || b[j].0 < a[i].0 {
            r.push(b[j]);
            j += 1;
        } else {
            r.push((a[i].0, a[i].1 + b[j].1));
            i += 1;
            j += 1;
        }
    }
    r
}

/// A quotient of polynomials.
#[derive(Clone, Debug)]
pub struct RatFn {
    /// Numerator.
    pub num: Poly,
    /// Denominator (never zero).
    pub den: Poly,
}

impl RatFn {
    fn constant(q: Q) -> RatFn {
        RatFn {
            num: Poly::constant(q),
            den: Poly::constant(Q::one()),
        }
    }
    fn add(&self, o: &RatFn) -> RatFn {
        if self.den == o.den {
            return RatFn {
                num: self.num.add(&o.num),
                den: self.den.clone(),
            };
        }
        // When one denominator divides the other, the larger is a common denominator.
        if self.den.len() <= o.den.len() {
            if let Some(q) = o.den.exact_div(&self.den) {
                return RatFn {
                    num: self.num.mul(&q).add(&o.num),
                    den: o.den.clone(),
                };
            }
        } else if let Some(q) = self.den.exact_div(&o.den) {
            return RatFn {
                num: o.num.mul(&q).add(&self.num),
                den: self.den.clone(),
            };
        }
        RatFn {
            num: self.num.mul(&o.den).add(&o.num.mul(&self.den)),
            den: self.den.mul(&o.den),
        }
    }
    fn mul(&self, o: &RatFn) -> RatFn {
        RatFn {
            num: self.num.mul(&o.num),
            den: self.den.mul(&o.den),
        }
    }
    fn powi(&self, n: i32) -> Option<RatFn> {
        if n >= 0 {
            Some(RatFn {
                num: self.num.pow(n as u32),
                den: self.den.pow(n as u32),
            })
        } else if self.num.is_zero() {
            None
        } else {
            Some(RatFn {
                num: self.den.pow(n.unsigned_abs()),
                den: self.num.pow(n.unsigned_abs()),
            })
        }
    }
    fn too_big(&self, limit: usize) -> bool {
        self.num.len() > limit || self.den.len() > limit
    }
}

/// Converts an expression into a rational function of its free symbols, expanding
/// definitions that have no implicit relation. `None` if it is not rational (a square root of
/// a non-definition, a function call) or grows beyond a fixed size.
pub fn to_ratfn(arena: &Arena, id: NodeId) -> Option<RatFn> {
    let mut memo: Memo = BTreeMap::new();
    convert(arena, id, &mut memo, false, TERM_LIMIT)
}

/// Variable number of a function-call atom (`sin θ`), above every symbol's.
const ATOM_BASE: u32 = 1 << 30;

/// Variable number of a square-root atom `√b` (`SQRT_BASE` + the id of `b`), between the
/// symbols' and the function calls'.
const SQRT_BASE: u32 = 1 << 29;

/// Conversions already made, failures included (`None`).
type Memo = BTreeMap<NodeId, Option<RatFn>>;

fn convert(arena: &Arena, id: NodeId, memo: &mut Memo, atoms: bool, limit: usize) -> Option<RatFn> {
    if let Some(r) = memo.get(&id) {
        return r.clone();
    }
    let r = convert_node(arena, id, memo, atoms, limit);
    memo.insert(id, r.clone());
    r
}

fn convert_node(
    arena: &Arena,
    id: NodeId,
    memo: &mut Memo,
    atoms: bool,
    limit: usize,
) -> Option<RatFn> {
    let r = match arena.node(id) {
        Node::Num(q) => RatFn::constant(q.clone()),
        Node::Sym(s) => match &arena.symbol(*s).kind {
            SymKind::Def {
                value,
                relation: None,
            } => convert(arena, *value, memo, atoms, limit)?,
            _ => RatFn {
                num: Poly::var(s.0),
                den: Poly::constant(Q::one()),
            },
        },
        Node::Add(c, ts) => {
            let mut acc = RatFn::constant(c.clone());
            for &t in ts.iter() {
                acc = acc.add(&convert(arena, t, memo, atoms, limit)?);
                if acc.too_big(limit) {
                    return None;
                }
            }
            acc
        }
        Node::Mul(c, fs) => {
            let mut acc = RatFn::constant(c.clone());
            for (b, e) in fs.iter() {
                // With atoms, `b^(n + ½)` is `b^n · √b`, the root a variable of its own.
                let e = if atoms
                    && e.to_i64_pair().is_some_and(|(_, d)| d == 2)
                    && b.0 < ATOM_BASE - SQRT_BASE
                {
                    acc = acc.mul(&RatFn {
                        num: Poly::var(SQRT_BASE + b.0),
                        den: Poly::constant(Q::one()),
                    });
                    e - &Q::new(1, 2)
                } else {
                    e.clone()
                };
                let n = e.to_i32()?;
                if n.unsigned_abs() > 16 {
                    return None;
                }
                if n == 0 {
                    continue;
                }
                acc = acc.mul(&convert(arena, *b, memo, atoms, limit)?.powi(n)?);
                if acc.too_big(limit) {
                    return None;
                }
            }
            acc
        }
        Node::Call(..) if atoms => RatFn {
            num: Poly::var(ATOM_BASE + id.0),
            den: Poly::constant(Q::one()),
        },
        Node::Call(..) => return None,
    };
    Some(r)
}

/// Tries to prove `id == 0` exactly, using the implicit relations of definitions.
/// `Some(true)`: proved; `Some(false)`: the reduced numerator is a nonzero polynomial;
/// `None`: the expression is outside what this method handles.
pub fn proves_zero(arena: &Arena, id: NodeId) -> Option<bool> {
    let f = to_ratfn(arena, id)?;
    let mut num = f.num;
    // Reduce by every implicit relation, newest definition first.
    let relations: Vec<(SymId, NodeId)> = arena
        .symbols()
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match s.kind {
            SymKind::Def {
                relation: Some(rel),
                ..
            } => Some((SymId(i as u32), rel)),
            _ => None,
        })
        .collect();
    for (s, rel) in relations.into_iter().rev() {
        if num.degree(s.0) == 0 {
            continue;
        }
        let relp = to_ratfn(arena, rel)?.num;
        num = num.pseudo_rem(&relp, s.0)?;
    }
    Some(num.is_zero())
}

/// Lexicographic monomial order (smaller variable numbers first), as division needs.
fn lex_cmp(a: &Monomial, b: &Monomial) -> std::cmp::Ordering {
    let (mut i, mut j) = (0, 0);
    loop {
        match (a.get(i), b.get(j)) {
            (None, None) => return std::cmp::Ordering::Equal,
            (Some(_), None) => return std::cmp::Ordering::Greater,
            (None, Some(_)) => return std::cmp::Ordering::Less,
            (Some(&(va, ea)), Some(&(vb, eb))) => {
                if va != vb {
                    return if va < vb {
                        std::cmp::Ordering::Greater
                    } else {
                        std::cmp::Ordering::Less
                    };
                }
                if ea != eb {
                    return ea.cmp(&eb);
                }
                i += 1;
                j += 1;
            }
        }
    }
}

impl Poly {
    /// Whether this is a constant (or zero).
    pub fn is_constant(&self) -> bool {
        self.terms.keys().all(|m| m.is_empty())
    }

    /// The constant term.
    pub fn constant_value(&self) -> Q {
        self.terms.get(&Vec::new()).cloned().unwrap_or_else(Q::zero)
    }

    fn leading(&self) -> Option<(&Monomial, &Q)> {
        self.terms.iter().max_by(|x, y| lex_cmp(x.0, y.0))
    }

    /// `self / d` if `d` divides `self` exactly.
    pub fn exact_div(&self, d: &Poly) -> Option<Poly> {
        let (dm, dc) = d.leading()?;
        let (dm, dc) = (dm.clone(), dc.clone());
        let inv = dc.pow(-1);
        let mut rem = self.clone();
        let mut quo = Poly::zero();
        let mut guard = 0;
        while let Some((rm, rc)) = rem.leading().map(|(m, c)| (m.clone(), c.clone())) {
            guard += 1;
            if guard > TERM_LIMIT {
                return None;
            }
            // The leading monomial of d must divide that of the remainder.
            let mut q: Monomial = Vec::new();
            for &(v, e) in &rm {
                let de = exp_of(&dm, v);
                if de > e {
                    return None;
                }
                if e > de {
                    q.push((v, e - de));
                }
            }
            if dm.iter().any(|&(v, _)| exp_of(&rm, v) == 0) {
                return None;
            }
            let t = Poly {
                terms: [(q, &rc * &inv)].into_iter().collect(),
            };
            quo = quo.add(&t);
            rem = rem.add(&t.mul(d).scale(&Q::from(-1)));
        }
        Some(quo)
    }

    /// Division with remainder by one polynomial in the lexicographic order:
    /// `self = q · d + rem`, no term of `rem` divisible by the leading term of `d`.
    pub fn div_rem(&self, d: &Poly) -> Option<(Poly, Poly)> {
        let (dm, dc) = d.leading()?;
        let (dm, dc) = (dm.clone(), dc.clone());
        let inv = dc.pow(-1);
        let mut p = self.clone();
        let mut quo = Poly::zero();
        let mut rem = Poly::zero();
        let mut guard = 0;
        while let Some((pm, pc)) = p.leading().map(|(m, c)| (m.clone(), c.clone())) {
            guard += 1;
            if guard > TERM_LIMIT {
                return None;
            }
            let divisible = dm.iter().all(|&(v, e)| exp_of(&pm, v) >= e);
            if !divisible {
                rem.add_term(pm.clone(), pc.clone());
                p.terms.remove(&pm);
                continue;
            }
            let q = mono_quotient(&pm, &dm);
            let t = Poly {
                terms: [(q, &pc * &inv)].into_iter().collect(),
            };
            quo = quo.add(&t);
            p = p.add(&t.mul(d).scale(&Q::from(-1)));
        }
        Some((quo, rem))
    }

    /// Eliminates `c^2` by `c^2 = 1 - s^2` for variables `c`, `s`.
    fn reduce_pythagoras(&self, c: u32, s: u32) -> Poly {
        // c^2 + s^2 - 1 is monic in c, so the pseudo-remainder is the exact reduction.
        let mut rel = Poly::zero();
        rel.add_term(vec![(c, 2)], Q::one());
        rel.add_term(vec![(s, 2)], Q::one());
        rel.add_term(vec![], Q::from(-1));
        self.pseudo_rem(&rel, c).unwrap_or_else(|| self.clone())
    }
}

/// Rebuilds an arena expression from a polynomial of [`to_ratfn`]'s variables.
fn to_expr(arena: &mut Arena, p: &Poly) -> NodeId {
    let mut terms = Vec::with_capacity(p.terms.len());
    for (m, c) in &p.terms {
        let factors: Vec<(NodeId, Q)> = m
            .iter()
            .map(|&(v, e)| var_factor(arena, v, i64::from(e)))
            .collect();
        terms.push(arena.mul_pow(c.clone(), &factors));
    }
    arena.add(&terms)
}

/// Simplifies a rational expression in its symbols and in `sin u`, `cos u` atoms: both sides
/// of the quotient are reduced with `cos² u = 1 − sin² u` and the denominator divided out when
/// it divides the numerator exactly (`g_tt g_φφ − g_tφ²` of Boyer-Lindquist Kerr becomes
/// `−Δ sin² θ`). `None` when the expression is outside this or nothing divides.
pub fn simplify_quotient(arena: &mut Arena, id: NodeId) -> Option<NodeId> {
    let mut memo = BTreeMap::new();
    let f = convert(arena, id, &mut memo, true, TERM_LIMIT)?;
    let (mut num, mut den) = (f.num, f.den);
    for (c, s) in trig_pairs(arena) {
        num = num.reduce_pythagoras(c, s);
        den = den.reduce_pythagoras(c, s);
    }
    let q = num.exact_div(&den)?;
    Some(to_factored_expr(arena, &q))
}

/// Rebuilds a polynomial as `c · m · P`, with `m` the largest monomial dividing every term and
/// `P` written as a definition's symbol when it equals one's expansion up to a constant
/// (`−r² sin²θ + 2 M r sin²θ − a² sin²θ` becomes `−Δ sin²θ`), so that the result cancels
/// against the factors of other expressions.
fn to_factored_expr(arena: &mut Arena, p: &Poly) -> NodeId {
    if p.is_zero() {
        return arena.int(0);
    }
    let (lead, common, rest) = split_content(p);
    let mut factors: Vec<(NodeId, Q)> = common
        .iter()
        .map(|&(v, e)| var_factor(arena, v, i64::from(e)))
        .collect();
    let rest_node = match definition_matching(arena, &rest) {
        Some((sym, k)) => {
            let node = arena.sym(sym);
            factors.push((node, Q::one()));
            return arena.mul_pow(&lead * &k, &factors);
        }
        None => to_expr(arena, &rest),
    };
    factors.push((rest_node, Q::one()));
    arena.mul_pow(lead, &factors)
}

/// A definition without a relation whose expansion is `p / k` for a constant `k`.
fn definition_matching(arena: &Arena, p: &Poly) -> Option<(SymId, Q)> {
    if p.len() < 2 {
        return None;
    }
    let (pm, pc) = p.terms.iter().next()?;
    for (sym, d) in definition_polys(arena, false, TERM_LIMIT) {
        if d.len() != p.len() {
            continue;
        }
        let Some(dc) = d.terms.get(pm) else {
            continue;
        };
        let k = pc * &dc.pow(-1);
        if d.scale(&k) == *p {
            return Some((sym, k));
        }
    }
    None
}

/// The base and exponent that variable `v` to the power `e` stands for: a symbol, a
/// function-call atom, or a square-root atom (`√b` to the `e` is `b^(e/2)`).
fn var_factor(arena: &Arena, v: u32, e: i64) -> (NodeId, Q) {
    if v >= ATOM_BASE {
        (arena.node_id((v - ATOM_BASE) as usize), Q::from(e))
    } else if v >= SQRT_BASE {
        (arena.node_id((v - SQRT_BASE) as usize), Q::new(e, 2))
    } else {
        (arena.sym(SymId(v)), Q::from(e))
    }
}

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

/// `(cos u, sin u)` atom variable pairs of the arena.
fn trig_pairs(arena: &Arena) -> Vec<(u32, u32)> {
    let atoms: Vec<(NodeId, crate::expr::Func, NodeId)> = (0..arena.len())
        .filter_map(|i| match arena.node(arena.node_id(i)) {
            Node::Call(func, x) => Some((arena.node_id(i), *func, *x)),
            _ => None,
        })
        .collect();
    let mut pairs = Vec::new();
    for &(c_id, func, x) in &atoms {
        if func != crate::expr::Func::Cos {
            continue;
        }
        if let Some(&(s_id, _, _)) = atoms
            .iter()
            .find(|a| a.1 == crate::expr::Func::Sin && a.2 == x)
        {
            pairs.push((ATOM_BASE + c_id.0, ATOM_BASE + s_id.0));
        }
    }
    pairs
}

/// The polynomial expansion of every definition without a relation that is a polynomial (in
/// its symbols, and in function-call and root atoms with `atoms`), up to `limit` terms.
fn definition_polys(arena: &Arena, atoms: bool, limit: usize) -> Vec<(SymId, Poly)> {
    let mut v = Vec::new();
    for (i, s) in arena.symbols().iter().enumerate() {
        let SymKind::Def {
            value,
            relation: None,
        } = s.kind
        else {
            continue;
        };
        let mut memo = BTreeMap::new();
        let Some(f) = convert(arena, value, &mut memo, atoms, limit) else {
            continue;
        };
        if f.den.is_constant() {
            v.push((
                SymId(i as u32),
                f.num.scale(&f.den.constant_value().pow(-1)),
            ));
        }
    }
    v
}

/// The monomial dividing every term, and the polynomial divided by it and by its first
/// coefficient: `p = c · m · rest`.
fn split_content(p: &Poly) -> (Q, Monomial, Poly) {
    let Some((first_m, first_c)) = p.terms.iter().next() else {
        return (Q::one(), Vec::new(), Poly::zero());
    };
    let mut common: Monomial = first_m.clone();
    for m in p.terms.keys() {
        common = common
            .iter()
            .filter_map(|&(v, e)| {
                let f = exp_of(m, v);
                (f > 0).then_some((v, e.min(f)))
            })
            .collect();
    }
    let lead = first_c.clone();
    let inv = lead.pow(-1);
    let mut rest = Poly::zero();
    for (m, c) in &p.terms {
        rest.add_term(mono_quotient(m, &common), c * &inv);
    }
    (lead, common, rest)
}

/// Divides `p` by `d` as many times as it goes (at most `max`), returning the count.
fn divide_out(p: &mut Poly, d: &Poly, max: u32) -> u32 {
    let mut k = 0;
    while k < max {
        match p.exact_div(d) {
            Some(q) => {
                *p = q;
                k += 1;
            }
            None => break,
        }
    }
    k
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
