//! `[animation]`, `camera.motion` and `[[camera.keyframe]]`: the camera of each frame of an
//! animated scene.
//!
//! Invariant: [`Scene::frame`] of a validated scene gives, for every frame `k` from 0 to
//! `frames - 1`, a scene of one frame (no `[animation]`, `motion = "fixed"`, no keyframes) that
//! passed every check of [`Scene::validate`] that needs no metric; frame `k` is rendered as
//! that scene, so it is bit for bit the picture of a scene file with those camera fields. The
//! camera's motion is decided in [`Scene::frame`] alone: `"fixed"` shifts the event by `dt` in
//! coordinate time per frame, `"keyframes"` also interpolates the keyframed fields linearly in
//! the frame number, and `"geodesic"` (free fall) follows the camera's timelike geodesic
//! ([`crate::freefall`]), each frame taken with the transported camera.

use super::{finite3, invalid, norm, Scene, SceneError};
use crate::freefall::FrameCamera;
use serde::{Deserialize, Serialize};

/// The most frames an animation may have.
pub const MAX_FRAMES: u32 = 100_000;

/// The largest `animation.fps` (a GIF counts its frame delays in hundredths of a second).
pub const MAX_FPS: f64 = 100.0;

/// `[animation]`; a scene without it is one picture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnimationSettings {
    /// Frames, 1 to [`MAX_FRAMES`] (default 1).
    pub frames: u32,
    /// Coordinate time between frames (default 1); with `motion = "geodesic"` the camera's
    /// proper time.
    pub dt: f64,
    /// Playback rate of an assembled movie in frames per second, `0 < fps <= 100` (default 24).
    pub fps: f64,
}

impl Default for AnimationSettings {
    fn default() -> Self {
        AnimationSettings {
            frames: 1,
            dt: 1.0,
            fps: 24.0,
        }
    }
}

/// `camera.motion`: how the camera moves from frame to frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraMotion {
    /// The same place, look and velocity; the event `dt` later in coordinate time each frame.
    #[default]
    Fixed,
    /// Free fall along the timelike geodesic through the first frame's event, the axes
    /// parallel-transported; frame `k` at proper time `k dt`.
    Geodesic,
    /// As `Fixed`, with the fields of `[[camera.keyframe]]` interpolated in the frame number.
    Keyframes,
}

impl CameraMotion {
    fn name(self) -> &'static str {
        match self {
            CameraMotion::Fixed => "fixed",
            CameraMotion::Geodesic => "geodesic",
            CameraMotion::Keyframes => "keyframes",
        }
    }
}

/// One `[[camera.keyframe]]`: the camera fields it gives at frame `frame`. A field no keyframe
/// gives keeps its `[camera]` (or, for `fov_deg`, `[image]`) value in every frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// The frame number, from 0 to `animation.frames - 1` (required).
    pub frame: u32,
    /// `camera.position` at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// `camera.look_at` at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<[f64; 3]>,
    /// `camera.up` at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<[f64; 3]>,
    /// `camera.velocity` at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// `image.fov_deg` at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov_deg: Option<f64>,
}

/// One frame of an animated scene ([`Scene::frame`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameScene {
    /// The frame number.
    pub frame: u32,
    /// The frame as a scene of its own: one picture, `motion = "fixed"`, no keyframes.
    pub scene: Scene,
    /// The camera's proper time since frame 0 (0 unless the camera falls freely).
    pub proper_time: f64,
}

/// The value at frame `k` of a field given by some keyframes, `(frame, value)` in increasing
/// frame order: linear between the two keyframes around `k`, the nearest one's value before
/// the first and after the last, a keyframe's own value bit for bit at its frame. `None` when
/// no keyframe gives the field.
fn interpolate<const N: usize>(keys: &[(u32, [f64; N])], k: u32) -> Option<[f64; N]> {
    let after = keys.iter().position(|&(f, _)| f >= k);
    match after {
        None => keys.last().map(|&(_, v)| v),
        Some(0) => Some(keys[0].1),
        Some(i) if keys[i].0 == k => Some(keys[i].1),
        Some(i) => {
            let ((f0, a), (f1, b)) = (keys[i - 1], keys[i]);
            let s = f64::from(k - f0) / f64::from(f1 - f0);
            Some(std::array::from_fn(|c| a[c] + (b[c] - a[c]) * s))
        }
    }
}

impl SceneError {
    /// The error with `at frame k` added to what it says is allowed (for the checks and camera
    /// of one frame of an animated scene).
    pub fn at_frame(self, k: u32) -> SceneError {
        match self {
            SceneError::Invalid {
                field,
                value,
                allowed,
            } => SceneError::Invalid {
                field,
                value,
                allowed: format!("{allowed} (at frame {k})"),
            },
            SceneError::Unsupported { field, reason } => SceneError::Unsupported {
                field,
                reason: format!("{reason} (at frame {k})"),
            },
            other => other,
        }
    }
}

