//! Ray tracing through curved spacetimes.
//!
//! The renderer knows metrics only through [`kernels::Spacetime`]; everything here is generic
//! over it. A [`Scene`] (`docs/scenes.md`) fixes the image,
//! the camera, the black holes (any number up to 16, at rest or moving), the sky and the
//! integrator; [`render`] traces one photon
//! per pixel backwards in time from the camera and returns the image, a record per ray and a
//! [`Summary`].
//!
//! Any type implementing the trait can be rendered, in either of its charts
//! ([`kernels::Chart`]: the scene's camera and the sky directions are converted to and from a
//! spherical chart's `(r, θ, φ)`), with as many skies as its metric file has `escape`
//! statements ([`render_skies`]): a ray that reaches the escape sphere shows sky 0, one that
//! enters the region of the `i`-th `escape` statement first shows sky `i`
//! ([`trace`] for the rules and the sky direction).
//!
//! [`render_scene`] picks each hole's generated kernel once, before any ray is traced
//! ([`holes`]: a hole at rest without spin is [`kernels::schwarzschild_ks::SchwarzschildKs`],
//! no Kerr terms paid for; spinning about +z [`kernels::kerr::Kerr`]; moving, orbiting or
//! tilted holes their own kernels, with time derivatives only when they move), and the tracer
//! is monomorphised for it; several holes are traced through the sum of their Kerr-Schild
//! terms ([`kernels::superposition::Superposition`]). A scene without a hole is flat space,
//! drawn with straight lines and no integration (its camera tetrad uses
//! [`kernels::minkowski::Minkowski`]). The renderer itself contains no metric formula.
//!
//! An animated scene (`[animation]`) is a sequence of such pictures: [`Scene::frame`] gives
//! frame `k` as a scene of its own (the camera's motion is decided there), [`frames`] renders
//! it and sums the frames' summaries, and [`movie`] assembles the frames into a GIF, APNG or
//! MP4. [`render_scene`] itself draws one picture from `scene.camera` as written, without
//! looking at `[animation]` or the keyframes.
//!
//! ```
//! use renderer::{render_scene, RenderOptions, Scene, Sky};
//! let mut scene = Scene::builtin();
//! scene.image.width = 8;
//! scene.image.height = 8;
//! let out = render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
//! assert_eq!(out.summary.rays, 64);
//! assert!(out.summary.captured > 0 && out.summary.escaped > 0);
//! ```

#![warn(missing_docs)]
// Tensor components are clearest indexed as in the formulas.
#![allow(clippy::needless_range_loop)]

pub mod bundle;
pub mod camera;
pub mod effects;
pub mod exact;
pub mod frames;
pub mod freefall;
pub mod geometry;
pub mod holes;
pub mod methods;
pub mod movie;
pub mod npy;
pub mod ode;
pub mod output;
pub mod path;
pub mod runtime_metric;
pub mod scene;
pub mod sky;
pub mod study;
pub mod trace;
pub mod worldline;

pub use camera::{pixel_direction, pixel_span, Camera};
pub use kernels::{Chart, Spacetime};
pub use scene::{Scene, SceneError};
pub use sky::Sky;
pub use trace::{CaptureRule, Fate};

use geometry::Shifted;
use holes::{HoleKernel, PairKernel};
use image::RgbImage;
use kernels::minkowski::Minkowski;
use kernels::superposition::Superposition;
use rayon::prelude::*;
use serde::Serialize;
use std::io::IsTerminal;
use std::time::Instant;
use trace::{trace_each, TraceSettings};

/// Colour of a captured ray.
pub const CAPTURED_COLOUR: [u8; 3] = [0, 0, 0];
/// Colour of a ray still undecided after `max_steps`.
pub const UNDECIDED_COLOUR: [u8; 3] = [0, 0, 255];
/// Colour of a ray whose state went NaN or infinite, and of a ray that escaped into a sky
/// [`render_skies`] was not given.
pub const NAN_COLOUR: [u8; 3] = [255, 0, 255];

/// How [`render`] runs (not what it draws).
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Show a progress bar on stderr, if stderr is a terminal.
    pub progress: bool,
    /// A progress bar to advance by one per ray instead (one bar over all the frames of an
    /// animation); `progress` is then ignored.
    pub bar: Option<indicatif::ProgressBar>,
}

