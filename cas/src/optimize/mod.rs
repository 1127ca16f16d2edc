//! The optimiser: from a kernel's expressions to a short straight-line program.
//!
//! [`cse`] numbers values and extracts a program with shared subexpressions (sums and
//! products shared under associativity and commutativity, not only exact repeats);
//! [`scales`] moves numeric factors to where they cost nothing; [`program`] is the program
//! itself, which `metricgen eval` runs and the emitter prints.

pub mod cse;
pub mod program;
pub mod scales;
