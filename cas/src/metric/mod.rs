//! Metric files: the parser (text to syntax tree) and the lowering into expressions.

/// The syntax tree of a metric file.
pub mod ast;
/// Text to syntax tree, with located errors.
pub mod parse;
