//! Expansion of a tensor expression tree into monomials, the first step of the canonical
//! form ([`super::canon`]): products multiplied out, powers of single slotless monomials
//! distributed, derivatives pushed onto single heads by the product and chain rules, heads
//! to inline replaced by their definitions, and letters used twice turned into summed
//! labels. The monomials are not yet canonical; [`super::canon`] finishes them.

use super::canon::{finish, Base, CSlot, Canon, Label, Mono, MAX_TERMS};
use super::context::{Context, HeadId, HeadKind};
use super::error::limit;
use super::error::TensorError;
use super::expr::{Idx, Tree};
use crate::expr::rational::Q;
use crate::expr::Func;
use rustc_hash::FxHashMap;

/// The state of one expansion.
struct Cx<'a> {
    ctx: &'a Context,
    /// Heads replaced by their definitions.
    inline: &'a [HeadId],
    /// Definitions being inlined (not inlined again inside themselves).
    stack: Vec<HeadId>,
    /// The last summed label handed out.
    fresh: u32,
    /// Monomials produced by products so far, against [`MAX_TERMS`].
    terms: usize,
}

impl Cx<'_> {
    /// A new summed label.
    fn fresh(&mut self) -> u32 {
        self.fresh += 1;
        self.fresh
    }
}

/// The tree `t` expanded into (not yet canonical) monomials, the heads in `inline` replaced
/// by their definitions.
pub(super) fn expand_tree(
    t: &Tree,
    ctx: &Context,
    inline: &[HeadId],
) -> Result<Vec<Mono>, TensorError> {
    let mut cx = Cx {
        ctx,
        inline,
        stack: Vec::new(),
        fresh: 1 << 24,
        terms: 0,
    };
    expand(t, &mut cx)
}

/// The monomial `1`.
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

/// The product of two sums of monomials, refused past [`MAX_TERMS`] terms in all.
fn product(a: Vec<Mono>, b: Vec<Mono>, cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
    cx.terms += a.len() * b.len();
    if cx.terms > MAX_TERMS {
        return Err(limit(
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

/// The monomials of `t`.
fn expand(t: &Tree, cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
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
fn canon_of(t: &Tree, cx: &mut Cx<'_>) -> Result<Canon, TensorError> {
    let v = expand(t, cx)?;
    Ok(finish(v, cx.ctx))
}

/// The monomials of a head with indices: its definition if it is to be inlined, else the
/// one tensor factor.
fn expand_atom(head: HeadId, indices: &[Idx], cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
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

/// `f(c)` as monomials: evaluated where `c` is zero (`sin 0 = 0`, `cos 0 = 1`).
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
fn deriv_mono(m: &Mono, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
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
fn deriv_factor(b: &Base, e: &Q, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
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
fn inner_deriv(a: &Canon, d: CSlot, cx: &mut Cx<'_>) -> Result<Vec<Mono>, TensorError> {
    let mut out = Vec::new();
    for m in &a.terms {
        let mut m = m.clone();
        refresh(&mut m, cx);
        out.extend(deriv_mono(&m, d, cx)?);
    }
    Ok(out)
}
