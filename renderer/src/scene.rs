//! Scenes: the TOML format of `docs/scenes.md`, its
//! defaults and its validation.
//!
//! Invariant: a [`Scene`] that passed [`Scene::validate`] has an image of 1 to 32768 pixels
//! each way and at most [`MAX_PIXELS`] in all, a pinhole field of view strictly between 0 and
//! 180 degrees, a finite camera with `|velocity| < 1` at a finite time, black holes with
//! `mass > 0`, `0 <= spin < 1`, a nonzero spin axis and a worldline slower than light (at rest,
//! uniform with `|velocity| < 1`, or a circular orbit with `|omega| radius < 1`,
//! [`crate::worldline`]), `0 < tolerance <= 1e-2`, `1 <= max_steps <= 1e7` and an escape sphere
//! ([`Scene::escape_sphere`]) beyond every horizon and the camera that holds every hole for as
//! long as a ray is traced; each frame of an animated scene passed the same checks
//! ([`animation`]). On top of that it passed [`Scene::check_supported`]: at most
//! [`MAX_HOLES`] holes, and the intensity effect only with one. Checks that need the metric
//! (camera inside the capture region, a static observer inside an ergoregion) are made by
//! [`crate::camera::Camera::new`]. Every field is optional (but an orbit's `radius` and
//! `omega`); unknown fields are errors, so typos are reported.

pub mod animation;

pub use animation::{AnimationSettings, CameraMotion, FrameScene, Keyframe};

use crate::worldline::{self, Motion};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// The most `[[black_hole]]` a scene may have.
pub const MAX_HOLES: usize = kernels::superposition::MAX_TERMS;

/// A scene file, field for field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// `[image]`.
    pub image: ImageSettings,
    /// `[camera]`.
    pub camera: CameraSettings,
    /// `[[black_hole]]`; empty means flat space.
    #[serde(rename = "black_hole")]
    pub black_holes: Vec<BlackHole>,
    /// `[sky]`.
    pub sky: SkySettings,
    /// `[integrator]`.
    pub integrator: IntegratorSettings,
    /// `[effects]`.
    pub effects: Effects,
    /// `[animation]`; `None`: one picture.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationSettings>,
    /// A camera already built (event and tetrad) that this picture is taken with instead of
    /// the one `camera` describes: a freely falling camera's frame ([`Scene::frame`]), whose
    /// axes are carried along its worldline rather than aimed at `look_at`. Not part of the
    /// scene file.
    #[serde(skip)]
    pub camera_frame: Option<crate::camera::Camera>,
    /// `[metric]`: a metric file compiled at run time ([`crate::runtime_metric`]), instead of
    /// `[[black_hole]]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metric: Option<crate::runtime_metric::MetricSettings>,
}

/// How pixels map to directions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    /// Perspective with horizontal field of view `fov_deg`.
    #[default]
    Pinhole,
    /// A full 360 x 180 degree panorama.
    Equirectangular,
}

/// `[image]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImageSettings {
    /// Pixels per row (default 512).
    pub width: u32,
    /// Rows (default 512).
    pub height: u32,
    /// [`Projection::Pinhole`].
    pub projection: Projection,
    /// Horizontal field of view of the pinhole camera in degrees (default 90).
    pub fov_deg: f64,
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            width: 512,
            height: 512,
            projection: Projection::Pinhole,
            fov_deg: 90.0,
        }
    }
}

/// The camera's reference observer, before the boost with `velocity`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// 4-velocity along `∂_t` (none inside an ergoregion).
    #[default]
    Static,
    /// At rest in the slice `t = const`: `u_a = -alpha ∂_a t`.
    Normal,
}

/// `[camera]`. The position is given either as `position` or, as astronomers set an
/// observer, by `distance`, `inclination_deg` and `azimuth_deg` ([`CameraSettings::position`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CameraFields")]
pub struct CameraSettings {
    /// Kerr-Schild Cartesian `x, y, z` at `t = time` (default 100, 0, 0).
    pub position: [f64; 3],
    /// Coordinate time `t` of the camera event (default 0): where moving holes are when the
    /// picture is taken.
    pub time: f64,
    /// The point the image centre looks at (default 0, 0, 0).
    pub look_at: [f64; 3],
    /// Roughly up in the image (default 0, 0, 1).
    pub up: [f64; 3],
    /// 3-velocity in units of c relative to the reference observer (default 0, 0, 0).
    pub velocity: [f64; 3],
    /// Reference observer (default "static").
    pub frame: Frame,
    /// How the camera moves from frame to frame of an animation (default "fixed").
    pub motion: CameraMotion,
    /// `[[camera.keyframe]]`, for `motion = "keyframes"`.
    #[serde(rename = "keyframe", skip_serializing_if = "Vec::is_empty")]
    pub keyframes: Vec<Keyframe>,
}

