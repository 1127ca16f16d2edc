//! Generic helpers over [`Spacetime`]: a translated spacetime, flat space, and the metric
//! products the camera needs. Nothing here knows a curved metric's formula.

use kernels::Spacetime;

/// A spacetime moved in space: `Shifted { inner, offset }` at `x` is `inner` at `x - offset`
/// (the scene's black-hole `position`). Time is not shifted.
#[derive(Debug)]
pub struct Shifted<'a, S> {
    /// The spacetime with its hole at the origin.
    pub inner: &'a S,
    /// Where the origin of `inner` sits, in spatial coordinates.
    pub offset: [f64; 3],
}

impl<S> Shifted<'_, S> {
    fn local(&self, x: &[f64; 4]) -> [f64; 4] {
        [x[0], x[1] - self.offset[0], x[2] - self.offset[1], x[3] - self.offset[2]]
    }
}

impl<S: Spacetime> Spacetime for Shifted<'_, S> {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.inner.metric(&self.local(x))
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.inner.inverse_metric(&self.local(x))
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        self.inner.hamiltonian_rhs(&self.local(x), p)
    }
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.inner.is_captured(&self.local(x))
    }
}

/// Minkowski space in Cartesian coordinates, `eta = diag(-1, 1, 1, 1)`: what a scene without a
/// black hole is. The renderer never integrates through it (rays are straight lines); it is a
/// [`Spacetime`] so the camera and the tests can treat it like any other.
#[derive(Clone, Copy, Debug, Default)]
pub struct Minkowski;

/// The flat metric `eta_ab`.
pub const ETA: [[f64; 4]; 4] =
    [[-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

impl Spacetime for Minkowski {
    fn metric(&self, _x: &[f64; 4]) -> [[f64; 4]; 4] {
        ETA
    }
    fn inverse_metric(&self, _x: &[f64; 4]) -> [[f64; 4]; 4] {
        ETA
    }
    fn hamiltonian_rhs(&self, _x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        ([-p[0], p[1], p[2], p[3]], [0.0; 4])
    }
    fn is_captured(&self, _x: &[f64; 4]) -> bool {
        false
    }
}

/// `g_ab u^a v^b`.
pub fn dot(g: &[[f64; 4]; 4], u: &[f64; 4], v: &[f64; 4]) -> f64 {
    let mut s = 0.0;
    for a in 0..4 {
        for b in 0..4 {
            s += g[a][b] * u[a] * v[b];
        }
    }
    s
}

/// `T_ab v^b`: lowers an index.
pub fn lower(g: &[[f64; 4]; 4], v: &[f64; 4]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for a in 0..4 {
        out[a] = (0..4).map(|b| g[a][b] * v[b]).sum();
    }
    out
}

/// `u + s v`.
pub fn axpy(u: &[f64; 4], s: f64, v: &[f64; 4]) -> [f64; 4] {
    [u[0] + s * v[0], u[1] + s * v[1], u[2] + s * v[2], u[3] + s * v[3]]
}

/// `s v`.
pub fn scale(s: f64, v: &[f64; 4]) -> [f64; 4] {
    [s * v[0], s * v[1], s * v[2], s * v[3]]
}

/// `1/2 g^ab p_a p_b`, the Hamiltonian (zero for a photon).
pub fn hamiltonian<S: Spacetime>(st: &S, x: &[f64; 4], p: &[f64; 4]) -> f64 {
    0.5 * dot(&st.inverse_metric(x), p, p)
}
