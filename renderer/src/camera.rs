//! The camera: its orthonormal tetrad in the local metric and the pixel directions.
//!
//! Invariant: `e0, forward, right, up` are orthonormal in the metric at the camera
//! (`g(e0, e0) = -1`, the others `+1`, all mutually orthogonal), `e0` future-directed.
//!
//! Construction (`docs/scenes.md`, "The camera"): the reference observer's 4-velocity `u`
//! ("static": `u ∝ ∂_t`; "normal": `u_a = -alpha ∂_a t`), then the coordinate vectors
//! `look_at - position`, `forward x up` and `right x forward` (Euclidean cross products of the
//! given 3-vectors) made orthonormal by Gram-Schmidt against `u` and each other; then the whole
//! tetrad is carried by the pure Lorentz boost of speed `|velocity|` (Euclidean length) along the
//! coordinate vector `velocity` made orthogonal to `u` and unit:
//! `e' = e + g(e, d) ((gamma - 1) d + gamma s u)` for the spatial legs, `e0' = gamma (u + s d)`.
//!
//! Charts ([`kernels::Chart`]): the scene gives the position, `look_at`, `up` and `velocity`
//! in Cartesian `x, y, z`. In a spherical chart the position becomes `(r, θ, φ)` and the three
//! axis vectors and the velocity their spherical components there (`v^r = r̂·v`,
//! `v^θ = θ̂·v / r`, `v^φ = φ̂·v / (r sin θ)`, [`crate::geometry::spherical_vector`]) before
//! the Gram-Schmidt; the camera cannot sit on the axis `x = y = 0`.
//!
//! Rays: a pixel's unit direction `n` (components along forward, right, up) gives the
//! past-directed null vector `k = -e0' + n_f forward' + n_r right' + n_u up'`, traced forward in
//! the affine parameter, i.e. backwards in time: its spatial coordinate velocity starts along
//! `n`, toward where the light came from. The arriving photon is `-k`, with energy
//! `-g(-k, e0') = 1` in the camera frame.

use crate::geometry::{axpy, dot, lower, scale, spherical_point, spherical_vector};
use crate::scene::{CameraSettings, Frame, ImageSettings, Projection, SceneError};
use kernels::{Chart, Spacetime};
use std::f64::consts::PI;

/// The camera's event and orthonormal frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Event `[t, x, y, z]` with `t = 0` (`[t, r, θ, φ]` in a spherical chart).
    pub x: [f64; 4],
    /// The metric `g_ab` at the camera.
    pub g: [[f64; 4]; 4],
    /// The camera's 4-velocity.
    pub e0: [f64; 4],
    /// Boosted forward axis.
    pub forward: [f64; 4],
    /// Boosted right axis.
    pub right: [f64; 4],
    /// Boosted up axis.
    pub up: [f64; 4],
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `v` made orthogonal to the unit timelike `u` and the unit spacelike `es`, then unit.
fn gram_schmidt(
    g: &[[f64; 4]; 4],
    v: [f64; 4],
    u: &[f64; 4],
    es: &[&[f64; 4]],
) -> Option<[f64; 4]> {
    let scale0 = dot(g, &v, &v).abs().sqrt();
    let mut w = axpy(&v, dot(g, &v, u), u);
    for e in es {
        w = axpy(&w, -dot(g, &w, e), e);
    }
    let n2 = dot(g, &w, &w);
    (n2 > 1e-20 * scale0 * scale0 && n2.is_finite()).then(|| scale(1.0 / n2.sqrt(), &w))
}

