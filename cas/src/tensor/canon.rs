//! The canonical form of a tensor expression: a sorted sum of monomials in which products are
//! expanded, derivatives pushed onto single heads by the product rule, `δ` and `g^ab g_bc`
//! contracted away, symmetric slots sorted (with the sign of antisymmetric ones applied) and
//! summed indices renamed canonically.
//!
//! Invariant: two expressions have equal [`Canon`]s exactly when the algorithm can prove them
//! equal from the declared monoterm symmetries, commutativity and renaming of summed indices.
//! A monomial equal to minus itself (`S_ab A^ab` with `S` symmetric and `A` antisymmetric) is
//! dropped. The search over factor orders and symmetry images keeps every candidate that ties
//! for the lexicographically least encoding (a beam of at most [`MAX_BEAM`] states), so the
//! form is canonical for all but pathological products.

use super::context::{Context, HeadId, HeadKind, KindId};
use super::expr::{err, Idx, TensorExpr, Tree};
use crate::expr::rational::Q;
use crate::expr::Func;
use super::error::TensorError as ParseError;
use rustc_hash::FxHashMap;
use std::fmt;

pub use super::search::MAX_BEAM;

/// Most monomials an expansion may produce before it is refused.
pub const MAX_TERMS: usize = 200_000;

/// What an index slot of a canonical monomial is called.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Label {
    /// A free index, by letter.
    Free(char),
    /// A free index, by its position among the expression's free indices (used to compare
    /// expressions up to renaming of free indices).
    Slot(u32),
    /// A summed index; canonical monomials number them from 0 in order of first appearance.
    Dummy(u32),
}

/// One index of a canonical monomial.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct CSlot {
    /// Kind.
    pub kind: KindId,
    /// Position.
    pub upper: bool,
    /// Name.
    pub label: Label,
}

/// The base of a factor.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Base {
    /// `∂_{derivs} head_{slots}`; derivative slots are lower and commute.
    Atom {
        /// The head.
        head: HeadId,
        /// Its slots.
        slots: Vec<CSlot>,
        /// Derivative indices.
        derivs: Vec<CSlot>,
    },
    /// A function of a scalar.
    Call(Func, Box<Canon>),
    /// A scalar sub-expression (raised to a power that could not be distributed).
    Sub(Box<Canon>),
}

/// `coeff · Π base^exp`; only slotless bases have exponents other than 1.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Mono {
    /// Rational coefficient (never zero in a [`Canon`]).
    pub coeff: Q,
    /// Factors in canonical order: slotless ones first (sorted), then tensor factors.
    pub factors: Vec<(Base, Q)>,
}

/// A canonical sum of monomials.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug, Default)]
pub struct Canon {
    /// Terms sorted by their factors; like terms merged.
    pub terms: Vec<Mono>,
}

impl Base {
    fn has_slots(&self) -> bool {
        match self {
            Base::Atom { slots, derivs, .. } => !slots.is_empty() || !derivs.is_empty(),
            _ => false,
        }
    }

    pub(crate) fn labels_mut(&mut self) -> impl Iterator<Item = &mut CSlot> {
        match self {
            Base::Atom { slots, derivs, .. } => slots.iter_mut().chain(derivs.iter_mut()),
            _ => <&mut [CSlot]>::default()
                .iter_mut()
                .chain(<&mut [CSlot]>::default().iter_mut()),
        }
    }

    pub(crate) fn labels(&self) -> impl Iterator<Item = &CSlot> {
        match self {
            Base::Atom { slots, derivs, .. } => slots.iter().chain(derivs.iter()),
            _ => <&[CSlot]>::default()
                .iter()
                .chain(<&[CSlot]>::default().iter()),
        }
    }
}

impl Canon {
    /// The zero expression.
    pub fn zero() -> Canon {
        Canon::default()
    }

    /// Whether the expression is identically zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// `c · self`.
    pub fn scale(&self, c: &Q) -> Canon {
        if c.is_zero() {
            return Canon::zero();
        }
        Canon {
            terms: self
                .terms
                .iter()
                .map(|m| Mono {
                    coeff: &m.coeff * c,
                    factors: m.factors.clone(),
                })
                .collect(),
        }
    }