/// What happened to one pixel's ray.
#[derive(Clone, Copy, Debug)]
pub struct RayRecord {
    /// Escaped, captured, undecided or NaN.
    pub fate: Fate,
    /// For a captured ray, the rule that caught it.
    pub capture: Option<CaptureRule>,
    /// The sky the ray shows when escaped: 0 for the escape sphere, `i` for the metric's
    /// `i`-th `escape` statement.
    pub sky: Option<usize>,
    /// Unit sky direction (Cartesian components) when escaped.
    pub direction: Option<[f64; 3]>,
    /// Polar angle of the sky direction from +z (NaN unless escaped).
    pub theta: f64,
    /// Azimuth `atan2(y, x)` of the sky direction (NaN unless escaped).
    pub phi: f64,
    /// `g = nu_observed / nu_emitted` (NaN unless escaped and the scene asked for redshift).
    pub redshift: f64,
    /// Integrator steps (0 in flat space).
    pub steps: u64,
    /// Calls of `hamiltonian_rhs`.
    pub rhs_evaluations: u64,
    /// Null-constraint violation along the ray, see [`trace::Traced::max_constraint`] (0 in flat space).
    pub max_constraint: f64,
    /// Largest growth of `|dx^0/dλ|` along the ray, see [`trace::Traced::max_rate`] (0 in flat space).
    pub max_rate: f64,
    /// Evaluations of the geodesic-deviation (Riemann) kernel (0 unless the scene asked for
    /// intensity), as [`bundle::BundleTraced::riemann_evaluations`] computes them (checked
    /// against the kernel's observed calls in `tests/intensity.rs`).
    pub riemann_evaluations: u64,
    /// With the intensity effect, the escaped ray's image of the pixel on the sky.
    pub footprint: Option<bundle::Footprint>,
    /// With the intensity effect, the magnification `dΩ_camera / dΩ_sky` of the pixel's
    /// bundle (negative for a mirrored image; NaN otherwise).
    pub magnification: f64,
    /// The event `(t, x, y, z)` where the ray was decided: after its last step (NaN in flat
    /// space). For a captured ray, next to the horizon that took it.
    pub end: [f64; 4],
}

impl RayRecord {
    /// A placeholder for a ray not traced yet.
    const PENDING: RayRecord = RayRecord {
        fate: Fate::Undecided,
        capture: None,
        sky: None,
        direction: None,
        theta: f64::NAN,
        phi: f64::NAN,
        redshift: f64::NAN,
        steps: 0,
        rhs_evaluations: 0,
        max_constraint: 0.0,
        max_rate: 0.0,
        riemann_evaluations: 0,
        footprint: None,
        magnification: f64::NAN,
        end: [f64::NAN; 4],
    };

    /// The ray-map row `[fate, theta, phi, redshift, steps]`.
    pub fn raymap_row(&self) -> [f64; 5] {
        [
            self.fate.code() as f64,
            self.theta,
            self.phi,
            self.redshift,
            self.steps as f64,
        ]
    }

    fn straight(direction: [f64; 3], redshift: f64) -> RayRecord {
        let (theta, phi) = sky::angles(&direction);
        RayRecord {
            fate: Fate::Escaped,
            sky: Some(0),
            direction: Some(direction),
            theta,
            phi,
            redshift,
            ..RayRecord::PENDING
        }
    }

    fn traced(t: &trace::Traced, want_redshift: bool) -> RayRecord {
        let mut r = RayRecord {
            fate: t.fate,
            capture: t.capture,
            direction: None,
            theta: f64::NAN,
            phi: f64::NAN,
            redshift: f64::NAN,
            steps: t.steps,
            rhs_evaluations: t.rhs_evaluations,
            max_constraint: t.max_constraint,
            max_rate: t.max_rate,
            end: t.end,
            ..RayRecord::PENDING
        };
        if let Some(c) = &t.crossing {
            let d = c.direction();
            (r.theta, r.phi) = sky::angles(&d);
            r.direction = Some(d);
            r.sky = Some(c.sky);
            // nu_observed = 1 by construction; nu_emitted = -p_t of the future-directed photon
            // = +p_t of the traced (past-directed) one.
            if want_redshift {
                r.redshift = 1.0 / c.p[0];
            }
        }
        r
    }
}