impl Camera {
    /// The camera of `settings` in `spacetime` (which must already include the hole's
    /// position; in a spherical chart, `settings` are relative to the hole). Errors: camera
    /// inside the capture region or an escape region, or on a spherical chart's axis
    /// (`camera.position`), no static observer there (`camera.frame`), and degenerate axes
    /// (`camera.look_at`, `camera.up`).
    pub fn new<S: Spacetime>(
        spacetime: &S,
        settings: &CameraSettings,
    ) -> Result<Camera, SceneError> {
        let p = &settings.position;
        let bad = |field: &str, value: String, allowed: String| SceneError::Invalid {
            field: field.to_owned(),
            value,
            allowed,
        };
        let chart = spacetime.chart();
        let x = match chart {
            Chart::Cartesian => [settings.time, p[0], p[1], p[2]],
            Chart::Spherical => {
                if p[0] == 0.0 && p[1] == 0.0 {
                    return Err(bad(
                        "camera.position",
                        format!("{p:?}"),
                        "expected a point off the z axis: the metric's chart is spherical,                          and its axis is a coordinate singularity"
                            .to_owned(),
                    ));
                }
                let s = spherical_point(p);
                [settings.time, s[0], s[1], s[2]]
            }
        };
        // A Cartesian vector at the camera as chart components.
        let spatial = |v: &[f64; 3]| -> [f64; 4] {
            match chart {
                Chart::Cartesian => [0.0, v[0], v[1], v[2]],
                Chart::Spherical => {
                    let c = spherical_vector(&[x[1], x[2], x[3]], v);
                    [0.0, c[0], c[1], c[2]]
                }
            }
        };
        if spacetime.is_captured(&x) {
            return Err(bad(
                "camera.position",
                format!("{p:?}"),
                "expected a point outside the black hole's capture region (horizon)".to_owned(),
            ));
        }
        if let Some(i) = spacetime.escaped(&x) {
            return Err(bad(
                "camera.position",
                format!("{p:?}"),
                format!(
                    "expected a point outside the metric's escape regions (it is in that of sky {i})"
                ),
            ));
        }
        let g = spacetime.metric(&x);
        let u = match settings.frame {
            Frame::Static => {
                if g[0][0].is_nan() || g[0][0] >= 0.0 {
                    return Err(bad(
                        "camera.frame",
                        "\"static\"".to_owned(),
                        format!(
                            "no static observer exists at camera.position {p:?}: it is inside an ergoregion \
                             (g_tt = {} >= 0); use frame = \"normal\"",
                            g[0][0]
                        ),
                    ));
                }
                [1.0 / (-g[0][0]).sqrt(), 0.0, 0.0, 0.0]
            }
            Frame::Normal => {
                let gi = spacetime.inverse_metric(&x);
                if gi[0][0].is_nan() || gi[0][0] >= 0.0 {
                    return Err(bad(
                        "camera.frame",
                        "\"normal\"".to_owned(),
                        format!(
                            "the slice t = const is not spacelike at {p:?} (g^tt = {} >= 0)",
                            gi[0][0]
                        ),
                    ));
                }
                let alpha = 1.0 / (-gi[0][0]).sqrt();
                [
                    -alpha * gi[0][0],
                    -alpha * gi[1][0],
                    -alpha * gi[2][0],
                    -alpha * gi[3][0],
                ]
            }
        };
        let f3 = [
            settings.look_at[0] - p[0],
            settings.look_at[1] - p[1],
            settings.look_at[2] - p[2],
        ];
        let r3 = cross(&f3, &settings.up);
        let u3 = cross(&r3, &f3);
        let axis_err = |field: &str, v: &[f64; 3]| {
            bad(
                field,
                format!("{v:?}"),
                "expected axes that stay independent in the local metric".to_owned(),
            )
        };
        let fwd = gram_schmidt(&g, spatial(&f3), &u, &[])
            .ok_or_else(|| axis_err("camera.look_at", &settings.look_at))?;
        let right = gram_schmidt(&g, spatial(&r3), &u, &[&fwd])
            .ok_or_else(|| axis_err("camera.up", &settings.up))?;
        let up = gram_schmidt(&g, spatial(&u3), &u, &[&fwd, &right])
            .ok_or_else(|| axis_err("camera.up", &settings.up))?;

        let v = &settings.velocity;
        let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if s == 0.0 {
            return Ok(Camera {
                x,
                g,
                e0: u,
                forward: fwd,
                right,
                up,
            });
        }
        if s >= 1.0 {
            return Err(bad(
                "camera.velocity",
                format!("{v:?}"),
                "expected a speed below 1".to_owned(),
            ));
        }
        let d = gram_schmidt(&g, spatial(v), &u, &[]).ok_or_else(|| {
            bad(
                "camera.velocity",
                format!("{v:?}"),
                "expected a direction that is spacelike at the camera".to_owned(),
            )
        })?;
        let gamma = 1.0 / (1.0 - s * s).sqrt();
        let boost = |e: &[f64; 4]| {
            let c = dot(&g, e, &d);
            axpy(&axpy(e, c * (gamma - 1.0), &d), c * gamma * s, &u)
        };
        let e0 = scale(gamma, &axpy(&u, s, &d));
        Ok(Camera {
            x,
            g,
            e0,
            forward: boost(&fwd),
            right: boost(&right),
            up: boost(&up),
        })
    }

