//! Expressions: the recursive descent from sums through products, signs, powers and
//! derivatives down to numbers, names, tensors, calls and vectors, bounded by
//! [`MAX_DEPTH`], and the out-of-line builders of their syntax-tree nodes.

use super::ast::{AddOp, Expr, Index, MulOp, Number, Span};
use super::error::ParseError;
use super::indices::split_lower;
use super::lexer::Tok;
use super::{ident, misplaced, PResult, Parser, MAX_DEPTH};

impl Parser<'_> {
    // The functions on the recursive path keep their frames small (error messages are built in
    // separate cold functions) so that MAX_DEPTH levels fit comfortably in a 2 MiB thread stack
    // even unoptimised.

    /// Runs `f` one nesting level deeper, refusing to go past [`MAX_DEPTH`].
    fn nested<T>(&mut self, f: fn(&mut Self) -> PResult<T>) -> PResult<T> {
        if self.depth >= MAX_DEPTH {
            return Err(self.too_deep());
        }
        self.depth += 1;
        let r = f(self);
        self.depth -= 1;
        r
    }

    #[cold]
    #[inline(never)]
    fn too_deep(&self) -> Box<ParseError> {
        Box::new(ParseError::TooDeep {
            span: self.peek().span,
        })
    }

    /// Can the current token start a factor (and so be multiplied by juxtaposition)?
    fn starts_factor(&self) -> bool {
        match self.peek().tok {
            Tok::Ident(_) => !self.such_that_at(0),
            Tok::Number(_) | Tok::LParen | Tok::LBracket => true,
            _ => false,
        }
    }

    /// Checks that an expression starts here, after `after` (named in the error otherwise).
    fn check_operand(&self, after: &str) -> PResult<()> {
        if self.starts_factor() || self.peek().tok == Tok::Minus {
            Ok(())
        } else {
            Err(self.no_operand(after))
        }
    }

    #[cold]
    #[inline(never)]
    fn no_operand(&self, after: &str) -> Box<ParseError> {
        self.expected(&format!("an expression after {after}"))
    }

    /// A whole expression after `after`, one nesting level deeper.
    pub(super) fn operand(&mut self, after: &str) -> PResult<Box<Expr>> {
        self.check_operand(after)?;
        self.nested(Self::sum)
    }

    fn sum(&mut self) -> PResult<Box<Expr>> {
        let first = self.product()?;
        let Some(mut op) = self.add_op() else {
            return Ok(first);
        };
        let mut terms = Vec::new();
        push_item(&mut terms, AddOp::Add, first);
        loop {
            self.advance();
            self.check_operand(if op == AddOp::Add { "`+`" } else { "`-`" })?;
            let term = self.product()?;
            push_item(&mut terms, op, term);
            match self.add_op() {
                Some(next) => op = next,
                None => return Ok(collect(terms, |terms, span| Expr::Sum { terms, span })),
            }
        }
    }

    fn add_op(&self) -> Option<AddOp> {
        match self.peek().tok {
            Tok::Plus => Some(AddOp::Add),
            Tok::Minus => Some(AddOp::Sub),
            _ => None,
        }
    }

    fn product(&mut self) -> PResult<Box<Expr>> {
        let first = self.signed()?;
        let Some(mut op) = self.mul_op() else {
            return Ok(first);
        };
        let mut factors = Vec::new();
        push_item(&mut factors, MulOp::Mul, first);
        loop {
            let factor = match op {
                // Juxtaposition: the factor cannot start with a sign.
                None => self.factor()?,
                Some(op) => {
                    self.advance();
                    self.check_operand(if op == MulOp::Mul { "`*`" } else { "`/`" })?;
                    self.signed()?
                }
            };
            push_item(&mut factors, op.unwrap_or(MulOp::Mul), factor);
            match self.mul_op() {
                Some(next) => op = next,
                None => {
                    return Ok(collect(factors, |factors, span| Expr::Product {
                        factors,
                        span,
                    }))
                }
            }
        }
    }

    /// `Some(Some(op))` before `*` or `/`, `Some(None)` before a juxtaposed factor.
    fn mul_op(&self) -> Option<Option<MulOp>> {
        match self.peek().tok {
            Tok::Star => Some(Some(MulOp::Mul)),
            Tok::Slash => Some(Some(MulOp::Div)),
            _ if self.starts_factor() => Some(None),
            _ => None,
        }
    }

    /// `-` signed | factor.
    fn signed(&mut self) -> PResult<Box<Expr>> {
        if self.peek().tok != Tok::Minus {
            return self.factor();
        }
        let minus = self.advance();
        self.check_operand("`-`")?;
        let arg = self.nested(Self::signed)?;
        Ok(neg(minus, arg))
    }

    /// `d INDEX factor` | primary [`^` exponent].
    fn factor(&mut self) -> PResult<Box<Expr>> {
        if self.at_derivative() {
            return self.derivative();
        }
        let base = self.primary()?;
        if self.peek().tok != Tok::Caret {
            return Ok(base);
        }
        self.advance();
        let exp = self.nested(Self::exponent)?;
        Ok(pow(base, exp))
    }

    /// Is the current token `d` with indices (`d_b`, `d^b`)?
    fn at_derivative(&self) -> bool {
        let Tok::Ident(text) = self.peek().tok else {
            return false;
        };
        match split_lower(text) {
            Some((base, _)) => base == "d",
            None => {
                text == "d"
                    && self.peek_at(1).tok == Tok::Caret
                    && matches!(self.peek_at(2).tok, Tok::Ident(_))
            }
        }
    }

    /// `d_b factor`.
    fn derivative(&mut self) -> PResult<Box<Expr>> {
        let (index, start) = self.derivative_index()?;
        let arg = self.nested(Self::factor)?;
        Ok(deriv(index, start, arg))
    }

    /// The `d_b` of a derivative, checked to have one index and to be followed by a factor.
    fn derivative_index(&mut self) -> PResult<(Index, Span)> {
        let Tok::Ident(text) = self.peek().tok else {
            return Err(self.expected("`d`"));
        };
        let start = self.advance();
        let (_, indices) = self.tensor_indices(text, start)?;
        let written = start.to(self.last);
        let [index] = indices[..] else {
            return Err(self.bad_derivative(written, indices.len()));
        };
        if !self.starts_factor() {
            return Err(self.bad_derivative(written, 1));
        }
        Ok((index, start))
    }

    #[cold]
    #[inline(never)]
    fn bad_derivative(&self, span: Span, count: usize) -> Box<ParseError> {
        let written = self.text(span);
        if count == 1 {
            self.expected(&format!("the expression that `{written}` differentiates"))
        } else {
            Box::new(ParseError::DerivativeIndices {
                span,
                written: written.to_string(),
                count,
            })
        }
    }

    /// After `^`: `-` exponent | factor.
    fn exponent(&mut self) -> PResult<Box<Expr>> {
        if self.peek().tok == Tok::Minus {
            let minus = self.advance();
            let arg = self.nested(Self::exponent)?;
            return Ok(neg(minus, arg));
        }
        if !self.starts_factor() {
            return Err(self.expected("an exponent after `^`"));
        }
        self.factor()
    }

    fn primary(&mut self) -> PResult<Box<Expr>> {
        match self.peek().tok {
            Tok::Number(text) => {
                let span = self.advance();
                Ok(number(text, span))
            }
            Tok::Ident(_) => self.name(),
            Tok::LParen => {
                let open = self.advance();
                let inner = self.operand("`(`")?;
                self.close(Tok::RParen, open, "`)`")?;
                Ok(inner)
            }
            Tok::LBracket => self.vector(),
            _ => Err(self.expected("an expression")),
        }
    }

    /// A name, a tensor or a call.
    fn name(&mut self) -> PResult<Box<Expr>> {
        let Tok::Ident(text) = self.peek().tok else {
            return Err(self.expected("a name"));
        };
        let span = self.advance();
        let next = self.peek();
        let tensor = match split_lower(text) {
            Some((base, _)) => self.tensors.contains(base),
            None => {
                next.tok == Tok::Caret
                    && matches!(self.peek_at(1).tok, Tok::Ident(_))
                    && self.tensors.contains(text)
            }
        };
        if tensor {
            return self.tensor(text, span);
        }
        let adjacent = next.span.start == span.end;
        match next.tok {
            Tok::LParen if adjacent => self.call(text, span),
            Tok::LBracket if adjacent => Err(self.component_in_expression(text, span)),
            _ => Ok(name(text, span)),
        }
    }

    /// A tensor with indices; its name is consumed.
    fn tensor(&mut self, text: &str, span: Span) -> PResult<Box<Expr>> {
        let (name, indices) = self.tensor_indices(text, span)?;
        Ok(Box::new(Expr::Tensor {
            name,
            indices,
            span: span.to(self.last),
        }))
    }

    #[cold]
    #[inline(never)]
    fn component_in_expression(&self, text: &str, span: Span) -> Box<ParseError> {
        misplaced(
            span.to(self.peek().span),
            format!("found `{text}[` in an expression; components like `{text}[t,t]` can only be assigned, and a vector after a name needs a space: `{text} [...]`"),
        )
    }

    /// `[e1, e2, ...]`.
    fn vector(&mut self) -> PResult<Box<Expr>> {
        let open = self.advance();
        let mut elements = Vec::new();
        loop {
            let element = self.operand(if elements.is_empty() { "`[`" } else { "`,`" })?;
            push_expr(&mut elements, element);
            if self.peek().tok == Tok::Comma {
                self.advance();
            } else {
                self.close(Tok::RBracket, open, "`,` or `]`")?;
                return Ok(vector(elements, open.to(self.last)));
            }
        }
    }

    /// `func(args)`; the name is consumed, `(` is next.
    fn call(&mut self, func: &str, func_span: Span) -> PResult<Box<Expr>> {
        let open = self.advance();
        let mut args = Vec::new();
        if self.peek().tok == Tok::RParen {
            self.advance();
        } else {
            loop {
                let arg = self.operand(if args.is_empty() { "`(`" } else { "`,`" })?;
                push_expr(&mut args, arg);
                if self.peek().tok == Tok::Comma {
                    self.advance();
                } else {
                    self.close(Tok::RParen, open, "`,` or `)`")?;
                    break;
                }
            }
        }
        Ok(call(func, func_span, args, func_span.to(self.last)))
    }
}

