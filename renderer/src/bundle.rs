//! Thin ray bundles: the intensity effect's Jacobi fields.
//!
//! A pixel sees a thin bundle of rays, all through the camera, whose directions fill the pixel.
//! Two Jacobi fields `J_1`, `J_2` follow the bundle's edges: `J^a = ∂x^a/∂s` for the rays that
//! leave the camera with direction `n + s δn_i` (`δn_1`, `δn_2` the change of the viewing
//! direction across one pixel, along a row and along a column). They obey the geodesic
//! deviation equation `D²J^a/dλ² = −R^a_bcd k^b J^c k^d`, integrated as the first-order system
//! in `J` and `W = DJ/dλ = dJ/dλ + Γ^a_bc k^b J^c`:
//!
//! ```text
//! dJ^a/dλ = W^a − Γ^a_bc k^b J^c
//! dW^a/dλ = −R^a_bcd k^b J^c k^d − Γ^a_bc k^b W^c
//! ```
//!
//! with `k^a = dx^a/dλ` from `hamiltonian_rhs`, `Γ` from the kernel's `christoffel` and the
//! Riemann term from its `geodesic_deviation` (two calls per right-hand side, one per field,
//! counted as Riemann evaluations). At the camera all the bundle's rays start at one event:
//! `J = 0` and `W = dJ/dλ = δk`, the change of the initial tangent.
//!
//! At the escape sphere `dJ^i/dλ` is the change of the coordinate velocity across the bundle,
//! hence the change `δn_sky` of the sky direction (DESIGN.md: the direction of `dx^i/dλ`
//! there): the pixel's [`Footprint`] on the sky. Its magnification is the ratio of solid angles
//! `mu = dΩ_camera / dΩ_sky` = `|δn_1 × δn_2|` at the camera over the same at the sky, negative
//! when the image is mirrored; for a point source on the sky it is the factor by which its flux
//! is multiplied (the sky at infinity is where the renderer's light comes from).

use crate::camera::Camera;
use crate::trace::{trace_state, TraceSettings, Traced};
use kernels::Spacetime;

/// The size of the traced state: the photon `(x^a, p_a)`, then `(J_1, W_1, J_2, W_2)`.
pub const STATE: usize = 24;

/// `Γ^a_bc k^b` as the matrix `[a][c]`.
#[inline]
fn gamma_k(gamma: &[[[f64; 4]; 4]; 4], k: &[f64; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|a| std::array::from_fn(|c| (0..4).map(|b| gamma[a][b][c] * k[b]).sum()))
}

/// The right-hand side of the photon and its two Jacobi fields (module documentation).
#[inline]
pub fn rhs<S: Spacetime>(st: &S, y: &[f64; STATE]) -> [f64; STATE] {
    let x = [y[0], y[1], y[2], y[3]];
    let p = [y[4], y[5], y[6], y[7]];
    let (k, dp) = st.hamiltonian_rhs(&x, &p);
    let gk = gamma_k(&st.christoffel(&x), &k);
    let mut out = [0.0; STATE];
    out[..4].copy_from_slice(&k);
    out[4..8].copy_from_slice(&dp);
    for f in 0..2 {
        let o = 8 + 8 * f;
        let j: [f64; 4] = std::array::from_fn(|a| y[o + a]);
        let w: [f64; 4] = std::array::from_fn(|a| y[o + 4 + a]);
        let dev = st.geodesic_deviation(&x, &k, &j);
        for a in 0..4 {
            let (mut gj, mut gw) = (0.0, 0.0);
            for c in 0..4 {
                gj += gk[a][c] * j[c];
                gw += gk[a][c] * w[c];
            }
            out[o + a] = w[a] - gj;
            out[o + 4 + a] = dev[a] - gw;
        }
    }
    out
}

/// Geodesic-deviation (Riemann) evaluations per call of [`rhs`].
pub const RIEMANN_PER_RHS: u64 = 2;