    /// `self + other`, merged.
    pub fn add(&self, other: &Canon) -> Canon {
        let mut terms = self.terms.clone();
        terms.extend(other.terms.iter().cloned());
        merge(terms)
    }

    /// Renames free labels by `f` and canonicalises again (used to permute free slots).
    pub fn relabel(&self, ctx: &Context, f: &dyn Fn(Label) -> Label) -> Canon {
        let terms = self
            .terms
            .iter()
            .filter_map(|m| {
                let mut m = m.clone();
                for (b, _) in &mut m.factors {
                    for s in b.labels_mut() {
                        if !matches!(s.label, Label::Dummy(_)) {
                            s.label = f(s.label);
                        }
                    }
                }
                canon_mono(m, ctx)
            })
            .collect();
        merge(terms)
    }

    /// Prints the canonical form in metric-file syntax; free slots `Slot(k)` print as the
    /// letters of `free` (when given).
    pub fn display<'a>(&'a self, ctx: &'a Context, free: &'a [Idx]) -> impl fmt::Display + 'a {
        CanonDisplay {
            canon: self,
            ctx,
            free,
        }
    }

    /// Converts back to a tree; summed indices get letters of their kind not used by `free`.
    pub fn to_tree(&self, ctx: &Context, free: &[Idx]) -> Tree {
        let used: Vec<char> = free.iter().map(|i| i.letter).collect();
        to_tree(self, ctx, free, &used)
    }
}

fn to_tree(c: &Canon, ctx: &Context, free: &[Idx], used: &[char]) -> Tree {
    if c.terms.is_empty() {
        return Tree::Num(Q::zero());
    }
    let mut terms = Vec::new();
    for m in &c.terms {
        // Letters for the monomial's dummies.
        let mut names: FxHashMap<u32, char> = FxHashMap::default();
        let mut taken: Vec<char> = used.to_vec();
        let letter_of =
            |s: &CSlot, names: &mut FxHashMap<u32, char>, taken: &mut Vec<char>| -> char {
                match s.label {
                    Label::Free(c) => c,
                    Label::Slot(k) => free.get(k as usize).map_or('?', |i| i.letter),
                    Label::Dummy(d) => *names.entry(d).or_insert_with(|| {
                        let c = ctx
                            .kind(s.kind)
                            .letters
                            .iter()
                            .copied()
                            .find(|c| !taken.contains(c))
                            .unwrap_or('?');
                        taken.push(c);
                        c
                    }),
                }
            };
        let mut factors: Vec<(bool, Tree)> = Vec::new();
        let neg = m.coeff.is_negative();
        let c = m.coeff.abs();
        if !c.is_one() || m.factors.is_empty() {
            factors.push((false, Tree::Num(c)));
        }
        for (b, e) in &m.factors {
            let t = match b {
                Base::Atom {
                    head,
                    slots,
                    derivs,
                } => {
                    let idx =
                        |s: &CSlot, names: &mut FxHashMap<u32, char>, taken: &mut Vec<char>| Idx {
                            letter: letter_of(s, names, taken),
                            upper: s.upper,
                            kind: s.kind,
                            span: Default::default(),
                        };
                    let indices: Vec<Idx> = slots
                        .iter()
                        .map(|s| idx(s, &mut names, &mut taken))
                        .collect();
                    let mut t = Tree::Atom {
                        head: *head,
                        indices,
                        span: Default::default(),
                    };
                    for d in derivs.iter().rev() {
                        t = Tree::Deriv {
                            index: idx(d, &mut names, &mut taken),
                            arg: Box::new(t),
                        };
                    }
                    t
                }
                Base::Call(f, a) => Tree::Call(*f, Box::new(to_tree(a, ctx, &[], &taken))),
                Base::Sub(a) => to_tree(a, ctx, &[], &taken),
            };
            factors.push((
                false,
                if e.is_one() {
                    t
                } else {
                    Tree::Pow(Box::new(t), e.clone())
                },
            ));
        }
        let t = if factors.len() == 1 {
            factors.pop().map(|f| f.1).unwrap_or(Tree::Num(Q::one()))
        } else {
            Tree::Product(factors)
        };
        terms.push((neg, t));
    }
    if terms.len() == 1 && !terms[0].0 {
        terms.pop().map(|t| t.1).unwrap_or(Tree::Num(Q::zero()))
    } else {
        Tree::Sum(terms)
    }
}

