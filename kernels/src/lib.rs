//! Numeric kernels for spacetime metrics.
//!
//! The metric sources live in `kernels/metrics/*.metric`; `metricgen` turns each into a
//! generated module here. The [`Spacetime`] trait is what the renderer consumes: it never
//! sees a formula, only these functions.

/// A spacetime as the ray tracer sees it: the metric, its inverse, the Hamiltonian geodesic
/// right-hand side and the capture predicate, all at a coordinate point `x = [x^0, x^1, x^2, x^3]`.
///
/// Index conventions: `g[a][b] = g_ab`, `g_inv[a][b] = g^ab`. Photons are traced with the
/// Hamiltonian `H = 1/2 g^ab p_a p_b` in covariant momentum `p_a`.
pub trait Spacetime: Sync {
    /// The metric components `g_ab` at `x`.
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4];
    /// The inverse metric `g^ab` at `x`.
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4];
    /// Hamilton's equations for `H = 1/2 g^ab p_a p_b`:
    /// returns `(dx^a/dλ, dp_a/dλ) = (g^ab p_b, -1/2 ∂_a g^bc p_b p_c)`.
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]);
    /// Whether a ray at `x` counts as captured (inside the horizon or another region the
    /// metric file declares with `capture`).
    fn is_captured(&self, x: &[f64; 4]) -> bool;
}