/// Counts over a whole render (`--summary`, `docs/scenes.md`), plus `captured_frozen`,
/// `steps_mean_escaped`, `steps_mean_captured`, `constraint_max` and `rate_max_escaped`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Rays traced (pixels).
    pub rays: u64,
    /// Rays that escaped (into any sky).
    pub escaped: u64,
    /// Escaped rays by sky: `escaped_by_sky[i]` showed sky `i` (as many entries as skies were
    /// given).
    pub escaped_by_sky: Vec<u64>,
    /// Rays captured by the hole (by either rule).
    pub captured: u64,
    /// Of the captured rays, those caught by the freeze rule (the rest by the metric's
    /// `is_captured`; see [`trace`]).
    pub captured_frozen: u64,
    /// Rays undecided after `max_steps`.
    pub undecided: u64,
    /// Rays whose state went NaN or infinite.
    pub nan: u64,
    /// Mean integrator steps per ray.
    pub steps_mean: f64,
    /// Most steps any ray took.
    pub steps_max: u64,
    /// Mean steps of the escaped rays (0 if none).
    pub steps_mean_escaped: f64,
    /// Mean steps of the captured rays (0 if none).
    pub steps_mean_captured: f64,
    /// Wall-clock seconds of the tracing (and colouring) of the rays.
    pub seconds: f64,
    /// Effects turned on in `[effects]` (lensing is always on and not listed).
    pub effects: Vec<String>,
    /// Calls of `hamiltonian_rhs` over all rays.
    pub rhs_evaluations: u64,
    /// Geodesic-deviation (Riemann) kernel evaluations over all rays (0 without intensity),
    /// computed per ray by [`bundle::BundleTraced::riemann_evaluations`].
    pub riemann_evaluations: u64,
    /// Largest null-constraint violation of any ray (relative, see [`trace::Traced::max_constraint`]).
    pub constraint_max: f64,
    /// Largest growth of `|dx^0/dλ|` on any escaped ray (what [`trace::FREEZE_FACTOR`] must
    /// exceed).
    pub rate_max_escaped: f64,
    /// The generated kernels that ran: one per black hole, by module name (`kerr`,
    /// `schwarzschild_moving`, ...; `minkowski` for flat space), or the Rust type of the
    /// spacetime given to [`render`].
    pub kernels: Vec<String>,
    /// Captured rays by black hole (from [`render_scene`] with holes; empty otherwise): the
    /// hole whose horizon a ray ended at, the nearest in units of the holes' masses to the
    /// ray's last event, measured from that hole's position at the event's own time.
    pub captured_by_hole: Vec<u64>,
    /// The `[metric]` scene's metric, by its name (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metric: Option<String>,
}

impl Summary {
    /// One short human line.
    pub fn line(&self) -> String {
        format!(
            "{} rays: {} escaped, {} captured ({} frozen at the horizon), {} undecided, {} nan; \
             {:.1} steps/ray (escaped {:.1}, captured {:.1}, max {}); {:.2} s ({:.0} rays/s)",
            self.rays,
            self.escaped,
            self.captured,
            self.captured_frozen,
            self.undecided,
            self.nan,
            self.steps_mean,
            self.steps_mean_escaped,
            self.steps_mean_captured,
            self.steps_max,
            self.seconds,
            self.rays as f64 / self.seconds.max(1e-9)
        )
    }
}

/// Everything a render produced.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// The picture.
    pub image: RgbImage,
    /// One record per pixel, row-major from the top row.
    pub rays: Vec<RayRecord>,
    /// Counts.
    pub summary: Summary,
    /// The camera the rays started from: its event and tetrad, in the spacetime's chart.
    pub camera: Camera,
}

impl RenderOutput {
    /// The output with `summary.captured_by_hole` counted for `holes`.
    fn with_captures(mut self, holes: &[scene::BlackHole]) -> RenderOutput {
        let mut counts = vec![0u64; holes.len()];
        for r in self.rays.iter().filter(|r| r.fate == Fate::Captured) {
            let [t, x, y, z] = r.end;
            let distance = |h: &scene::BlackHole| {
                let c = h.position_at(t);
                ((x - c[0]).powi(2) + (y - c[1]).powi(2) + (z - c[2]).powi(2)).sqrt() / h.mass
            };
            let nearest = (0..holes.len())
                .min_by(|&i, &j| distance(&holes[i]).total_cmp(&distance(&holes[j])));
            if let Some(i) = nearest {
                counts[i] += 1;
            }
        }
        self.summary.captured_by_hole = counts;
        self
    }

