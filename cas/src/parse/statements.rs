//! Statements: `metric`, `coordinates`, `parameters`, `chart`, `function`, `let` (with its
//! `such that` condition), `capture` and `escape`, component assignments `g[t,t] = ...` and
//! index formulas `g_ab = ...`.

use super::ast::{CmpOp, ComponentIndex, Expr, Number, Span, Statement, StatementKind};
use super::indices::{indices_of, prefix_ident, split_lower};
use super::lexer::Tok;
use super::{ident, misplaced, PResult, Parser};

const STATEMENTS: &str = "metric, coordinates, parameters, function, let, capture, escape, \
                          chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`";

/// Does the expression contain a vector, a tensor or a derivative (is it tensor-valued)?
fn has_indices(e: &Expr) -> bool {
    match e {
        Expr::Number(_) | Expr::Name(_) => false,
        Expr::Tensor { .. } | Expr::Vector { .. } | Expr::Deriv { .. } => true,
        Expr::Call { args, .. } => args.iter().any(has_indices),
        Expr::Neg { arg, .. } => has_indices(arg),
        Expr::Sum { terms, .. } => terms.iter().any(|(_, t)| has_indices(t)),
        Expr::Product { factors, .. } => factors.iter().any(|(_, f)| has_indices(f)),
        Expr::Pow { base, exp, .. } => has_indices(base) || has_indices(exp),
    }
}

impl<'s> Parser<'s> {
    pub(super) fn statement(&mut self, previous: Option<&Statement>) -> PResult<Statement> {
        let first = self.peek().clone();
        let kind = match first.tok {
            Tok::Ident("metric") => {
                self.advance();
                let name = self.expect_name("the metric's name after `metric`")?;
                if !self.at_eol() {
                    return Err(self.expected("end of line after the metric name"));
                }
                StatementKind::Metric { name }
            }
            Tok::Ident(kw @ ("coordinates" | "parameters")) => {
                self.advance();
                let mut names = Vec::new();
                while let Tok::Ident(text) = self.peek().tok {
                    let span = self.advance();
                    names.push(ident(text, span));
                }
                let noun = if kw == "coordinates" {
                    "coordinate"
                } else {
                    "parameter"
                };
                if !self.at_eol() {
                    return Err(
                        self.expected(&format!("a {noun} name (names are separated by spaces)"))
                    );
                }
                if kw == "coordinates" {
                    if names.is_empty() {
                        return Err(
                            self.expected("at least one coordinate name after `coordinates`")
                        );
                    }
                    StatementKind::Coordinates { names }
                } else {
                    StatementKind::Parameters { names }
                }
            }
            Tok::Ident("chart") => {
                self.advance();
                let name =
                    self.expect_name("the chart after `chart`: `cartesian` or `spherical`")?;
                if !self.at_eol() {
                    return Err(self.expected("end of line after the chart"));
                }
                StatementKind::Chart { name }
            }
            Tok::Ident("function") => self.function()?,
            Tok::Ident("let") => self.let_statement()?,
            Tok::Ident(kw @ ("capture" | "escape")) => {
                self.advance();
                let lhs = *self.operand(&format!("`{kw}`"))?;
                let op = match self.peek().tok {
                    Tok::Lt => CmpOp::Lt,
                    Tok::Le => CmpOp::Le,
                    Tok::Gt => CmpOp::Gt,
                    Tok::Ge => CmpOp::Ge,
                    _ => return Err(self.expected("a comparison `<`, `<=`, `>` or `>=`")),
                };
                self.advance();
                let rhs = *self.operand(&format!("`{}`", op.as_str()))?;
                if kw == "capture" {
                    StatementKind::Capture { lhs, op, rhs }
                } else {
                    StatementKind::Escape { lhs, op, rhs }
                }
            }
            Tok::Ident("such") if self.such_that_at(0) => {
                let span = first.span.to(self.peek_at(1).span);
                let message = match previous.map(|s| &s.kind) {
                    Some(StatementKind::Let { such_that: Some(_), .. }) => {
                        "this `let` already has a `such that` condition"
                    }
                    _ => "`such that` must continue a `let` statement: put it on the `let` line or on an indented line right after it",
                };
                return Err(misplaced(span, message));
            }
            Tok::Ident(text) => self.assignment(text, first.span)?,
            _ => return Err(self.expected(&format!("a statement ({STATEMENTS})"))),
        };
        self.expect_eol()?;
        Ok(Statement {
            kind,
            span: first.span.to(self.last),
        })
    }