struct CanonDisplay<'a> {
    canon: &'a Canon,
    ctx: &'a Context,
    free: &'a [Idx],
}

impl fmt::Display for CanonDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.canon.to_tree(self.ctx, self.free);
        let e = TensorExpr::with_free_unchecked(t, self.free.to_vec());
        let text = e.display(self.ctx).to_string();
        f.write_str(&text)
    }
}

/// Options of the expansion.
struct Cx<'a> {
    ctx: &'a Context,
    inline: &'a [HeadId],
    stack: Vec<HeadId>,
    fresh: u32,
    terms: usize,
}

impl Cx<'_> {
    fn fresh(&mut self) -> u32 {
        self.fresh += 1;
        self.fresh
    }
}

impl TensorExpr {
    /// The canonical form (free indices by letter).
    pub fn canonical(&self, ctx: &Context) -> Result<Canon, ParseError> {
        canonical_with(self, ctx, &[], false)
    }

    /// The canonical form with free indices named by position, so that expressions differing
    /// only by the names of their indices have equal forms. Heads in `inline` are replaced by
    /// their definitions first.
    pub fn positional(&self, ctx: &Context, inline: &[HeadId]) -> Result<Canon, ParseError> {
        canonical_with(self, ctx, inline, true)
    }

    /// Whether `self` and `other` are the same tensor up to renaming indices: same slots
    /// (kinds, positions) in the same order and equal positional canonical forms.
    ///
    /// # Example
    /// ```
    /// use cas::tensor::{Context, HeadSymmetry, TensorExpr};
    /// let mut ctx = Context::spacetime(4);
    /// ctx.declare("T^a_bc", HeadSymmetry::none()).unwrap();
    /// let a = TensorExpr::parse("T^a_bc + T^a_cb", &ctx).unwrap();
    /// let b = TensorExpr::parse("T^x_zy + T^x_yz", &ctx).unwrap();
    /// assert!(a.same_as(&b, &ctx).unwrap());
    /// ```
    pub fn same_as(&self, other: &TensorExpr, ctx: &Context) -> Result<bool, ParseError> {
        if self.slots() != other.slots() {
            return Ok(false);
        }
        Ok(self.positional(ctx, &[])? == other.positional(ctx, &[])?)
    }

    /// The expression rebuilt from its canonical form: products expanded, derivatives by the
    /// product rule, `δ` contracted, like terms collected (so `S_ab A^ab` becomes `0`).
    pub fn simplify(&self, ctx: &Context) -> Result<TensorExpr, ParseError> {
        let c = self.canonical(ctx)?;
        Ok(TensorExpr::with_free_unchecked(
            c.to_tree(ctx, self.free()),
            self.free().to_vec(),
        ))
    }
}

fn canonical_with(
    e: &TensorExpr,
    ctx: &Context,
    inline: &[HeadId],
    positional: bool,
) -> Result<Canon, ParseError> {
    let mut cx = Cx {
        ctx,
        inline,
        stack: Vec::new(),
        fresh: 1 << 24,
        terms: 0,
    };
    let mut monos = expand(e.tree(), &mut cx)?;
    if positional {
        let pos: FxHashMap<char, u32> = e
            .free()
            .iter()
            .enumerate()
            .map(|(k, i)| (i.letter, k as u32))
            .collect();
        for m in &mut monos {
            for (b, _) in &mut m.factors {
                for s in b.labels_mut() {
                    if let Label::Free(c) = s.label {
                        if let Some(&k) = pos.get(&c) {
                            s.label = Label::Slot(k);
                        }
                    }
                }
            }
        }
    }
    Ok(finish(monos, ctx))
}

fn finish(monos: Vec<Mono>, ctx: &Context) -> Canon {
    let terms = monos
        .into_iter()
        .filter_map(|m| canon_mono(m, ctx))
        .collect();
    merge(terms)
}

/// Sorts canonical monomials and merges like terms.
fn merge(mut terms: Vec<Mono>) -> Canon {
    terms.sort_by(|a, b| a.factors.cmp(&b.factors));
    let mut out: Vec<Mono> = Vec::with_capacity(terms.len());
    for m in terms {
        match out.last_mut() {
            Some(last) if last.factors == m.factors => last.coeff += &m.coeff,
            _ => out.push(m),
        }
    }
    out.retain(|m| !m.coeff.is_zero());
    Canon { terms: out }
}

