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

use std::collections::HashSet;

use ast::{
    AddOp, CmpOp, ComponentIndex, Expr, Ident, Index, MetricFile, MulOp, Number, Span, Statement,
    StatementKind,
};

/// How deeply parentheses, brackets, calls, unary minuses, powers and derivatives may nest.
pub const MAX_DEPTH: usize = 256;

/// Tensor names known before any statement: flat metric, identity, metric, derivative.
const BUILTIN_TENSORS: [&str; 4] = ["eta", "delta", "g", "d"];

/// A syntax error in a metric file, with the text it is about.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// A character or literal the lexer cannot read.
    #[error("{message}")]
    Lex {
        /// The unreadable text.
        span: Span,
        /// What is wrong with it (`unexpected character ...`).
        message: String,
    },
    /// Something other than what the grammar allows at this point.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// The token found.
        span: Span,
        /// What the grammar allows here (`a name after `let``).
        expected: String,
        /// The token found, described (`end of line`, `` `=` ``).
        found: String,
    },
    /// A closing bracket with no opening one.
    #[error("found `{closing}` without a matching `{opening}`; expected end of line")]
    Unmatched {
        /// The closing bracket.
        span: Span,
        /// `)` or `]`.
        closing: char,
        /// `(` or `[`.
        opening: char,
    },
    /// Brackets, signs, powers or derivatives nested deeper than [`MAX_DEPTH`].
    #[error(
        "expression nested too deeply (more than {MAX_DEPTH} levels of brackets, signs, powers or derivatives)"
    )]
    TooDeep {
        /// The token at which the limit was passed.
        span: Span,
    },
    /// A derivative `d_a`, `d^a` with other than one index.
    #[error("the derivative `{written}` must have exactly one index, found {count}")]
    DerivativeIndices {
        /// The derivative as written.
        span: Span,
        /// Its text.
        written: String,
        /// How many indices it has.
        count: usize,
    },
    /// A statement or a construct that is not valid where it stands (`such that` outside a
    /// `let`, a component read in an expression, an unknown statement keyword).
    #[error("{message}")]
    Misplaced {
        /// The construct.
        span: Span,
        /// What it is and what would be valid instead.
        message: String,
    },
}

impl ParseError {
    /// The text the error is about.
    pub fn span(&self) -> Span {
        match self {
            ParseError::Lex { span, .. }
            | ParseError::Expected { span, .. }
            | ParseError::Unmatched { span, .. }
            | ParseError::TooDeep { span }
            | ParseError::DerivativeIndices { span, .. }
            | ParseError::Misplaced { span, .. } => *span,
        }
    }

    /// The span, to be moved into another text.
    pub fn span_mut(&mut self) -> &mut Span {
        match self {
            ParseError::Lex { span, .. }
            | ParseError::Expected { span, .. }
            | ParseError::Unmatched { span, .. }
            | ParseError::TooDeep { span }
            | ParseError::DerivativeIndices { span, .. }
            | ParseError::Misplaced { span, .. } => span,
        }
    }

    /// The message without the location.
    pub fn message(&self) -> String {
        self.to_string()
    }

    /// Formats the error like a compiler: `file:line:col: error: message`, then the source
    /// line and a caret under the offending token (as many `^` as it has characters, at least
    /// one).
    ///
    /// # Example
    /// ```
    /// use cas::parse::parse;
    /// let src = "metric m\nlet x = (1 + 2\n";
    /// let errors = parse(src).unwrap_err();
    /// assert_eq!(
    ///     errors[0].render("m.metric", src),
    ///     "m.metric:2:15: error: expected `)` to close `(` opened at 2:9, found end of line\n\
    ///      let x = (1 + 2\n              ^"
    /// );
    /// ```
    pub fn render(&self, file_name: &str, src: &str) -> String {
        crate::source::render(self.span(), &self.to_string(), file_name, src)
    }
}

impl crate::source::Located for ParseError {
    fn span(&self) -> Span {
        ParseError::span(self)
    }
}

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

// ---------------------------------------------------------------------------------------------
// Lexer

/// A token; `Error` carries a lexical error message, reported when the parser reaches it.
#[derive(Clone, Debug, PartialEq)]
enum Tok<'s> {
    Ident(&'s str),
    Number(&'s str),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    LBracket,
    RBracket,
    Comma,
    Eq,
    Lt,
    Le,
    Gt,
    Ge,
    Newline,
    Eof,
    Error(String),
}

#[derive(Clone, Debug)]
struct Token<'s> {
    tok: Tok<'s>,
    span: Span,
}

struct Lexer<'s> {
    src: &'s str,
    pos: usize,
    line: usize,
    col: usize,
    toks: Vec<Token<'s>>,
}

impl<'s> Lexer<'s> {
    fn nth(&self, n: usize) -> Option<char> {
        self.src.get(self.pos..).and_then(|s| s.chars().nth(n))
    }

    fn bump(&mut self) {
        if let Some(c) = self.nth(0) {
            self.pos += c.len_utf8();
            if c == '\n' {
                self.line += 1;
                self.col = 1;
            } else {
                self.col += 1;
            }
        }
    }

