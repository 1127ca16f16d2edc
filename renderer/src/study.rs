//! What accuracy costs in time: `render study accuracy`.
//!
//! For each integrator ([`Method`]: Dormand-Prince 5(4), DOP853, fixed-relative-step RK4) and
//! each tolerance (for RK4 the step factor `c`), and for the renderer's own lockstep
//! Dormand-Prince tracer (what `render` uses), this measures the time and the error of:
//!
//! 1. **Schwarzschild deflection**: [`DEFLECTION_RAYS`] rays from a static camera at 50 M,
//!    escaping at every angle from grazing the shadow to straight outward; error = the angle
//!    between the traced sky direction and the exact one ([`crate::exact::StaticRay`],
//!    elliptic integrals). Maximum and median.
//! 2. **The shadow edge**: the critical viewing angle found by bisection on the ray's fate
//!    ([`EDGE_BISECTIONS`] rays) against `asin(3 sqrt(3) M sqrt(1 - 2M/r) / r)`.
//! 3. **Kerr constants of motion**: [`KERR_RAYS`] rays round a spin-0.9 hole; the largest
//!    change, relative to their scale, of `L_z` and of Carter's `Q` between the camera and the
//!    escape sphere, and the largest null-constraint violation (`E` is conserved to rounding
//!    by construction: the kernels' `dp_t/dλ` is exactly 0).
//! 4. **A picture**: the benchmark scene (spin 0.99 from (100, 0, 8), 60 degrees) at a small
//!    size, against a DOP853 reference at tolerance 1e-13: the sky-direction error per pixel
//!    (median, 99th percentile, maximum over pixels that escape in both), the fraction of
//!    pixels whose fate differs, the mean steps per ray, the frame's wall time on all cores
//!    and the CPU time per ray.
//!
//! It also times the same picture with each effect on and off. It writes `accuracy.md`
//! (tables), `accuracy.csv` and `accuracy.png` (error against time per ray, log axes, a curve
//! per integrator) into the output directory.

use crate::exact::{KerrChart, Schwarzschild};
use crate::methods::{trace_method, Method};
use crate::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use crate::trace::{trace_many, Fate, TraceSettings, Traced};
use crate::{pixel_direction, render_scene, Camera, RenderOptions, Scene, Sky};
use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Rays of the deflection measurement.
pub const DEFLECTION_RAYS: usize = 48;
/// Bisection steps of the shadow-edge measurement.
pub const EDGE_BISECTIONS: usize = 34;
/// Rays of the Kerr constants measurement.
pub const KERR_RAYS: usize = 48;
/// The tolerance of the reference picture (DOP853).
pub const REFERENCE_TOLERANCE: f64 = 1e-13;

/// Which integrator a row measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// [`crate::methods::trace_method`] with this method, one ray at a time.
    Generic(Method),
    /// The renderer's own tracer ([`crate::trace::trace_many`]: Dormand-Prince 5(4), four
    /// rays in lockstep), what `render` uses.
    Renderer,
}

impl Integrator {
    /// The row's name.
    pub fn name(self) -> String {
        match self {
            Integrator::Generic(m) => m.name().to_owned(),
            Integrator::Renderer => "dopri5 lockstep (render)".to_owned(),
        }
    }

    fn trace<S: kernels::Spacetime>(
        self,
        st: &S,
        rays: &[([f64; 4], [f64; 4])],
        s: &TraceSettings,
    ) -> Vec<Traced> {
        match self {
            Integrator::Generic(m) => rays
                .iter()
                .map(|&(x, p)| trace_method(st, x, p, s, m))
                .collect(),
            Integrator::Renderer => trace_many(st, rays, s),
        }
    }
}

/// One configuration's measurements.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The integrator.
    pub integrator: Integrator,
    /// Its tolerance (RK4: the step factor `c`).
    pub tolerance: f64,
    /// Schwarzschild sky-direction error (rad): maximum and median.
    pub deflection_max: f64,
    /// See [`Row::deflection_max`].
    pub deflection_median: f64,
    /// |measured - exact| critical viewing angle (rad).
    pub edge_error: f64,
    /// Largest relative change of `L_z` along the Kerr rays.
    pub lz_error: f64,
    /// Largest relative change of Carter's `Q`.
    pub carter_error: f64,
    /// Largest relative null-constraint violation.
    pub constraint: f64,
    /// Picture: sky-direction error against the reference (rad): median, 99th percentile, max.
    pub sky_median: f64,
    /// See [`Row::sky_median`].
    pub sky_p99: f64,
    /// See [`Row::sky_median`].
    pub sky_max: f64,
    /// Fraction of the picture's pixels whose fate differs from the reference's.
    pub fate_changed: f64,
    /// Mean integrator steps per ray of the picture.
    pub steps_mean: f64,
    /// Wall time of the picture on all cores (s).
    pub frame_seconds: f64,
    /// CPU time per ray of the picture (microseconds: wall time times threads over rays).
    pub ray_micros: f64,
}

