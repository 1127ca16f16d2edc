//! Parser for `.metric` files: a hand-written lexer and a recursive-descent parser from source
//! text to the syntax tree of [`ast`].
//!
//! Invariants: [`parse`] never panics and never recurses without bound (expressions nested more
//! than [`MAX_DEPTH`] levels are an error); every [`ParseError`] has a span inside the source,
//! on character boundaries.
//!
//! # Grammar
//! One statement a line; `#` starts a comment; an indented line starting with `such that`
//! continues the `let` above it.
//!
//! ```text
//! statement := "metric" NAME | "coordinates" NAME+ | "parameters" NAME*
//!            | "function" NAME "(" [NAME ("," NAME)*] ")"
//!            | "let" LHS "=" expr ["such" "that" expr "=" expr]
//!            | NAME "[" (NAME | INTEGER) ("," ...)* "]" "=" expr      component
//!            | LHS "=" expr                                          index formula (LHS has indices)
//!            | ("capture" | "escape") expr ("<" | "<=" | ">" | ">=") expr
//!            | "chart" NAME                                          cartesian or spherical
//! expr      := product (("+" | "-") product)*
//! product   := signed (("*" | "/") signed | factor)*      juxtaposition multiplies
//! signed    := "-" signed | factor
//! factor    := "d" INDEX factor | primary ["^" exponent]
//! exponent  := "-" exponent | factor                       right-associative
//! primary   := NUMBER | NAME | TENSOR | NAME"(" args ")" | "(" expr ")" | "[" expr ("," expr)* "]"
//! ```
//! The operand after `+`, `-`, `*` and `/` may start with a unary minus; a juxtaposed factor
//! may not (`a -b` is `a - b`).
//! Products are left-associative: `a / b c` is `(a / b) * c` and `1/2 g^ad (...)` is
//! `(1/2) * g^ad * (...)`. `-x^2` is `-(x^2)`; `x^-1` is `x^(-1)`.
//!
//! A call is a name immediately followed by `(`; with a space in between (`M (r + 1)`) it is a
//! product.
//!
//! # Abstract indices
//! An identifier containing `_` is split at its first `_` into a tensor name and lower index
//! letters if the name is a known tensor and the rest is ASCII letters only: `eta_ab`, `l_a`.
//! Known tensors are `eta`, `delta`, `g`, `d` and every name that an earlier statement gave
//! indices; anything else stays a plain name (`r_s`). After a known tensor, `^` followed by a
//! name is a group of upper indices, and that name may itself contain `_`-separated lower groups:
//! `delta^a_b`, `T^a_bc^d`. After anything else `^` is a power. `d` with one index is the
//! coordinate derivative of the factor after it: `d_b g_dc`, `d_c (H l_a)`.
//!
//! On the left of an index formula (`h_ab = ...`) an identifier with a letters-only part after
//! `_` is always split. On the left of `let NAME_xy = ...` with `NAME` not yet a known tensor, it
//! is split when `^` groups follow or the right-hand side contains a vector literal, a tensor or
//! a derivative (`let l_a = [1, x, y, z]`); otherwise it is a scalar (`let r_s = 2 M`).

/// The syntax tree of a metric file.
pub mod ast;

mod error;
mod expressions;
mod indices;
mod lexer;
mod statements;
#[cfg(test)]
mod tests;

use std::collections::HashSet;

use ast::{Ident, MetricFile, Span, Statement};
use lexer::{lex, Tok, Token};

pub use error::ParseError;

/// How deeply parentheses, brackets, calls, unary minuses, powers and derivatives may nest.
pub const MAX_DEPTH: usize = 256;

/// Tensor names known before any statement: flat metric, identity, metric, derivative.
const BUILTIN_TENSORS: [&str; 4] = ["eta", "delta", "g", "d"];

/// Parses a whole `.metric` file.
///
/// On failure returns every error found, at least one: after an error the parser skips to the
/// end of the statement's line (and its `such that` continuation) and goes on.
///
/// # Example
/// ```
/// use cas::parse::ast::StatementKind;
/// use cas::parse::parse;
/// let file = parse("metric flat\ncoordinates t x\ng_ab = eta_ab\n").unwrap();
/// assert_eq!(file.statements.len(), 3);
/// assert!(matches!(file.statements[2].kind, StatementKind::IndexFormula { .. }));
/// ```
pub fn parse(src: &str) -> Result<MetricFile, Vec<ParseError>> {
    let mut parser = Parser {
        src,
        toks: lex(src),
        pos: 0,
        depth: 0,
        last: Span::default(),
        tensors: BUILTIN_TENSORS.iter().map(|s| s.to_string()).collect(),
        eof: Token {
            tok: Tok::Eof,
            span: Span::default(),
        },
    };
    if let Some(t) = parser.toks.last() {
        parser.eof = t.clone();
    }
    let mut statements: Vec<Statement> = Vec::new();
    let mut errors = Vec::new();
    loop {
        parser.skip_newlines();
        if parser.peek().tok == Tok::Eof {
            break;
        }
        parser.depth = 0;
        let previous = statements.last();
        match parser.statement(previous) {
            Ok(s) => statements.push(s),
            Err(e) => {
                errors.push(*e);
                parser.recover();
            }
        }
    }
    if errors.is_empty() {
        Ok(MetricFile { statements })
    } else {
        Err(errors)
    }
}