impl Scene {
    /// Whether the scene has `[animation]`: its outputs are then numbered per frame.
    pub fn is_animated(&self) -> bool {
        self.animation.is_some()
    }

    /// `animation.frames`, 1 without `[animation]`.
    pub fn frame_count(&self) -> u32 {
        self.animation.as_ref().map_or(1, |a| a.frames)
    }

    /// `animation.fps`, 24 without `[animation]`.
    pub fn fps(&self) -> f64 {
        self.animation
            .as_ref()
            .map_or(AnimationSettings::default().fps, |a| a.fps)
    }

    /// Frame `k` as a scene of its own (see the module's invariant). With `motion = "fixed"`
    /// the camera's time is `time + k dt` and nothing else changes (frame 0 is the scene as
    /// given); with `"keyframes"` each keyframed field is also [`interpolate`]d at `k`; with
    /// `"geodesic"` the frame is taken with the falling camera at proper time `k dt`
    /// ([`Scene::camera_frame`], its event also written into `camera.time` and
    /// `camera.position`). Errors: `k` not below `frames` (naming `frame`), and a falling
    /// camera that enters a horizon by frame `k` (naming `animation.frames`: a camera inside a
    /// horizon is not supported).
    pub fn frame(&self, k: u32) -> Result<FrameScene, SceneError> {
        let fall = match self.camera.motion {
            CameraMotion::Geodesic if k < self.frame_count() => self.geodesic_frames(k + 1)?.pop(),
            _ => None,
        };
        self.frame_with(k, fall)
    }

    /// The freely falling camera's first `frames` frames ([`crate::freefall::scene_path`]
    /// from the scene's camera, `animation.dt` apart in proper time); an error naming
    /// `animation.frames` when the camera enters a horizon (or stops otherwise) before the
    /// last of them.
    fn geodesic_frames(&self, frames: u32) -> Result<Vec<FrameCamera>, SceneError> {
        let mut first = self.clone();
        first.animation = None;
        first.camera.motion = CameraMotion::Fixed;
        first.camera.keyframes = Vec::new();
        first.camera_frame = None;
        let dt = self.animation.as_ref().map_or(1.0, |a| a.dt);
        let path = crate::freefall::scene_path(&first, dt, frames as usize)?;
        if let Some(stop) = path.stop {
            return Err(SceneError::Unsupported {
                field: "animation.frames".to_owned(),
                reason: format!(
                    "{stop}; render frames before it (at most animation.frames = {})",
                    stop.frame
                ),
            });
        }
        Ok(path.frames)
    }

    /// [`Scene::frame`] with the freely falling camera's frame `fall` (for `"geodesic"`).
    fn frame_with(&self, k: u32, fall: Option<FrameCamera>) -> Result<FrameScene, SceneError> {
        let frames = self.frame_count();
        if k >= frames {
            return Err(invalid(
                "frame",
                k,
                format!(
                    "expected a frame from 0 to {} (animation.frames)",
                    frames - 1
                ),
            ));
        }
        let dt = self.animation.as_ref().map_or(0.0, |a| a.dt);
        let mut scene = self.clone();
        scene.animation = None;
        scene.camera.keyframes = Vec::new();
        scene.camera.motion = CameraMotion::Fixed;
        if k > 0 {
            scene.camera.time = self.camera.time + f64::from(k) * dt;
        }
        match self.camera.motion {
            CameraMotion::Fixed => {}
            CameraMotion::Keyframes => {
                let keys = &self.camera.keyframes;
                let field = |get: fn(&Keyframe) -> Option<[f64; 3]>| {
                    let given: Vec<(u32, [f64; 3])> = keys
                        .iter()
                        .filter_map(|kf| get(kf).map(|v| (kf.frame, v)))
                        .collect();
                    interpolate(&given, k)
                };
                let cam = &mut scene.camera;
                cam.position = field(|kf| kf.position).unwrap_or(cam.position);
                cam.look_at = field(|kf| kf.look_at).unwrap_or(cam.look_at);
                cam.up = field(|kf| kf.up).unwrap_or(cam.up);
                cam.velocity = field(|kf| kf.velocity).unwrap_or(cam.velocity);
                let fov: Vec<(u32, [f64; 1])> = keys
                    .iter()
                    .filter_map(|kf| kf.fov_deg.map(|v| (kf.frame, [v])))
                    .collect();
                if let Some([f]) = interpolate(&fov, k) {
                    scene.image.fov_deg = f;
                }
            }
            CameraMotion::Geodesic => {
                let Some(fall) = fall else {
                    return Err(SceneError::Unsupported {
                        field: "camera.motion".to_owned(),
                        reason: format!("the freely falling camera has no frame {k}"),
                    });
                };
                let x = fall.camera.x;
                scene.camera.time = x[0];
                scene.camera.position = [x[1], x[2], x[3]];
                scene.camera_frame = Some(fall.camera);
                return Ok(FrameScene {
                    frame: k,
                    scene,
                    proper_time: fall.proper_time,
                });
            }
        }
        Ok(FrameScene {
            frame: k,
            scene,
            proper_time: 0.0,
        })
    }