/// `[camera]` as written: `position`, or the observer's distance and angles.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct CameraFields {
    position: Option<[f64; 3]>,
    distance: Option<f64>,
    inclination_deg: Option<f64>,
    azimuth_deg: Option<f64>,
    time: f64,
    look_at: [f64; 3],
    up: [f64; 3],
    velocity: [f64; 3],
    frame: Frame,
    motion: CameraMotion,
    #[serde(rename = "keyframe")]
    keyframes: Vec<Keyframe>,
}

impl Default for CameraFields {
    fn default() -> Self {
        let c = CameraSettings::default();
        CameraFields {
            position: None,
            distance: None,
            inclination_deg: None,
            azimuth_deg: None,
            time: c.time,
            look_at: c.look_at,
            up: c.up,
            velocity: c.velocity,
            frame: c.frame,
            motion: c.motion,
            keyframes: c.keyframes,
        }
    }
}

impl TryFrom<CameraFields> for CameraSettings {
    type Error = String;

    /// `distance = D`, `inclination_deg = i` (from +z, default 90) and `azimuth_deg = az` (from
    /// +x toward +y, default 0) put the camera at `D (sin i cos az, sin i sin az, cos i)`;
    /// giving them and `position` is an error, as are the angles without a distance.
    fn try_from(f: CameraFields) -> Result<Self, String> {
        let position = match (f.position, f.distance) {
            (Some(_), Some(_)) => {
                return Err(
                    "camera.position and camera.distance: give one of them (distance, \
                            inclination_deg and azimuth_deg place the camera instead of position)"
                        .to_owned(),
                )
            }
            (Some(p), None) => {
                if f.inclination_deg.is_some() || f.azimuth_deg.is_some() {
                    return Err("camera.inclination_deg and camera.azimuth_deg go with \
                                camera.distance, not with camera.position"
                        .to_owned());
                }
                p
            }
            (None, Some(d)) => {
                if !(d.is_finite() && d > 0.0) {
                    return Err(format!(
                        "camera.distance = {d}: expected a finite distance above 0"
                    ));
                }
                let i = f.inclination_deg.unwrap_or(90.0);
                if !(0.0..=180.0).contains(&i) {
                    return Err(format!(
                        "camera.inclination_deg = {i}: expected an angle from 0 to 180 degrees \
                         (from +z)"
                    ));
                }
                let az = f.azimuth_deg.unwrap_or(0.0);
                if !az.is_finite() {
                    return Err(format!(
                        "camera.azimuth_deg = {az}: expected a finite angle in degrees"
                    ));
                }
                let (i, az) = (i.to_radians(), az.to_radians());
                [d * i.sin() * az.cos(), d * i.sin() * az.sin(), d * i.cos()]
            }
            (None, None) => {
                if f.inclination_deg.is_some() || f.azimuth_deg.is_some() {
                    return Err("camera.inclination_deg and camera.azimuth_deg need \
                                camera.distance"
                        .to_owned());
                }
                CameraSettings::default().position
            }
        };
        Ok(CameraSettings {
            position,
            time: f.time,
            look_at: f.look_at,
            up: f.up,
            velocity: f.velocity,
            frame: f.frame,
            motion: f.motion,
            keyframes: f.keyframes,
        })
    }
}

impl Default for CameraSettings {
    fn default() -> Self {
        CameraSettings {
            position: [100.0, 0.0, 0.0],
            time: 0.0,
            look_at: [0.0; 3],
            up: [0.0, 0.0, 1.0],
            velocity: [0.0; 3],
            frame: Frame::Static,
            motion: CameraMotion::Fixed,
            keyframes: Vec::new(),
        }
    }
}