    fn mark(&self) -> Span {
        Span {
            start: self.pos,
            end: self.pos,
            line: self.line,
            col: self.col,
        }
    }

    fn push(&mut self, tok: Tok<'s>, start: Span) {
        self.toks.push(Token {
            tok,
            span: Span {
                end: self.pos,
                ..start
            },
        });
    }

    fn text(&self, start: Span) -> &'s str {
        self.src.get(start.start..self.pos).unwrap_or("")
    }

    fn bump_while(&mut self, f: impl Fn(char) -> bool) {
        while self.nth(0).is_some_and(&f) {
            self.bump();
        }
    }

    fn number(&mut self, start: Span) {
        let digit = |c: Option<char>| c.is_some_and(|c| c.is_ascii_digit());
        self.bump_while(|c| c.is_ascii_digit());
        if self.nth(0) == Some('.') {
            if !digit(self.nth(1)) {
                self.bump();
                let msg = format!(
                    "expected a digit after the decimal point in `{}`",
                    self.text(start)
                );
                return self.push(Tok::Error(msg), start);
            }
            self.bump();
            self.bump_while(|c| c.is_ascii_digit());
        }
        if matches!(self.nth(0), Some('e' | 'E'))
            && (digit(self.nth(1))
                || (matches!(self.nth(1), Some('+' | '-')) && digit(self.nth(2))))
        {
            self.bump();
            self.bump();
            self.bump_while(|c| c.is_ascii_digit());
        }
        let number = self.text(start);
        if self.nth(0).is_some_and(is_ident_char) {
            let name_start = self.mark();
            self.bump_while(is_ident_char);
            let msg = format!(
                "a number must be separated from the name after it by a space or an operator: write `{number} {}`",
                self.text(name_start)
            );
            return self.push(Tok::Error(msg), start);
        }
        self.push(Tok::Number(number), start);
    }

    fn run(mut self) -> Vec<Token<'s>> {
        // Where the comment on the current line began: "end of line" errors point there.
        let mut comment: Option<Span> = None;
        while let Some(c) = self.nth(0) {
            let start = self.mark();
            let single = match c {
                '+' => Some(Tok::Plus),
                '-' => Some(Tok::Minus),
                '*' => Some(Tok::Star),
                '/' => Some(Tok::Slash),
                '^' => Some(Tok::Caret),
                '(' => Some(Tok::LParen),
                ')' => Some(Tok::RParen),
                '[' => Some(Tok::LBracket),
                ']' => Some(Tok::RBracket),
                ',' => Some(Tok::Comma),
                '=' => Some(Tok::Eq),
                _ => None,
            };
            if let Some(tok) = single {
                self.bump();
                self.push(tok, start);
                continue;
            }
            match c {
                ' ' | '\t' => self.bump(),
                '\r' if self.nth(1) != Some('\n') => self.bump(),
                '\r' | '\n' => {
                    let at = comment.take().unwrap_or(start);
                    self.bump_while(|c| c == '\r');
                    self.bump();
                    self.toks.push(Token {
                        tok: Tok::Newline,
                        span: Span {
                            end: at.start,
                            ..at
                        },
                    });
                }
                '#' => {
                    comment = Some(start);
                    self.bump_while(|c| c != '\n' && c != '\r');
                }
                '<' | '>' => {
                    self.bump();
                    let eq = self.nth(0) == Some('=');
                    if eq {
                        self.bump();
                    }
                    let tok = match (c, eq) {
                        ('<', false) => Tok::Lt,
                        ('<', true) => Tok::Le,
                        (_, false) => Tok::Gt,
                        (_, true) => Tok::Ge,
                    };
                    self.push(tok, start);
                }
                '0'..='9' => self.number(start),
                c if c.is_ascii_alphabetic() || c == '_' => {
                    self.bump_while(is_ident_char);
                    let text = self.text(start);
                    self.push(Tok::Ident(text), start);
                }
                '.' if self.nth(1).is_some_and(|c| c.is_ascii_digit()) => {
                    self.bump();
                    self.bump_while(|c| c.is_ascii_digit());
                    let msg = format!(
                        "a decimal number must start with a digit: write `0{}`",
                        self.text(start)
                    );
                    self.push(Tok::Error(msg), start);
                }
                c => {
                    self.bump();
                    let shown = if c.is_control() || c.is_whitespace() {
                        format!("U+{:04X}", u32::from(c))
                    } else {
                        format!("`{c}`")
                    };
                    let hint = if c.is_alphabetic() {
                        "; names use ASCII letters, digits and `_`"
                    } else {
                        "; expected a name, a number or an operator"
                    };
                    self.push(
                        Tok::Error(format!("unexpected character {shown}{hint}")),
                        start,
                    );
                }
            }
        }
        let start = comment.unwrap_or_else(|| self.mark());
        self.toks.push(Token {
            tok: Tok::Eof,
            span: Span {
                end: start.start,
                ..start
            },
        });
        self.toks
    }
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn lex(src: &str) -> Vec<Token<'_>> {
    Lexer {
        src,
        pos: 0,
        line: 1,
        col: 1,
        toks: Vec::new(),
    }
    .run()
}

// ---------------------------------------------------------------------------------------------
// Parser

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

