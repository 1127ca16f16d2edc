//! Tensor expressions in abstract index notation, as written: a tree over declared heads,
//! checked for index consistency when built.
//!
//! Invariant: a [`TensorExpr`] is consistent. Every index letter belongs to a declared kind and
//! sits in a slot of that kind; in a product (a derivative counts as a factor) a letter occurs
//! once (free) or twice, once up and once down (summed); the terms of a sum have the same free
//! indices; powers, function arguments and divisors are scalars. Summed letters are local to
//! the product that sums them, so `(x_a x^a) (y_a y^a)` is two independent sums.

use super::context::{Context, HeadId, HeadKind, KindId, Slot};
use super::display::pattern_of;
use super::error::{index_error, unknown, unsupported, TensorError};
use super::indices::free_indices;
use super::text::parse_expr;
use crate::expr::rational::Q;
use crate::expr::Func;
use crate::parse::ast::{self, AddOp, MulOp, Span};
use std::fmt;

/// One index as written: a letter, its position and its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Idx {
    /// The letter.
    pub letter: char,
    /// Upper (`^a`) or lower (`_a`).
    pub upper: bool,
    /// The kind the letter belongs to.
    pub kind: KindId,
    /// Where it was written (default for expressions built in code).
    pub span: Span,
}

impl Idx {
    /// `(letter, upper)`, the identity of an index up to where it was written.
    pub fn key(&self) -> (char, bool) {
        (self.letter, self.upper)
    }
}

/// A tensor expression tree, mirroring the metric-file syntax.
#[derive(Clone, Debug)]
pub enum Tree {
    /// An exact number.
    Num(Q),
    /// A head with indices in slot order (a scalar head has none).
    Atom {
        /// The head.
        head: HeadId,
        /// One index per slot.
        indices: Vec<Idx>,
        /// Where it was written.
        span: Span,
    },
    /// Terms, each with `true` when subtracted.
    Sum(Vec<(bool, Tree)>),
    /// Factors, each with `true` when divided by.
    Product(Vec<(bool, Tree)>),
    /// Negation.
    Neg(Box<Tree>),
    /// A scalar to a rational power.
    Pow(Box<Tree>, Q),
    /// A function of a scalar.
    Call(Func, Box<Tree>),
    /// The coordinate derivative `∂_index arg`.
    Deriv {
        /// The derivative's index.
        index: Idx,
        /// What is differentiated.
        arg: Box<Tree>,
    },
}

/// A checked tensor expression and its free indices in slot order.
#[derive(Clone, Debug)]
pub struct TensorExpr {
    tree: Tree,
    free: Vec<Idx>,
}

/// An equation `NAME_indices = expression`, as used to define a tensor.
#[derive(Clone, Debug)]
pub struct Formula {
    /// The defined tensor's name.
    pub name: String,
    /// Its indices, in slot order.
    pub indices: Vec<Idx>,
    /// The right-hand side, with its free indices in the order of `indices`.
    pub rhs: TensorExpr,
}

pub(super) fn show_indices(v: &[(char, bool)]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.iter()
        .map(|(c, u)| format!("{}{c}", if *u { '^' } else { '_' }))
        .collect::<Vec<_>>()
        .join(" ")
}

impl TensorExpr {
    /// Parses one line of abstract index notation, such as `T^a_bc + T^a_cb` or
    /// `1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)`.
    ///
    /// The text is read by the metric-file parser (see [`crate::parse`]): indices are
    /// single letters, `d_b X` is the coordinate derivative, juxtaposition multiplies. Errors
    /// are located in `src` (line 1).
    ///
    /// # Example
    /// ```
    /// use cas::tensor::{Context, HeadSymmetry, TensorExpr};
    /// let mut ctx = Context::spacetime(4);
    /// ctx.declare("T^abc", HeadSymmetry::none()).unwrap();
    /// let e = TensorExpr::parse("T^abc + T^acb", &ctx).unwrap();
    /// assert_eq!(e.rank(), 3);
    /// let bad = TensorExpr::parse("T^abc + T^abd", &ctx).unwrap_err();
    /// assert_eq!(bad.span().col, 9);
    /// ```
    pub fn parse(src: &str, ctx: &Context) -> Result<TensorExpr, TensorError> {
        let e = parse_expr(src, ctx, &[], (0, 0))?;
        let tree = resolve(&e, ctx, Reading::Text)?;
        TensorExpr::from_tree(tree, ctx)
    }

