//! Free indices of a tensor expression tree, and the index-consistency rules checked while
//! computing them: slots fit their heads, a letter occurs at most twice in a product (once up,
//! once down), the terms of a sum agree, and divisors, powers and function arguments are
//! scalars.

use super::context::Context;
use super::error::{index_error, unsupported, TensorError};
use super::expr::{first_span, show_indices, Idx, Tree};

/// Sorted `(letter, upper)` keys of a set of indices.
type IndexKeys = Vec<(char, bool)>;

/// Free indices of a tree, checking consistency (the rules in the docs of [`super::expr`]).
pub(crate) fn free_indices(t: &Tree, ctx: &Context) -> Result<Vec<Idx>, TensorError> {
    match t {
        Tree::Num(_) => Ok(vec![]),
        Tree::Atom {
            head,
            indices,
            span,
        } => {
            let h = ctx.head(*head);
            if h.rank() != indices.len() {
                return Err(index_error(
                    *span,
                    format!(
                        "`{}` has {} indices, written with {}",
                        h.name,
                        h.rank(),
                        indices.len()
                    ),
                ));
            }
            for (k, (i, s)) in indices.iter().zip(&h.slots).enumerate() {
                if i.kind != s.kind || i.upper != s.upper {
                    return Err(index_error(
                        i.span,
                        format!(
                            "index `{}` does not fit slot {} of `{}`",
                            i.letter,
                            k + 1,
                            h.name
                        ),
                    ));
                }
            }
            contract(vec![indices.clone()])
        }
        Tree::Neg(a) => free_indices(a, ctx),
        Tree::Sum(terms) => {
            let mut first: Option<(Vec<Idx>, IndexKeys)> = None;
            for (_, term) in terms {
                let f = free_indices(term, ctx)?;
                let mut key: Vec<(char, bool)> = f.iter().map(Idx::key).collect();
                key.sort_unstable();
                match &first {
                    None => first = Some((f, key)),
                    Some((_, k0)) => {
                        if *k0 != key {
                            let span = first_span(term).unwrap_or_default();
                            return Err(index_error(
                                span,
                                format!(
                                    "the terms of a sum must have the same free indices: this term has {}, the first has {}",
                                    show_indices(&key),
                                    show_indices(k0)
                                ),
                            ));
                        }
                    }
                }
            }
            Ok(first.map(|f| f.0).unwrap_or_default())
        }
        Tree::Product(factors) => {
            let mut groups = Vec::with_capacity(factors.len());
            for (div, f) in factors {
                let fi = free_indices(f, ctx)?;
                if *div {
                    if let Some(i) = fi.first() {
                        return Err(index_error(
                            i.span,
                            format!(
                                "cannot divide by an expression with free indices (`{}` is free)",
                                i.letter
                            ),
                        ));
                    }
                }
                groups.push(fi);
            }
            contract(groups)
        }
        Tree::Pow(base, _) => {
            let f = free_indices(base, ctx)?;
            if let Some(i) = f.first() {
                return Err(unsupported(
                    i.span,
                    format!("a power takes a scalar base; index `{}` is free", i.letter),
                ));
            }
            Ok(vec![])
        }
        Tree::Call(func, arg) => {
            let f = free_indices(arg, ctx)?;
            if let Some(i) = f.first() {
                return Err(index_error(
                    i.span,
                    format!(
                        "`{}` takes a scalar argument; index `{}` is free",
                        func.name(),
                        i.letter
                    ),
                ));
            }
            Ok(vec![])
        }
        Tree::Deriv { index, arg } => {
            let fa = free_indices(arg, ctx)?;
            contract(vec![vec![*index], fa])
        }
    }
}

/// Free indices left when the index groups of one product are contracted.
fn contract(groups: Vec<Vec<Idx>>) -> Result<Vec<Idx>, TensorError> {
    let all: Vec<Idx> = groups.into_iter().flatten().collect();
    let mut free = Vec::new();
    for (k, i) in all.iter().enumerate() {
        let same: Vec<&Idx> = all.iter().filter(|j| j.letter == i.letter).collect();
        match same.len() {
            1 => free.push(*i),
            2 => {
                let first = all.iter().position(|j| j.letter == i.letter) == Some(k);
                if first && same[0].upper == same[1].upper {
                    let pos = if i.upper { "upper" } else { "lower" };
                    return Err(index_error(
                        same[1].span,
                        format!(
                            "index `{}` is contracted between two {pos} indices; a sum needs one upper and one lower",
                            i.letter
                        ),
                    ));
                }
            }
            n => {
                return Err(index_error(
                    same[2].span,
                    format!(
                        "index `{}` appears {n} times in one product; at most twice (once up, once down)",
                        i.letter
                    ),
                ))
            }
        }
    }
    Ok(free)
}