    fn function(&mut self) -> PResult<StatementKind> {
        self.advance();
        let name = self.expect_name("the function's name after `function`")?;
        let open = self.expect(
            Tok::LParen,
            &format!("`(` after the function name `{}`", name.text),
        )?;
        let mut args = Vec::new();
        if self.peek().tok == Tok::RParen {
            self.advance();
        } else {
            loop {
                args.push(self.expect_name("an argument name")?);
                if self.peek().tok == Tok::Comma {
                    self.advance();
                } else {
                    self.close(Tok::RParen, open, "`,` or `)`")?;
                    break;
                }
            }
        }
        Ok(StatementKind::Function { name, args })
    }

    fn let_statement(&mut self) -> PResult<StatementKind> {
        self.advance();
        let name_tok = self.peek().clone();
        let Tok::Ident(text) = name_tok.tok else {
            return Err(self.expected("a name after `let`"));
        };
        self.advance();
        let mut upper = Vec::new();
        self.lhs_upper_groups(&mut upper)?;
        let lhs = self.text(name_tok.span.to(self.last));
        self.expect(Tok::Eq, &format!("`=` after `let {lhs}`"))?;
        let value = *self.operand("`=`")?;
        let split = split_lower(text).filter(|(base, _)| {
            !upper.is_empty() || self.tensors.contains(*base) || has_indices(&value)
        });
        let (name, mut indices) = match split {
            Some((base, letters)) => (
                prefix_ident(text, name_tok.span, base.len()),
                indices_of(letters, name_tok.span, base.len() + 1, false),
            ),
            None => (ident(text, name_tok.span), Vec::new()),
        };
        indices.append(&mut upper);
        if !indices.is_empty() {
            self.tensors.insert(name.text.clone());
        }
        let mut such_that = None;
        let on_next_line = self.continuation();
        if self.such_that_at(0) || on_next_line.is_some() {
            for _ in 0..on_next_line.unwrap_or(0) {
                self.advance();
            }
            self.advance();
            self.advance();
            let lhs = *self.operand("`such that`")?;
            self.expect(Tok::Eq, "`=` in the `such that` condition")?;
            let rhs = *self.operand("`=`")?;
            such_that = Some((lhs, rhs));
        }
        Ok(StatementKind::Let {
            name,
            indices,
            value,
            such_that,
        })
    }

    /// A statement starting with a name that is not a keyword: a component assignment, an index
    /// formula, or an error.
    fn assignment(&mut self, text: &'s str, span: Span) -> PResult<StatementKind> {
        let next = self.peek_at(1).tok.clone();
        if next == Tok::LBracket {
            self.advance();
            let open = self.advance();
            let mut components = Vec::new();
            loop {
                let t = self.peek().clone();
                match t.tok {
                    Tok::Ident(c) => components.push(ComponentIndex::Coordinate(ident(c, t.span))),
                    Tok::Number(n) if n.bytes().all(|b| b.is_ascii_digit()) => {
                        components.push(ComponentIndex::Integer(Number {
                            text: n.to_string(),
                            span: t.span,
                        }))
                    }
                    _ => return Err(self.expected("a coordinate name or an integer")),
                }
                self.advance();
                if self.peek().tok == Tok::Comma {
                    self.advance();
                } else {
                    self.close(Tok::RBracket, open, "`,` or `]`")?;
                    break;
                }
            }
            let lhs = self.text(span.to(self.last));
            self.expect(Tok::Eq, &format!("`=` after `{lhs}`"))?;
            let value = *self.operand("`=`")?;
            self.tensors.insert(text.to_string());
            return Ok(StatementKind::Component {
                tensor: ident(text, span),
                components,
                value,
            });
        }
        let split = split_lower(text);
        if next == Tok::Caret || (split.is_some() && next == Tok::Eq) {
            self.advance();
            let (tensor, mut indices) = match split {
                Some((base, letters)) => (
                    prefix_ident(text, span, base.len()),
                    indices_of(letters, span, base.len() + 1, false),
                ),
                None => (ident(text, span), Vec::new()),
            };
            self.lhs_upper_groups(&mut indices)?;
            let lhs = self.text(span.to(self.last));
            self.expect(Tok::Eq, &format!("`=` after `{lhs}`"))?;
            let value = *self.operand("`=`")?;
            self.tensors.insert(tensor.text.clone());
            return Ok(StatementKind::IndexFormula {
                tensor,
                indices,
                value,
            });
        }
        if next == Tok::Eq {
            return Err(misplaced(
                span,
                format!("`{text} = ...` defines nothing: write `let {text} = ...` for a definition, or give indices (`{text}_ab = ...`) or components (`{text}[t,t] = ...`)"),
            ));
        }
        Err(misplaced(
            span,
            format!("unknown statement `{text}`; expected one of {STATEMENTS}"),
        ))
    }
}
