//! Why a quantity could not be derived from a metric.

use crate::source::{Located, Span};
use crate::tensor::TensorError;

/// An error of the derivation.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DeriveError {
    /// A curvature formula that the index engine could not evaluate on this metric.
    #[error("cannot derive the curvature of this metric: {source}")]
    Formula {
        /// The metric's components in the file (once [`DeriveError::at`] placed it).
        span: Span,
        /// What the index engine reported.
        source: TensorError,
    },
    /// A quantity that the derivation does not define.
    #[error("`{name}` is not derived")]
    NotDerived {
        /// The name asked for.
        name: String,
    },
}

impl From<TensorError> for DeriveError {
    fn from(source: TensorError) -> Self {
        DeriveError::Formula {
            span: Span::default(),
            source,
        }
    }
}

impl DeriveError {
    /// The same error, pointing at `span` (the metric's components in the file).
    pub fn at(self, span: Span) -> DeriveError {
        match self {
            DeriveError::Formula { source, .. } => DeriveError::Formula { span, source },
            other => other,
        }
    }

    /// The text the error is about.
    pub fn span(&self) -> Span {
        match self {
            DeriveError::Formula { span, .. } => *span,
            DeriveError::NotDerived { .. } => Span::default(),
        }
    }

    /// `file:line:col: error: message`, the source line and a caret.
    pub fn render(&self, file_name: &str, src: &str) -> String {
        crate::source::render(self.span(), &self.to_string(), file_name, src)
    }
}

impl Located for DeriveError {
    fn span(&self) -> Span {
        DeriveError::span(self)
    }
}