// Node builders. They are kept out of line so that the 120-byte `Expr` temporaries they need
// live in their own short-lived frames, not in the frames of the recursive functions above.

#[inline(never)]
#[allow(clippy::boxed_local)] // the box is what the recursive functions return
fn push_item<Op>(items: &mut Vec<(Op, Expr)>, op: Op, e: Box<Expr>) {
    items.push((op, *e));
}

#[inline(never)]
#[allow(clippy::boxed_local)]
fn push_expr(items: &mut Vec<Expr>, e: Box<Expr>) {
    items.push(*e);
}

/// Builds a sum or product from at least two items.
#[inline(never)]
fn collect<Op>(items: Vec<(Op, Expr)>, make: fn(Vec<(Op, Expr)>, Span) -> Expr) -> Box<Expr> {
    let span = match (items.first(), items.last()) {
        (Some(a), Some(b)) => a.1.span().to(b.1.span()),
        _ => Span::default(),
    };
    Box::new(make(items, span))
}

#[inline(never)]
fn neg(minus: Span, arg: Box<Expr>) -> Box<Expr> {
    Box::new(Expr::Neg {
        span: minus.to(arg.span()),
        arg,
    })
}

#[inline(never)]
fn pow(base: Box<Expr>, exp: Box<Expr>) -> Box<Expr> {
    Box::new(Expr::Pow {
        span: base.span().to(exp.span()),
        base,
        exp,
    })
}

#[inline(never)]
fn deriv(index: Index, start: Span, arg: Box<Expr>) -> Box<Expr> {
    Box::new(Expr::Deriv {
        index,
        span: start.to(arg.span()),
        arg,
    })
}

#[inline(never)]
fn number(text: &str, span: Span) -> Box<Expr> {
    Box::new(Expr::Number(Number {
        text: text.to_string(),
        span,
    }))
}

#[inline(never)]
fn name(text: &str, span: Span) -> Box<Expr> {
    Box::new(Expr::Name(ident(text, span)))
}

#[inline(never)]
fn vector(elements: Vec<Expr>, span: Span) -> Box<Expr> {
    Box::new(Expr::Vector { elements, span })
}

#[inline(never)]
fn call(func: &str, func_span: Span, args: Vec<Expr>, span: Span) -> Box<Expr> {
    Box::new(Expr::Call {
        func: func.to_string(),
        func_span,
        args,
        span,
    })
}