/// One `[[black_hole]]`. Its worldline ([`BlackHole::motion`]) is `orbit` if given, otherwise
/// `position + velocity t`; at the origin and at rest when neither is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlackHole {
    /// Mass `M` (default 1).
    pub mass: f64,
    /// Dimensionless spin `a/M`, `0 <= spin < 1` (default 0).
    pub spin: f64,
    /// Direction of the spin in the hole's rest frame, normalised when used
    /// ([`BlackHole::spin_direction`]; default 0, 0, 1).
    pub spin_axis: [f64; 3],
    /// Centre at `t = 0` (`None`: the origin). Not with `orbit`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// Uniform 3-velocity in units of c, `|velocity| < 1` (`None`: at rest). Not with `orbit`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// A circular orbit, instead of `position` and `velocity`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<Orbit>,
}

impl Default for BlackHole {
    fn default() -> Self {
        BlackHole {
            mass: 1.0,
            spin: 0.0,
            spin_axis: [0.0, 0.0, 1.0],
            position: None,
            velocity: None,
            orbit: None,
        }
    }
}

fn plus_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// `black_hole.orbit`: the circle `center + radius (cos(omega t + phase) e1 + sin(omega t +
/// phase) e2)`, `phase = phase_deg` in radians, in the plane normal to `axis` with the in-plane
/// pair of [`worldline::orbit_plane`] (for `axis` +z: `e1` = +x, `e2` = +y, counter-clockwise
/// seen from +z for `omega > 0`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    /// The circle's centre (default 0, 0, 0).
    #[serde(default)]
    pub center: [f64; 3],
    /// The circle's radius, `>= 0` (required).
    pub radius: f64,
    /// Angular velocity in radians per unit coordinate time, `|omega| radius < 1` (required).
    pub omega: f64,
    /// The angle at `t = 0` in degrees, from `e1` toward `e2` (default 0).
    #[serde(default)]
    pub phase_deg: f64,
    /// Normal of the orbit's plane; the hole goes counter-clockwise about it for `omega > 0`
    /// (default 0, 0, 1).
    #[serde(default = "plus_z")]
    pub axis: [f64; 3],
}

impl Default for Orbit {
    /// A circle of radius 0 about the origin: at rest there.
    fn default() -> Self {
        Orbit {
            center: [0.0; 3],
            radius: 0.0,
            omega: 0.0,
            phase_deg: 0.0,
            axis: plus_z(),
        }
    }
}

impl BlackHole {
    /// A hole of mass `mass` and spin `spin` about +z, at rest at `position`.
    pub fn at_rest(mass: f64, spin: f64, position: [f64; 3]) -> BlackHole {
        BlackHole {
            mass,
            spin,
            position: Some(position),
            ..BlackHole::default()
        }
    }

    /// The worldline: [`Motion::Orbit`] with `orbit`, [`Motion::Uniform`] with a nonzero
    /// `velocity`, [`Motion::Rest`] otherwise (a missing `position` is the origin).
    pub fn motion(&self) -> Motion {
        if let Some(o) = &self.orbit {
            return Motion::orbit(o.center, o.radius, o.omega, o.phase_deg, &o.axis);
        }
        let position = self.position.unwrap_or([0.0; 3]);
        match self.velocity {
            Some(velocity) if velocity.iter().any(|&v| v != 0.0) => {
                Motion::Uniform { position, velocity }
            }
            _ => Motion::Rest { position },
        }
    }

    /// The centre at coordinate time `t` ([`BlackHole::motion`]); for a hole at rest its
    /// `position` (or the origin), bit for bit.
    pub fn position_at(&self, t: f64) -> [f64; 3] {
        self.motion().position(t)
    }

    /// `spin_axis` normalised (+z for a zero or non-finite one, which validation rejects).
    pub fn spin_direction(&self) -> [f64; 3] {
        worldline::normalise(&self.spin_axis).unwrap_or(plus_z())
    }

    /// The outer horizon's radius `M (1 + sqrt(1 - spin²))`.
    pub fn horizon_radius(&self) -> f64 {
        self.mass * (1.0 + (1.0 - self.spin * self.spin).sqrt())
    }
}

/// `[sky]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkySettings {
    /// An equirectangular PNG or JPEG; relative paths are relative to the scene file. `None`: the
    /// built-in procedural sky.
    pub image: Option<PathBuf>,
}

/// `[integrator]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorSettings {
    /// Error target of the adaptive step (default 1e-8).
    pub tolerance: f64,
    /// Steps after which a ray is undecided (default 100000).
    pub max_steps: u64,
    /// Radius of the escape sphere about the hole (default max(1000 M, 10 x the camera's distance)).
    pub escape_radius: Option<f64>,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            tolerance: 1e-8,
            max_steps: 100_000,
            escape_radius: None,
        }
    }
}

