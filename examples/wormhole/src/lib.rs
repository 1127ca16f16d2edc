//! The Morris-Thorne wormhole, declared with `#[metric]` and drawn with the renderer's
//! library API: a camera on one side looks through the throat at the other side's sky.
//!
//! Two charts of the same spacetime, each one attribute:
//! - [`Wormhole`] (module [`wormhole`]): the textbook chart `(t, l, theta, phi)`,
//!   `ds^2 = -dt^2 + dl^2 + (b0^2 + l^2) dOmega^2`, a spherical chart;
//! - [`WormholeIso`] (module [`wormhole_iso`]): isotropic Cartesian `(t, x, y, z)`,
//!   `ds^2 = -dt^2 + psi^2 |dx|^2`, `psi = 1 + b0^2 / (4 rho^2)`. Both sides of the throat fit
//!   in it: ours is `rho > b0/2`, the far side the ball inside, the far side's infinity the
//!   point `rho = 0`.
//!
//! Each metric file states where rays leave, one `escape` statement per side: sky 0 is this
//! side's (the renderer's procedural sky, or an image), sky 1 the far side's ([`far_sky`]).
//! [`render`] hands both to [`renderer::render_skies`] and traces in the isotropic chart,
//! which has no coordinate axis to slow the rays down; [`render_spherical`] traces the same
//! view in the spherical chart.
//!
//! The sky direction the renderer reports is that of the ray's coordinate velocity where it
//! escaped. On the far side it points the other way from the far side's own sky direction,
//! in both charts: in the isotropic chart a ray going out to the far side's infinity moves
//! toward `rho = 0`; in the spherical chart, drawn as `l (sin θ cos φ, sin θ sin φ, cos θ)`,
//! `l` is negative there. So [`far_sky`] looks up its pattern at `-d`.

use codegen_macros::metric;
use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection, SceneError};
use renderer::{RenderOptions, RenderOutput, Scene, Sky};

/// The wormhole in its spherical chart `(t, l, theta, phi)`.
#[metric(file = "metrics/wormhole.metric")]
pub struct Wormhole;

/// The wormhole in isotropic Cartesian coordinates `(t, x, y, z)`.
#[metric(file = "metrics/wormhole_iso.metric")]
pub struct WormholeIso;

/// The proper distance from the throat, in throat radii, at which the metric files' `escape`
/// statements let rays go, on either side.
pub const ESCAPE_L: f64 = 4000.0;

/// The sky of the near side's `escape` statement.
pub const NEAR: usize = 0;
/// The sky of the far side's `escape` statement.
pub const FAR: usize = 1;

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

/// `rho` of the isotropic chart at proper distance `l` (either side).
pub fn rho(b0: f64, l: f64) -> f64 {
    (l + (l * l + b0 * b0).sqrt()) / 2.0
}

/// The scene of `view` with the camera at radius `radius` (in the chart's own coordinates)
/// and the tracer's length scale `length`. The `[[black_hole]]` entry only places the metric
/// at the origin and gives that length scale (its `mass`); the escape sphere is a backstop
/// at twice the `escape` statements' distance, which no ray reaches.
fn scene(view: &View, radius: f64, length: f64) -> Scene {
    let inc = view.inclination_deg.to_radians();
    let mut scene = Scene {
        image: view.image.clone(),
        camera: CameraSettings {
            position: [radius * inc.sin(), 0.0, radius * inc.cos()],
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(length, 0.0, [0.0; 3])],
        ..Scene::default()
    };
    scene.integrator.tolerance = view.tolerance;
    scene.integrator.escape_radius = Some(2.0 * ESCAPE_L * view.b0);
    scene
}

/// The scene of `view` for [`WormholeIso`]: the camera at `rho(distance)`, positions resolved
/// relative to `rho` down to `b0 / 1e5` (the far side's escape is at `rho = b0 / 16000`).
pub fn iso_scene(view: &View) -> Scene {
    scene(view, rho(view.b0, view.distance), view.b0 / 1e5)
}

/// The scene of `view` for [`Wormhole`]: the camera at `l = distance`, length scale `b0`.
pub fn spherical_scene(view: &View) -> Scene {
    scene(view, view.distance, view.b0)
}

/// The far side's sky: the procedural sky with its colour channels rotated (never pure black
/// or pure blue either), seen in the direction opposite to the coordinate velocity `d` the
/// renderer reports (see the crate docs).
pub fn far_sky(d: &[f64; 3]) -> [u8; 3] {
    let [r, g, b] = renderer::sky::procedural(&[-d[0], -d[1], -d[2]]);
    [b.max(40), r, g]
}

/// The two skies, in the order of the metric files' `escape` statements.
pub fn skies(near: Sky) -> [Sky; 2] {
    [near, Sky::Function(far_sky)]
}

/// Renders `view` in the isotropic chart: the near sky around the throat, the far sky through
/// it (`rays[k].sky` is [`NEAR`] or [`FAR`] for escaped rays).
pub fn render(view: &View, near: Sky) -> Result<RenderOutput, SceneError> {
    let st = WormholeIso {
        params: wormhole_iso::WormholeIsoParams { b0: view.b0 },
    };
    let opts = RenderOptions {
        progress: true,
        ..RenderOptions::default()
    };
    renderer::render_skies(&st, &iso_scene(view), &skies(near), &opts)
}

/// [`render`] in the spherical chart `(t, l, theta, phi)`.
pub fn render_spherical(view: &View, near: Sky) -> Result<RenderOutput, SceneError> {
    let st = Wormhole {
        params: wormhole::WormholeParams { b0: view.b0 },
    };
    let opts = RenderOptions {
        progress: true,
        ..RenderOptions::default()
    };
    renderer::render_skies(&st, &spherical_scene(view), &skies(near), &opts)
}