/// Errors are boxed and expressions returned boxed so that the frames of the recursive functions
/// stay small (see `nested`).
type PResult<T> = Result<T, Box<ParseError>>;

fn misplaced(span: Span, message: impl Into<String>) -> Box<ParseError> {
    Box::new(ParseError::Misplaced {
        span,
        message: message.into(),
    })
}

struct Parser<'s> {
    src: &'s str,
    toks: Vec<Token<'s>>,
    pos: usize,
    /// Current expression nesting, bounded by [`MAX_DEPTH`].
    depth: usize,
    /// Span of the last consumed token.
    last: Span,
    /// Names that take indices.
    tensors: HashSet<String>,
    /// Returned by `peek` past the end (never happens: the last token is `Eof`).
    eof: Token<'s>,
}

fn ident(text: &str, span: Span) -> Ident {
    Ident {
        text: text.to_string(),
        span,
    }
}

impl<'s> Parser<'s> {
    // --- token access -------------------------------------------------------------------------

    fn peek(&self) -> &Token<'s> {
        self.peek_at(0)
    }

    fn peek_at(&self, n: usize) -> &Token<'s> {
        self.toks.get(self.pos + n).unwrap_or(&self.eof)
    }

    /// Consumes the current token and returns its span.
    fn advance(&mut self) -> Span {
        let t = self.peek();
        let span = t.span;
        if t.tok != Tok::Eof {
            self.pos += 1;
            self.last = span;
        }
        span
    }

    fn at_eol(&self) -> bool {
        matches!(self.peek().tok, Tok::Newline | Tok::Eof)
    }

    fn skip_newlines(&mut self) {
        while self.peek().tok == Tok::Newline {
            self.advance();
        }
    }

    /// Is the token at `n` the start of `such that`?
    fn such_that_at(&self, n: usize) -> bool {
        self.peek_at(n).tok == Tok::Ident("such") && self.peek_at(n + 1).tok == Tok::Ident("that")
    }

    /// The index of the next line's first token if that line is an indented `such that`.
    fn continuation(&self) -> Option<usize> {
        let mut n = 0;
        while self.peek_at(n).tok == Tok::Newline {
            n += 1;
        }
        (n > 0 && self.such_that_at(n) && self.peek_at(n).span.col > 1).then_some(n)
    }

    /// Skips the rest of a broken statement, including `such that` continuation lines.
    fn recover(&mut self) {
        loop {
            while !self.at_eol() {
                self.advance();
            }
            match self.continuation() {
                Some(n) => {
                    for _ in 0..n {
                        self.advance();
                    }
                }
                None => break,
            }
        }
    }

    fn text(&self, span: Span) -> &'s str {
        self.src.get(span.start..span.end).unwrap_or("")
    }

    /// How a token is named in messages.
    fn describe(tok: &Token<'_>) -> String {
        match &tok.tok {
            Tok::Ident(s) | Tok::Number(s) => format!("`{s}`"),
            Tok::Newline => "end of line".into(),
            Tok::Eof => "end of file".into(),
            Tok::Error(_) => "an invalid token".into(),
            t => format!("`{}`", Self::symbol(t)),
        }
    }

    fn symbol(t: &Tok<'_>) -> &'static str {
        match t {
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Caret => "^",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBracket => "[",
            Tok::RBracket => "]",
            Tok::Comma => ",",
            Tok::Eq => "=",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            _ => "?",
        }
    }

    /// "expected {what}, found {the current token}", or the lexer's message for a bad token.
    fn expected(&self, what: &str) -> Box<ParseError> {
        let t = self.peek();
        match &t.tok {
            Tok::Error(msg) => Box::new(ParseError::Lex {
                span: t.span,
                message: msg.clone(),
            }),
            _ => Box::new(ParseError::Expected {
                span: t.span,
                expected: what.to_string(),
                found: Self::describe(t),
            }),
        }
    }

    fn expect(&mut self, tok: Tok<'static>, what: &str) -> PResult<Span> {
        if self.peek().tok == tok {
            Ok(self.advance())
        } else {
            Err(self.expected(what))
        }
    }

    fn expect_name(&mut self, what: &str) -> PResult<Ident> {
        match self.peek().tok {
            Tok::Ident(text) => {
                let span = self.advance();
                Ok(ident(text, span))
            }
            _ => Err(self.expected(what)),
        }
    }

    fn expect_eol(&self) -> PResult<()> {
        if self.at_eol() {
            return Ok(());
        }
        let t = self.peek();
        Err(match t.tok {
            Tok::RParen => Box::new(ParseError::Unmatched {
                span: t.span,
                closing: ')',
                opening: '(',
            }),
            Tok::RBracket => Box::new(ParseError::Unmatched {
                span: t.span,
                closing: ']',
                opening: '[',
            }),
            _ if self.such_that_at(0) => misplaced(
                t.span.to(self.peek_at(1).span),
                "found `such that` outside a `let` statement; only `let` takes a `such that` condition",
            ),
            _ => self.expected("end of line"),
        })
    }

    /// Expects the closing bracket `tok` of the bracket opened at `open`.
    fn close(&mut self, tok: Tok<'static>, open: Span, what: &str) -> PResult<()> {
        if self.peek().tok == tok {
            self.advance();
            return Ok(());
        }
        let opener = if tok == Tok::RParen { "(" } else { "[" };
        Err(self.expected(&format!(
            "{what} to close `{opener}` opened at {}:{}",
            open.line, open.col
        )))
    }
}