/// The picture of the study: the renderer benchmark's scene at `size` x `size`.
pub fn picture_scene(size: u32, tolerance: f64) -> Scene {
    let mut scene = Scene {
        image: ImageSettings {
            width: size,
            height: size,
            projection: Projection::Pinhole,
            fov_deg: 60.0,
        },
        camera: CameraSettings {
            position: [100.0, 0.0, 8.0],
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(1.0, 0.99, [0.0; 3])],
        ..Scene::default()
    };
    scene.integrator.tolerance = tolerance;
    scene
}

/// Everything one picture needs: the kernel, the starting photons and the settings.
struct Picture {
    kerr: Kerr,
    rays: Vec<([f64; 4], [f64; 4])>,
    escape_radius: f64,
}

impl Picture {
    fn new(size: u32) -> Picture {
        let scene = picture_scene(size, 1e-8);
        let kerr = Kerr {
            params: KerrParams { M: 1.0, a: 0.99 },
        };
        let camera = Camera::new(&kerr, &scene.camera).expect("the study's camera is valid");
        let rays = (0..size)
            .flat_map(|j| (0..size).map(move |i| (i, j)))
            .map(|(i, j)| {
                let k = camera.ray(&pixel_direction(&scene.image, i, j));
                (camera.x, camera.covariant(&k))
            })
            .collect();
        Picture {
            kerr,
            rays,
            escape_radius: scene.escape_radius(),
        }
    }

    /// Traces every pixel on all cores: the results and the wall time.
    fn trace(&self, integrator: Integrator, tolerance: f64) -> (Vec<Traced>, f64) {
        let s = TraceSettings::new(tolerance, 1_000_000, self.escape_radius, [0.0; 3], 1.0);
        let start = Instant::now();
        let out: Vec<Traced> = self
            .rays
            .par_chunks(64)
            .flat_map_iter(|chunk| integrator.trace(&self.kerr, chunk, &s))
            .collect();
        (out, start.elapsed().as_secs_f64())
    }
}

fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    // atan2(|a x b|, a . b): accurate for tiny angles too.
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    s.atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
}

/// The value below which a fraction `q` of `v` lies (`v` sorted in place; 0 when empty).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

const R_CAMERA: f64 = 50.0;

/// Schwarzschild rays from a static camera at `R_CAMERA` in the x-y plane: the photon and the
/// angle `psi` from the outward direction.
fn schwarzschild_rays(st: &SchwarzschildKs, psis: &[f64]) -> Vec<([f64; 4], [f64; 4])> {
    let camera = Camera::new(
        st,
        &CameraSettings {
            position: [R_CAMERA, 0.0, 0.0],
            ..CameraSettings::default()
        },
    )
    .expect("the study's camera is valid");
    // Forward is inward (-x), right is +y: the angle from inward is pi - psi.
    psis.iter()
        .map(|&psi| {
            let chi = std::f64::consts::PI - psi;
            let k = camera.ray(&[chi.cos(), chi.sin(), 0.0]);
            (camera.x, camera.covariant(&k))
        })
        .collect()
}

