//! Kerr-Schild Kerr in this crate, from the attribute or from the checked-in module.

#[cfg(feature = "macro")]
#[codegen_macros::metric(file = "../../kernels/metrics/kerr.metric")]
pub struct Kerr;

/// The module `metricgen` wrote, compiled here so that both variants compile the same items.
#[cfg(not(feature = "macro"))]
#[rustfmt::skip]
#[path = "../../../kernels/src/kerr.rs"]
pub mod kerr;
#[cfg(not(feature = "macro"))]
pub use kerr::Kerr;

/// Keeps the kernels from being optimised away.
pub fn christoffel(x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
    use kernels::Spacetime;
    Kerr {
        params: kerr::KerrParams { M: 1.0, a: 0.9 },
    }
    .christoffel(x)
}