fn one() -> Vec<Mono> {
    vec![Mono {
        coeff: Q::one(),
        factors: vec![],
    }]
}

/// Turns letters used twice in a monomial into fresh summed labels.
fn close_dummies(m: &mut Mono, cx: &mut Cx<'_>) {
    let mut count: FxHashMap<char, u32> = FxHashMap::default();
    for (b, _) in &m.factors {
        for s in b.labels() {
            if let Label::Free(c) = s.label {
                *count.entry(c).or_default() += 1;
            }
        }
    }
    let mut rename: FxHashMap<char, u32> = FxHashMap::default();
    for (c, n) in count {
        if n >= 2 {
            rename.insert(c, cx.fresh());
        }
    }
    if rename.is_empty() {
        return;
    }
    for (b, _) in &mut m.factors {
        for s in b.labels_mut() {
            if let Label::Free(c) = s.label {
                if let Some(&d) = rename.get(&c) {
                    s.label = Label::Dummy(d);
                }
            }
        }
    }
}

/// Gives the summed labels of monomials taken out of a canonical sub-expression fresh ids.
fn refresh(m: &mut Mono, cx: &mut Cx<'_>) {
    let mut map: FxHashMap<u32, u32> = FxHashMap::default();
    for (b, _) in &mut m.factors {
        for s in b.labels_mut() {
            if let Label::Dummy(d) = s.label {
                let n = *map.entry(d).or_insert_with(|| {
                    cx.fresh += 1;
                    cx.fresh
                });
                s.label = Label::Dummy(n);
            }
        }
    }
}

fn product(a: Vec<Mono>, b: Vec<Mono>, cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    cx.terms += a.len() * b.len();
    if cx.terms > MAX_TERMS {
        return Err(err(
            Default::default(),
            format!("the expression expands to more than {MAX_TERMS} terms"),
        ));
    }
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in &a {
        for y in &b {
            let mut factors = x.factors.clone();
            factors.extend(y.factors.iter().cloned());
            out.push(Mono {
                coeff: &x.coeff * &y.coeff,
                factors,
            });
        }
    }
    Ok(out)
}

fn expand(t: &Tree, cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    Ok(match t {
        Tree::Num(q) => {
            if q.is_zero() {
                vec![]
            } else {
                vec![Mono {
                    coeff: q.clone(),
                    factors: vec![],
                }]
            }
        }
        Tree::Atom { head, indices, .. } => expand_atom(*head, indices, cx)?,
        Tree::Neg(a) => {
            let mut v = expand(a, cx)?;
            for m in &mut v {
                m.coeff = -m.coeff.clone();
            }
            v
        }
        Tree::Sum(terms) => {
            let mut out = Vec::new();
            for (neg, term) in terms {
                let mut v = expand(term, cx)?;
                if *neg {
                    for m in &mut v {
                        m.coeff = -m.coeff.clone();
                    }
                }
                out.extend(v);
            }
            out
        }
        Tree::Product(factors) => {
            let mut acc = one();
            for (div, f) in factors {
                let v = if *div {
                    let c = canon_of(f, cx)?;
                    pow_canon(c, Q::from(-1), cx)
                } else {
                    expand(f, cx)?
                };
                acc = product(acc, v, cx)?;
            }
            for m in &mut acc {
                close_dummies(m, cx);
            }
            acc
        }
        Tree::Pow(b, q) => {
            let c = canon_of(b, cx)?;
            pow_canon(c, q.clone(), cx)
        }
        Tree::Call(f, a) => {
            let c = canon_of(a, cx)?;
            call_canon(*f, c)
        }
        Tree::Deriv { index, arg } => {
            let v = expand(arg, cx)?;
            let d = CSlot {
                kind: index.kind,
                upper: index.upper,
                label: Label::Free(index.letter),
            };
            let mut out = Vec::new();
            for m in &v {
                out.extend(deriv_mono(m, d, cx)?);
            }
            for m in &mut out {
                close_dummies(m, cx);
            }
            out
        }
    })
}

/// The canonical form of a scalar sub-tree.
fn canon_of(t: &Tree, cx: &mut Cx<'_>) -> Result<Canon, ParseError> {
    let v = expand(t, cx)?;
    Ok(finish(v, cx.ctx))
}

