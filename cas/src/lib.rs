//! Exact computer algebra for spacetime metrics.
//!
//! Expressions live in a hash-consed [`expr::Arena`] in canonical form; [`diff`] differentiates
//! them, [`eval`] evaluates them, [`metric`] reads `.metric` files and [`curvature`] derives
//! the inverse metric, Christoffel symbols, Riemann and Ricci tensors and invariants.
#![warn(missing_docs)]

pub mod cse;
pub mod curvature;
pub mod derive;
pub mod diff;
pub mod emit;
pub mod eval;
pub mod expr;
pub mod kernel;
pub mod metric;
pub mod poly;
pub mod program;
pub mod rational;
pub mod scales;
pub mod symmetry;
pub mod tensor;

pub use expr::{Arena, Func, Node, NodeId, SymId, SymKind};
pub use rational::Q;
