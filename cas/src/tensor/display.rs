//! Printing tensor expressions in metric-file syntax.
//!
//! Invariant: the printed text parses back (with [`super::TensorExpr::parse`]) to an equal
//! tree up to redundant parentheses: `d_b X` binds the next factor only, so a derivative in a
//! product needs no parentheses; sums inside products and fractions under powers get them.

use super::context::{Context, Slot};
use super::expr::{Idx, Tree};
use crate::expr::rational::Q;
use std::fmt;

/// Writes a head's slots as a pattern with the kinds' first letters: `T^a_bc`.
pub(crate) fn pattern_of(ctx: &Context, name: &str, slots: &[Slot]) -> String {
    let mut s = name.to_string();
    let mut pos = None;
    let mut used: Vec<char> = Vec::new();
    for sl in slots {
        if pos != Some(sl.upper) {
            s.push(if sl.upper { '^' } else { '_' });
            pos = Some(sl.upper);
        }
        let letters = &ctx.kind(sl.kind).letters;
        let c = letters
            .iter()
            .copied()
            .find(|c| !used.contains(c))
            .unwrap_or('?');
        used.push(c);
        s.push(c);
    }
    s
}

pub(crate) struct TreeDisplay<'a> {
    pub(crate) tree: &'a Tree,
    pub(crate) ctx: &'a Context,
}

pub(crate) fn write_indices(f: &mut impl fmt::Write, indices: &[Idx]) -> fmt::Result {
    let mut pos = None;
    for i in indices {
        if pos != Some(i.upper) {
            f.write_char(if i.upper { '^' } else { '_' })?;
            pos = Some(i.upper);
        }
        f.write_char(i.letter)?;
    }
    Ok(())
}

fn write_tree(f: &mut fmt::Formatter<'_>, t: &Tree, ctx: &Context, prec: u8) -> fmt::Result {
    // prec: 0 a sum's term, 1 a product's first factor (or a negated one), 2 a later factor
    // or a derivative's argument, 3 a power's base.
    let open = |f: &mut fmt::Formatter<'_>, p: bool| if p { f.write_str("(") } else { Ok(()) };
    match t {
        Tree::Num(q) => {
            let text = q.to_string();
            let neg = text.starts_with('-');
            let paren = (prec >= 1 && neg) || (prec >= 3 && text.contains('/'));
            open(f, paren)?;
            f.write_str(&text)?;
            if paren {
                f.write_str(")")?;
            }
            Ok(())
        }
        Tree::Atom { head, indices, .. } => {
            f.write_str(&ctx.head(*head).name)?;
            write_indices(f, indices)
        }
        Tree::Sum(terms) => {
            open(f, prec > 0)?;
            for (k, (neg, term)) in terms.iter().enumerate() {
                match (k, neg) {
                    (0, false) => {}
                    (0, true) => f.write_str("-")?,
                    (_, false) => f.write_str(" + ")?,
                    (_, true) => f.write_str(" - ")?,
                }
                write_tree(f, term, ctx, if *neg { 1 } else { 0 })?;
            }
            if prec > 0 {
                f.write_str(")")?;
            }
            Ok(())
        }
        Tree::Product(factors) => {
            open(f, prec >= 2)?;
            for (k, (div, factor)) in factors.iter().enumerate() {
                if *div {
                    f.write_str(if k == 0 { "1 / " } else { " / " })?;
                    write_tree(f, factor, ctx, 3)?;
                } else {
                    if k > 0 {
                        f.write_str(" ")?;
                    }
                    write_tree(f, factor, ctx, if k == 0 { 1 } else { 2 })?;
                }
            }
            if prec >= 2 {
                f.write_str(")")?;
            }
            Ok(())
        }
        Tree::Neg(a) => {
            open(f, prec > 0)?;
            f.write_str("-")?;
            write_tree(f, a, ctx, 1)?;
            if prec > 0 {
                f.write_str(")")?;
            }
            Ok(())
        }
        Tree::Pow(b, q) => {
            if *q == Q::new(1, 2) {
                f.write_str("sqrt(")?;
                write_tree(f, b, ctx, 0)?;
                return f.write_str(")");
            }
            write_tree(f, b, ctx, 3)?;
            if q.is_integer() && !q.is_negative() {
                write!(f, "^{q}")
            } else {
                write!(f, "^({q})")
            }
        }
        Tree::Call(func, a) => {
            write!(f, "{}(", func.name())?;
            write_tree(f, a, ctx, 0)?;
            f.write_str(")")
        }
        Tree::Deriv { index, arg } => {
            open(f, prec >= 3)?;
            f.write_str("d")?;
            write_indices(f, std::slice::from_ref(index))?;
            f.write_str(" ")?;
            write_tree(f, arg, ctx, 2)?;
            if prec >= 3 {
                f.write_str(")")?;
            }
            Ok(())
        }
    }
}

impl fmt::Display for TreeDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_tree(f, self.tree, self.ctx, 0)
    }
}
