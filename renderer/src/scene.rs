//! Scenes: the TOML format of `docs/scenes.md`, its
//! defaults and its validation.
//!
//! Invariant: a [`Scene`] that passed [`Scene::validate`] has an image of 1 to 32768 pixels
//! each way and at most [`MAX_PIXELS`] in all, a pinhole field of view strictly between 0 and
//! 180 degrees, a finite camera with `|velocity| < 1`, at most one black hole with `mass > 0`
//! and `0 <= spin < 1`, `0 < tolerance <= 1e-2`, `1 <= max_steps <= 1e7` and an escape radius
//! beyond the horizon and the camera. Checks that need the metric (camera inside the capture
//! region, a static observer inside an ergoregion) are made by [`crate::camera::Camera::new`].
//! Every field is optional; unknown fields are errors, so typos are reported.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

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

/// `[camera]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSettings {
    /// Kerr-Schild Cartesian `x, y, z` at `t = 0` (default 100, 0, 0).
    pub position: [f64; 3],
    /// The point the image centre looks at (default 0, 0, 0).
    pub look_at: [f64; 3],
    /// Roughly up in the image (default 0, 0, 1).
    pub up: [f64; 3],
    /// 3-velocity in units of c relative to the reference observer (default 0, 0, 0).
    pub velocity: [f64; 3],
    /// Reference observer (default "static").
    pub frame: Frame,
}

impl Default for CameraSettings {
    fn default() -> Self {
        CameraSettings {
            position: [100.0, 0.0, 0.0],
            look_at: [0.0; 3],
            up: [0.0, 0.0, 1.0],
            velocity: [0.0; 3],
            frame: Frame::Static,
        }
    }
}

/// One `[[black_hole]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlackHole {
    /// Mass `M` (default 1).
    pub mass: f64,
    /// Dimensionless spin `a/M`, `0 <= spin < 1` (default 0).
    pub spin: f64,
    /// Centre (default 0, 0, 0).
    pub position: [f64; 3],
}

impl Default for BlackHole {
    fn default() -> Self {
        BlackHole {
            mass: 1.0,
            spin: 0.0,
            position: [0.0; 3],
        }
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
            black_holes: vec![BlackHole {
                mass: 1.0,
                spin: 0.9,
                position: [0.0; 3],
            }],
            ..Scene::default()
        }
    }

    /// The escape radius: the given one or `max(1000 M, 10 x the camera's distance from the
    /// hole)` (1000 in flat space, where it is unused).
    pub fn escape_radius(&self) -> f64 {
        if let Some(r) = self.integrator.escape_radius {
            return r;
        }
        match self.black_holes.first() {
            None => 1000.0,
            Some(bh) => (1000.0 * bh.mass).max(10.0 * self.camera_distance(bh)),
        }
    }

    fn camera_distance(&self, bh: &BlackHole) -> f64 {
        let c = &self.camera.position;
        norm(&[
            c[0] - bh.position[0],
            c[1] - bh.position[1],
            c[2] - bh.position[2],
        ])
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

    /// Checks every field that can be judged without the metric.
    pub fn validate(&self) -> Result<(), SceneError> {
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

        if self.black_holes.len() > 1 {
            return Err(invalid(
                "black_hole",
                format!("{} holes", self.black_holes.len()),
                "expected at most one [[black_hole]]: several holes need superposed metrics, not supported yet",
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
            finite3(&format!("black_hole[{i}].position"), &bh.position)?;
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
            if let Some(bh) = self.black_holes.first() {
                let horizon = bh.mass * (1.0 + (1.0 - bh.spin * bh.spin).sqrt());
                if r <= horizon {
                    return Err(invalid(
                        "integrator.escape_radius",
                        r,
                        format!("expected more than the horizon radius ({horizon})"),
                    ));
                }
                let d = self.camera_distance(bh);
                if r <= d {
                    return Err(invalid(
                        "integrator.escape_radius",
                        r,
                        format!("expected more than the camera's distance from the hole ({d})"),
                    ));
                }
            }
        }

        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_scene_is_the_documented_defaults() {
        let s = Scene::from_toml("").unwrap();
        assert_eq!(s, Scene::default());
        assert_eq!(
            (s.image.width, s.image.height, s.image.fov_deg),
            (512, 512, 90.0)
        );
        assert_eq!(s.integrator.tolerance, 1e-8);
        assert_eq!(s.integrator.max_steps, 100_000);
        assert!(s.black_holes.is_empty());
        s.validate().unwrap();
    }

    #[test]
    fn full_scene_parses() {
        let s = Scene::from_toml(
            r#"
            [image]
            width = 64
            height = 32
            projection = "equirectangular"
            fov_deg = 70.0
            [camera]
            position = [0.0, 50.0, 5.0]
            look_at = [0.0, 0.0, 0.0]
            up = [0.0, 0.0, 1.0]
            velocity = [0.1, 0.0, 0.0]
            frame = "normal"
            [[black_hole]]
            mass = 2.0
            spin = 0.5
            position = [1.0, 0.0, 0.0]
            [sky]
            image = "sky.png"
            [integrator]
            tolerance = 1e-7
            max_steps = 5000
            escape_radius = 800.0
            [effects]
            redshift = true
            intensity = false
            "#,
        )
        .unwrap();
        assert_eq!(s.image.projection, Projection::Equirectangular);
        assert_eq!(s.camera.frame, Frame::Normal);
        assert_eq!(
            s.black_holes[0],
            BlackHole {
                mass: 2.0,
                spin: 0.5,
                position: [1.0, 0.0, 0.0]
            }
        );
        assert_eq!(s.escape_radius(), 800.0);
        assert_eq!(s.effect_names(), vec!["redshift"]);
        s.validate().unwrap();
    }

    #[test]
    fn integers_are_accepted_for_numbers() {
        let s = Scene::from_toml("[camera]\nposition = [1, 2, 50]\n[[black_hole]]\nmass = 5\n")
            .unwrap();
        assert_eq!(s.camera.position, [1.0, 2.0, 50.0]);
        assert_eq!(s.black_holes[0].mass, 5.0);
    }

    #[test]
    fn default_escape_radius() {
        let mut s = Scene::builtin();
        assert_eq!(s.escape_radius(), 1000.0);
        s.black_holes[0].mass = 0.01;
        s.camera.position = [0.0, 300.0, 0.0];
        assert_eq!(s.escape_radius(), 3000.0);
    }

    #[test]
    fn typos_are_reported() {
        let e = Scene::from_toml("[image]\nwidht = 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("widht"), "{e}");
        let e = Scene::from_toml("[camera]\nframe = \"still\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("frame") && e.contains("static"), "{e}");
    }
}
