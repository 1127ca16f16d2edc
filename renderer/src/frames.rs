//! The frames of an animated scene: each rendered as a scene of its own
//! ([`Scene::frame`]), their file names, the frame ranges `--frames A..B` picks, and the
//! summary over several frames.
//!
//! Invariant: frame `k` is [`render_scene`] of `scene.frame(k)`, whatever other frames are
//! rendered in the same run, so splitting an animation among runs changes no bit of any frame.

use crate::{render_scene, scene_camera, RenderOptions, RenderOutput, Scene, SceneError, Sky};
use crate::{Camera, Summary};
use serde::Serialize;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One frame's entry in the summary of an animation: its own counts and its camera.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameRecord {
    /// The frame number.
    pub frame: u32,
    /// The camera's event `[t, x, y, z]`.
    pub camera_event: [f64; 4],
    /// The camera's 4-velocity `u^a` in the scene's coordinates.
    pub camera_velocity: [f64; 4],
    /// The camera's proper time since frame 0 (0 unless it falls freely).
    pub proper_time: f64,
    /// The frame's own counts.
    #[serde(flatten)]
    pub summary: Summary,
}

/// The summary of the frames of one run: the totals over them, then each frame's record.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnimationSummary {
    /// Totals over the frames ([`total`]).
    #[serde(flatten)]
    pub total: Summary,
    /// One record per frame, in the order rendered.
    pub frames: Vec<FrameRecord>,
}

impl AnimationSummary {
    /// The summary of `frames`.
    pub fn new(frames: Vec<FrameRecord>) -> AnimationSummary {
        let summaries: Vec<&Summary> = frames.iter().map(|f| &f.summary).collect();
        AnimationSummary {
            total: total(&summaries),
            frames,
        }
    }
}

/// `path` with `_NNNN` (the frame number, at least 4 digits) before its extension:
/// `out.png` becomes `out_0007.png` for frame 7.
pub fn frame_path(path: &Path, k: u32) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(e) => format!("{stem}_{k:04}.{}", e.to_string_lossy()),
        None => format!("{stem}_{k:04}"),
    };
    path.with_file_name(name)
}

/// The frames `A..B` of `--frames A..B` (`A` to `B - 1`) for a scene of `frames` frames;
/// errors say what is allowed.
pub fn parse_range(text: &str, frames: u32) -> Result<Range<u32>, String> {
    let allowed =
        format!("expected A..B, frames A to B - 1, with 0 <= A < B <= {frames} (animation.frames)");
    let bad = || format!("invalid `--frames` = {text:?}: {allowed}");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a < b && b <= frames {
        Ok(a..b)
    } else {
        Err(bad())
    }
}

/// Builds the camera of every frame of `range` ([`scene_camera`]) without tracing a ray, so
/// a frame whose camera cannot be (inside a horizon, no static observer) is reported before
/// any frame is rendered; the error names the frame.
pub fn check_cameras(scene: &Scene, range: Range<u32>) -> Result<(), SceneError> {
    for k in range {
        let frame = scene.frame(k)?;
        scene_camera(&frame.scene).map_err(|e| e.at_frame(k))?;
    }
    Ok(())
}

/// Renders frame `k` of `scene` ([`Scene::frame`], [`render_scene`]) and its record.
pub fn render_frame(
    scene: &Scene,
    k: u32,
    sky: &Sky,
    opts: &RenderOptions,
) -> Result<(RenderOutput, FrameRecord), SceneError> {
    let frame = scene.frame(k)?;
    let out = render_scene(&frame.scene, sky, opts).map_err(|e| e.at_frame(k))?;
    let record = record(k, &out.camera, frame.proper_time, &out.summary);
    Ok((out, record))
}

fn record(frame: u32, camera: &Camera, proper_time: f64, summary: &Summary) -> FrameRecord {
    FrameRecord {
        frame,
        camera_event: camera.x,
        camera_velocity: camera.e0,
        proper_time,
        summary: summary.clone(),
    }
}

/// Element by element sum of count vectors of possibly different lengths.
fn add_counts(total: &mut Vec<u64>, counts: &[u64]) {
    if total.len() < counts.len() {
        total.resize(counts.len(), 0);
    }
    for (t, c) in total.iter_mut().zip(counts) {
        *t += c;
    }
}

/// The totals over several frames' summaries: counts, evaluations and seconds added, means
/// weighted by the rays they are over, maxima the largest; `effects` and `kernels` those of
/// the first frame (every frame has the same).
pub fn total(frames: &[&Summary]) -> Summary {
    let sum = |f: fn(&Summary) -> u64| frames.iter().map(|s| f(s)).sum::<u64>();
    let mean = |n: fn(&Summary) -> u64, m: fn(&Summary) -> f64| {
        let count = sum(n);
        let weighted: f64 = frames.iter().map(|s| n(s) as f64 * m(s)).sum();
        if count == 0 {
            0.0
        } else {
            weighted / count as f64
        }
    };
    let max = |f: fn(&Summary) -> f64| frames.iter().map(|s| f(s)).fold(0.0, f64::max);
    let mut escaped_by_sky = Vec::new();
    let mut captured_by_hole = Vec::new();
    for s in frames {
        add_counts(&mut escaped_by_sky, &s.escaped_by_sky);
        add_counts(&mut captured_by_hole, &s.captured_by_hole);
    }
    let first = frames.first();
    Summary {
        rays: sum(|s| s.rays),
        escaped: sum(|s| s.escaped),
        escaped_by_sky,
        captured: sum(|s| s.captured),
        captured_frozen: sum(|s| s.captured_frozen),
        undecided: sum(|s| s.undecided),
        nan: sum(|s| s.nan),
        steps_mean: mean(|s| s.rays, |s| s.steps_mean),
        steps_max: frames.iter().map(|s| s.steps_max).max().unwrap_or(0),
        steps_mean_escaped: mean(|s| s.escaped, |s| s.steps_mean_escaped),
        steps_mean_captured: mean(|s| s.captured, |s| s.steps_mean_captured),
        seconds: frames.iter().map(|s| s.seconds).sum(),
        effects: first.map(|s| s.effects.clone()).unwrap_or_default(),
        rhs_evaluations: sum(|s| s.rhs_evaluations),
        riemann_evaluations: sum(|s| s.riemann_evaluations),
        constraint_max: max(|s| s.constraint_max),
        rate_max_escaped: max(|s| s.rate_max_escaped),
        kernels: first.map(|s| s.kernels.clone()).unwrap_or_default(),
        captured_by_hole,
        metric: first.and_then(|s| s.metric.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths_number_before_the_extension() {
        assert_eq!(
            frame_path(Path::new("dir/out.png"), 7),
            Path::new("dir/out_0007.png")
        );
        assert_eq!(
            frame_path(Path::new("r.npy"), 12345),
            Path::new("r_12345.npy")
        );
        assert_eq!(frame_path(Path::new("map"), 0), Path::new("map_0000"));
    }

    #[test]
    fn ranges_are_checked_against_the_frames() {
        assert_eq!(parse_range("2..5", 5), Ok(2..5));
        assert_eq!(parse_range(" 0 .. 1", 1), Ok(0..1));
        for bad in ["3..3", "4..2", "0..6", "1", "a..2", "-1..2", "1..=3"] {
            let e = parse_range(bad, 5).unwrap_err();
            assert!(e.contains("--frames") && e.contains("<= 5"), "{bad}: {e}");
        }
    }
}