/// The start of a pixel's bundle: the photon of viewing direction `n` (camera frame: forward,
/// right, up) and the two fields for the direction changes `dn` across the pixel.
pub fn start(camera: &Camera, n: &[f64; 3], dn: &[[f64; 3]; 2]) -> [f64; STATE] {
    let k = camera.ray(n);
    let p = camera.covariant(&k);
    let mut y = [0.0; STATE];
    y[..4].copy_from_slice(&camera.x);
    y[4..8].copy_from_slice(&p);
    for (f, d) in dn.iter().enumerate() {
        let dk = camera.direction(d);
        // J = 0; W = dJ/dλ + Γ k J = δk.
        y[8 + 8 * f + 4..8 + 8 * f + 8].copy_from_slice(&dk);
    }
    y
}

/// A pixel's image on the sky: its centre direction and the change of the direction across
/// the pixel along its two sides (unit sphere, coordinate components).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// The unit sky direction of the pixel's central ray.
    pub centre: [f64; 3],
    /// `δn_sky` across the pixel, along the row and along the column.
    pub sides: [[f64; 3]; 2],
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Footprint {
    /// The footprint of a bundle whose central ray has coordinate velocity `v` (spatial
    /// components) and whose fields change it by `dv` along the two sides.
    pub fn from_velocity(v: &[f64; 3], dv: &[[f64; 3]; 2]) -> Footprint {
        let len = dot(v, v).sqrt();
        let n = v.map(|c| c / len);
        let side = |d: &[f64; 3]| {
            let along = dot(&n, d);
            [0, 1, 2].map(|i| (d[i] - along * n[i]) / len)
        };
        Footprint {
            centre: n,
            sides: [side(&dv[0]), side(&dv[1])],
        }
    }

    /// The footprint at the end of a traced bundle, from the state's derivative there.
    pub fn from_derivative(f: &[f64; STATE]) -> Footprint {
        let v = [f[1], f[2], f[3]];
        let dv = [[f[9], f[10], f[11]], [f[17], f[18], f[19]]];
        Footprint::from_velocity(&v, &dv)
    }

    /// The solid angle of the footprint, signed: positive when `(centre, sides[0], sides[1])`
    /// is right-handed.
    pub fn signed_solid_angle(&self) -> f64 {
        dot(&self.centre, &cross(&self.sides[0], &self.sides[1]))
    }

    /// The sky direction at fraction `(u, v)` of the two sides from the centre (`-0.5..0.5`
    /// spans the pixel), not normalised.
    pub fn at(&self, u: f64, v: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| self.centre[i] + u * self.sides[0][i] + v * self.sides[1][i])
    }
}

/// The magnification `mu = dΩ_camera / dΩ_sky` of a pixel whose directions span `camera_sides`
/// (camera frame) and whose footprint is `sky` (signed: negative for a mirrored image).
pub fn magnification(n: &[f64; 3], camera_sides: &[[f64; 3]; 2], sky: &Footprint) -> f64 {
    // The camera frame (forward, right, up) is left-handed (right = forward × up), the sky's
    // coordinates right-handed: an unlensed image has opposite signs.
    let cam = -dot(n, &cross(&camera_sides[0], &camera_sides[1]));
    cam / sky.signed_solid_angle()
}

/// A pixel's bundle traced to its end.
#[derive(Clone, Copy, Debug)]
pub struct BundleTraced {
    /// The central ray's result (as [`crate::trace::trace`] would give it, with the steps the
    /// bundle's integration took).
    pub traced: Traced,
    /// The pixel's footprint on the sky, when the ray escaped.
    pub footprint: Option<Footprint>,
    /// Geodesic-deviation kernel evaluations.
    pub riemann_evaluations: u64,
}

/// Traces the bundle of the pixel with viewing direction `n` and sides `sides` (camera frame,
/// see [`crate::camera::pixel_span`]).
pub fn trace_pixel<S: Spacetime>(
    st: &S,
    camera: &Camera,
    n: &[f64; 3],
    sides: &[[f64; 3]; 2],
    settings: &TraceSettings,
) -> BundleTraced {
    let y0 = start(camera, n, sides);
    let (traced, end) = trace_state(st, |y: &[f64; STATE]| rhs(st, y), y0, settings);
    BundleTraced {
        traced,
        footprint: end.map(|f| Footprint::from_derivative(&f)),
        riemann_evaluations: RIEMANN_PER_RHS * traced.rhs_evaluations,
    }
}