    /// The output with `summary.kernels` set.
    fn with_kernels(mut self, kernels: Vec<String>) -> RenderOutput {
        self.summary.kernels = kernels;
        self
    }

    /// The record of pixel `(i, j)` (column, row).
    pub fn ray(&self, i: u32, j: u32) -> &RayRecord {
        &self.rays[(j * self.image.width() + i) as usize]
    }

    /// The ray map as `.npy` bytes: shape `(height, width, 5)`.
    pub fn raymap_npy(&self) -> Vec<u8> {
        let data: Vec<f64> = self.rays.iter().flat_map(|r| r.raymap_row()).collect();
        npy::encode(
            &[self.image.height() as usize, self.image.width() as usize, 5],
            &data,
        )
    }
}

/// Renders `scene` with `spacetime` as the metric of its black hole placed at the origin (the
/// hole's `position` is applied here). Scenes without a black hole are flat space: `spacetime`
/// is then unused and rays are straight lines. The scene is validated first; errors name the
/// offending field. Every escaped ray shows `sky`: [`render_skies`] with one sky.
pub fn render<S: Spacetime>(
    spacetime: &S,
    scene: &Scene,
    sky: &Sky,
    opts: &RenderOptions,
) -> Result<RenderOutput, SceneError> {
    render_skies(spacetime, scene, std::slice::from_ref(sky), opts)
}

/// [`render`] with a sky per way out: a ray that reaches the escape sphere shows `skies[0]`;
/// one that first enters the region of the metric's `i`-th `escape` statement
/// ([`Spacetime::escaped`] gives `Some(i)`) shows `skies[i]` (a ray escaping into a sky not
/// given is drawn [`NAN_COLOUR`]). Each in the direction of the ray's coordinate velocity where
/// it escaped, as a Cartesian direction (converted from `(dr, dθ, dφ)` in a spherical chart;
/// see [`trace`]).
///
/// The scene is Cartesian whatever the chart: in a spherical one ([`Spacetime::chart`]) the
/// hole sits at the chart's origin, and the camera's position, `look_at`, `up` and velocity,
/// taken relative to the hole's `position`, are converted to `(r, θ, φ)` and its components
/// there ([`camera`]); the escape sphere is `r = escape_radius`. The intensity effect needs a
/// Cartesian chart (an error naming `effects.intensity` otherwise).
pub fn render_skies<S: Spacetime>(
    spacetime: &S,
    scene: &Scene,
    skies: &[Sky],
    opts: &RenderOptions,
) -> Result<RenderOutput, SceneError> {
    scene.validate()?;
    if skies.is_empty() {
        return Err(SceneError::Invalid {
            field: "skies".to_owned(),
            value: "[]".to_owned(),
            allowed: "expected at least one sky".to_owned(),
        });
    }
    let redshift = scene.effects.redshift;
    let intensity = scene.effects.intensity;
    match scene.black_holes.first() {
        None => {
            let camera = camera_in(&Minkowski::default(), scene)?;
            Ok(run(scene, &camera, skies, opts, |j, row| {
                for (i, out) in row.iter_mut().enumerate() {
                    let (n, sides) = pixel_span(&scene.image, i as u32, j);
                    let k = camera.ray(&n);
                    let p = camera.covariant(&k);
                    let g = if redshift { 1.0 / p[0] } else { f64::NAN };
                    let len = (k[1] * k[1] + k[2] * k[2] + k[3] * k[3]).sqrt();
                    *out = RayRecord::straight([k[1] / len, k[2] / len, k[3] / len], g);
                    if intensity {
                        // Straight rays: the footprint is the camera's own map of directions.
                        let dv = sides.map(|s| {
                            let d = camera.direction(&s);
                            [d[1], d[2], d[3]]
                        });
                        let fp = bundle::Footprint::from_velocity(&[k[1], k[2], k[3]], &dv);
                        out.magnification = bundle::magnification(&n, &sides, &fp);
                        out.footprint = Some(fp);
                    }
                }
            }))
        }
        Some(bh) => {
            // A Cartesian chart is moved to the hole; a spherical one stays at the origin (a
            // zero offset changes no bit) and the camera is moved instead.
            let hole = bh.position_at(scene.camera.time);
            let (offset, camera_settings) = match spacetime.chart() {
                Chart::Cartesian => (hole, scene.camera.clone()),
                Chart::Spherical => {
                    if intensity {
                        return Err(SceneError::Unsupported {
                            field: "effects.intensity".to_owned(),
                            reason: "the intensity effect needs a Cartesian chart; this \
                                     metric's chart is spherical"
                                .to_owned(),
                        });
                    }
                    let c = &scene.camera;
                    let rel = |p: &[f64; 3]| [0, 1, 2].map(|i| p[i] - hole[i]);
                    let settings = scene::CameraSettings {
                        position: rel(&c.position),
                        look_at: rel(&c.look_at),
                        ..c.clone()
                    };
                    ([0.0; 3], settings)
                }
            };
            let st = Shifted {
                inner: spacetime,
                offset,
            };
            let sphere = (offset, scene.escape_radius());
            let out = trace_scene(&st, &camera_settings, sphere, bh.mass, scene, skies, opts)?;
            Ok(out.with_kernels(vec![std::any::type_name::<S>().to_owned()]))
        }
    }
}

