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
//! The adaptive step controls the whole bundle ([`BundleNorm`]): the photon as
//! [`crate::trace::PhotonNorm`] does, and each field relative to its own size. (With the photon
//! alone controlled the footprints at the default tolerance 1e-8 are off by 7e-8 to 5e-7 away
//! from the shadow's edge; with the fields too, by 3e-9 to 2e-8, for ~25% more steps.)
//!
//! At the escape sphere `dJ^i/dλ` is the change of the coordinate velocity across the bundle,
//! hence the change `δn_sky` of the sky direction (`docs/scenes.md`: the direction of `dx^i/dλ`
//! there): the pixel's [`Footprint`] on the sky. Its magnification is the ratio of solid angles
//! `mu = dΩ_camera / dΩ_sky` = `|δn_1 × δn_2|` at the camera over the same at the sky, negative
//! when the image is mirrored; for a point source on the sky it is the factor by which its flux
//! is multiplied (the sky at infinity is where the renderer's light comes from).

use crate::camera::Camera;
use crate::ode::Norm;
use crate::trace::{dist2, p2, trace_state_with, PhotonNorm, TraceSettings, Traced};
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

/// Geodesic-deviation (Riemann) evaluations per call of [`rhs`] (what
/// [`BundleTraced::riemann_evaluations`] is computed from).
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
    /// Geodesic-deviation kernel evaluations, computed as [`RIEMANN_PER_RHS`] times the
    /// right-hand sides evaluated (bookkeeping, not an observation: `tests/intensity.rs` counts
    /// the kernel's actual calls and checks this against them).
    pub riemann_evaluations: u64,
}

/// Traces the bundle of the pixel with viewing direction `n` and sides `sides` (camera frame,
/// see [`crate::camera::pixel_span`]), the step controlled by [`BundleNorm`]: the photon and
/// both Jacobi fields are held to the tolerance.
pub fn trace_pixel<S: Spacetime>(
    st: &S,
    camera: &Camera,
    n: &[f64; 3],
    sides: &[[f64; 3]; 2],
    settings: &TraceSettings,
) -> BundleTraced {
    trace_pixel_with(st, camera, n, sides, settings, &BundleNorm::new(settings))
}

/// [`trace_pixel`] with the step controlled by the error norm `error` instead of
/// [`BundleNorm`] (for experiments: [`crate::trace::PhotonNorm`] controls the photon alone and
/// leaves the Jacobi fields to ride along unchecked).
pub fn trace_pixel_with<S: Spacetime>(
    st: &S,
    camera: &Camera,
    n: &[f64; 3],
    sides: &[[f64; 3]; 2],
    settings: &TraceSettings,
    error: &impl Norm<STATE>,
) -> BundleTraced {
    let y0 = start(camera, n, sides);
    let (traced, end) = trace_state_with(st, |y: &[f64; STATE]| rhs(st, y), y0, settings, error);
    BundleTraced {
        traced,
        footprint: end.map(|f| Footprint::from_derivative(&f)),
        riemann_evaluations: RIEMANN_PER_RHS * traced.rhs_evaluations,
    }
}

/// The error norm of a bundle's state: the larger of [`PhotonNorm`] on the photon and the same
/// kind of measure on each Jacobi field, so a step is accepted only when the photon and both
/// fields are within the tolerance.
///
/// A field `(J, W)` is measured relative to its own size (it is linear in the pixel's size, so
/// only relative errors mean anything): Hairer's root mean square over its eight components with
/// `sc = tol m rho / |p|` for `J` and `sc = tol m` for `W`, where
/// `m^2 = |J|^2 |p|^2 / rho^2 + |W|^2` (the larger at the two ends of the step), `rho` and `|p|`
/// as in [`PhotonNorm`] (distance from the hole with the mass as its absolute part, Euclidean
/// length of `p_a`). `rho / |p|` is the affine time the ray takes to cross its distance from
/// the hole, over which `J` changes by about `W` times it (`dJ/dλ ≈ W`): so `J` and `W` weigh
/// alike, and at the camera, where `J = 0`, the field is measured by its `W = δk`.
///
/// Cartesian charts only (the intensity effect needs one).
#[derive(Clone, Copy, Debug)]
pub struct BundleNorm {
    photon: PhotonNorm,
    centre: [f64; 3],
    length2: f64,
    /// `1 / (8 tol^2)`.
    inv8tol2: f64,
}

impl BundleNorm {
    /// The norm for the tolerance, hole centre and length scale of `settings`.
    pub fn new(settings: &TraceSettings) -> Self {
        BundleNorm {
            photon: PhotonNorm::new(settings.tolerance, settings.centre, settings.length_scale),
            centre: settings.centre,
            length2: settings.length_scale * settings.length_scale,
            inv8tol2: 1.0 / (8.0 * settings.tolerance * settings.tolerance),
        }
    }
}

/// `|v[o..o+4]|^2` and `|v[o+4..o+8]|^2`.
#[inline]
fn field2(v: &[f64; STATE], o: usize) -> (f64, f64) {
    let j = v[o] * v[o] + v[o + 1] * v[o + 1] + v[o + 2] * v[o + 2] + v[o + 3] * v[o + 3];
    let w = v[o + 4] * v[o + 4] + v[o + 5] * v[o + 5] + v[o + 6] * v[o + 6] + v[o + 7] * v[o + 7];
    (j, w)
}

impl Norm<STATE> for BundleNorm {
    #[inline]
    fn scaled(&self, v: &[f64; STATE], y0: &[f64; STATE], y1: &[f64; STATE]) -> f64 {
        self.scaled2(v, y0, y1).sqrt()
    }

    #[inline]
    fn scaled2(&self, v: &[f64; STATE], y0: &[f64; STATE], y1: &[f64; STATE]) -> f64 {
        let mut worst = self.photon.scaled2(v, y0, y1);
        let rho2 = dist2(y0, &self.centre).max(dist2(y1, &self.centre)) + self.length2;
        let pp2 = p2(y0).max(p2(y1));
        // |J|^2 is weighed by |p|^2 / rho^2 to make it a |W|^2.
        let q = pp2 / rho2;
        for o in [8, 16] {
            let m2 = |y: &[f64; STATE]| {
                let (j, w) = field2(y, o);
                j * q + w
            };
            let m2 = m2(y0).max(m2(y1)).max(f64::MIN_POSITIVE);
            let (ej, ew) = field2(v, o);
            worst = worst.max((ej * q + ew) / m2 * self.inv8tol2);
        }
        worst
    }
}
