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
use std::collections::BTreeMap;

/// A monomial: `(variable, exponent)` pairs sorted by variable, exponents positive.
pub type Monomial = Vec<(u32, u32)>;

/// A polynomial with exact rational coefficients.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly {
    pub(crate) terms: BTreeMap<Monomial, Q>,
}

/// Largest number of terms a polynomial may grow to before a conversion gives up.
pub(crate) const TERM_LIMIT: usize = 20_000;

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

    pub(crate) fn add_term(&mut self, m: Monomial, c: Q) {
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
pub(crate) fn mono_quotient(m: &Monomial, d: &Monomial) -> Monomial {
    m.iter()
        .filter_map(|&(v, e)| {
            let e = e - exp_of(d, v);
            (e > 0).then_some((v, e))
        })
        .collect()
}

pub(crate) fn exp_of(m: &Monomial, v: u32) -> u32 {
    m.iter().find(|p| p.0 == v).map_or(0, |p| p.1)
}

pub(crate) fn mono_mul(a: &Monomial, b: &Monomial) -> Monomial {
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
pub(crate) const ATOM_BASE: u32 = 1 << 30;

/// Variable number of a square-root atom `√b` (`SQRT_BASE` + the id of `b`), between the
/// symbols' and the function calls'.
pub(crate) const SQRT_BASE: u32 = 1 << 29;

/// Conversions already made, failures included (`None`).
pub(crate) type Memo = BTreeMap<NodeId, Option<RatFn>>;

pub(crate) fn convert(
    arena: &Arena,
    id: NodeId,
    memo: &mut Memo,
    atoms: bool,
    limit: usize,
) -> Option<RatFn> {
    if let Some(r) = memo.get(&id) {
        return r.clone();
    }
    let r = convert_node(arena, id, memo, atoms, limit);
    memo.insert(id, r.clone());
    r
}

pub(crate) fn convert_node(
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
pub(crate) fn lex_cmp(a: &Monomial, b: &Monomial) -> std::cmp::Ordering {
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
    pub(crate) fn reduce_pythagoras(&self, c: u32, s: u32) -> Poly {
        // c^2 + s^2 - 1 is monic in c, so the pseudo-remainder is the exact reduction.
        let mut rel = Poly::zero();
        rel.add_term(vec![(c, 2)], Q::one());
        rel.add_term(vec![(s, 2)], Q::one());
        rel.add_term(vec![], Q::from(-1));
        self.pseudo_rem(&rel, c).unwrap_or_else(|| self.clone())
    }
}

/// Rebuilds an arena expression from a polynomial of [`to_ratfn`]'s variables.
pub(crate) fn to_expr(arena: &mut Arena, p: &Poly) -> NodeId {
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
pub(crate) fn to_factored_expr(arena: &mut Arena, p: &Poly) -> NodeId {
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
pub(crate) fn definition_matching(arena: &Arena, p: &Poly) -> Option<(SymId, Q)> {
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
pub(crate) fn var_factor(arena: &Arena, v: u32, e: i64) -> (NodeId, Q) {
    if v >= ATOM_BASE {
        (arena.node_id((v - ATOM_BASE) as usize), Q::from(e))
    } else if v >= SQRT_BASE {
        (arena.node_id((v - SQRT_BASE) as usize), Q::new(e, 2))
    } else {
        (arena.sym(SymId(v)), Q::from(e))
    }
}

/// `(cos u, sin u)` atom variable pairs of the arena.
pub(crate) fn trig_pairs(arena: &Arena) -> Vec<(u32, u32)> {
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
pub(crate) fn definition_polys(arena: &Arena, atoms: bool, limit: usize) -> Vec<(SymId, Poly)> {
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
pub(crate) fn split_content(p: &Poly) -> (Q, Monomial, Poly) {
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
pub(crate) fn divide_out(p: &mut Poly, d: &Poly, max: u32) -> u32 {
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
