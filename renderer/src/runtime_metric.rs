//! `[metric]` scenes: any metric file, compiled at run time and rendered.
//!
//! A scene with a `[metric]` section (`docs/scenes.md`) names a metric file and every one of
//! its parameters; [`render`] compiles the file in-process ([`metric_jit::JitSpacetime`]: the
//! CAS derives and optimises its kernels, Cranelift turns them into machine code, no Rust
//! toolchain is involved) and traces the scene through it with the same tracer as the
//! built-in kernels. The camera's position, axes and the sky directions are in the metric's
//! chart, as for the built-in kernels: Cartesian `(x, y, z)`, or for a spherical chart the
//! Cartesian point whose `(r, θ, φ)` is the chart's; the metric's origin is the scene's.
//!
//! `file` is a path relative to the scene file's folder, or the bare name of a shipped metric
//! (`"kerr_newman"`: no folder, no extension), whose text is built into the binary.

use crate::scene::{CameraSettings, Scene, SceneError};
use crate::{RenderOptions, RenderOutput, Sky};
use kernels::{Chart, Spacetime as _};
use metric_jit::JitSpacetime;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The error norm's length scale for a `[metric]` scene: metric files are written in units
/// of their own mass or length parameter, which the shipped ones set to 1.
pub const LENGTH: f64 = 1.0;

/// `[metric]`: a metric file and its parameters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricSettings {
    /// The metric file, relative to the scene file's folder, or a shipped metric's bare name.
    pub file: PathBuf,
    /// Every parameter of the file, by name.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
}

/// Where a `[metric]` file's text comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MetricSource {
    /// A shipped metric, by name, its text built in.
    Shipped(&'static str, &'static str),
    /// A file on disk.
    File(PathBuf),
}

impl MetricSettings {
    /// The shipped metric `file` names, if it is a bare name (no folder, no extension) of one.
    fn shipped(&self) -> Option<(&'static str, &'static str)> {
        let s = self.file.to_str()?;
        if s.contains(['/', '\\', '.']) {
            return None;
        }
        metric_jit::SHIPPED.iter().find(|(n, _)| *n == s).copied()
    }

    /// Makes a relative `file` relative to `base` (the scene file's folder), unless it names a
    /// shipped metric.
    pub fn resolve_relative_to(&mut self, base: &Path) {
        if self.shipped().is_none() && self.file.is_relative() {
            self.file = base.join(&self.file);
        }
    }

    /// Where the text comes from.
    pub fn source(&self) -> MetricSource {
        match self.shipped() {
            Some((n, t)) => MetricSource::Shipped(n, t),
            None => MetricSource::File(self.file.clone()),
        }
    }

    /// Reads and compiles the metric with the scene's parameters.
    pub fn compile(&self) -> Result<JitSpacetime, SceneError> {
        let params: Vec<(String, f64)> = self
            .parameters
            .iter()
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        let file = self.file.display().to_string();
        let result = match self.source() {
            MetricSource::Shipped(name, text) => {
                JitSpacetime::from_source(&format!("{name}.metric"), text, &params)
            }
            MetricSource::File(path) => JitSpacetime::from_file(&path, &params),
        };
        result.map_err(|e| SceneError::Metric {
            file,
            message: e.to_string(),
        })
    }
}

/// The `[metric]` checks that need no metric: not together with `[[black_hole]]`.
pub fn check(scene: &Scene) -> Result<(), SceneError> {
    if scene.metric.is_some() && !scene.black_holes.is_empty() {
        return Err(SceneError::Invalid {
            field: "metric".to_owned(),
            value: format!("[metric] and {} [[black_hole]]", scene.black_holes.len()),
            allowed: "expected either a [metric] section or [[black_hole]] sections, not both"
                .to_owned(),
        });
    }
    Ok(())
}

/// The escape sphere of a `[metric]` scene: about the origin, `integrator.escape_radius` if
/// given, else `max(1000, 10 d)` with `d` the camera's distance from the origin (the
/// built-in kernels' default for one hole of mass 1 at the origin).
pub fn escape_sphere(scene: &Scene) -> Result<([f64; 3], f64), SceneError> {
    let p = &scene.camera.position;
    let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    match scene.integrator.escape_radius {
        None => Ok(([0.0; 3], (1000.0f64).max(10.0 * d))),
        Some(r) if r > d => Ok(([0.0; 3], r)),
        Some(r) => Err(SceneError::Invalid {
            field: "integrator.escape_radius".to_owned(),
            value: format!("{r:?}"),
            allowed: format!(
                "expected more than the camera's distance from the metric's origin ({d})"
            ),
        }),
    }
}

/// Renders a `[metric]` scene: compiles the metric, then traces every pixel through it. The
/// summary names the metric (`metric`) and the kernels that ran (`jit:NAME`).
pub fn render(
    scene: &Scene,
    settings: &MetricSettings,
    sky: &Sky,
    opts: &RenderOptions,
) -> Result<RenderOutput, SceneError> {
    let sphere = escape_sphere(scene)?;
    let st = settings.compile()?;
    if scene.effects.intensity && st.chart() == Chart::Spherical {
        return Err(SceneError::Unsupported {
            field: "effects.intensity".to_owned(),
            reason: "the intensity effect needs a Cartesian chart; this metric's chart is \
                     spherical"
                .to_owned(),
        });
    }
    let camera: &CameraSettings = &scene.camera;
    let skies = std::slice::from_ref(sky);
    let mut out = crate::trace_scene(&st, camera, sphere, LENGTH, scene, skies, opts)?;
    out.summary.kernels = vec![format!("jit:{}", st.name())];
    out.summary.metric = Some(st.name().to_owned());
    Ok(out)
}