/// `[effects]`; lensing is always on.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Effects {
    /// Track the frequency shift `g = nu_observed / nu_emitted` of each ray and shift the sky's
    /// colour and brightness by it ([`crate::effects`]).
    pub redshift: bool,
    /// Trace each pixel's thin ray bundle (geodesic deviation, the Riemann kernel) and show the
    /// sky averaged over the pixel's footprint, so point sources are magnified
    /// ([`crate::bundle`], [`crate::effects`]).
    pub intensity: bool,
}

/// A scene that cannot be rendered. Each message names the field, the value and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneError {
    /// The scene file could not be read.
    Read {
        /// The scene file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The scene file is not valid TOML for a scene (syntax, unknown field, wrong type).
    Parse {
        /// The scene file, if any.
        path: Option<PathBuf>,
        /// The TOML parser's message, which points at the offending key.
        message: String,
    },
    /// A field has a value outside what is allowed.
    Invalid {
        /// Dotted field name, e.g. `black_hole[0].spin`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A field asks for something the renderer cannot do yet.
    Unsupported {
        /// Dotted field name.
        field: String,
        /// What is missing.
        reason: String,
    },
    /// `sky.image` cannot be read or decoded.
    Sky {
        /// The image path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The `[metric]` file cannot be read, compiled or given its parameters.
    Metric {
        /// `metric.file` as resolved.
        file: String,
        /// Why: errors in the file are located as `file:line:col: error: ...` with the line
        /// and a caret, as `metricgen` prints them.
        message: String,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Read { path, reason } => {
                write!(f, "cannot read scene `{}`: {reason}", path.display())
            }
            SceneError::Parse {
                path: Some(p),
                message,
            } => write!(f, "invalid scene `{}`: {message}", p.display()),
            SceneError::Parse {
                path: None,
                message,
            } => write!(f, "invalid scene: {message}"),
            SceneError::Invalid {
                field,
                value,
                allowed,
            } => write!(f, "invalid `{field}` = {value}: {allowed}"),
            SceneError::Unsupported { field, reason } => {
                write!(f, "`{field}` is not supported yet: {reason}")
            }
            SceneError::Sky { path, reason } => {
                write!(
                    f,
                    "cannot use `sky.image` = {:?}: {reason}",
                    path.display().to_string()
                )
            }
            SceneError::Metric { file, message } if message.contains('\n') => {
                write!(f, "cannot use `metric.file` = {file:?}:\n{message}")
            }
            SceneError::Metric { file, message } => {
                write!(f, "cannot use `metric.file` = {file:?}: {message}")
            }
        }
    }
}

impl std::error::Error for SceneError {}

/// The largest `integrator.tolerance`: above it the adaptive steps are so long that rays skip
/// past the photon sphere and the shadow falls apart.
pub const MAX_TOLERANCE: f64 = 1e-2;

/// The largest `integrator.max_steps` (100 times the default).
pub const MAX_STEPS: u64 = 10_000_000;

/// The most pixels an image may have in all (`image.width` x `image.height`).
pub const MAX_PIXELS: u64 = 1 << 26;

fn invalid(
    field: impl Into<String>,
    value: impl fmt::Debug,
    allowed: impl Into<String>,
) -> SceneError {
    SceneError::Invalid {
        field: field.into(),
        value: format!("{value:?}"),
        allowed: allowed.into(),
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn finite3(field: &str, v: &[f64; 3]) -> Result<(), SceneError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, v, "expected three finite numbers"))
    }
}