/// Splits `l_ab` into `("l", "ab")` if there is a non-empty base and the rest is letters.
fn split_lower(text: &str) -> Option<(&str, &str)> {
    let (base, rest) = text.split_once('_')?;
    let letters = !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_alphabetic());
    (!base.is_empty() && letters).then_some((base, rest))
}

/// Index letters of `letters`, which starts at byte `offset` after `span.start` (identifiers are
/// ASCII, so bytes and columns agree).
fn indices_of(letters: &str, span: Span, offset: usize, upper: bool) -> Vec<Index> {
    letters
        .chars()
        .enumerate()
        .map(|(k, letter)| {
            let start = span.start + offset + k;
            Index {
                letter,
                upper,
                span: Span {
                    start,
                    end: start + 1,
                    line: span.line,
                    col: span.col + offset + k,
                },
            }
        })
        .collect()
}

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

fn ident(text: &str, span: Span) -> Ident {
    Ident {
        text: text.to_string(),
        span,
    }
}

/// A name part of an identifier token: `len` bytes from its start.
fn prefix_ident(text: &str, span: Span, len: usize) -> Ident {
    let text = text.get(..len).unwrap_or(text);
    ident(
        text,
        Span {
            end: span.start + text.len(),
            ..span
        },
    )
}

const STATEMENTS: &str = "metric, coordinates, parameters, function, let, capture, escape, \
                          chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`";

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

    // --- statements ---------------------------------------------------------------------------

    fn statement(&mut self, previous: Option<&Statement>) -> PResult<Statement> {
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

    /// Upper index groups `^ab_c^d` after a tensor name, appended to `indices`.
    fn upper_groups(&mut self, indices: &mut Vec<Index>) -> PResult<()> {
        while self.peek().tok == Tok::Caret {
            let Tok::Ident(text) = self.peek_at(1).tok else {
                return Ok(());
            };
            self.advance();
            let span = self.advance();
            let mut offset = 0;
            for (k, group) in text.split('_').enumerate() {
                if group.is_empty() || !group.bytes().all(|b| b.is_ascii_alphabetic()) {
                    return Err(misplaced(
                        span,
                        format!("expected index letters after `^`, found `{text}`; indices are single letters, like `^ab` or `^a_b`"),
                    ));
                }
                indices.extend(indices_of(group, span, offset, k == 0));
                offset += group.len() + 1;
            }
        }
        Ok(())
    }

    /// Upper index groups on the left of `=`, where `^` cannot be a power.
    fn lhs_upper_groups(&mut self, indices: &mut Vec<Index>) -> PResult<()> {
        if self.peek().tok == Tok::Caret && !matches!(self.peek_at(1).tok, Tok::Ident(_)) {
            self.advance();
            return Err(self.expected("index letters after `^`"));
        }
        self.upper_groups(indices)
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

    // --- expressions --------------------------------------------------------------------------
    //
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
    fn operand(&mut self, after: &str) -> PResult<Box<Expr>> {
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

    /// The tensor name and indices of an identifier already consumed (`l_a`, or `g` followed by
    /// `^ad`).
    fn tensor_indices(&mut self, text: &str, span: Span) -> PResult<(Ident, Vec<Index>)> {
        let (name, mut indices) = match split_lower(text) {
            Some((base, letters)) => (
                prefix_ident(text, span, base.len()),
                indices_of(letters, span, base.len() + 1, false),
            ),
            None => (ident(text, span), Vec::new()),
        };
        self.upper_groups(&mut indices)?;
        Ok((name, indices))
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

#[cfg(test)]
mod tests {
    use super::*;

    const KERR: &str = "\
metric kerr                      # name of the generated module / struct
coordinates t x y z
parameters M a
let R2 = x^2 + y^2 + z^2
let r = sqrt((R2 - a^2)/2 + sqrt(((R2 - a^2)/2)^2 + a^2 z^2))
    such that r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0     # differentiate r implicitly through this
let H = M r^3 / (r^4 + a^2 z^2)
let l_a = [1, (r x + a y)/(r^2 + a^2), (r y - a x)/(r^2 + a^2), z/r]
g_ab = eta_ab + 2 H l_a l_b
capture r < M + sqrt(M^2 - a^2)  # optional: when a ray counts as captured
";

    const KERR_BL: &str = "\
metric kerr_bl
coordinates t r theta phi
parameters M a
let Sigma = r^2 + a^2 cos(theta)^2
let Delta = r^2 - 2 M r + a^2
g[t,t] = -(1 - 2 M r / Sigma)
g[t,phi] = -2 M a r sin(theta)^2 / Sigma
g[r,r] = Sigma / Delta
g[theta,theta] = Sigma
g[phi,phi] = (r^2 + a^2 + 2 M a^2 r sin(theta)^2 / Sigma) sin(theta)^2
";

    fn ok(src: &str) -> Vec<Statement> {
        match parse(src) {
            Ok(file) => file.statements,
            Err(errors) => panic!(
                "{}",
                errors
                    .iter()
                    .map(|e| e.render("t.metric", src))
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
        }
    }

    /// The value of the single `let` (or index formula) in `src`, printed.
    fn show(src: &str) -> String {
        match &ok(src).last().expect("a statement").kind {
            StatementKind::Let { value, .. } | StatementKind::IndexFormula { value, .. } => {
                value.to_string()
            }
            other => panic!("not a definition: {other:?}"),
        }
    }

    fn errors(src: &str) -> Vec<ParseError> {
        match parse(src) {
            Ok(file) => panic!("expected an error, parsed {file:?}"),
            Err(errors) => errors,
        }
    }

    /// The first error as `line:col: message`.
    fn error(src: &str) -> String {
        let e = &errors(src)[0];
        format!("{}:{}: {e}", e.span().line, e.span().col)
    }

    fn letters(indices: &[Index]) -> String {
        indices
            .iter()
            .map(|i| format!("{}{}", if i.upper { '^' } else { '_' }, i.letter))
            .collect()
    }

    #[test]
    fn kerr_example() {
        let s = ok(KERR);
        assert_eq!(s.len(), 9);
        let StatementKind::Metric { name } = &s[0].kind else {
            panic!()
        };
        assert_eq!(
            (name.text.as_str(), name.span.line, name.span.col),
            ("kerr", 1, 8)
        );
        let StatementKind::Coordinates { names } = &s[1].kind else {
            panic!()
        };
        assert_eq!(
            names.iter().map(|n| n.text.as_str()).collect::<Vec<_>>(),
            ["t", "x", "y", "z"]
        );
        let StatementKind::Parameters { names } = &s[2].kind else {
            panic!()
        };
        assert_eq!(names.len(), 2);

        let StatementKind::Let {
            name,
            indices,
            value,
            such_that: Some((lhs, rhs)),
        } = &s[4].kind
        else {
            panic!("{:?}", s[4])
        };
        assert_eq!(name.text, "r");
        assert!(indices.is_empty());
        assert_eq!(
            value.to_string(),
            "sqrt((((R2 - (a ^ 2)) / 2) + sqrt(((((R2 - (a ^ 2)) / 2) ^ 2) + ((a ^ 2) * (z ^ 2))))))"
        );
        assert_eq!(
            lhs.to_string(),
            "((r ^ 4) - ((R2 - (a ^ 2)) * (r ^ 2)) - ((a ^ 2) * (z ^ 2)))"
        );
        assert_eq!(rhs.to_string(), "0");
        assert_eq!((lhs.span().line, lhs.span().col), (6, 15));
        assert_eq!(s[4].span.line, 5);
        assert!(
            s[4].span.end > rhs.span().start,
            "the statement span covers the continuation"
        );

        assert_eq!(
            show(&KERR[..KERR.find("let l_a").unwrap()]),
            "(M * (r ^ 3) / ((r ^ 4) + ((a ^ 2) * (z ^ 2))))"
        );

        let StatementKind::Let {
            name,
            indices,
            value: Expr::Vector { elements, .. },
            such_that: None,
        } = &s[6].kind
        else {
            panic!("{:?}", s[6])
        };
        assert_eq!((name.text.as_str(), letters(indices).as_str()), ("l", "_a"));
        assert_eq!(elements.len(), 4);
        assert_eq!(elements[3].to_string(), "(z / r)");

        let StatementKind::IndexFormula {
            tensor,
            indices,
            value,
        } = &s[7].kind
        else {
            panic!()
        };
        assert_eq!(
            (tensor.text.as_str(), letters(indices).as_str()),
            ("g", "_a_b")
        );
        assert_eq!((indices[1].span.line, indices[1].span.col), (9, 4));
        assert_eq!(value.to_string(), "(eta_ab + (2 * H * l_a * l_b))");
        let Expr::Sum { terms, .. } = value else {
            panic!()
        };
        let Expr::Tensor {
            name,
            indices,
            span,
        } = &terms[0].1
        else {
            panic!()
        };
        assert_eq!(
            (
                name.text.as_str(),
                letters(indices).as_str(),
                span.col,
                span.end - span.start
            ),
            ("eta", "_a_b", 8, 6)
        );
        let Expr::Product { factors, .. } = &terms[1].1 else {
            panic!()
        };
        assert!(matches!(&factors[3].1, Expr::Tensor { name, .. } if name.text == "l"));

        let StatementKind::Capture { lhs, op, rhs } = &s[8].kind else {
            panic!()
        };
        assert_eq!((lhs.to_string().as_str(), *op), ("r", CmpOp::Lt));
        assert_eq!(rhs.to_string(), "(M + sqrt(((M ^ 2) - (a ^ 2))))");
    }

    #[test]
    fn boyer_lindquist_example() {
        let s = ok(KERR_BL);
        assert_eq!(s.len(), 10);
        let StatementKind::Component {
            tensor,
            components,
            value,
        } = &s[6].kind
        else {
            panic!()
        };
        assert_eq!(tensor.text, "g");
        assert!(
            matches!(&components[..], [ComponentIndex::Coordinate(a), ComponentIndex::Coordinate(b)]
            if a.text == "t" && b.text == "phi" && b.span.col == 5)
        );
        assert_eq!(
            value.to_string(),
            "((-2) * M * a * r * (sin(theta) ^ 2) / Sigma)"
        );
        let StatementKind::Component { value, .. } = &s[5].kind else {
            panic!()
        };
        assert_eq!(value.to_string(), "(-(1 - (2 * M * r / Sigma)))");
        assert_eq!(
            show(&KERR_BL[..KERR_BL.find("let Delta").unwrap()]),
            "((r ^ 2) + ((a ^ 2) * (cos(theta) ^ 2)))"
        );
        let StatementKind::Component { value, .. } = &s[9].kind else {
            panic!()
        };
        assert_eq!(
            value.to_string(),
            "(((r ^ 2) + (a ^ 2) + (2 * M * (a ^ 2) * r * (sin(theta) ^ 2) / Sigma)) * (sin(theta) ^ 2))"
        );
    }

    #[test]
    fn index_groups_and_derivatives() {
        let christoffel = "let Gamma^a_bc = 1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)";
        let s = ok(christoffel);
        let StatementKind::Let {
            name,
            indices,
            value,
            ..
        } = &s[0].kind
        else {
            panic!()
        };
        assert_eq!(
            (name.text.as_str(), letters(indices).as_str()),
            ("Gamma", "^a_b_c")
        );
        assert_eq!(
            value.to_string(),
            "(1 / 2 * g^ad * ((d_b g_dc) + (d_c g_db) - (d_d g_bc)))"
        );
        let Expr::Product { factors, .. } = value else {
            panic!()
        };
        assert_eq!(
            factors.iter().map(|f| f.0).collect::<Vec<_>>(),
            [MulOp::Mul, MulOp::Div, MulOp::Mul, MulOp::Mul]
        );
        let Expr::Tensor { indices, .. } = &factors[2].1 else {
            panic!()
        };
        assert_eq!(letters(indices), "^a^d");
        assert_eq!(indices[1].span.col, christoffel.find("ad").unwrap() + 2);
        let Expr::Sum { terms, .. } = &factors[3].1 else {
            panic!()
        };
        let Expr::Deriv { index, arg, .. } = &terms[0].1 else {
            panic!()
        };
        assert_eq!((index.letter, index.upper), ('b', false));
        assert!(matches!(&**arg, Expr::Tensor { name, .. } if name.text == "g"));

        let src = "let T^a_bc = delta^a_b l_c\nlet S^a_bc = T^a_bc + T^a_cb\nR^a_bcd = T^a_bc^d - d_c (H l_a)\n";
        let s = ok(src);
        let StatementKind::Let { value, .. } = &s[0].kind else {
            panic!()
        };
        assert_eq!(value.to_string(), "(delta^a_b * l_c)");
        let StatementKind::Let { value, .. } = &s[1].kind else {
            panic!()
        };
        assert_eq!(value.to_string(), "(T^a_bc + T^a_cb)");
        let StatementKind::IndexFormula {
            tensor,
            indices,
            value,
        } = &s[2].kind
        else {
            panic!()
        };
        assert_eq!(
            (tensor.text.as_str(), letters(indices).as_str()),
            ("R", "^a_b_c_d")
        );
        assert_eq!(value.to_string(), "(T^a_bc^d - (d_c (H * l_a)))");
        // Chained derivatives, and `d_b X^2` differentiates the power.
        assert_eq!(
            show("let q_ab = d_a d_b f x^2"),
            "((d_a (d_b f)) * (x ^ 2))"
        );
        assert_eq!(show("let q_a = d_a x^2"), "(d_a (x ^ 2))");
        assert_eq!(show("let q_a = d_a(x)"), "(d_a x)");
        assert_eq!(show("let q_a = l_a^2"), "(l_a ^ 2)");
    }

    #[test]
    fn precedence() {
        assert_eq!(show("let v = r^(3/2)"), "(r ^ (3 / 2))");
        assert_eq!(show("let v = a^2 z^2"), "((a ^ 2) * (z ^ 2))");
        let s = ok("let v = a^2 z^2");
        let StatementKind::Let {
            value: Expr::Product { factors, .. },
            ..
        } = &s[0].kind
        else {
            panic!()
        };
        assert!(factors
            .iter()
            .all(|(op, f)| *op == MulOp::Mul && matches!(f, Expr::Pow { .. })));
        assert_eq!(show("let v = -x^2"), "(-(x ^ 2))");
        assert_eq!(show("let v = x^-1"), "(x ^ (-1))");
        assert_eq!(show("let v = x^y^z"), "(x ^ (y ^ z))");
        assert_eq!(show("let v = a / b c"), "(a / b * c)");
        assert_eq!(show("let v = 2 * -x y"), "(2 * (-x) * y)");
        assert_eq!(show("let v = a -b"), "(a - b)");
        assert_eq!(show("let v = a - -b"), "(a - (-b))");
        assert_eq!(show("let v = M (r + 1)"), "(M * (r + 1))");
        assert_eq!(show("let v = f(r, x) g(y)"), "(f(r, x) * g(y))");
        assert_eq!(show("let v = sqrt (x)"), "(sqrt * x)");
        assert_eq!(show("let v = 1e-3 + 0.5 + 2E+4"), "(1e-3 + 0.5 + 2E+4)");
        assert_eq!(show("let v = (a)(b)2"), "(a * b * 2)");
    }

    #[test]
    fn names_with_underscores() {
        // `r` is no tensor, so `r_s` is a scalar, on both sides.
        let s = ok("let r_s = 2 M\nlet v = r_s x_a\nlet u_a = [1, 0]\nlet w = u_b\n");
        let StatementKind::Let { name, indices, .. } = &s[0].kind else {
            panic!()
        };
        assert_eq!((name.text.as_str(), indices.len()), ("r_s", 0));
        assert_eq!(show("let v = r_s x_a"), "(r_s * x_a)");
        let StatementKind::Let { name, indices, .. } = &s[2].kind else {
            panic!()
        };
        assert_eq!((name.text.as_str(), letters(indices).as_str()), ("u", "_a"));
        let StatementKind::Let { value, .. } = &s[3].kind else {
            panic!()
        };
        assert!(matches!(value, Expr::Tensor { name, .. } if name.text == "u"));
        // Not letters after `_`, or nothing before it: plain names.
        assert_eq!(show("let v = g_1 _ab"), "(g_1 * _ab)");
        // `^` after a non-tensor is a power, even with a name.
        assert_eq!(show("let v = x^a_b"), "(x ^ a_b)");
        // Top-level index formulas always split.
        let s = ok("h_ab = 0\nlet k = h_ab");
        let StatementKind::Let { value, .. } = &s[1].kind else {
            panic!()
        };
        assert!(matches!(value, Expr::Tensor { .. }));
    }

    #[test]
    fn statements_and_layout() {
        let src = "metric m\r\n\tcoordinates\tt r  # c\r\nparameters\r\nfunction f(r, t)\r\nfunction c()\r\n\
                   escape r >= 100\r\ncapture r <= 2 M\r\nlet x = 1 such that x = 1\r\n\r\n# only a comment\r\n\
                   chart  spherical # why\r\nescape r < -100\r\n";
        let s = ok(src);
        assert_eq!(s.len(), 10);
        assert!(
            matches!(&s[8].kind, StatementKind::Chart { name } if name.text == "spherical" && name.span.col == 8)
        );
        assert!(matches!(
            &s[9].kind,
            StatementKind::Escape { op: CmpOp::Lt, .. }
        ));
        assert!(
            matches!(&s[1].kind, StatementKind::Coordinates { names } if names.len() == 2 && names[0].span.col == 14)
        );
        assert!(matches!(&s[2].kind, StatementKind::Parameters { names } if names.is_empty()));
        assert!(
            matches!(&s[3].kind, StatementKind::Function { name, args } if name.text == "f" && args.len() == 2)
        );
        assert!(matches!(&s[4].kind, StatementKind::Function { args, .. } if args.is_empty()));
        assert!(matches!(
            &s[5].kind,
            StatementKind::Escape { op: CmpOp::Ge, .. }
        ));
        assert!(matches!(
            &s[6].kind,
            StatementKind::Capture { op: CmpOp::Le, .. }
        ));
        assert!(matches!(
            &s[7].kind,
            StatementKind::Let {
                such_that: Some(_),
                ..
            }
        ));
        assert_eq!((s[7].span.line, s[7].span.col), (8, 1));
        assert_eq!(
            &src[s[7].span.start..s[7].span.end],
            "let x = 1 such that x = 1"
        );
        // A continuation line may follow blank and comment lines.
        let s = ok("let x = 1\n\n# why\n  such that x = 1\nlet y = 2");
        assert!(matches!(
            &s[0].kind,
            StatementKind::Let {
                such_that: Some(_),
                ..
            }
        ));
        assert_eq!(s.len(), 2);
        // Integer components.
        let s = ok("g[0, 1] = 1");
        assert!(
            matches!(&s[0].kind, StatementKind::Component { components, .. }
            if matches!(&components[1], ComponentIndex::Integer(n) if n.text == "1"))
        );
        assert!(parse("").is_ok_and(|f| f.statements.is_empty()));
    }

    #[test]
    fn located_errors() {
        let cases: &[(&str, &str)] = &[
            ("metric m\nlet x = (1 + 2\n", "2:15: expected `)` to close `(` opened at 2:9, found end of line"),
            ("let x = (1 + 2  # why\n", "1:17: expected `)` to close `(` opened at 1:9, found end of line"),
            ("let H = 2M r", "1:9: a number must be separated from the name after it by a space or an operator: write `2 M`"),
            ("metric m\ncoordinate t x\n", "2:1: unknown statement `coordinate`; expected one of metric, coordinates, parameters, function, let, capture, escape, chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`"),
            ("coordinates t, x", "1:14: expected a coordinate name (names are separated by spaces), found `,`"),
            ("coordinates # none", "1:13: expected at least one coordinate name after `coordinates`, found end of file"),
            ("let = 3", "1:5: expected a name after `let`, found `=`"),
            ("let x 3", "1:7: expected `=` after `let x`, found `3`"),
            ("capture r M", "1:12: expected a comparison `<`, `<=`, `>` or `>=`, found end of file"),
            ("chart", "1:6: expected the chart after `chart`: `cartesian` or `spherical`, found end of file"),
            ("chart spherical r", "1:17: expected end of line after the chart, found `r`"),
            ("chart (x)", "1:7: expected the chart after `chart`: `cartesian` or `spherical`, found `(`"),
            ("g[t,1.5] = 1", "1:5: expected a coordinate name or an integer, found `1.5`"),
            ("g[t,t = 1", "1:7: expected `,` or `]` to close `[` opened at 1:2, found `=`"),
            ("let x = 1 +\n", "1:12: expected an expression after `+`, found end of line"),
            ("let x = a @ b", "1:11: unexpected character `@`; expected a name, a number or an operator"),
            ("let x = θ", "1:9: unexpected character `θ`; names use ASCII letters, digits and `_`"),
            ("let x = a\0", "1:10: unexpected character U+0000; expected a name, a number or an operator"),
            ("let x = .5", "1:9: a decimal number must start with a digit: write `0.5`"),
            ("let x = 1.", "1:9: expected a digit after the decimal point in `1.`"),
            ("let y = sqrt(x y", "1:17: expected `,` or `)` to close `(` opened at 1:13, found end of file"),
            ("let x = 1 )", "1:11: found `)` without a matching `(`; expected end of line"),
            ("x = 1", "1:1: `x = ...` defines nothing: write `let x = ...` for a definition, or give indices (`x_ab = ...`) or components (`x[t,t] = ...`)"),
            ("let v_a = d_ab x", "1:11: the derivative `d_ab` must have exactly one index, found 2"),
            ("let v_a = d_a + 1", "1:15: expected the expression that `d_a` differentiates, found `+`"),
            ("let x = g^a1", "1:11: expected index letters after `^`, found `a1`; indices are single letters, like `^ab` or `^a_b`"),
            ("let x = r^", "1:11: expected an exponent after `^`, found end of file"),
            ("let x = l[1]", "1:9: found `l[` in an expression; components like `l[t,t]` can only be assigned, and a vector after a name needs a space: `l [...]`"),
            ("let x = 1\nsuch that x = 1", "2:1: `such that` must continue a `let` statement: put it on the `let` line or on an indented line right after it"),
            ("let x = 1 such that x = 1\n  such that x = 2", "2:3: this `let` already has a `such that` condition"),
            ("capture r < 2 such that r = 1", "1:15: found `such that` outside a `let` statement; only `let` takes a `such that` condition"),
            ("function f x", "1:12: expected `(` after the function name `f`, found `x`"),
            ("metric a b", "1:10: expected end of line after the metric name, found `b`"),
            ("= 1", "1:1: expected a statement (metric, coordinates, parameters, function, let, capture, escape, chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`), found `=`"),
            ("let x = []", "1:10: expected an expression after `[`, found `]`"),
            ("let x = 1\r\nlet y = (\r\n", "2:10: expected an expression after `(`, found end of line"),
            ("let x = \t🦀 + 1", "1:10: unexpected character `🦀`; expected a name, a number or an operator"),
        ];
        for (src, expected) in cases {
            assert_eq!(&error(src), expected, "source: {src:?}");
        }
        let src = "metric kerr\nparameters M a\nlet H = M r^3 / (r^4 + a^2 z^2\n";
        assert_eq!(
            errors(src)[0].render("kerr.metric", src),
            "kerr.metric:3:31: error: expected `)` to close `(` opened at 3:17, found end of line\n\
             let H = M r^3 / (r^4 + a^2 z^2\n                              ^"
        );
        let src = "let x = 12M";
        assert_eq!(
            errors(src)[0].render("a.metric", src),
            "a.metric:1:9: error: a number must be separated from the name after it by a space or an operator: write `12 M`\n\
             let x = 12M\n        ^^^"
        );
        let src = "let x =\ta 🦀 b";
        assert_eq!(
            errors(src)[0].render("a.metric", src).lines().last(),
            Some("       \t  ^")
        );
    }

    #[test]
    fn several_errors_are_collected() {
        let src = "metric m\nlet x = (1\n    such that x = (\nlet y = 2\nfoo bar\nlet z = 3 3 )\n";
        let found: Vec<_> = errors(src)
            .iter()
            .map(|e| (e.span().line, e.span().col))
            .collect();
        assert_eq!(found, [(2, 11), (5, 1), (6, 13)]);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        for src in [
            format!("let x = {}1{}", "(".repeat(100_000), ")".repeat(100_000)),
            format!("let x = {}1", "-".repeat(100_000)),
            format!("let x = 2{}", "^2".repeat(100_000)),
            format!("let x = {}1", "d_a ".repeat(100_000)),
            format!("let x = {}1", "sqrt(".repeat(100_000)),
            format!("let x = {}1", "[".repeat(100_000)),
            format!("let x = 2{}", "^-x".repeat(100_000)),
            format!("let x = {}1", "f(x, ".repeat(100_000)),
            format!("let x = {}1", "a + (".repeat(100_000)),
            format!("let x = {}1", "sqrt(1 + [2, -(3 * d_a x^(".repeat(20_000)),
        ] {
            let e = error(&src);
            assert!(e.contains("expression nested too deeply"), "{e}");
        }
        // Just under the limit is fine; long flat chains are fine.
        let depth = MAX_DEPTH - 2;
        ok(&format!(
            "let x = {}1{}",
            "(".repeat(depth),
            ")".repeat(depth)
        ));
        ok(&format!("let x = 1{}", " + x y".repeat(100_000)));
        ok(&format!("let x = {}1", "a * -".repeat(100_000)));
    }

    mod fuzz {
        use super::KERR;
        use crate::parse::parse;
        use proptest::prelude::*;
        use proptest::sample::Index as Pos;

        const PIECES: &[&str] = &[
            "x",
            "M",
            "r",
            "a",
            "z",
            "l_a",
            "g_ab",
            "eta_ab",
            "delta^a_b",
            "d_b",
            "T",
            "^a_bc",
            "g",
            "d",
            "_",
            "2",
            "0.5",
            "1e-3",
            "12",
            "+",
            "-",
            "*",
            "/",
            "^",
            "(",
            ")",
            "[",
            "]",
            ",",
            "=",
            "#",
            "<",
            ">",
            "<=",
            ">=",
            " ",
            " ",
            " ",
            "\n",
            "\n",
            "\t",
            "\r\n",
            "such that",
            "    such that ",
            "let ",
            "metric ",
            "coordinates ",
            "parameters ",
            "function ",
            "capture ",
            "escape ",
            "chart ",
            "spherical",
            "sqrt(",
            "sin(",
            "g[",
            "2M",
            "é",
            "🦀",
            "\0",
            ".",
            "\r",
        ];

        fn piece() -> impl Strategy<Value = String> {
            prop_oneof![
                9 => prop::sample::select(PIECES).prop_map(str::to_string),
                1 => any::<char>().prop_map(|c| c.to_string()),
            ]
        }

        #[derive(Clone, Debug)]
        enum Edit {
            Delete(Pos, usize),
            Insert(Pos, String),
            Duplicate(Pos, usize),
            Swap(Pos, Pos),
        }

        fn edit() -> impl Strategy<Value = Edit> {
            prop_oneof![
                (any::<Pos>(), 1..6usize).prop_map(|(p, n)| Edit::Delete(p, n)),
                (any::<Pos>(), piece()).prop_map(|(p, s)| Edit::Insert(p, s)),
                (any::<Pos>(), 1..12usize).prop_map(|(p, n)| Edit::Duplicate(p, n)),
                (any::<Pos>(), any::<Pos>()).prop_map(|(p, q)| Edit::Swap(p, q)),
            ]
        }

        fn mutate(src: &str, edits: &[Edit]) -> String {
            let mut chars: Vec<char> = src.chars().collect();
            for e in edits {
                let len = chars.len().max(1);
                match e {
                    Edit::Delete(p, n) => {
                        let at = p.index(len).min(chars.len());
                        let end = (at + n).min(chars.len());
                        chars.drain(at..end);
                    }
                    Edit::Insert(p, s) => {
                        let at = p.index(len + 1).min(chars.len());
                        chars.splice(at..at, s.chars());
                    }
                    Edit::Duplicate(p, n) => {
                        let at = p.index(len).min(chars.len());
                        let end = (at + n).min(chars.len());
                        let copy: Vec<char> = chars[at..end].to_vec();
                        chars.splice(at..at, copy);
                    }
                    Edit::Swap(p, q) => {
                        if !chars.is_empty() {
                            let n = chars.len();
                            chars.swap(p.index(n), q.index(n));
                        }
                    }
                }
            }
            chars.into_iter().collect()
        }

        /// Parsing returns; every error lies in the source, has the right line and column, and
        /// renders.
        fn check(src: &str) -> Result<(), TestCaseError> {
            let spans: Vec<_> = match parse(src) {
                Ok(file) => file.statements.iter().map(|s| s.span).collect(),
                Err(errors) => {
                    prop_assert!(!errors.is_empty());
                    for e in &errors {
                        let r = e.render("f.metric", src);
                        prop_assert!(
                            r.starts_with("f.metric:")
                                && r.contains(&e.message())
                                && r.ends_with('^'),
                            "{}",
                            r
                        );
                        prop_assert!(!e.message().is_empty());
                    }
                    errors.iter().map(|e| e.span()).collect()
                }
            };
            for s in spans {
                prop_assert!(s.start <= s.end && s.end <= src.len(), "{:?}", s);
                prop_assert!(
                    src.is_char_boundary(s.start) && src.is_char_boundary(s.end),
                    "{:?}",
                    s
                );
                let before = &src[..s.start];
                let line = before.matches('\n').count() + 1;
                let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                prop_assert_eq!((s.line, s.col), (line, col));
            }
            Ok(())
        }

        proptest! {
            #![proptest_config(ProptestConfig { cases: 2500, failure_persistence: None, ..ProptestConfig::default() })]

            #[test]
            fn random_text_never_panics(pieces in prop::collection::vec(piece(), 0..80)) {
                check(&pieces.concat())?;
            }

            #[test]
            fn mutated_kerr_never_panics(edits in prop::collection::vec(edit(), 1..8)) {
                check(&mutate(KERR, &edits))?;
            }
        }
    }
}