    /// The checks of `[animation]` and `[[camera.keyframe]]`, then those of every frame's own
    /// scene ([`Scene::frame`]); called by [`Scene::validate`] after the scene's own values.
    pub(super) fn check_animation(&self) -> Result<(), SceneError> {
        if let Some(a) = &self.animation {
            if a.frames == 0 || a.frames > MAX_FRAMES {
                return Err(invalid(
                    "animation.frames",
                    a.frames,
                    format!("expected 1 to {MAX_FRAMES} frames"),
                ));
            }
            if !a.dt.is_finite() {
                return Err(invalid(
                    "animation.dt",
                    a.dt,
                    "expected a finite time between frames",
                ));
            }
            if !(a.fps > 0.0 && a.fps <= MAX_FPS) {
                return Err(invalid(
                    "animation.fps",
                    a.fps,
                    format!("expected 0 < fps <= {MAX_FPS} (frames per second)"),
                ));
            }
        }
        self.check_keyframes()?;
        if !self.is_animated() && self.camera.motion == CameraMotion::Fixed {
            return Ok(());
        }
        // A falling camera's worldline once for all frames.
        let mut fall = match self.camera.motion {
            CameraMotion::Geodesic => self.geodesic_frames(self.frame_count())?,
            _ => Vec::new(),
        }
        .into_iter();
        for k in 0..self.frame_count() {
            let frame = self.frame_with(k, fall.next())?;
            frame.scene.check_values().map_err(|e| e.at_frame(k))?;
        }
        Ok(())
    }