    /// Builds a checked expression from the metric parser's syntax tree, as a metric file means
    /// it: the parser already told tensors (`l_a`) from plain names (`r_s`), so a plain name is
    /// a scalar head, and a call `f(t, r)` of a declared [`HeadKind::Function`] is that head.
    pub fn from_ast(e: &ast::Expr, ctx: &Context) -> Result<TensorExpr, TensorError> {
        let tree = resolve(e, ctx, Reading::Ast)?;
        TensorExpr::from_tree(tree, ctx)
    }

    /// Checks a tree built in code; the free indices come in order of first appearance.
    pub fn from_tree(tree: Tree, ctx: &Context) -> Result<TensorExpr, TensorError> {
        let free = free_indices(&tree, ctx)?;
        Ok(TensorExpr { tree, free })
    }

    /// An expression with stated free indices (used for simplified forms, which may be `0`).
    pub(crate) fn with_free_unchecked(tree: Tree, free: Vec<Idx>) -> TensorExpr {
        TensorExpr { tree, free }
    }

    /// The same expression with its free indices put in the order of `order` (same letters
    /// and positions).
    pub fn with_free_order(mut self, order: &[Idx]) -> Result<TensorExpr, TensorError> {
        let mut a: Vec<(char, bool)> = self.free.iter().map(Idx::key).collect();
        let mut b: Vec<(char, bool)> = order.iter().map(Idx::key).collect();
        a.sort_unstable();
        b.sort_unstable();
        if a != b {
            return Err(index_error(
                self.span(),
                format!(
                    "free indices {} do not match {}",
                    show_indices(&a),
                    show_indices(&b)
                ),
            ));
        }
        let mut free = Vec::with_capacity(order.len());
        for o in order {
            let i = self
                .free
                .iter()
                .find(|i| i.key() == o.key())
                .copied()
                .unwrap_or(*o);
            free.push(i);
        }
        self.free = free;
        Ok(self)
    }

    /// The tree.
    pub fn tree(&self) -> &Tree {
        &self.tree
    }

    /// Free indices in slot order.
    pub fn free(&self) -> &[Idx] {
        &self.free
    }

    /// Number of free indices.
    pub fn rank(&self) -> usize {
        self.free.len()
    }

    /// Where the expression was written (its first atom), or the default span.
    pub fn span(&self) -> Span {
        first_span(&self.tree).unwrap_or_default()
    }

    /// The slots (kind, position) of the free indices, in order.
    pub fn slots(&self) -> Vec<Slot> {
        self.free
            .iter()
            .map(|i| Slot {
                kind: i.kind,
                upper: i.upper,
            })
            .collect()
    }

    /// `∂_index self`, unexpanded (see [`TensorExpr::simplify`] for the product rule).
    pub fn deriv(&self, index: Idx, ctx: &Context) -> Result<TensorExpr, TensorError> {
        let tree = Tree::Deriv {
            index,
            arg: Box::new(self.tree.clone()),
        };
        let e = TensorExpr::from_tree(tree, ctx)?;
        let mut order: Vec<Idx> = self.free.clone();
        if !order.iter().any(|i| i.letter == index.letter) {
            order.push(index);
        } else {
            order.retain(|i| i.letter != index.letter);
        }
        e.with_free_order(&order)
    }