/// Measures one configuration (the picture's reference given).
fn measure(integrator: Integrator, tolerance: f64, picture: &Picture, reference: &[Traced]) -> Row {
    let hole = Schwarzschild { mass: 1.0 };
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    let s = TraceSettings::new(tolerance, 1_000_000, 1000.0, [0.0; 3], 1.0);

    // 1. Deflection.
    let edge = std::f64::consts::PI - hole.shadow_angle(R_CAMERA);
    let psis: Vec<f64> = (0..DEFLECTION_RAYS)
        .map(|k| (edge - 1e-3) * (k as f64 + 0.5) / DEFLECTION_RAYS as f64)
        .collect();
    let traced = integrator.trace(&st, &schwarzschild_rays(&st, &psis), &s);
    let mut errors: Vec<f64> = psis
        .iter()
        .zip(&traced)
        .map(|(&psi, t)| {
            let want = hole.static_ray(R_CAMERA, psi).sky_direction(
                1000.0,
                &[1.0, 0.0, 0.0],
                &[0.0, 1.0, 0.0],
            );
            match (t.crossing, want) {
                (Some(c), Some(w)) => angle(&c.direction(), &w),
                _ => std::f64::consts::PI,
            }
        })
        .collect();
    let deflection_max = errors.iter().cloned().fold(0.0, f64::max);
    let deflection_median = quantile(&mut errors, 0.5);

    // 2. Shadow edge by bisection in psi: escapes below the edge, captured above.
    let (mut lo, mut hi) = (edge - 0.02, edge + 0.02);
    for _ in 0..EDGE_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        let t = integrator.trace(&st, &schwarzschild_rays(&st, &[mid]), &s)[0];
        if t.fate == Fate::Escaped {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let edge_error = (0.5 * (lo + hi) - edge).abs();

    // 3. Kerr constants.
    let a = 0.9;
    let kerr = Kerr {
        params: KerrParams { M: 1.0, a },
    };
    let chart = KerrChart { a };
    let camera = Camera::new(
        &kerr,
        &CameraSettings {
            position: [30.0, 0.0, 6.0],
            ..CameraSettings::default()
        },
    )
    .expect("the study's camera is valid");
    let rays: Vec<_> = (0..KERR_RAYS)
        .map(|k| {
            let t = k as f64 / KERR_RAYS as f64 * std::f64::consts::TAU;
            let s = 0.2 + 0.3 * (k % 3) as f64;
            let n = [1.0, s * t.cos(), s * t.sin()];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            (camera.x, camera.covariant(&camera.ray(&n.map(|c| c / len))))
        })
        .collect();
    let traced = integrator.trace(&kerr, &rays, &s);
    let (mut lz_error, mut carter_error, mut constraint) = (0.0f64, 0.0f64, 0.0f64);
    for ((x0, p0), t) in rays.iter().zip(&traced) {
        constraint = constraint.max(t.max_constraint);
        if let Some(c) = t.crossing {
            let (k0, k1) = (chart.constants(x0, p0), chart.constants(&c.x, &c.p));
            let scale = k0.energy.powi(2) + k0.angular_momentum.powi(2) + k0.carter.abs();
            lz_error =
                lz_error.max((k1.angular_momentum - k0.angular_momentum).abs() / scale.sqrt());
            carter_error = carter_error.max((k1.carter - k0.carter).abs() / scale);
        }
    }

    // 4. The picture.
    let (traced, seconds) = picture.trace(integrator, tolerance);
    let mut sky = Vec::new();
    let mut changed = 0usize;
    for (t, r) in traced.iter().zip(reference) {
        if t.fate != r.fate {
            changed += 1;
        } else if let (Some(a), Some(b)) = (t.crossing, r.crossing) {
            sky.push(angle(&a.direction(), &b.direction()));
        }
    }
    let sky_max = sky.iter().cloned().fold(0.0, f64::max);
    let sky_p99 = quantile(&mut sky, 0.99);
    let sky_median = quantile(&mut sky, 0.5);
    let n = traced.len() as f64;
    Row {
        integrator,
        tolerance,
        deflection_max,
        deflection_median,
        edge_error,
        lz_error,
        carter_error,
        constraint,
        sky_median,
        sky_p99,
        sky_max,
        fate_changed: changed as f64 / n,
        steps_mean: traced.iter().map(|t| t.steps as f64).sum::<f64>() / n,
        frame_seconds: seconds,
        ray_micros: seconds * rayon::current_num_threads() as f64 / n * 1e6,
    }
}

/// The time of the picture with each combination of effects (production renderer).
#[derive(Clone, Debug, PartialEq)]
pub struct EffectsRow {
    /// The effects turned on.
    pub effects: Vec<String>,
    /// Wall time of the frame (s).
    pub frame_seconds: f64,
    /// `hamiltonian_rhs` evaluations.
    pub rhs_evaluations: u64,
    /// Geodesic-deviation (Riemann) evaluations.
    pub riemann_evaluations: u64,
}

/// Study settings.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Side of the picture in pixels.
    pub size: u32,
    /// Tolerances of the adaptive methods.
    pub tolerances: Vec<f64>,
    /// Step factors of RK4.
    pub rk4_steps: Vec<f64>,
}