/// The checks of one hole's `spin_axis`, `position`, `velocity` and `orbit`.
fn check_worldline(i: usize, bh: &BlackHole) -> Result<(), SceneError> {
    let field = |name: &str| format!("black_hole[{i}].{name}");
    if worldline::normalise(&bh.spin_axis).is_none() {
        return Err(invalid(
            field("spin_axis"),
            bh.spin_axis,
            "expected a nonzero direction of three finite numbers",
        ));
    }
    if let Some(p) = &bh.position {
        finite3(&field("position"), p)?;
    }
    if let Some(v) = &bh.velocity {
        finite3(&field("velocity"), v)?;
        let speed = norm(v);
        if speed >= 1.0 {
            return Err(invalid(
                field("velocity"),
                v,
                format!("expected a speed below 1 (units of c); its length is {speed}"),
            ));
        }
    }
    let Some(o) = &bh.orbit else {
        return Ok(());
    };
    for (name, given) in [("position", bh.position), ("velocity", bh.velocity)] {
        if let Some(v) = given {
            return Err(invalid(
                field(name),
                v,
                "expected no position or velocity with an orbit: the orbit's center, radius, \
                 omega and phase_deg place the hole at every time",
            ));
        }
    }
    finite3(&field("orbit.center"), &o.center)?;
    if !(o.radius >= 0.0 && o.radius.is_finite()) {
        return Err(invalid(
            field("orbit.radius"),
            o.radius,
            "expected a finite radius >= 0",
        ));
    }
    if !o.omega.is_finite() {
        return Err(invalid(
            field("orbit.omega"),
            o.omega,
            "expected a finite angular velocity (radians per unit time)",
        ));
    }
    if !o.phase_deg.is_finite() {
        return Err(invalid(
            field("orbit.phase_deg"),
            o.phase_deg,
            "expected a finite angle in degrees",
        ));
    }
    if worldline::normalise(&o.axis).is_none() {
        return Err(invalid(
            field("orbit.axis"),
            o.axis,
            "expected a nonzero direction of three finite numbers",
        ));
    }
    let speed = o.omega.abs() * o.radius;
    if speed >= 1.0 {
        return Err(invalid(
            field("orbit.omega"),
            o.omega,
            format!(
                "expected |omega| < 1 / radius = {} so that the orbital speed |omega| radius \
                 stays below 1 (units of c); it is {speed}",
                1.0 / o.radius
            ),
        ));
    }
    Ok(())
}

impl Scene {
    /// Parses scene TOML. Relative `sky.image` paths stay as written (see [`Scene::from_file`]).
    pub fn from_toml(text: &str) -> Result<Scene, SceneError> {
        toml::from_str(text).map_err(|e| SceneError::Parse {
            path: None,
            message: e.to_string(),
        })
    }