    /// Prints the expression in metric-file syntax.
    pub fn display<'a>(&'a self, ctx: &'a Context) -> impl fmt::Display + 'a {
        super::display::TreeDisplay {
            tree: &self.tree,
            ctx,
        }
    }
}

impl Formula {
    /// Parses `NAME_indices = expression`, e.g. `Gamma^a_bc = 1/2 g^ad (d_b g_dc + ...)`, or a
    /// scalar `K = R_abcd R^abcd`. The defined name need not be declared.
    pub fn parse(src: &str, ctx: &Context) -> Result<Formula, TensorError> {
        let Some(eq) = src.find('=') else {
            return Err(unsupported(
                Span {
                    start: 0,
                    end: src.len(),
                    line: 1,
                    col: 1,
                },
                "expected `NAME_indices = expression`",
            ));
        };
        let lhs_text = &src[..eq];
        let name_end = lhs_text.find(['^', '_']).unwrap_or(lhs_text.len());
        let name = lhs_text[..name_end].trim().to_string();
        let lhs = parse_expr(lhs_text, ctx, &[&name], (0, 0))?;
        let mut indices = Vec::new();
        match &lhs {
            ast::Expr::Tensor { indices: ix, .. } => {
                for i in ix {
                    let Some(kind) = ctx.kind_of(i.letter) else {
                        return Err(unknown(i.span, unknown_letter(i.letter)));
                    };
                    if indices.iter().any(|j: &Idx| j.letter == i.letter) {
                        return Err(index_error(
                            i.span,
                            format!("index `{}` appears twice on the left", i.letter),
                        ));
                    }
                    indices.push(Idx {
                        letter: i.letter,
                        upper: i.upper,
                        kind,
                        span: i.span,
                    });
                }
            }
            ast::Expr::Name(_) => {}
            other => {
                return Err(unsupported(
                    other.span(),
                    "expected a tensor name with indices on the left of `=`",
                ));
            }
        }
        let rhs_src = &src[eq + 1..];
        let at = (eq + 1, src[..eq + 1].chars().count());
        let rhs = parse_expr(rhs_src, ctx, &[], at)?;
        let rhs = TensorExpr::from_tree(resolve(&rhs, ctx, Reading::Text)?, ctx)?;
        let span = rhs.span();
        let rhs = rhs.with_free_order(&indices).map_err(|e| {
            unsupported(
                span,
                format!(
                    "{} on the left of `=`",
                    e.message()
                        .replace("do not match", "on the right do not match")
                ),
            )
        })?;
        Ok(Formula { name, indices, rhs })
    }
}

fn unknown_tensor(name: &str, span: Span, ctx: &Context) -> TensorError {
    let mut known: Vec<String> = ctx
        .heads()
        .iter()
        .filter(|h| h.rank() > 0 && h.kind == HeadKind::Field)
        .map(|h| pattern_of(ctx, &h.name, &h.slots))
        .collect();
    known.truncate(12);
    let list = if known.is_empty() {
        String::new()
    } else {
        format!("; declared tensors are {}", known.join(", "))
    };
    unknown(span, format!("unknown tensor `{name}`{list}"))
}

fn unknown_letter(c: char) -> String {
    format!("`{c}` is not an index letter of any declared kind")
}

pub(super) fn first_span(t: &Tree) -> Option<Span> {
    match t {
        Tree::Num(_) => None,
        Tree::Atom { span, .. } => Some(*span),
        Tree::Sum(ts) | Tree::Product(ts) => ts.iter().find_map(|(_, t)| first_span(t)),
        Tree::Neg(a) | Tree::Pow(a, _) | Tree::Call(_, a) => first_span(a),
        Tree::Deriv { index, arg } => {
            Some(first_span(arg).map_or(index.span, |s| index.span.to(s)))
        }
    }
}