/// Traces every pixel of `scene` through `st` (which already holds the holes where they are)
/// from the camera of `camera_settings`: escape sphere `sphere = (centre, radius)`, the error
/// norm's length scale `length` (a mass).
fn trace_scene<S: Spacetime>(
    st: &S,
    camera_settings: &scene::CameraSettings,
    sphere: ([f64; 3], f64),
    length: f64,
    scene: &Scene,
    skies: &[Sky],
    opts: &RenderOptions,
) -> Result<RenderOutput, SceneError> {
    let redshift = scene.effects.redshift;
    let camera = match &scene.camera_frame {
        Some(c) => c.clone(),
        None => Camera::new(st, camera_settings)?,
    };
    let ig = &scene.integrator;
    let settings = TraceSettings::new(ig.tolerance, ig.max_steps, sphere.1, sphere.0, length);
    if scene.effects.intensity {
        return Ok(run(scene, &camera, skies, opts, |j, row| {
            for (i, out) in row.iter_mut().enumerate() {
                let (n, sides) = pixel_span(&scene.image, i as u32, j);
                let b = bundle::trace_pixel(st, &camera, &n, &sides, &settings);
                *out = RayRecord::traced(&b.traced, redshift);
                out.riemann_evaluations = b.riemann_evaluations;
                if let Some(fp) = b.footprint {
                    out.magnification = bundle::magnification(&n, &sides, &fp);
                    out.footprint = Some(fp);
                }
            }
        }));
    }
    Ok(run(scene, &camera, skies, opts, |j, row| {
        let starts: Vec<([f64; 4], [f64; 4])> = (0..scene.image.width)
            .map(|i| {
                (
                    camera.x,
                    camera.covariant(&camera.ray(&pixel_direction(&scene.image, i, j))),
                )
            })
            .collect();
        trace_each(st, &starts, &settings, |i, t| {
            row[i] = RayRecord::traced(&t, redshift)
        });
    }))
}

