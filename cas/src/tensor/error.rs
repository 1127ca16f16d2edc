//! What can be wrong with a tensor expression, a formula or a declaration, each error with the
//! text it is about.

use crate::parse::ParseError;
use crate::source::{Located, Span};

/// An error of the index engine.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TensorError {
    /// The text of a formula or expression is not valid syntax.
    #[error(transparent)]
    Syntax(#[from] ParseError),
    /// A declaration through the [`Context`](super::Context) API that does not fit (a pattern
    /// with unknown letters, a symmetry that maps slots of different kinds); it points at no
    /// source text.
    #[error("{message}")]
    Declaration {
        /// What is wrong.
        message: String,
    },
    /// A name or index letter that no declaration knows.
    #[error("{message}")]
    Unknown {
        /// The name or letter.
        span: Span,
        /// What it is and what is known.
        message: String,
    },
    /// Indices that do not fit together: the terms of a sum with different free indices, an
    /// index repeated more than twice, a contraction of two lower or of two upper indices, an
    /// index of the wrong kind for its slot.
    #[error("{message}")]
    Indices {
        /// The expression or index at fault.
        span: Span,
        /// Which indices and why.
        message: String,
    },
    /// A construct the engine does not take (a tensor in a denominator or an exponent, a
    /// function of a tensor, a vector literal).
    #[error("{message}")]
    Unsupported {
        /// The construct.
        span: Span,
        /// What it is and what would be valid instead.
        message: String,
    },
    /// An expression past the engine's size limits (terms of an expansion).
    #[error("{message}")]
    Limit {
        /// The expression.
        span: Span,
        /// Which limit.
        message: String,
    },
    /// Explicit components that cannot be computed: a tensor without components in the chart,
    /// an index out of range, a context without a metric or an index kind.
    #[error("{message}")]
    Components {
        /// The expression whose components were asked for.
        span: Span,
        /// What is missing.
        message: String,
    },
}

impl TensorError {
    /// The text the error is about (the default span for declarations).
    pub fn span(&self) -> Span {
        match self {
            TensorError::Syntax(e) => e.span(),
            TensorError::Declaration { .. } => Span::default(),
            TensorError::Unknown { span, .. }
            | TensorError::Indices { span, .. }
            | TensorError::Unsupported { span, .. }
            | TensorError::Limit { span, .. }
            | TensorError::Components { span, .. } => *span,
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

impl Located for TensorError {
    fn span(&self) -> Span {
        TensorError::span(self)
    }
}

pub(crate) fn unsupported(span: Span, message: impl Into<String>) -> TensorError {
    TensorError::Unsupported {
        span,
        message: message.into(),
    }
}

pub(crate) fn index_error(span: Span, message: impl Into<String>) -> TensorError {
    TensorError::Indices {
        span,
        message: message.into(),
    }
}

pub(crate) fn unknown(span: Span, message: impl Into<String>) -> TensorError {
    TensorError::Unknown {
        span,
        message: message.into(),
    }
}

pub(crate) fn components(span: Span, message: impl Into<String>) -> TensorError {
    TensorError::Components {
        span,
        message: message.into(),
    }
}

pub(crate) fn limit(span: Span, message: impl Into<String>) -> TensorError {
    TensorError::Limit {
        span,
        message: message.into(),
    }
}

pub(crate) fn declaration(message: impl Into<String>) -> TensorError {
    TensorError::Declaration {
        message: message.into(),
    }
}
