//! Exact computer algebra for spacetime metrics: from a metric file to optimised kernels.
//!
//! The crate is a stack of layers; each uses only the layers above it in this list (a test,
//! `cas/tests/layers.rs`, keeps it so):
//!
//! 1. [`source`]: spans into source text and how located errors are printed (every layer's
//!    error enum carries a span and implements [`source::Located`]);
//! 2. [`expr`]: the hash-consed expression arena, exact rationals, derivatives, evaluation,
//!    polynomial arithmetic;
//! 3. [`model`]: the metric model ([`Metric`], its chart and conditions);
//! 4. [`parse`]: metric-file text to a syntax tree;
//! 5. [`tensor`] and [`symmetry`]: abstract index notation, expansion into components,
//!    symmetry detection and independent-component bases;
//! 6. [`lower`]: a syntax tree to a [`Metric`] (index formulas read by [`tensor`]);
//! 7. [`derive`]: the inverse metric, Christoffel symbols, curvature and every kernel's
//!    expressions, from one derivation;
//! 8. [`optimize`]: which form of each kernel's expressions is compiled (rational
//!    simplification, reduction modulo implicit definitions), common-subexpression
//!    elimination into straight-line programs, constant placement, FMA selection; the
//!    pipeline entry [`kernels`] (derive, then choose roots) and [`optimize::evaluate`];
//! 9. [`emit`]: programs to Rust tokens;
//!
//! and the `metricgen` binary on top.
#![warn(missing_docs)]

pub mod source;

pub mod expr;

pub mod model;

pub mod parse;

pub mod symmetry;
pub mod tensor;

pub mod lower;

pub mod derive;

pub mod optimize;

pub mod emit;

pub use expr::{Arena, Func, Node, NodeId, SymId, SymKind, Q};
pub use lower::{load, load_file, Lowered};
pub use model::Metric;
pub use optimize::kernels;
