//! A spacetime moved in space by a constant offset.

use crate::lanes::F64x4;
use crate::{Chart, KerrSchildTerm, Spacetime};

/// A spacetime moved in space: `Shifted { inner, offset }` at `x` is `inner` at `x - offset`
/// (a black hole's position). Time is not shifted. Only Cartesian charts can be
/// moved so.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shifted<S> {
    /// The spacetime with its hole at the origin (a reference works too: `&S` is a
    /// spacetime when `S` is).
    pub inner: S,
    /// Where the origin of `inner` sits, in spatial coordinates.
    pub offset: [f64; 3],
}

impl<S> Shifted<S> {
    #[inline]
    fn local(&self, x: &[f64; 4]) -> [f64; 4] {
        [
            x[0],
            x[1] - self.offset[0],
            x[2] - self.offset[1],
            x[3] - self.offset[2],
        ]
    }
}

impl<S: Spacetime> Spacetime for Shifted<S> {
    // A translation by a constant vector is a change of chart with unit Jacobian: no component
    // of any tensor changes, only the point at which it is evaluated.
    #[inline]
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.inner.metric(&self.local(x))
    }
    #[inline]
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.inner.inverse_metric(&self.local(x))
    }
    #[inline]
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.inner.metric_derivatives(&self.local(x))
    }
    #[inline]
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.inner.christoffel(&self.local(x))
    }
    #[inline]
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        self.inner.geodesic_acceleration(&self.local(x), k)
    }
    #[inline]
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        self.inner.hamiltonian_rhs(&self.local(x), p)
    }
    #[inline(always)]
    fn hamiltonian_rhs_x4(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        self.inner
            .hamiltonian_rhs_x4(&std::array::from_fn(|l| self.local(&x[l])), p)
    }
    #[inline]
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        self.inner.geodesic_deviation(&self.local(x), k, j)
    }
    #[inline]
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.inner.is_captured(&self.local(x))
    }
    #[inline]
    fn escaped(&self, x: &[f64; 4]) -> Option<usize> {
        self.inner.escaped(&self.local(x))
    }
    #[inline]
    fn chart(&self) -> Chart {
        self.inner.chart()
    }
}

impl<S: KerrSchildTerm> KerrSchildTerm for Shifted<S> {
    #[inline]
    fn kerr_schild_term(&self, x: &[f64; 4]) -> [[f64; 5]; 5] {
        self.inner.kerr_schild_term(&self.local(x))
    }
    #[inline]
    fn kerr_schild_term_lanes(&self, x: &[F64x4; 4]) -> [[F64x4; 5]; 5] {
        let o = self.offset;
        self.inner
            .kerr_schild_term_lanes(&[x[0], x[1] - o[0], x[2] - o[1], x[3] - o[2]])
    }
}