/// A constant exponent: numbers combined by `+ - * / ^`.
fn constant(e: &ast::Expr) -> Option<Q> {
    match e {
        ast::Expr::Number(n) => Q::parse_decimal(&n.text),
        ast::Expr::Neg { arg, .. } => constant(arg).map(|q| -q),
        ast::Expr::Sum { terms, .. } => {
            let mut acc = Q::zero();
            for (op, t) in terms {
                let v = constant(t)?;
                acc += &(if *op == AddOp::Sub { -v } else { v });
            }
            Some(acc)
        }
        ast::Expr::Product { factors, .. } => {
            let mut acc = Q::one();
            for (op, f) in factors {
                let v = constant(f)?;
                if *op == MulOp::Div {
                    if v.is_zero() {
                        return None;
                    }
                    acc = &acc * &v.pow(-1);
                } else {
                    acc = &acc * &v;
                }
            }
            Some(acc)
        }
        ast::Expr::Pow { base, exp, .. } => {
            let b = constant(base)?;
            let x = constant(exp)?;
            match x.to_i32() {
                Some(i) if i.unsigned_abs() <= 64 && !(b.is_zero() && i < 0) => Some(b.pow(i)),
                _ => b.exact_pow(&x),
            }
        }
        _ => None,
    }
}

/// How a syntax tree is read.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Reading {
    /// From one line of text parsed with the declared heads made known as tensors: an unknown
    /// `Q_ab` comes back as a plain name and `Q^ab` as a power, and are reported as unknown
    /// tensors.
    Text,
    /// From a metric file: the parser knew the file's tensors, so a plain name is a scalar.
    Ast,
}

/// The tree an expression of the syntax tree means, with names resolved against the declared
/// heads.
fn resolve(e: &ast::Expr, ctx: &Context, how: Reading) -> Result<Tree, TensorError> {
    let rec = |e: &ast::Expr| resolve(e, ctx, how);
    Ok(match e {
        ast::Expr::Number(n) => match Q::parse_decimal(&n.text) {
            Some(q) => Tree::Num(q),
            None => return Err(unsupported(n.span, format!("malformed number `{}`", n.text))),
        },
        ast::Expr::Name(id) => resolve_name(id, ctx, how)?,
        ast::Expr::Tensor { name, indices, span } => resolve_tensor(name, indices, *span, ctx)?,
        ast::Expr::Call { func, func_span, args, span } => {
            resolve_call(func, *func_span, args, *span, ctx, how)?
        }
        ast::Expr::Vector { span, .. } => {
            return Err(unsupported(*span, "a vector literal is not a tensor expression; declare the tensor and give its components in the chart"))
        }
        ast::Expr::Neg { arg, .. } => Tree::Neg(Box::new(rec(arg)?)),
        ast::Expr::Sum { terms, .. } => Tree::Sum(
            terms
                .iter()
                .map(|(op, t)| Ok((*op == AddOp::Sub, rec(t)?)))
                .collect::<Result<_, TensorError>>()?,
        ),
        ast::Expr::Product { factors, .. } => Tree::Product(
            factors
                .iter()
                .map(|(op, f)| Ok((*op == MulOp::Div, rec(f)?)))
                .collect::<Result<_, TensorError>>()?,
        ),
        ast::Expr::Pow { base, exp, .. } => resolve_pow(base, exp, ctx, how)?,
        ast::Expr::Deriv { index, arg, .. } => resolve_deriv(index, arg, ctx, how)?,
    })
}

/// A plain name: a declared scalar head, or an error naming what was meant.
fn resolve_name(id: &ast::Ident, ctx: &Context, how: Reading) -> Result<Tree, TensorError> {
    let heads = ctx.named(&id.text);
    match heads.iter().find(|&&h| ctx.head(h).rank() == 0) {
        Some(&head) => Ok(Tree::Atom {
            head,
            indices: vec![],
            span: id.span,
        }),
        None if !heads.is_empty() => {
            let h = ctx.head(heads[0]);
            Err(unknown(
                id.span,
                format!(
                    "`{}` is a tensor with indices (`{}`), written without indices",
                    id.text,
                    pattern_of(ctx, &h.name, &h.slots)
                ),
            ))
        }
        None => Err(unknown_name(id, ctx, how)),
    }
}