fn expand_atom(head: HeadId, indices: &[Idx], cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    let h = cx.ctx.head(head);
    if cx.inline.contains(&head) && !cx.stack.contains(&head) {
        if let Some(def) = h.definition.clone() {
            cx.stack.push(head);
            let v = expand(def.tree(), cx);
            cx.stack.pop();
            let mut v = v?;
            let map: FxHashMap<char, char> = def
                .free()
                .iter()
                .zip(indices)
                .map(|(d, i)| (d.letter, i.letter))
                .collect();
            for m in &mut v {
                for (b, _) in &mut m.factors {
                    for s in b.labels_mut() {
                        if let Label::Free(c) = s.label {
                            if let Some(&n) = map.get(&c) {
                                s.label = Label::Free(n);
                            }
                        }
                    }
                }
                close_dummies(m, cx);
            }
            return Ok(v);
        }
    }
    let slots = indices
        .iter()
        .map(|i| CSlot {
            kind: i.kind,
            upper: i.upper,
            label: Label::Free(i.letter),
        })
        .collect();
    let mut m = Mono {
        coeff: Q::one(),
        factors: vec![(
            Base::Atom {
                head,
                slots,
                derivs: vec![],
            },
            Q::one(),
        )],
    };
    close_dummies(&mut m, cx);
    Ok(vec![m])
}

/// `c^q` as monomials: split over a single slotless monomial, otherwise a `Sub` factor.
fn pow_canon(c: Canon, q: Q, cx: &mut Cx<'_>) -> Vec<Mono> {
    if q.is_zero() {
        return one();
    }
    if c.terms.is_empty() {
        if q.is_negative() {
            return vec![Mono {
                coeff: Q::one(),
                factors: vec![(Base::Sub(Box::new(c)), q)],
            }];
        }
        return vec![];
    }
    if q.is_one() {
        let mut v = c.terms;
        for m in &mut v {
            refresh(m, cx);
        }
        return v;
    }
    if c.terms.len() == 1 {
        let m = &c.terms[0];
        let slotless = m.factors.iter().all(|(b, _)| !b.has_slots());
        if slotless {
            if q.is_integer() {
                if let Some(i) = q.to_i32().filter(|i| i.unsigned_abs() <= 64) {
                    if !(m.coeff.is_zero() && i < 0) {
                        return vec![Mono {
                            coeff: m.coeff.pow(i),
                            factors: m.factors.iter().map(|(b, e)| (b.clone(), e * &q)).collect(),
                        }];
                    }
                }
            } else if m.factors.is_empty() {
                if let Some(v) = m.coeff.exact_pow(&q) {
                    return vec![Mono {
                        coeff: v,
                        factors: vec![],
                    }];
                }
            } else if m.coeff.is_one() && m.factors.len() == 1 && m.factors[0].1.numer_is_odd() {
                let (b, e) = &m.factors[0];
                return vec![Mono {
                    coeff: Q::one(),
                    factors: vec![(b.clone(), e * &q)],
                }];
            }
        }
    }
    vec![Mono {
        coeff: Q::one(),
        factors: vec![(Base::Sub(Box::new(c)), q)],
    }]
}

fn call_canon(f: Func, c: Canon) -> Vec<Mono> {
    if c.terms.is_empty() {
        match f {
            Func::Sin | Func::Tan => return vec![],
            Func::Cos | Func::Exp => return one(),
            Func::Log => {}
        }
    }
    vec![Mono {
        coeff: Q::one(),
        factors: vec![(Base::Call(f, Box::new(c)), Q::one())],
    }]
}

/// `∂_d m` by the product rule.
fn deriv_mono(m: &Mono, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    let mut out = Vec::new();
    for p in 0..m.factors.len() {
        let (b, e) = &m.factors[p];
        let dv = deriv_factor(b, e, d, cx)?;
        if dv.is_empty() {
            continue;
        }
        let rest = Mono {
            coeff: m.coeff.clone(),
            factors: m
                .factors
                .iter()
                .enumerate()
                .filter(|&(k, _)| k != p)
                .map(|(_, f)| f.clone())
                .collect(),
        };
        out.extend(product(vec![rest], dv, cx)?);
    }
    Ok(out)
}