/// Renders `scene` with the generated kernels of its black holes ([`holes`]): each hole's
/// kernel is chosen by what it does (at rest or moving, spinning or not), one hole is traced
/// with its kernel alone, two at rest with spins along +z with their pair kernel
/// ([`holes::PairKernel`]), any others with their
/// [`kernels::superposition::Superposition`]; flat space when there is no hole. The summary's `kernels` names the kernels that ran.
pub fn render_scene(
    scene: &Scene,
    sky: &Sky,
    opts: &RenderOptions,
) -> Result<RenderOutput, SceneError> {
    scene.validate()?;
    if let Some(m) = &scene.metric {
        return runtime_metric::render(scene, m, sky, opts);
    }
    let skies = std::slice::from_ref(sky);
    let sphere = scene.escape_sphere();
    let mass: f64 = scene.black_holes.iter().map(|h| h.mass).sum();
    let out = match scene.black_holes.as_slice() {
        [] => render(&Minkowski::default(), scene, sky, opts)?
            .with_kernels(vec!["minkowski".to_owned()]),
        [hole] => {
            let kernel = HoleKernel::of(hole);
            let cam = &scene.camera;
            let out = match &kernel {
                HoleKernel::Schwarzschild(k) => {
                    trace_scene(k, cam, sphere, mass, scene, skies, opts)
                }
                HoleKernel::Kerr(k) => trace_scene(k, cam, sphere, mass, scene, skies, opts),
                HoleKernel::KerrTilted(k) => trace_scene(k, cam, sphere, mass, scene, skies, opts),
                HoleKernel::SchwarzschildMoving(k) => {
                    trace_scene(k, cam, sphere, mass, scene, skies, opts)
                }
                HoleKernel::KerrMoving(k) => trace_scene(k, cam, sphere, mass, scene, skies, opts),
                HoleKernel::SchwarzschildOrbit(k) => {
                    trace_scene(k, cam, sphere, mass, scene, skies, opts)
                }
                HoleKernel::KerrOrbit(k) => trace_scene(k, cam, sphere, mass, scene, skies, opts),
            }?;
            out.with_kernels(vec![kernel.name().to_owned()])
        }
        [a, b] if PairKernel::of(a, b).is_some() => {
            let kernel = PairKernel::of(a, b).expect("checked by the guard");
            let cam = &scene.camera;
            let out = match &kernel {
                PairKernel::Schwarzschild(k) => {
                    trace_scene(k, cam, sphere, mass, scene, skies, opts)
                }
                PairKernel::Kerr(k) => trace_scene(k, cam, sphere, mass, scene, skies, opts),
            }?;
            out.with_kernels(vec![kernel.name().to_owned()])
        }
        several => {
            let kernels: Vec<HoleKernel> = several.iter().map(HoleKernel::of).collect();
            let names = kernels.iter().map(|k| k.name().to_owned()).collect();
            let sum = Superposition::new(kernels.into_iter().map(HoleKernel::boxed).collect());
            trace_scene(&sum, &scene.camera, sphere, mass, scene, skies, opts)?.with_kernels(names)
        }
    };
    Ok(out.with_captures(&scene.black_holes))
}

/// The camera of `scene` as [`render_scene`] builds it, without tracing a ray: its errors
/// (camera inside a horizon, no static observer there) are those of the render. Holes are
/// summed ([`holes::superposition`]) even when there is one, so the tetrad may differ from the
/// render's in the last bits; use it to check a camera, not to draw with it.
pub fn scene_camera(scene: &Scene) -> Result<Camera, SceneError> {
    match scene.black_holes.as_slice() {
        [] => camera_in(&Minkowski::default(), scene),
        holes => camera_in(&holes::superposition(holes), scene),
    }
}

/// The spacetime of `scene` behind one trait object, with its escape sphere and length scale:
/// its `[metric]` compiled at run time, or its holes' kernels ([`holes::spacetime`]), for
/// work on a few rays or one worldline (`render trace`, a falling camera).
pub fn scene_spacetime(
    scene: &Scene,
) -> Result<(Box<dyn Spacetime>, ([f64; 3], f64), f64), SceneError> {
    if let Some(m) = &scene.metric {
        let sphere = runtime_metric::escape_sphere(scene)?;
        return Ok((Box::new(m.compile()?), sphere, 1.0));
    }
    let mass: f64 = scene.black_holes.iter().map(|b| b.mass).sum();
    let length = if mass > 0.0 { mass } else { 1.0 };
    Ok((
        holes::spacetime(&scene.black_holes),
        scene.escape_sphere(),
        length,
    ))
}

/// The camera of `scene` in `st`: its prepared frame if it has one (a falling camera's,
/// [`Scene::camera_frame`]), else built from `scene.camera`.
pub(crate) fn camera_in<S: Spacetime>(st: &S, scene: &Scene) -> Result<Camera, SceneError> {
    match &scene.camera_frame {
        Some(c) => Ok(c.clone()),
        None => Camera::new(st, &scene.camera),
    }
}

/// The colour of a ray: its sky where it escaped (averaged over its footprint with the
/// intensity effect, shifted by `g` with the redshift effect), or its fate's colour.
fn colour(skies: &[Sky], effects: &scene::Effects, r: &RayRecord) -> [u8; 3] {
    match (r.fate, r.direction) {
        (Fate::Escaped, Some(d)) => {
            let Some(sky) = skies.get(r.sky.unwrap_or(0)) else {
                return NAN_COLOUR;
            };
            let g = if effects.redshift { r.redshift } else { 1.0 };
            match r.footprint {
                Some(fp) if effects.intensity => {
                    let linear = effects::footprint_average(|d| sky.sample_linear(d), &fp);
                    effects::shift_linear(linear, g).map(effects::linear_to_srgb)
                }
                _ => effects::shift_srgb(sky.sample(&d), g),
            }
        }
        (Fate::Captured, _) => CAPTURED_COLOUR,
        (Fate::Undecided, _) => UNDECIDED_COLOUR,
        _ => NAN_COLOUR,
    }
}

