//! Abstract index notation: tensor expressions over declared heads, their canonical form, and
//! their expansion into explicit components in a chart.
//!
//! - [`context`]: index kinds (alphabets with a dimension and a role) and tensor heads (typed
//!   slots, declared symmetry, optional definition).
//! - [`expr`]: the checked expression tree ([`TensorExpr`]), read from text or from the metric
//!   parser's syntax tree, with located errors for inconsistent indices.
//! - [`canon`]: the canonical form under the heads' symmetries and renaming of indices.
//! - [`explicit`]: expansion into [`Components`], arrays of nodes of the caller's arena.
//! - [`error`]: what can be wrong with an expression, a formula or a declaration.
//! - [`perm`]: signed slot permutations and the groups they generate.
//!
//! # Example
//! ```
//! use cas::tensor::{Context, HeadSymmetry, TensorExpr};
//! let mut ctx = Context::spacetime(4);
//! ctx.declare("S_ab", HeadSymmetry::symmetric(2, &[0, 1])).unwrap();
//! ctx.declare("A^ab", HeadSymmetry::antisymmetric(2, &[0, 1])).unwrap();
//! let e = TensorExpr::parse("S_ab A^ab", &ctx).unwrap();
//! assert!(e.canonical(&ctx).unwrap().is_zero());
//! ```

pub mod canon;
mod components;
pub mod context;
mod display;
pub mod error;
mod expansion;
pub mod explicit;
pub mod expr;
mod indices;
pub mod perm;
mod search;
mod text;

pub use canon::{Canon, Label};
pub use context::{
    Context, HeadId, HeadKind, HeadSymmetry, IndexKind, KindId, Position, Role, Slot, TensorHead,
};
pub use error::TensorError;
pub use explicit::{expand, expand_at, Bindings, Components};
pub use expr::{Formula, Idx, TensorExpr, Tree};
pub use perm::{Group, SignedPerm};
