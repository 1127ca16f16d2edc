//! The expression layer: a hash-consed arena of canonical expressions over exact rationals,
//! with differentiation, numeric and exact evaluation, and polynomial arithmetic.
//!
//! Everything above this layer builds and reads expressions only through [`Arena`].

mod arena;
pub mod diff;
pub mod eval;
pub mod matrix;
pub mod poly;
pub mod print;
pub mod rational;

pub use arena::*;
pub use rational::Q;