/// `∂_d (b^e)` as monomials.
fn deriv_factor(b: &Base, e: &Q, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    let ctx = cx.ctx;
    // e · b^(e-1), the outer factor of the chain rule.
    let outer = |b: &Base| -> Mono {
        let em1 = e - &Q::one();
        let factors = if em1.is_zero() {
            vec![]
        } else {
            vec![(b.clone(), em1)]
        };
        Mono {
            coeff: e.clone(),
            factors,
        }
    };
    match b {
        Base::Atom {
            head,
            slots,
            derivs,
        } => {
            let h = ctx.head(*head);
            if h.kind.is_constant() {
                return Ok(vec![]);
            }
            if h.kind == HeadKind::Coordinates {
                if !derivs.is_empty() {
                    return Ok(vec![]);
                }
                if slots.len() == 1 && slots[0].kind == d.kind && slots[0].upper && !d.upper {
                    let delta = ctx.delta(d.kind);
                    return Ok(vec![Mono {
                        coeff: Q::one(),
                        factors: vec![(
                            Base::Atom {
                                head: delta,
                                slots: vec![slots[0], d],
                                derivs: vec![],
                            },
                            Q::one(),
                        )],
                    }]);
                }
            }
            let mut derivs = derivs.clone();
            derivs.push(d);
            let db = Base::Atom {
                head: *head,
                slots: slots.clone(),
                derivs,
            };
            let mut m = outer(b);
            m.factors.push((db, Q::one()));
            Ok(vec![m])
        }
        Base::Call(f, a) => {
            let inner = inner_deriv(a, d, cx)?;
            if inner.is_empty() {
                return Ok(vec![]);
            }
            let fprime: Vec<Mono> = match f {
                Func::Sin => call_canon(Func::Cos, (**a).clone()),
                Func::Cos => {
                    let mut v = call_canon(Func::Sin, (**a).clone());
                    for m in &mut v {
                        m.coeff = -m.coeff.clone();
                    }
                    v
                }
                Func::Tan => {
                    let c = Canon {
                        terms: call_canon(Func::Cos, (**a).clone()),
                    };
                    pow_canon(c, Q::from(-2), cx)
                }
                Func::Exp => call_canon(Func::Exp, (**a).clone()),
                Func::Log => pow_canon((**a).clone(), Q::from(-1), cx),
            };
            let v = product(vec![outer(b)], fprime, cx)?;
            product(v, inner, cx)
        }
        Base::Sub(a) => {
            let inner = inner_deriv(a, d, cx)?;
            if inner.is_empty() {
                return Ok(vec![]);
            }
            product(vec![outer(b)], inner, cx)
        }
    }
}

/// `∂_d a` for a canonical scalar sub-expression, with fresh summed labels.
fn inner_deriv(a: &Canon, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, ParseError> {
    let mut out = Vec::new();
    for m in &a.terms {
        let mut m = m.clone();
        refresh(&mut m, cx);
        out.extend(deriv_mono(&m, d, cx)?);
    }
    Ok(out)
}

/// Canonicalises one monomial; `None` when it vanishes.
pub(crate) fn canon_mono(mut m: Mono, ctx: &Context) -> Option<Mono> {
    if m.coeff.is_zero() {
        return None;
    }
    super::search::contract_identities(&mut m, ctx);
    // Scalar factors: merge equal bases.
    let mut scalars: Vec<(Base, Q)> = Vec::new();
    let mut tensors: Vec<Base> = Vec::new();
    for (b, e) in m.factors {
        if b.has_slots() {
            tensors.push(b);
        } else if let Some(s) = scalars.iter_mut().find(|s| s.0 == b) {
            s.1 += &e;
        } else {
            scalars.push((b, e));
        }
    }
    scalars.retain(|s| !s.1.is_zero());
    scalars.sort();
    for b in &tensors {
        if let Base::Atom { head, .. } = b {
            if ctx.head(*head).group.conflict {
                return None;
            }
        }
    }
    let (sign, tensors) = super::search::search(tensors, ctx)?;
    let mut factors = scalars;
    factors.extend(tensors.into_iter().map(|b| (b, Q::one())));
    let coeff = if sign < 0 { -m.coeff } else { m.coeff };
    Some(Mono { coeff, factors })
}