    /// `camera.keyframe` is given exactly with `motion = "keyframes"`, each in range, in
    /// increasing frame order, with finite vectors, a velocity below 1 and a field of view
    /// between 0 and 180 degrees.
    fn check_keyframes(&self) -> Result<(), SceneError> {
        let cam = &self.camera;
        let keys = &cam.keyframes;
        match (cam.motion, keys.is_empty()) {
            (CameraMotion::Keyframes, true) => {
                return Err(invalid(
                    "camera.keyframe",
                    "none",
                    "expected at least one [[camera.keyframe]] with motion = \"keyframes\"",
                ))
            }
            (CameraMotion::Keyframes, false) | (_, true) => {}
            (motion, false) => {
                return Err(invalid(
                    "camera.keyframe",
                    format!("{} keyframes", keys.len()),
                    format!(
                        "expected keyframes only with camera.motion = \"keyframes\" (it is \"{}\")",
                        motion.name()
                    ),
                ))
            }
        }
        let frames = self.frame_count();
        for (i, kf) in keys.iter().enumerate() {
            let field = |name: &str| format!("camera.keyframe[{i}].{name}");
            if kf.frame >= frames {
                return Err(invalid(
                    field("frame"),
                    kf.frame,
                    format!(
                        "expected a frame from 0 to {} (animation.frames = {frames})",
                        frames - 1
                    ),
                ));
            }
            if i > 0 && kf.frame <= keys[i - 1].frame {
                return Err(invalid(
                    field("frame"),
                    kf.frame,
                    format!(
                        "expected keyframes in increasing frame order: more than frame {} of \
                         camera.keyframe[{}]",
                        keys[i - 1].frame,
                        i - 1
                    ),
                ));
            }
            for (name, v) in [
                ("position", &kf.position),
                ("look_at", &kf.look_at),
                ("up", &kf.up),
                ("velocity", &kf.velocity),
            ] {
                if let Some(v) = v {
                    finite3(&field(name), v)?;
                }
            }
            if let Some(v) = &kf.velocity {
                let speed = norm(v);
                if speed >= 1.0 {
                    return Err(invalid(
                        field("velocity"),
                        v,
                        format!("expected a speed below 1 (units of c); its length is {speed}"),
                    ));
                }
            }
            if let Some(f) = kf.fov_deg {
                if !(f > 0.0 && f < 180.0) {
                    return Err(invalid(
                        field("fov_deg"),
                        f,
                        "expected 0 < fov_deg < 180 (degrees)",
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
    fn interpolation_is_linear_between_keys_and_constant_outside() {
        let keys = [(2, [10.0, 0.0]), (6, [30.0, -4.0])];
        assert_eq!(interpolate(&keys, 0), Some([10.0, 0.0]));
        assert_eq!(interpolate(&keys, 2), Some([10.0, 0.0]));
        assert_eq!(interpolate(&keys, 3), Some([15.0, -1.0]));
        assert_eq!(interpolate(&keys, 4), Some([20.0, -2.0]));
        assert_eq!(interpolate(&keys, 6), Some([30.0, -4.0]));
        assert_eq!(interpolate(&keys, 9), Some([30.0, -4.0]));
        assert_eq!(interpolate::<2>(&[], 3), None);
    }

    fn animated(extra: &str) -> Scene {
        Scene::from_toml(&format!(
            "[animation]\nframes = 5\ndt = 2.0\n[camera]\ntime = 1.0\n{extra}"
        ))
        .unwrap()
    }

    #[test]
    fn fixed_frames_shift_the_time_only() {
        let s = animated("");
        s.validate().unwrap();
        let f = s.frame(3).unwrap();
        assert_eq!(f.scene.camera.time, 7.0);
        assert_eq!(f.scene.camera.position, s.camera.position);
        assert!(f.scene.animation.is_none());
        assert_eq!(s.frame(0).unwrap().scene.camera, s.camera);
        assert!(s.frame(5).is_err());
    }

    #[test]
    fn a_scene_of_one_picture_is_its_own_frame_0() {
        for s in [
            Scene::builtin(),
            Scene::default(),
            animated("").frame(2).unwrap().scene,
        ] {
            assert!(!s.is_animated());
            assert_eq!(s.frame_count(), 1);
            assert_eq!(s.frame(0).unwrap().scene, s);
            assert!(s.frame(1).is_err());
        }
    }

    #[test]
    fn keyframes_fill_the_fields_they_give() {
        let s = animated(
            "motion = \"keyframes\"\n\
             [[camera.keyframe]]\nframe = 1\nposition = [100.0, 0.0, 0.0]\nfov_deg = 60.0\n\
             [[camera.keyframe]]\nframe = 3\nposition = [200.0, 0.0, 10.0]\nfov_deg = 30.0\n",
        );
        s.validate().unwrap();
        let f = s.frame(2).unwrap().scene;
        assert_eq!(f.camera.position, [150.0, 0.0, 5.0]);
        assert_eq!(f.image.fov_deg, 45.0);
        assert_eq!(f.camera.time, 5.0);
        assert_eq!(
            f.camera.up,
            [0.0, 0.0, 1.0],
            "not keyframed: as in [camera]"
        );
        assert_eq!(s.frame(0).unwrap().scene.camera.position, [100.0, 0.0, 0.0]);
        assert_eq!(s.frame(4).unwrap().scene.image.fov_deg, 30.0);
    }

    fn rejects(extra: &str, field: &str, allowed: &str) {
        let e = animated(extra).validate().unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(allowed), "{e}");
    }

    #[test]
    fn bad_animations_and_keyframes_name_the_field() {
        let key = |body: &str| format!("motion = \"keyframes\"\n[[camera.keyframe]]\n{body}\n");
        rejects(&key("frame = 5"), "camera.keyframe[0].frame", "0 to 4");
        rejects(
            &format!("{}[[camera.keyframe]]\nframe = 2\n", key("frame = 2")),
            "camera.keyframe[1].frame",
            "increasing",
        );
        rejects(
            &key("frame = 1\nvelocity = [0.0, 1.0, 0.0]"),
            "camera.keyframe[0].velocity",
            "below 1",
        );
        rejects(
            &key("frame = 1\nfov_deg = 180.0"),
            "camera.keyframe[0].fov_deg",
            "0 < fov_deg < 180",
        );
        rejects(
            &key("frame = 1\nposition = [0.0, 0.0, 0.0]"),
            "camera.look_at",
            "at frame 0",
        );
        rejects("motion = \"keyframes\"", "camera.keyframe", "at least one");
        rejects(
            "[[camera.keyframe]]\nframe = 1",
            "camera.keyframe",
            "motion = \"keyframes\"",
        );
        // A camera dropped from rest at 6 M crosses the horizon at a proper time of about 14 M:
        // frames 5 M apart, the fourth is inside.
        let falls_in = Scene::from_toml(
            "[animation]\nframes = 5\ndt = 5.0\n[camera]\nposition = [6.0, 0.0, 0.0]\n\
             motion = \"geodesic\"\n[[black_hole]]\nmass = 1.0\n",
        )
        .unwrap();
        let e = falls_in.validate().unwrap_err().to_string();
        assert!(
            e.contains("animation.frames") && e.contains("horizon") && e.contains("at most"),
            "{e}"
        );
        assert!(falls_in.frame(2).is_ok());
        assert!(falls_in.frame(3).is_err());
        let mut s = animated("");
        s.animation.as_mut().unwrap().frames = 0;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("animation.frames"));
        s.animation.as_mut().unwrap().frames = 2;
        s.animation.as_mut().unwrap().fps = 0.0;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("animation.fps"));
    }
}