    /// The backward-traced null vector `k^a` for the unit direction `n` = (forward, right, up)
    /// components in the camera frame.
    pub fn ray(&self, n: &[f64; 3]) -> [f64; 4] {
        let mut k = scale(-1.0, &self.e0);
        k = axpy(&k, n[0], &self.forward);
        k = axpy(&k, n[1], &self.right);
        axpy(&k, n[2], &self.up)
    }

    /// The spatial vector `n_f forward + n_r right + n_u up` of camera-frame components `n`:
    /// the linear part of [`Camera::ray`], so the change of a ray's tangent when its viewing
    /// direction changes by `dn` is `direction(dn)`.
    pub fn direction(&self, n: &[f64; 3]) -> [f64; 4] {
        let mut k = scale(n[0], &self.forward);
        k = axpy(&k, n[1], &self.right);
        axpy(&k, n[2], &self.up)
    }

    /// `k_a = g_ab k^b` at the camera.
    pub fn covariant(&self, k: &[f64; 4]) -> [f64; 4] {
        lower(&self.g, k)
    }
}

/// The unit viewing direction of pixel `(i, j)` (column, row; row 0 at the top) as components
/// along the camera's (forward, right, up), by the pinhole and equirectangular rules of `docs/scenes.md`.
pub fn pixel_direction(image: &ImageSettings, i: u32, j: u32) -> [f64; 3] {
    image_direction(image, i as f64 + 0.5, j as f64 + 0.5)
}

/// The unit viewing direction at the continuous image position `(column, row)` in pixels from
/// the top-left corner (pixel `(i, j)`'s centre is `(i + 0.5, j + 0.5)`).
pub fn image_direction(image: &ImageSettings, column: f64, row: f64) -> [f64; 3] {
    let (w, h) = (image.width as f64, image.height as f64);
    let (u, v) = (column / w, row / h);
    match image.projection {
        Projection::Pinhole => {
            let t = (0.5 * image.fov_deg.to_radians()).tan();
            let d = [1.0, (u * 2.0 - 1.0) * t, (1.0 - v * 2.0) * t * (h / w)];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            [d[0] / n, d[1] / n, d[2] / n]
        }
        Projection::Equirectangular => {
            let azimuth = (u * 2.0 - 1.0) * PI;
            let polar = v * PI;
            [
                polar.sin() * azimuth.cos(),
                polar.sin() * azimuth.sin(),
                polar.cos(),
            ]
        }
    }
}

/// Pixel `(i, j)`'s viewing direction and its change across the pixel, along the row (one
/// column to the right) and along the column (one row down): central differences of
/// [`image_direction`] over a hundredth of a pixel (the direction varies on the scale of the
/// whole image, so truncation is ~(0.01 / width)^2 relative and rounding ~1e-16 width / 0.01).
pub fn pixel_span(image: &ImageSettings, i: u32, j: u32) -> ([f64; 3], [[f64; 3]; 2]) {
    const H: f64 = 0.01;
    let (c, r) = (i as f64 + 0.5, j as f64 + 0.5);
    let diff = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|k| (a[k] - b[k]) / (2.0 * H));
    let along_row = diff(
        image_direction(image, c + H, r),
        image_direction(image, c - H, r),
    );
    let along_col = diff(
        image_direction(image, c, r + H),
        image_direction(image, c, r - H),
    );
    (pixel_direction(image, i, j), [along_row, along_col])
}

