//! Exact multivariate polynomials and rational functions, used to *prove* identities that
//! canonical forms alone do not see, such as the nullness of the Kerr-Schild vector
//! `η^ab l_a l_b = 0`, which holds only modulo the `such that` relation that defines `r`.
//!
//! An expression is turned into a quotient of polynomials in its free symbols (definitions
//! without a relation are expanded; definitions with one stay variables); the numerator is then
//! reduced by pseudo-division by each relation in its defined variable. A zero remainder proves
//! the identity wherever the denominators and leading coefficients do not vanish.

use crate::expr::{Arena, Node, NodeId, SymId, SymKind};
use crate::rational::Q;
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
    fn too_big(&self) -> bool {
        self.num.len() > TERM_LIMIT || self.den.len() > TERM_LIMIT
    }
}

/// Converts an expression into a rational function of its free symbols, expanding
/// definitions that have no implicit relation. `None` if it is not rational (a square root of
/// a non-definition, a function call) or grows beyond a fixed size.
pub fn to_ratfn(arena: &Arena, id: NodeId) -> Option<RatFn> {
    let mut memo: BTreeMap<NodeId, RatFn> = BTreeMap::new();
    convert(arena, id, &mut memo, false)
}

/// Variable number of a function-call atom (`sin θ`), above every symbol's.
const ATOM_BASE: u32 = 1 << 30;

fn convert(
    arena: &Arena,
    id: NodeId,
    memo: &mut BTreeMap<NodeId, RatFn>,
    atoms: bool,
) -> Option<RatFn> {
    if let Some(r) = memo.get(&id) {
        return Some(r.clone());
    }
    let r = match arena.node(id) {
        Node::Num(q) => RatFn::constant(q.clone()),
        Node::Sym(s) => match &arena.symbol(*s).kind {
            SymKind::Def {
                value,
                relation: None,
            } => convert(arena, *value, memo, atoms)?,
            _ => RatFn {
                num: Poly::var(s.0),
                den: Poly::constant(Q::one()),
            },
        },
        Node::Add(c, ts) => {
            let mut acc = RatFn::constant(c.clone());
            for &t in ts.iter() {
                acc = acc.add(&convert(arena, t, memo, atoms)?);
                if acc.too_big() {
                    return None;
                }
            }
            acc
        }
        Node::Mul(c, fs) => {
            let mut acc = RatFn::constant(c.clone());
            for (b, e) in fs.iter() {
                let n = e.to_i32()?;
                if n.unsigned_abs() > 16 {
                    return None;
                }
                acc = acc.mul(&convert(arena, *b, memo, atoms)?.powi(n)?);
                if acc.too_big() {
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
    memo.insert(id, r.clone());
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
            .map(|&(v, e)| {
                let node = if v >= ATOM_BASE {
                    arena.node_id((v - ATOM_BASE) as usize)
                } else {
                    arena.sym(SymId(v))
                };
                (node, Q::from(e as i64))
            })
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
    let f = convert(arena, id, &mut memo, true)?;
    let (mut num, mut den) = (f.num, f.den);
    // Pair sin u with cos u atoms.
    let atoms: Vec<(NodeId, crate::expr::Func, NodeId)> = (0..arena.len())
        .filter_map(|i| match arena.node(arena.node_id(i)) {
            Node::Call(func, x) => Some((arena.node_id(i), *func, *x)),
            _ => None,
        })
        .collect();
    for &(c_id, func, x) in &atoms {
        if func != crate::expr::Func::Cos {
            continue;
        }
        if let Some(&(s_id, _, _)) = atoms
            .iter()
            .find(|a| a.1 == crate::expr::Func::Sin && a.2 == x)
        {
            let (c, s) = (ATOM_BASE + c_id.0, ATOM_BASE + s_id.0);
            num = num.reduce_pythagoras(c, s);
            den = den.reduce_pythagoras(c, s);
        }
    }
    let q = num.exact_div(&den)?;
    Some(to_expr(arena, &q))
}