/// The error for a name that is no declared head: an unknown tensor if it reads as one
/// (`Q_ab` from text), else an unknown scalar with the declared scalars listed.
fn unknown_name(id: &ast::Ident, ctx: &Context, how: Reading) -> TensorError {
    if let (Reading::Text, Some((base, rest))) = (how, id.text.split_once('_')) {
        if !base.is_empty() && !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_alphabetic()) {
            let span = Span {
                end: id.span.start + base.len(),
                ..id.span
            };
            return unknown_tensor(base, span, ctx);
        }
    }
    let mut scalars: Vec<&str> = ctx
        .heads()
        .iter()
        .filter(|h| h.rank() == 0)
        .map(|h| h.name.as_str())
        .collect();
    scalars.truncate(12);
    let list = if scalars.is_empty() {
        "none".to_string()
    } else {
        scalars.join(", ")
    };
    unknown(
        id.span,
        format!("unknown name `{}`; declared scalars are {list}", id.text),
    )
}

/// A call: a declared function head (its scalar arguments say what it depends on), `sqrt` as
/// a power, or a built-in function.
fn resolve_call(
    func: &str,
    func_span: Span,
    args: &[ast::Expr],
    span: Span,
    ctx: &Context,
    how: Reading,
) -> Result<Tree, TensorError> {
    let function = ctx
        .named(func)
        .into_iter()
        .find(|&h| ctx.head(h).kind == HeadKind::Function);
    if let Some(head) = function {
        // The arguments say what the function depends on; they must be scalars.
        for a in args {
            let t = resolve(a, ctx, how)?;
            if let Some(i) = free_indices(&t, ctx)?.first() {
                return Err(unsupported(
                    i.span,
                    format!(
                        "`{func}` takes scalar arguments; index `{}` is free",
                        i.letter
                    ),
                ));
            }
        }
        return Ok(Tree::Atom {
            head,
            indices: vec![],
            span: func_span,
        });
    }
    if args.len() != 1 {
        return Err(unsupported(
            span,
            format!("`{func}` takes one argument, found {}", args.len()),
        ));
    }
    let arg = Box::new(resolve(&args[0], ctx, how)?);
    if func == "sqrt" {
        return Ok(Tree::Pow(arg, Q::new(1, 2)));
    }
    match Func::from_name(func) {
        Some(f) => Ok(Tree::Call(f, arg)),
        None => Err(unknown(
            func_span,
            format!("unknown function `{func}`; expected one of sqrt, sin, cos, tan, exp, log"),
        )),
    }
}

/// A power with a constant rational exponent.
fn resolve_pow(
    base: &ast::Expr,
    exp: &ast::Expr,
    ctx: &Context,
    how: Reading,
) -> Result<Tree, TensorError> {
    // `Q^ab` with `Q` unknown reads as a power; say what was meant.
    if let (Reading::Text, ast::Expr::Name(id), ast::Expr::Name(ix)) = (how, base, exp) {
        let letters = ix
            .text
            .split('_')
            .all(|g| !g.is_empty() && g.bytes().all(|b| b.is_ascii_alphabetic()));
        if letters && ctx.named(&id.text).is_empty() {
            return Err(unknown_tensor(&id.text, id.span, ctx));
        }
    }
    let Some(q) = constant(exp) else {
        return Err(unsupported(
            exp.span(),
            "an exponent must be a rational number such as `2` or `(3/2)`",
        ));
    };
    Ok(Tree::Pow(Box::new(resolve(base, ctx, how)?), q))
}