    /// Reads, parses and validates a scene file; `sky.image` is resolved relative to its folder.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
        let mut scene = Scene::from_toml(&text).map_err(|e| match e {
            SceneError::Parse { message, .. } => SceneError::Parse {
                path: Some(path.to_owned()),
                message,
            },
            other => other,
        })?;
        if let Some(img) = &scene.sky.image {
            if img.is_relative() {
                let base = path.parent().unwrap_or(Path::new(""));
                scene.sky.image = Some(base.join(img));
            }
        }
        if let Some(m) = &mut scene.metric {
            m.resolve_relative_to(path.parent().unwrap_or(Path::new("")));
        }
        scene.validate()?;
        Ok(scene)
    }

    /// The built-in scene `render` draws without a scene file: a Kerr hole (mass 1, spin 0.9)
    /// seen from 30 M, 6 degrees above the equator, 512 x 512 pinhole with a 60 degree field of
    /// view, procedural sky.
    pub fn builtin() -> Scene {
        let inc = 84f64.to_radians();
        Scene {
            image: ImageSettings {
                fov_deg: 60.0,
                ..ImageSettings::default()
            },
            camera: CameraSettings {
                position: [30.0 * inc.sin(), 0.0, 30.0 * inc.cos()],
                ..CameraSettings::default()
            },
            black_holes: vec![BlackHole::at_rest(1.0, 0.9, [0.0; 3])],
            ..Scene::default()
        }
    }

    /// The escape radius, [`Scene::escape_sphere`]'s second half.
    pub fn escape_radius(&self) -> f64 {
        self.escape_sphere().1
    }

    /// The escape sphere `(centre, radius)`.
    ///
    /// The centre is the holes' centre of mass at the camera's time,
    /// `sum_i M_i x_i(camera.time) / sum_i M_i` (the origin without holes; for one hole its
    /// position there, bit for bit). The radius is `integrator.escape_radius` if given, else
    /// `max(1000 M, 10 d, 1.5 R_min)` with `M` the total mass, `d` the camera's distance from
    /// the centre and `R_min` the largest of the holes' [`Motion::min_escape_radius`] (the
    /// smallest radius that holds the hole's worldline over the coordinate time `radius + d` a
    /// ray traced back from the camera takes to leave; 0 for one hole at rest). Without holes
    /// the radius is 1000 (flat space does not use it).
    pub fn escape_sphere(&self) -> ([f64; 3], f64) {
        let centre = self.mass_centre();
        let radius = match self.integrator.escape_radius {
            Some(r) => r,
            None if self.black_holes.is_empty() => 1000.0,
            None => {
                let mass: f64 = self.black_holes.iter().map(|bh| bh.mass).sum();
                let d = self.camera_distance(&centre);
                let (r_min, _) = self.worldline_radius(&centre);
                (1000.0 * mass).max(10.0 * d).max(1.5 * r_min)
            }
        };
        (centre, radius)
    }

    /// The holes' centre of mass at the camera's time (see [`Scene::escape_sphere`]).
    fn mass_centre(&self) -> [f64; 3] {
        let t = self.camera.time;
        let mass: f64 = self.black_holes.iter().map(|bh| bh.mass).sum();
        let mut holes = self.black_holes.iter().map(|bh| {
            let w = bh.mass / mass; // exactly 1 for a single hole
            bh.position_at(t).map(|x| w * x)
        });
        match holes.next() {
            None => [0.0; 3],
            Some(first) => holes.fold(first, |c, p| [c[0] + p[0], c[1] + p[1], c[2] + p[2]]),
        }
    }

    /// The camera's distance from `centre`.
    fn camera_distance(&self, centre: &[f64; 3]) -> f64 {
        let c = &self.camera.position;
        norm(&[c[0] - centre[0], c[1] - centre[1], c[2] - centre[2]])
    }

    /// The largest [`Motion::min_escape_radius`] of the holes about `centre` and the index of
    /// the hole that sets it (`(0, None)` without holes).
    fn worldline_radius(&self, centre: &[f64; 3]) -> (f64, Option<usize>) {
        let d = self.camera_distance(centre);
        let mut out = (0.0, None);
        for (i, bh) in self.black_holes.iter().enumerate() {
            let r = bh.motion().min_escape_radius(centre, self.camera.time, d);
            if out.1.is_none() || r > out.0 {
                out = (r, Some(i));
            }
        }
        out
    }

    /// The effects asked for, as named in the summary.
    pub fn effect_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.effects.redshift {
            out.push("redshift".to_owned());
        }
        if self.effects.intensity {
            out.push("intensity".to_owned());
        }
        out
    }

    /// Checks every field that can be judged without the metric, those of `[animation]` and
    /// the camera's keyframes and of every frame's own scene ([`Scene::frame`]), then
    /// [`Scene::check_supported`].
    pub fn validate(&self) -> Result<(), SceneError> {
        crate::runtime_metric::check(self)?;
        self.check_values()?;
        self.check_animation()?;
        self.check_supported()
    }

    /// Rejects what the scene format describes but the renderer does not draw: more than
    /// [`MAX_HOLES`] holes, and the intensity effect with several holes (it needs the Riemann
    /// tensor, which the superposition's terms do not carry). Called by [`Scene::validate`]
    /// after every value was checked.
    pub fn check_supported(&self) -> Result<(), SceneError> {
        let n = self.black_holes.len();
        if n > MAX_HOLES {
            return Err(invalid(
                "black_hole",
                format!("{n} holes"),
                format!("expected at most {MAX_HOLES} [[black_hole]]"),
            ));
        }
        let pair = match self.black_holes.as_slice() {
            [a, b] => crate::holes::PairKernel::of(a, b).is_some(),
            _ => false,
        };
        if n > 1 && !pair && self.effects.intensity {
            return Err(SceneError::Unsupported {
                field: "effects.intensity".to_owned(),
                reason: "the intensity effect needs the Riemann tensor, and the sum of several \
                         holes' metrics is built from their first derivatives only; it works \
                         with one hole, or with two at rest whose spins are along +z (or zero)"
                    .to_owned(),
            });
        }
        Ok(())
    }

    /// Every check of [`Scene::validate`] but [`Scene::check_supported`] and those of the
    /// animation.
    fn check_values(&self) -> Result<(), SceneError> {
        let im = &self.image;
        for (field, v) in [("image.width", im.width), ("image.height", im.height)] {
            if v == 0 || v > 1 << 15 {
                return Err(invalid(field, v, "expected a pixel count from 1 to 32768"));
            }
        }
        let pixels = u64::from(im.width) * u64::from(im.height);
        if pixels > MAX_PIXELS {
            return Err(invalid(
                "image",
                format!("{} x {}", im.width, im.height),
                format!(
                    "expected at most {MAX_PIXELS} pixels in all (8192 x 8192); this is {pixels}"
                ),
            ));
        }
        if !(im.fov_deg > 0.0 && im.fov_deg < 180.0) {
            return Err(invalid(
                "image.fov_deg",
                im.fov_deg,
                "expected 0 < fov_deg < 180 (degrees)",
            ));
        }

        let cam = &self.camera;
        finite3("camera.position", &cam.position)?;
        finite3("camera.look_at", &cam.look_at)?;
        finite3("camera.up", &cam.up)?;
        finite3("camera.velocity", &cam.velocity)?;
        if !cam.time.is_finite() {
            return Err(invalid("camera.time", cam.time, "expected a finite time"));
        }
        let fwd = [
            cam.look_at[0] - cam.position[0],
            cam.look_at[1] - cam.position[1],
            cam.look_at[2] - cam.position[2],
        ];
        if norm(&fwd) == 0.0 {
            return Err(invalid(
                "camera.look_at",
                cam.look_at,
                "expected a point other than camera.position",
            ));
        }
        let up = &cam.up;
        let cross = [
            fwd[1] * up[2] - fwd[2] * up[1],
            fwd[2] * up[0] - fwd[0] * up[2],
            fwd[0] * up[1] - fwd[1] * up[0],
        ];
        if norm(&cross) <= 1e-9 * norm(&fwd) * norm(up) {
            return Err(invalid(
                "camera.up",
                cam.up,
                "expected a direction not parallel to look_at - position",
            ));
        }
        let speed = norm(&cam.velocity);
        if speed >= 1.0 {
            return Err(invalid(
                "camera.velocity",
                cam.velocity,
                format!("expected a speed below 1 (units of c); its length is {speed}"),
            ));
        }

        for (i, bh) in self.black_holes.iter().enumerate() {
            if !(bh.mass > 0.0 && bh.mass.is_finite()) {
                return Err(invalid(
                    format!("black_hole[{i}].mass"),
                    bh.mass,
                    "expected a finite mass > 0",
                ));
            }
            if !(bh.spin >= 0.0 && bh.spin < 1.0) {
                return Err(invalid(
                    format!("black_hole[{i}].spin"),
                    bh.spin,
                    "expected 0 <= spin < 1 (spin is a/M)",
                ));
            }
            check_worldline(i, bh)?;
        }

        let ig = &self.integrator;
        if !(ig.tolerance > 0.0 && ig.tolerance <= MAX_TOLERANCE) {
            return Err(invalid(
                "integrator.tolerance",
                ig.tolerance,
                "expected 0 < tolerance <= 0.01 (larger steps lose the shadow)",
            ));
        }
        if ig.max_steps == 0 || ig.max_steps > MAX_STEPS {
            return Err(invalid(
                "integrator.max_steps",
                ig.max_steps,
                format!("expected 1 to {MAX_STEPS} steps"),
            ));
        }
        if let Some(r) = ig.escape_radius {
            if !(r > 0.0 && r.is_finite()) {
                return Err(invalid(
                    "integrator.escape_radius",
                    r,
                    "expected a finite radius > 0",
                ));
            }
            for (i, bh) in self.black_holes.iter().enumerate() {
                let horizon = bh.horizon_radius();
                if r <= horizon {
                    return Err(invalid(
                        "integrator.escape_radius",
                        r,
                        format!(
                            "expected more than the horizon radius of black_hole[{i}] ({horizon})"
                        ),
                    ));
                }
            }
            if !self.black_holes.is_empty() {
                let (centre, _) = self.escape_sphere();
                let d = self.camera_distance(&centre);
                let (r_min, hole) = self.worldline_radius(&centre);
                if r <= r_min {
                    let i = hole.unwrap_or(0);
                    return Err(invalid(
                        "integrator.escape_radius",
                        r,
                        format!(
                            "expected more than {r_min}, the smallest radius about the holes' \
                             centre of mass {centre:?} that holds black_hole[{i}] for the \
                             coordinate time radius + d a ray takes to leave the sphere (d = \
                             {d}, the camera's distance from that centre)"
                        ),
                    ));
                }
                if r <= d {
                    return Err(invalid(
                        "integrator.escape_radius",
                        r,
                        format!(
                            "expected more than the camera's distance from the escape sphere's \
                             centre, the holes' centre of mass ({d})"
                        ),
                    ));
                }
            }
        }

        Ok(())
    }
}

#[cfg(test)]
mod tests;
