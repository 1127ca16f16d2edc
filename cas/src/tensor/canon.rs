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
//!
//! This file holds the form itself, its conversion back to an expression tree, and the
//! canonicalisation of each monomial; the expression tree is first expanded into monomials
//! by the sibling module `expansion`, and the search over factor orders is in `search`.

use super::context::{Context, HeadId, KindId};
use super::error::TensorError;
use super::expansion::expand_tree;
use super::expr::{Idx, TensorExpr, Tree};
use crate::expr::rational::Q;
use crate::expr::Func;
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
    /// Whether the base carries indices (a tensor factor rather than a scalar).
    pub(super) fn has_slots(&self) -> bool {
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

impl TensorExpr {
    /// The canonical form (free indices by letter).
    pub fn canonical(&self, ctx: &Context) -> Result<Canon, TensorError> {
        canonical_with(self, ctx, &[], false)
    }

    /// The canonical form with free indices named by position, so that expressions differing
    /// only by the names of their indices have equal forms. Heads in `inline` are replaced by
    /// their definitions first.
    pub fn positional(&self, ctx: &Context, inline: &[HeadId]) -> Result<Canon, TensorError> {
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
    pub fn same_as(&self, other: &TensorExpr, ctx: &Context) -> Result<bool, TensorError> {
        if self.slots() != other.slots() {
            return Ok(false);
        }
        Ok(self.positional(ctx, &[])? == other.positional(ctx, &[])?)
    }

    /// The expression rebuilt from its canonical form: products expanded, derivatives by the
    /// product rule, `δ` contracted, like terms collected (so `S_ab A^ab` becomes `0`).
    pub fn simplify(&self, ctx: &Context) -> Result<TensorExpr, TensorError> {
        let c = self.canonical(ctx)?;
        Ok(TensorExpr::with_free_unchecked(
            c.to_tree(ctx, self.free()),
            self.free().to_vec(),
        ))
    }
}

/// The canonical form of `e` with the heads in `inline` replaced by their definitions, free
/// indices by position when `positional`.
fn canonical_with(
    e: &TensorExpr,
    ctx: &Context,
    inline: &[HeadId],
    positional: bool,
) -> Result<Canon, TensorError> {
    let mut monos = expand_tree(e.tree(), ctx, inline)?;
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

/// The canonical form of expanded monomials: each canonicalised, then like terms merged.
pub(super) fn finish(monos: Vec<Mono>, ctx: &Context) -> Canon {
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
