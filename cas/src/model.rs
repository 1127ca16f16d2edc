//! The metric model: what a metric file says, as expressions in an arena.
//!
//! A [`Metric`] is the interface between reading a metric (the `lower` layer) and everything
//! derived from it (the `derive` layer): its coordinates and parameters as arena symbols, the
//! components `g_ab`, the Kerr-Schild structure when the file wrote the metric so, the
//! capture and escape conditions, and the [`Chart`] (the same type the generated kernels
//! use).

use crate::expr::{NodeId, SymId};
use crate::source::Span;
use indexmap::IndexMap;

/// A metric in a chart: the components `g_ab` as expressions over the arena's coordinates.
#[derive(Clone, Debug)]
pub struct Metric {
    /// Name (module name of the generated code).
    pub name: String,
    /// Coordinate symbols, in chart order.
    pub coords: Vec<SymId>,
    /// Parameter symbols, in declaration order.
    pub params: Vec<SymId>,
    /// `g[a][b] = g_ab`, symmetric.
    pub g: Vec<Vec<NodeId>>,
    /// The Kerr-Schild structure `g_ab = flat_ab + c l_a l_b`, when the metric was written so.
    pub kerr_schild: Option<KerrSchild>,
    /// The Kerr-Schild terms `g_ab = flat_ab + Σ_i c_i l_ia l_ib` when the metric was written
    /// as a sum of two or more of them (empty otherwise; one term is `kerr_schild`).
    pub kerr_schild_sum: Vec<KerrSchild>,
    /// When a ray counts as captured: `lhs < rhs` (or the other comparisons).
    pub capture: Option<Condition>,
    /// When a ray counts as escaped, one condition per `escape` statement in source order
    /// (the renderer's sky `i` for the `i`-th).
    pub escape: Vec<Condition>,
    /// How the coordinates map to the renderer's Cartesian scene.
    pub chart: Chart,
    /// Where each name the file declared (coordinate, parameter, definition, function,
    /// tensor) was declared, so later layers can point at it.
    pub declared: IndexMap<String, Span>,
    /// Where the metric's components were given (the `g` statement or statements).
    pub g_span: Span,
}

pub use metric_chart::Chart;

/// A rank-one update of a constant metric: `g_ab = flat_ab + scale · l_a l_b`.
#[derive(Clone, Debug)]
pub struct KerrSchild {
    /// The constant background metric (η for Kerr-Schild).
    pub flat: Vec<Vec<NodeId>>,
    /// The scalar factor (`2H`).
    pub scale: NodeId,
    /// The covector `l_a`.
    pub l: Vec<NodeId>,
}

/// A comparison `lhs op rhs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Condition {
    /// Left side.
    pub lhs: NodeId,
    /// The comparison.
    pub op: Cmp,
    /// Right side.
    pub rhs: NodeId,
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl Cmp {
    /// Applies the comparison.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }
}