impl StudyOptions {
    /// The study as published in `docs/study/`.
    pub fn full() -> StudyOptions {
        StudyOptions {
            size: 128,
            tolerances: vec![1e-4, 1e-6, 1e-8, 1e-10, 1e-12],
            rk4_steps: vec![0.3, 0.1, 0.03, 0.01, 0.003],
        }
    }

    /// A seconds-long version (for tests).
    pub fn quick() -> StudyOptions {
        StudyOptions {
            size: 12,
            tolerances: vec![1e-6, 1e-9],
            rk4_steps: vec![0.1],
        }
    }
}

/// The whole study: one row per configuration, then the effects' timings.
pub fn accuracy(
    opts: &StudyOptions,
    mut progress: impl FnMut(&str),
) -> (Vec<Row>, Vec<EffectsRow>) {
    let picture = Picture::new(opts.size);
    progress("reference picture (dop853, tolerance 1e-13)");
    let (reference, _) = picture.trace(Integrator::Generic(Method::Dop853), REFERENCE_TOLERANCE);
    let mut configs = Vec::new();
    for &t in &opts.tolerances {
        configs.push((Integrator::Renderer, t));
    }
    for m in [Method::Dopri5, Method::Dop853] {
        for &t in &opts.tolerances {
            configs.push((Integrator::Generic(m), t));
        }
    }
    for &c in &opts.rk4_steps {
        configs.push((Integrator::Generic(Method::Rk4), c));
    }
    let mut rows = Vec::new();
    for (integrator, tol) in configs {
        progress(&format!("{} at {tol:e}", integrator.name()));
        rows.push(measure(integrator, tol, &picture, &reference));
    }
    let mut effects = Vec::new();
    for (redshift, intensity) in [(false, false), (true, false), (false, true), (true, true)] {
        let mut scene = picture_scene(opts.size, 1e-8);
        scene.effects.redshift = redshift;
        scene.effects.intensity = intensity;
        progress(&format!("effects {:?}", scene.effect_names()));
        let out = render_scene(&scene, &Sky::Procedural, &RenderOptions::default())
            .expect("the study's scene is valid");
        effects.push(EffectsRow {
            effects: scene.effect_names(),
            frame_seconds: out.summary.seconds,
            rhs_evaluations: out.summary.rhs_evaluations,
            riemann_evaluations: out.summary.riemann_evaluations,
        });
    }
    (rows, effects)
}

const CSV_HEADER: &str = "integrator,tolerance,deflection_max_rad,deflection_median_rad,\
edge_error_rad,lz_error,carter_error,constraint,sky_median_rad,sky_p99_rad,sky_max_rad,\
fate_changed,steps_mean,frame_seconds,ray_microseconds";

/// The rows as CSV (one header line).
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in rows {
        let _ = writeln!(
            out,
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:.2},{:.4},{:.3}",
            r.integrator.name(),
            r.tolerance,
            r.deflection_max,
            r.deflection_median,
            r.edge_error,
            r.lz_error,
            r.carter_error,
            r.constraint,
            r.sky_median,
            r.sky_p99,
            r.sky_max,
            r.fate_changed,
            r.steps_mean,
            r.frame_seconds,
            r.ray_micros
        );
    }
    out
}

