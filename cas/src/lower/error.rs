//! What can be wrong with a metric file once it parses, each error with the text it is about,
//! and the error of reading a metric file from disk.

use crate::parse::ParseError;
use crate::source::{Located, Span};
use crate::tensor::TensorError;
use std::path::PathBuf;

/// An error found while lowering a parsed metric file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LowerError {
    /// The file does not parse.
    #[error(transparent)]
    Syntax(#[from] ParseError),
    /// An expression whose indices, names or constructs the index engine rejects.
    #[error(transparent)]
    Tensor(#[from] TensorError),
    /// A name declared twice, or a statement that may appear once given twice.
    #[error("{message}")]
    Duplicate {
        /// The second declaration or statement.
        span: Span,
        /// What is repeated.
        message: String,
    },
    /// A statement every metric file needs is missing (`metric`, `coordinates`, the metric).
    #[error("{message}")]
    Missing {
        /// The start of the file.
        span: Span,
        /// Which statement.
        message: String,
    },
    /// A division by an expression that is exactly zero, or a negative power of one.
    #[error("division by zero: this expression is exactly zero")]
    ZeroDivision {
        /// The divisor (or the base of the negative power).
        span: Span,
    },
    /// A statement that does not describe a valid metric: a reserved or misplaced name, an
    /// asymmetric or degenerate metric, a component out of range, a size past the limits.
    #[error("{message}")]
    Invalid {
        /// The statement or expression at fault.
        span: Span,
        /// What is wrong and what would be valid.
        message: String,
    },
}

impl LowerError {
    /// The text the error is about.
    pub fn span(&self) -> Span {
        match self {
            LowerError::Syntax(e) => e.span(),
            LowerError::Tensor(e) => e.span(),
            LowerError::Duplicate { span, .. }
            | LowerError::Missing { span, .. }
            | LowerError::ZeroDivision { span, .. }
            | LowerError::Invalid { span, .. } => *span,
        }
    }

    /// The message without the location.
    pub fn message(&self) -> String {
        self.to_string()
    }

    /// `file:line:col: error: message`, the source line and a caret.
    pub fn render(&self, file_name: &str, src: &str) -> String {
        crate::source::render(self.span(), &self.to_string(), file_name, src)
    }
}

impl Located for LowerError {
    fn span(&self) -> Span {
        LowerError::span(self)
    }
}

/// Why a metric file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("error: cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file was read but is not a valid metric; the message renders every error
    /// (`file:line:col: error: ...`, the line and a caret).
    #[error("{}", crate::source::render_all(errors, file_name, src))]
    Invalid {
        /// The file's name, as errors show it.
        file_name: String,
        /// The file's text.
        src: String,
        /// Every error found, in source order.
        errors: Vec<LowerError>,
    },
}
