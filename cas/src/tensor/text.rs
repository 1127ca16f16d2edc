//! Tensor expressions read from one line of text with the metric-file parser: the line is
//! wrapped in a synthetic file that declares the context's heads as tensors, and every span
//! is moved back into the caller's text.

use super::context::Context;
use super::error::{unsupported, TensorError};
use crate::parse::ast::{self, Span};
use crate::parse::{self, ParseError};

/// Parses one line with the metric parser; `extra` names are made known as tensors. Spans come
/// back relative to a line of which `src` starts at byte `at.0`, column `at.1 + 1`.
pub(super) fn parse_expr(
    src: &str,
    ctx: &Context,
    extra: &[&str],
    at: (usize, usize),
) -> Result<ast::Expr, TensorError> {
    if let Some(p) = src.find(['\n', '\r', '#']) {
        let what = if src[p..].starts_with('#') {
            "unexpected `#` in a tensor expression"
        } else {
            "a tensor expression is one line"
        };
        return Err(unsupported(
            Span {
                start: at.0 + p,
                end: at.0 + p + 1,
                line: 1,
                col: at.1 + src[..p].chars().count() + 1,
            },
            what,
        ));
    }
    let mut pre = String::new();
    let mut names: Vec<&str> = ctx
        .heads()
        .iter()
        .filter(|h| h.rank() > 0)
        .map(|h| h.name.as_str())
        .collect();
    names.extend(extra.iter().filter(|n| !n.is_empty()));
    names.sort_unstable();
    names.dedup();
    for n in names {
        if n.chars().all(|c| c.is_ascii_alphanumeric()) && n != "d" {
            pre.push_str(n);
            pre.push_str("_q = 0\n");
        }
    }
    let lines = pre.matches('\n').count();
    let head = "let e = ";
    let offset = pre.len() + head.len();
    let full = format!("{pre}{head}{src}\n");
    let fix = |mut e: ParseError| {
        let span = e.span_mut();
        if span.line == lines + 1 && span.start >= offset {
            span.line = 1;
            span.col = span.col.saturating_sub(head.len()).max(1) + at.1;
            span.start = span.start - offset + at.0;
            span.end = span.end.saturating_sub(offset).max(span.start - at.0) + at.0;
        } else {
            *span = Span {
                start: at.0,
                end: at.0 + src.len(),
                line: 1,
                col: at.1 + 1,
            };
        }
        TensorError::Syntax(e)
    };
    let file = parse::parse(&full).map_err(|errs| match errs.into_iter().next() {
        Some(e) => fix(e),
        None => unsupported(Span::default(), "syntax error"),
    })?;
    match file.statements.last().map(|s| &s.kind) {
        Some(ast::StatementKind::Let { value, .. }) => {
            Ok(shift_expr(value.clone(), lines, offset, head.len(), at))
        }
        _ => Err(unsupported(Span::default(), "expected an expression")),
    }
}

/// Moves every span of `e` from the synthetic source back into the caller's text.
fn shift_expr(
    e: ast::Expr,
    lines: usize,
    offset: usize,
    cols: usize,
    at: (usize, usize),
) -> ast::Expr {
    let fix = |s: Span| Span {
        start: s.start.saturating_sub(offset) + at.0,
        end: s.end.saturating_sub(offset) + at.0,
        line: s.line.saturating_sub(lines).max(1),
        col: s.col.saturating_sub(cols).max(1) + at.1,
    };
    let fix_id = |i: ast::Ident| ast::Ident {
        text: i.text,
        span: fix(i.span),
    };
    let fix_ix = |i: &ast::Index| ast::Index {
        span: fix(i.span),
        ..*i
    };
    let rec = |x: ast::Expr| shift_expr(x, lines, offset, cols, at);
    match e {
        ast::Expr::Number(n) => ast::Expr::Number(ast::Number {
            text: n.text,
            span: fix(n.span),
        }),
        ast::Expr::Name(i) => ast::Expr::Name(fix_id(i)),
        ast::Expr::Tensor {
            name,
            indices,
            span,
        } => ast::Expr::Tensor {
            name: fix_id(name),
            indices: indices.iter().map(fix_ix).collect(),
            span: fix(span),
        },
        ast::Expr::Call {
            func,
            func_span,
            args,
            span,
        } => ast::Expr::Call {
            func,
            func_span: fix(func_span),
            args: args.into_iter().map(rec).collect(),
            span: fix(span),
        },
        ast::Expr::Vector { elements, span } => ast::Expr::Vector {
            elements: elements.into_iter().map(rec).collect(),
            span: fix(span),
        },
        ast::Expr::Neg { arg, span } => ast::Expr::Neg {
            arg: Box::new(rec(*arg)),
            span: fix(span),
        },
        ast::Expr::Sum { terms, span } => ast::Expr::Sum {
            terms: terms.into_iter().map(|(o, t)| (o, rec(t))).collect(),
            span: fix(span),
        },
        ast::Expr::Product { factors, span } => ast::Expr::Product {
            factors: factors.into_iter().map(|(o, t)| (o, rec(t))).collect(),
            span: fix(span),
        },
        ast::Expr::Pow { base, exp, span } => ast::Expr::Pow {
            base: Box::new(rec(*base)),
            exp: Box::new(rec(*exp)),
            span: fix(span),
        },
        ast::Expr::Deriv { index, arg, span } => ast::Expr::Deriv {
            index: fix_ix(&index),
            arg: Box::new(rec(*arg)),
            span: fix(span),
        },
    }
}
