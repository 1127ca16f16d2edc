//! The syntax errors [`parse`](super::parse) reports, each with the span of the text it is
//! about, and their rendering as compiler-style messages.

use super::ast::Span;
use super::MAX_DEPTH;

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
