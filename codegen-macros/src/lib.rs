//! `#[metric(...)]`: the kernels `metricgen` writes, generated at compile time in any crate.
//!
//! ```
//! use codegen_macros::metric;
//! use kernels::Spacetime;
//!
//! // From a metric file, relative to the crate's `Cargo.toml`:
//! #[metric(file = "../kernels/metrics/reissner_nordstrom.metric")]
//! pub struct ReissnerNordstrom;
//!
//! // Or inline, with the statements of a metric file:
//! #[metric(
//!     coordinates = "t r theta phi",
//!     parameters = "M",
//!     g = "g[t,t] = -(1 - 2 M / r)
//!          g[r,r] = 1 / (1 - 2 M / r)
//!          g[theta,theta] = r^2
//!          g[phi,phi] = r^2 sin(theta)^2",
//!     capture = "r < 2 M",
//! )]
//! pub struct Schwarzschild;
//!
//! let bh = Schwarzschild { params: schwarzschild::SchwarzschildParams { M: 1.0 } };
//! let gamma = schwarzschild::christoffel(&[0.0, 10.0, 1.0, 0.0], &bh.params);
//! assert_eq!(gamma, bh.christoffel(&[0.0, 10.0, 1.0, 0.0]));
//! assert_eq!(gamma[1][2][2], -8.0); // Γ^r_θθ = -(r - 2M)
//! let rn = ReissnerNordstrom { params: reissner_nordstrom::ReissnerNordstromParams { M: 1.0, Q: 0.6 } };
//! assert!(rn.is_captured(&[0.0, 1.7, 1.0, 0.0]) && !rn.is_captured(&[0.0, 1.9, 1.0, 0.0]));
//! ```
//!
//! # What it expands to
//! For a metric named `NAME` (the file's `metric NAME`, the `name` key, or the struct's name
//! in snake case), the attribute writes
//!
//! ```text
//! VIS mod NAME { /* exactly what `metricgen` writes for the metric */ }
//! VIS use NAME::Name as Struct;      // `as Struct` only when the names differ
//! const _: &[u8] = include_bytes!("/abs/path/NAME.metric"); // file form: rebuild on change
//! ```
//!
//! The module's items are the token stream of `cas::emit::emit_module`, the function that
//! `metricgen` formats and prints: `NameParams`, `COORDINATES`, `PARAMETERS`, `metric`,
//! `inverse_metric`, `christoffel`, …, `escaped` (with `escape` conditions), `CHART`,
//! `RIEMANN_INDICES`, and `pub struct Name { pub params:
//! NameParams }` implementing `::kernels::Spacetime`. The unit struct is a placeholder: it is
//! replaced by that generated struct (re-exported under the struct's name and visibility),
//! so it gains a `params` field and the derives `Clone, Copy, Debug, Default, PartialEq`.
//! The crate using the attribute must depend on `kernels`.
//!
//! # Keys
//! - `file = "PATH"`: a metric file, relative to `CARGO_MANIFEST_DIR`. No other key with it.
//! - Inline: `coordinates` (required), `g` (required; component statements `g[t,t] = ...` or
//!   an index formula `g_ab = ...`), `name`, `chart` (`cartesian` or `spherical`; by default
//!   read off the coordinate names), `parameters`, `functions` (`f(r); h(r, theta)`), `let`
//!   (`R2 = x^2 + y^2; H = M / R2`, or repeated), `capture` (`r < 2 M`), `escape` (`r > 400`;
//!   several conditions, one per sky, separated by `;` or repeated).
//!   Statements in one string are separated by newlines or `;`; an indented `such that ...`
//!   line continues the `let` before it. The keys are assembled into metric-file text in the
//!   order `metric`, `coordinates`, `chart`, `parameters`, `function`, `let`, `g`, `capture`,
//!   `escape`.
//!
//! # Errors
//! Every mistake is reported in one build: unknown or repeated keys, values that are not
//! string literals, and every error `cas` finds in the metric. Errors point at the attribute
//! argument they come from and give `file:line:column` (file form) or `in `KEY` at
//! line:column` (inline form), with the line and a caret. On error the struct is left as
//! written, so the only errors shown are these.

mod args;
mod expand;

use proc_macro::TokenStream;

/// Generates a metric's kernels and replaces the unit struct by the generated one, which
/// implements `kernels::Spacetime`. See the [crate docs](crate) for the keys.
#[proc_macro_attribute]
pub fn metric(attr: TokenStream, item: TokenStream) -> TokenStream {
    expand::metric(attr.into(), item.into()).into()
}