/// Renders row by row on all cores (`shade_row(j, row)` fills row `j`'s records): rayon splits the
/// rows among the threads and steals whole rows when a thread runs dry, so the expensive rows
/// through the shadow do not hold the others up.
fn run(
    scene: &Scene,
    camera: &Camera,
    skies: &[Sky],
    opts: &RenderOptions,
    shade_row: impl Fn(u32, &mut [RayRecord]) + Sync,
) -> RenderOutput {
    let (w, h) = (scene.image.width, scene.image.height);
    let start = Instant::now();
    let own_bar = opts.progress && opts.bar.is_none() && std::io::stderr().is_terminal();
    let bar = own_bar.then(|| {
        let bar = indicatif::ProgressBar::new(h as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} rows, {elapsed} elapsed, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    // One record and one pixel per ray, written in place row by row (no per-row vectors to
    // collect and copy: fresh memory is slow to come by in a virtual machine).
    let mut rays = vec![RayRecord::PENDING; w as usize * h as usize];
    let mut pixels = vec![0u8; 3 * w as usize * h as usize];
    rays.par_chunks_mut(w as usize)
        .zip(pixels.par_chunks_mut(3 * w as usize))
        .enumerate()
        .for_each(|(j, (row, px))| {
            shade_row(j as u32, row);
            for (p, r) in px.chunks_exact_mut(3).zip(row.iter()) {
                p.copy_from_slice(&colour(skies, &scene.effects, r));
            }
            if let Some(b) = &bar {
                b.inc(1);
            }
            if let Some(b) = &opts.bar {
                b.inc(u64::from(w));
            }
        });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let seconds = start.elapsed().as_secs_f64();
    let image = RgbImage::from_raw(w, h, pixels).expect("3 bytes per pixel");
    // Everything the summary needs, in one pass over the records.
    let (mut n, mut steps) = ([0u64; 4], [0u64; 4]);
    let (mut frozen, mut steps_max, mut rhs, mut riemann) = (0u64, 0u64, 0u64, 0u64);
    let (mut constraint_max, mut rate_max_escaped) = (0.0f64, 0.0f64);
    let mut escaped_by_sky = vec![0u64; skies.len()];
    for r in &rays {
        if let Some(n) = r.sky.and_then(|i| escaped_by_sky.get_mut(i)) {
            *n += 1;
        }
        let f = r.fate.code() as usize;
        n[f] += 1;
        steps[f] += r.steps;
        frozen += (r.capture == Some(CaptureRule::Frozen)) as u64;
        steps_max = steps_max.max(r.steps);
        rhs += r.rhs_evaluations;
        riemann += r.riemann_evaluations;
        if r.max_constraint.is_finite() {
            constraint_max = constraint_max.max(r.max_constraint);
        }
        if r.fate == Fate::Escaped {
            rate_max_escaped = rate_max_escaped.max(r.max_rate);
        }
    }
    let mean = |s: u64, n: u64| if n == 0 { 0.0 } else { s as f64 / n as f64 };
    let summary = Summary {
        rays: rays.len() as u64,
        escaped: n[0],
        escaped_by_sky,
        captured: n[1],
        captured_frozen: frozen,
        undecided: n[2],
        nan: n[3],
        steps_mean: mean(steps.iter().sum(), rays.len() as u64),
        steps_max,
        steps_mean_escaped: mean(steps[0], n[0]),
        steps_mean_captured: mean(steps[1], n[1]),
        seconds,
        effects: scene.effect_names(),
        rhs_evaluations: rhs,
        riemann_evaluations: riemann,
        constraint_max,
        rate_max_escaped,
        kernels: Vec::new(),
        captured_by_hole: Vec::new(),
        metric: None,
    };
    RenderOutput {
        image,
        rays,
        summary,
        camera: camera.clone(),
    }
}
