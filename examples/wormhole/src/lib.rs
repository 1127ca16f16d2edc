//! The Morris-Thorne wormhole, declared with `#[metric]` and drawn with the renderer's
//! library API: a camera on one side looks through the throat at the other side's sky.
//!
//! Two charts of the same spacetime, each one attribute:
//! - [`Wormhole`] (module [`wormhole`]): the textbook chart `(t, l, theta, phi)`,
//!   `ds^2 = -dt^2 + dl^2 + (b0^2 + l^2) dOmega^2`;
//! - [`WormholeIso`] (module [`wormhole_iso`]): isotropic Cartesian `(t, x, y, z)`,
//!   `ds^2 = -dt^2 + psi^2 |dx|^2`, `psi = 1 + b0^2 / (4 rho^2)`, which is what the renderer
//!   can trace today (it assumes a Cartesian chart: camera position, escape sphere and sky
//!   directions in `x, y, z`). Both sides of the throat fit in it: ours is `rho > b0/2`, the
//!   far side the ball inside, the far side's infinity the point `rho = 0`.
//!
//! A ray that reaches the escape sphere shows the near sky, as in any render; a ray that
//! crosses the throat ends in the metric file's `capture` region near `rho = 0` (`l < -400
//! b0`), and shows the far sky in the direction of its position there (the inversion
//! `rho -> b0^2 / (4 rho)` that swaps the sides keeps directions).

use codegen_macros::metric;
use kernels::Spacetime;
use renderer::camera::{pixel_direction, Camera};
use renderer::scene::{CameraSettings, ImageSettings, Projection, SceneError};
use renderer::trace::{trace, Fate, TraceSettings};
use renderer::Sky;
use std::sync::atomic::{AtomicU64, Ordering};

/// The wormhole in its spherical chart `(t, l, theta, phi)`.
#[metric(file = "metrics/wormhole.metric")]
pub struct Wormhole;

/// The wormhole in isotropic Cartesian coordinates `(t, x, y, z)`.
#[metric(file = "metrics/wormhole_iso.metric")]
pub struct WormholeIso;

/// Where the camera is and what it sees.
#[derive(Clone, Debug)]
pub struct View {
    /// Throat radius.
    pub b0: f64,
    /// The camera's proper radial distance from the throat, `l > 0`.
    pub distance: f64,
    /// The camera's polar angle from +z, degrees (it looks at the throat's centre).
    pub inclination_deg: f64,
    /// Image size and field of view.
    pub image: ImageSettings,
    /// Integrator tolerance.
    pub tolerance: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            b0: 1.0,
            distance: 4.0,
            inclination_deg: 80.0,
            image: ImageSettings {
                width: 640,
                height: 400,
                projection: Projection::Pinhole,
                fov_deg: 70.0,
            },
            tolerance: 1e-8,
        }
    }
}

/// What became of one pixel's ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Side {
    /// Reached the escape sphere on the camera's side: the near sky, in this direction.
    Near([f64; 3]),
    /// Went through the throat: the far sky, in this direction.
    Far([f64; 3]),
    /// Neither (it stayed near the throat's photon sphere, or went NaN).
    Undecided,
}

/// `rho` of the isotropic chart at proper distance `l` (either side).
pub fn rho(b0: f64, l: f64) -> f64 {
    (l + (l * l + b0 * b0).sqrt()) / 2.0
}

/// The escape sphere on the near side: `l = 400 b0`, the mirror image of the `capture`
/// region of `wormhole_iso.metric`.
pub fn escape_radius(b0: f64) -> f64 {
    rho(b0, 400.0 * b0)
}

/// [`WormholeIso`], remembering where its capture predicate last looked: the end point of a
/// ray that went through (the tracer reports only that it was captured).
struct Probe<'a> {
    st: &'a WormholeIso,
    at: [AtomicU64; 4],
}

impl Spacetime for Probe<'_> {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.st.metric(x)
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.st.inverse_metric(x)
    }
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.st.metric_derivatives(x)
    }
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.st.christoffel(x)
    }
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        self.st.geodesic_acceleration(x, k)
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        self.st.hamiltonian_rhs(x, p)
    }
    fn hamiltonian_rhs_x4(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        self.st.hamiltonian_rhs_x4(x, p)
    }
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        self.st.geodesic_deviation(x, k, j)
    }
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        for (a, v) in self.at.iter().zip(x) {
            a.store(v.to_bits(), Ordering::Relaxed);
        }
        self.st.is_captured(x)
    }
}

/// Traces every pixel of `view` (rows in parallel); `sides[j * width + i]`.
pub fn trace_view(view: &View) -> Result<Vec<Side>, SceneError> {
    let st = WormholeIso {
        params: wormhole_iso::WormholeIsoParams { b0: view.b0 },
    };
    let inc = view.inclination_deg.to_radians();
    let r = rho(view.b0, view.distance);
    let settings = CameraSettings {
        position: [r * inc.sin(), 0.0, r * inc.cos()],
        ..CameraSettings::default()
    };
    let camera = Camera::new(&st, &settings)?;
    // Positions are resolved relative to rho down to rho = b0 / 1600 (the far side's escape).
    let ts = TraceSettings::new(
        view.tolerance,
        100_000,
        escape_radius(view.b0),
        [0.0; 3],
        view.b0 / 1e4,
    );
    let (w, h) = (view.image.width, view.image.height);
    use rayon::prelude::*;
    let rows: Vec<Vec<Side>> = (0..h)
        .into_par_iter()
        .map(|j| {
            (0..w)
                .map(|i| {
                    let probe = Probe {
                        st: &st,
                        at: Default::default(),
                    };
                    let k = camera.ray(&pixel_direction(&view.image, i, j));
                    let t = trace(&probe, camera.x, camera.covariant(&k), &ts);
                    match (t.fate, t.crossing) {
                        (Fate::Escaped, Some(c)) => Side::Near(c.direction()),
                        (Fate::Captured, _) => {
                            let x = probe
                                .at
                                .each_ref()
                                .map(|a| f64::from_bits(a.load(Ordering::Relaxed)));
                            Side::Far([x[1], x[2], x[3]])
                        }
                        _ => Side::Undecided,
                    }
                })
                .collect()
        })
        .collect();
    Ok(rows.concat())
}

/// The far side's sky: the procedural sky with its colour channels rotated (never pure black
/// or pure blue either).
pub fn far_sky(d: &[f64; 3]) -> [u8; 3] {
    let [r, g, b] = renderer::sky::procedural(d);
    [b.max(40), r, g]
}

/// The image: near sky for [`Side::Near`], [`far_sky`] for [`Side::Far`], pure blue for
/// undecided rays (as the renderer draws them).
pub fn image(view: &View, sides: &[Side], near: &Sky) -> image::RgbImage {
    image::RgbImage::from_fn(view.image.width, view.image.height, |i, j| {
        let c = match sides[(j * view.image.width + i) as usize] {
            Side::Near(d) => near.sample(&d),
            Side::Far(d) => far_sky(&d),
            Side::Undecided => renderer::UNDECIDED_COLOUR,
        };
        image::Rgb(c)
    })
}