/// The rows and the effects' timings as Markdown tables.
pub fn markdown(rows: &[Row], effects: &[EffectsRow], size: u32) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Picture: {size}x{size}, spin 0.99 from (100, 0, 8), 60 degrees, {} threads; \
         reference DOP853 at {REFERENCE_TOLERANCE:e}. Errors in radians unless relative.\n",
        rayon::current_num_threads()
    );
    out.push_str(
        "| integrator | tol (RK4: c) | deflection max | deflection median | shadow edge | \
         L_z rel | Q rel | null constraint | sky median | sky p99 | sky max | fate changed | \
         steps/ray | frame s | us/ray (CPU) |\n",
    );
    out.push_str(&"| --- ".repeat(15));
    out.push_str("|\n");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {:.0e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | \
             {:.1e} | {:.1e} | {:.4} | {:.1} | {:.3} | {:.2} |",
            r.integrator.name(),
            r.tolerance,
            r.deflection_max,
            r.deflection_median,
            r.edge_error,
            r.lz_error,
            r.carter_error,
            r.constraint,
            r.sky_median,
            r.sky_p99,
            r.sky_max,
            r.fate_changed,
            r.steps_mean,
            r.frame_seconds,
            r.ray_micros
        );
    }
    out.push_str("\nEffects (the renderer, tolerance 1e-8, the same picture):\n\n");
    out.push_str("| effects | frame s | vs none | rhs evaluations | Riemann evaluations |\n");
    out.push_str("| --- | --- | --- | --- | --- |\n");
    let base = effects.first().map_or(1.0, |e| e.frame_seconds);
    for e in effects {
        let name = if e.effects.is_empty() {
            "none".to_owned()
        } else {
            e.effects.join(" + ")
        };
        let _ = writeln!(
            out,
            "| {name} | {:.3} | {:.1}x | {} | {} |",
            e.frame_seconds,
            e.frame_seconds / base,
            e.rhs_evaluations,
            e.riemann_evaluations
        );
    }
    out
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Plots error against CPU time per ray, log axes, one curve per integrator: the picture's
/// median sky-direction error on the left, the Schwarzschild deflection's maximum error on the
/// right. PNG bytes.
pub fn plot(rows: &[Row]) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let (w, h) = (1400u32, 600u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((1, 2));
        let series: Vec<(String, Vec<&Row>)> = {
            let mut names: Vec<String> = Vec::new();
            for r in rows {
                if !names.contains(&r.integrator.name()) {
                    names.push(r.integrator.name());
                }
            }
            names
                .into_iter()
                .map(|n| {
                    let rs = rows.iter().filter(|r| r.integrator.name() == n).collect();
                    (n, rs)
                })
                .collect()
        };
        let colours = [RED, BLUE, GREEN, MAGENTA, BLACK];
        type Metric = fn(&Row) -> f64;
        let panels_spec: [(&str, Metric); 2] = [
            ("picture: median sky-direction error (rad)", |r| {
                r.sky_median
            }),
            ("Schwarzschild: max deflection error (rad)", |r| {
                r.deflection_max
            }),
        ];
        for (panel, (title, value)) in panels.iter().zip(panels_spec) {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| (r.ray_micros, value(r).max(1e-17)))
                .collect();
            let (x0, x1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
            let (y0, y1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
            let mut chart = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 22))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    (x0 / 1.5..x1 * 1.5).log_scale(),
                    (y0 / 3.0..y1 * 3.0).log_scale(),
                )
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("CPU time per ray (microseconds)")
                .y_desc("error")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(|e| e.to_string())?;
            for ((name, rs), colour) in series.iter().zip(colours) {
                let line: Vec<(f64, f64)> = rs
                    .iter()
                    .map(|r| (r.ray_micros, value(r).max(1e-17)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(line.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                    .map_err(|e| e.to_string())?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or("plot buffer size")?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(png)
}

/// Runs the study and writes `accuracy.md`, `accuracy.csv` and `accuracy.png` into `dir`
/// (atomically: all or nothing). `dir` is created if need be and the three files are checked
/// ([`crate::output::check`]) before anything is measured; if they cannot be written, a `dir`
/// created here is removed again. Returns the Markdown.
pub fn write_accuracy(
    dir: &Path,
    opts: &StudyOptions,
    progress: impl FnMut(&str),
) -> Result<String, String> {
    let (md_path, csv_path, png_path) = (
        dir.join("accuracy.md"),
        dir.join("accuracy.csv"),
        dir.join("accuracy.png"),
    );
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    if let Err(e) = crate::output::check(&[&md_path, &csv_path, &png_path], &[]) {
        if created {
            let _ = std::fs::remove_dir(dir);
        }
        return Err(e.to_string());
    }
    let (rows, effects) = accuracy(opts, progress);
    let md = markdown(&rows, &effects, opts.size);
    let png = plot(&rows)?;
    crate::output::write_all(&[
        (md_path.as_path(), md.clone().into_bytes()),
        (csv_path.as_path(), csv(&rows).into_bytes()),
        (png_path.as_path(), png),
    ])
    .map_err(|e| format!("cannot write the study: {e}"))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles() {
        let mut v = vec![5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&mut v, 0.5), 3.0);
        assert_eq!(quantile(&mut v, 1.0), 5.0);
        assert_eq!(quantile(&mut [], 0.5), 0.0);
    }

    #[test]
    fn tiny_angles_are_accurate() {
        let a = [1.0, 0.0, 0.0];
        let b = [1.0, 1e-12, 0.0];
        assert!((angle(&a, &b) - 1e-12).abs() < 1e-24);
    }
}