#[cfg(test)]
mod tests {
    use super::*;
    use kernels::kerr::{Kerr, KerrParams};
    use kernels::minkowski::Minkowski;

    const KERR: Kerr = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };

    fn check_orthonormal(c: &Camera) {
        let legs = [c.e0, c.forward, c.right, c.up];
        for a in 0..4 {
            for b in 0..4 {
                let want = if a != b {
                    0.0
                } else if a == 0 {
                    -1.0
                } else {
                    1.0
                };
                let got = dot(&c.g, &legs[a], &legs[b]);
                assert!((got - want).abs() < 1e-12, "g(e{a}, e{b}) = {got}");
            }
        }
        assert!(c.e0[0] > 0.0, "future-directed");
    }

    #[test]
    fn tetrads_are_orthonormal() {
        let kerr = KERR;
        for frame in [Frame::Static, Frame::Normal] {
            for velocity in [[0.0; 3], [0.3, -0.2, 0.5], [0.0, 0.0, 0.97]] {
                let s = CameraSettings {
                    position: [7.0, 2.0, 1.5],
                    time: 0.0,
                    look_at: [0.0, 1.0, 0.0],
                    up: [0.1, 0.0, 1.0],
                    velocity,
                    frame,
                    ..CameraSettings::default()
                };
                check_orthonormal(&Camera::new(&kerr, &s).unwrap());
                check_orthonormal(&Camera::new(&Minkowski::default(), &s).unwrap());
            }
        }
    }

    #[test]
    fn flat_static_axes() {
        let c = Camera::new(&Minkowski::default(), &CameraSettings::default()).unwrap();
        // Looking from +x toward the origin with z up: right is +y.
        assert_eq!(c.forward, [0.0, -1.0, 0.0, 0.0]);
        assert_eq!(c.right, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(c.up, [0.0, 0.0, 0.0, 1.0]);
        let k = c.ray(&[1.0, 0.0, 0.0]);
        assert_eq!(k, [-1.0, -1.0, 0.0, 0.0]);
    }

    #[test]
    fn ergoregion_rejects_static_frame() {
        let kerr = KERR;
        let s = CameraSettings {
            position: [1.8, 0.0, 0.0],
            ..CameraSettings::default()
        };
        let e = Camera::new(&kerr, &s).unwrap_err().to_string();
        assert!(
            e.contains("camera.frame") && e.contains("ergoregion"),
            "{e}"
        );
        let s = CameraSettings {
            frame: Frame::Normal,
            ..s
        };
        check_orthonormal(&Camera::new(&kerr, &s).unwrap());
        let s = CameraSettings {
            position: [1.0, 0.0, 0.5],
            ..s
        };
        let e = Camera::new(&kerr, &s).unwrap_err().to_string();
        assert!(e.contains("camera.position"), "{e}");
    }

    #[test]
    fn projections_follow_design() {
        let mut im = ImageSettings {
            width: 4,
            height: 2,
            projection: Projection::Equirectangular,
            fov_deg: 90.0,
        };
        // Column 0 is near azimuth -180 (behind), top row near up.
        let d = pixel_direction(&im, 0, 0);
        assert!(d[0] < 0.0 && d[1] < 0.0 && d[2] > 0.0, "{d:?}");
        let d = pixel_direction(&im, 2, 1);
        assert!(d[0] > 0.0 && d[1] > 0.0 && d[2] < 0.0, "{d:?}");
        im.projection = Projection::Pinhole;
        im.width = 3;
        im.height = 3;
        assert_eq!(pixel_direction(&im, 1, 1), [1.0, 0.0, 0.0]);
        let d = pixel_direction(&im, 2, 0);
        let t = (2.0f64 / 3.0) * (45f64.to_radians()).tan();
        assert!((d[1] / d[0] - t).abs() < 1e-15 && (d[2] / d[0] - t).abs() < 1e-15);
    }
}