/// A coordinate derivative `d_a X`: its index is lower and of a kind with coordinates.
fn resolve_deriv(
    index: &ast::Index,
    arg: &ast::Expr,
    ctx: &Context,
    how: Reading,
) -> Result<Tree, TensorError> {
    let Some(kind) = ctx.kind_of(index.letter) else {
        return Err(unknown(index.span, unknown_letter(index.letter)));
    };
    let k = ctx.kind(kind);
    if index.upper {
        return Err(unsupported(
            index.span,
            format!("a coordinate derivative takes a lower index: write `d_{0}`, or `g^{0}c d_c` to raise it", index.letter),
        ));
    }
    if k.coords.is_none() {
        return Err(unsupported(
            index.span,
            format!(
                "the derivative index `{}` is a {} index (kind `{}`), which has no coordinates to differentiate by",
                index.letter,
                k.role.name(),
                k.name
            ),
        ));
    }
    Ok(Tree::Deriv {
        index: Idx {
            letter: index.letter,
            upper: index.upper,
            kind,
            span: index.span,
        },
        arg: Box::new(resolve(arg, ctx, how)?),
    })
}

fn resolve_tensor(
    name: &ast::Ident,
    indices: &[ast::Index],
    span: Span,
    ctx: &Context,
) -> Result<Tree, TensorError> {
    let mut ix = Vec::with_capacity(indices.len());
    for i in indices {
        let Some(kind) = ctx.kind_of(i.letter) else {
            return Err(unknown(i.span, unknown_letter(i.letter)));
        };
        ix.push(Idx {
            letter: i.letter,
            upper: i.upper,
            kind,
            span: i.span,
        });
    }
    let slots: Vec<Slot> = ix
        .iter()
        .map(|i| Slot {
            kind: i.kind,
            upper: i.upper,
        })
        .collect();
    if let Some(head) = ctx.find(&name.text, &slots) {
        return Ok(Tree::Atom {
            head,
            indices: ix,
            span,
        });
    }
    let heads = ctx.named(&name.text);
    // The metric with one index up and one down is the identity.
    if slots.len() == 2 && slots[0].kind == slots[1].kind && slots[0].upper != slots[1].upper {
        let is_metric = heads.iter().any(|&h| {
            matches!(ctx.head(h).kind, HeadKind::Metric | HeadKind::InverseMetric)
                && ctx.head(h).slots[0].kind == slots[0].kind
        });
        if is_metric {
            if let Some(head) = ctx.find("delta", &slots) {
                return Ok(Tree::Atom {
                    head,
                    indices: ix,
                    span,
                });
            }
        }
    }
    if heads.is_empty() {
        return Err(unknown_tensor(&name.text, name.span, ctx));
    }
    // Same rank and positions but another kind: name the offending index.
    for &h in &heads {
        let hs = &ctx.head(h).slots;
        if hs.len() == slots.len() && hs.iter().zip(&slots).all(|(a, b)| a.upper == b.upper) {
            if let Some(k) = (0..hs.len()).find(|&k| hs[k].kind != slots[k].kind) {
                let want = ctx.kind(hs[k].kind);
                let got = ctx.kind(slots[k].kind);
                return Err(index_error(
                    ix[k].span,
                    format!(
                        "index `{}` is a {} index (kind `{}`), but slot {} of `{}` takes a {} index (kind `{}`)",
                        ix[k].letter,
                        got.role.name(),
                        got.name,
                        k + 1,
                        name.text,
                        want.role.name(),
                        want.name
                    ),
                ));
            }
        }
    }
    let forms: Vec<String> = heads
        .iter()
        .map(|&h| {
            format!(
                "`{}`",
                pattern_of(ctx, &ctx.head(h).name, &ctx.head(h).slots)
            )
        })
        .collect();
    let rank_ok = heads.iter().any(|&h| ctx.head(h).rank() == slots.len());
    let what = if rank_ok {
        "with its indices in other positions".to_string()
    } else {
        format!("with {} indices", slots.len())
    };
    Err(index_error(
        span,
        format!(
            "`{}` is declared as {}, but written {what}",
            name.text,
            forms.join(" and ")
        ),
    ))
}
