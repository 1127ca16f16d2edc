//! One geodesic as numbers: a pixel's backward null ray sampled from the integrator's dense
//! output, written as CSV or `.npy`, and drawn in the x-y and x-z planes (`render trace`).
//!
//! The ray is traced by the same rules as in a render ([`crate::trace`]: the same error
//! norm, capture, escape and step limit); only the step's continuous extension is read in
//! between, `samples` points per accepted step, so the path is as accurate as the integration.
//! An escaped ray's path ends exactly on the escape sphere.

use crate::camera::pixel_direction;
use crate::geometry::chart_to_cartesian;
use crate::ode::Dopri5;
use crate::scene::{Scene, SceneError};
use crate::trace::{
    crossing_fraction, crossing_fraction_spherical, trace_state_observed, PhotonNorm,
    TraceSettings, Traced,
};
use kernels::{Chart, Spacetime};

/// The columns of a path: the affine parameter, the position and the covariant momentum.
pub const COLUMNS: [&str; 9] = ["lambda", "t", "x", "y", "z", "p_t", "p_x", "p_y", "p_z"];

/// A sampled geodesic: rows of [`COLUMNS`] in the metric's chart.
#[derive(Clone, Debug)]
pub struct Path {
    /// `[λ, x^0..x^3, p_0..p_3]` per sample, λ increasing.
    pub rows: Vec<[f64; 9]>,
    /// The chart of the positions.
    pub chart: Chart,
    /// What became of the ray.
    pub traced: Traced,
}

/// Traces the null ray from `x0` with covariant momentum `p0` as a render would, recording
/// `samples` points per accepted step (at least 1: the step's end) from the dense output.
pub fn null_path<S: Spacetime>(
    st: &S,
    x0: [f64; 4],
    p0: [f64; 4],
    settings: &TraceSettings,
    samples: usize,
) -> Path {
    let samples = samples.max(1);
    let chart = st.chart();
    let y0: [f64; 8] = [x0[0], x0[1], x0[2], x0[3], p0[0], p0[1], p0[2], p0[3]];
    let mut rows = vec![row(0.0, &y0)];
    let norm = PhotonNorm::in_chart(
        chart,
        settings.tolerance,
        settings.centre,
        settings.length_scale,
    );
    let f = |y: &[f64; 8]| {
        let (dx, dp) = st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
        [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
    };
    let observe = |ig: &Dopri5<8>| {
        let dense = ig.dense();
        let start = ig.lambda - dense.h;
        // A step that leaves the escape sphere is the ray's last: it ends on the sphere.
        let end = if crate::trace::outside(chart, &ig.y, settings) {
            match chart {
                Chart::Cartesian => {
                    crossing_fraction(&dense, &settings.centre, settings.escape_radius)
                }
                Chart::Spherical => crossing_fraction_spherical(&dense, settings.escape_radius),
            }
        } else {
            1.0
        };
        for k in 1..=samples {
            let th = end * k as f64 / samples as f64;
            rows.push(row(start + th * dense.h, &dense.eval(th)));
        }
    };
    let (traced, _) = trace_state_observed(st, f, y0, settings, &norm, observe);
    Path {
        rows,
        chart,
        traced,
    }
}

/// The path of pixel `(i, j)` (column, row) of `scene`'s first frame: the ray a render traces
/// for it, with the scene's camera, integrator settings and escape sphere, `samples` points
/// per step. Also returns the holes as `(centre, horizon radius)` at the camera's time, for
/// [`plot`].
pub fn pixel_path(
    scene: &Scene,
    i: u32,
    j: u32,
    samples: usize,
) -> Result<(Path, Vec<([f64; 3], f64)>), SceneError> {
    scene.validate()?;
    let scene = scene.frame(0)?.scene;
    let (w, h) = (scene.image.width, scene.image.height);
    if i >= w || j >= h {
        return Err(SceneError::Invalid {
            field: "--pixel".to_owned(),
            value: format!("{i},{j}"),
            allowed: format!("expected a column below {w} and a row below {h}"),
        });
    }
    let (boxed, (centre, radius), length) = crate::scene_spacetime(&scene)?;
    let st: &dyn Spacetime = &*boxed;
    let camera = crate::camera_in(&st, &scene)?;
    let ig = &scene.integrator;
    let settings = TraceSettings::new(ig.tolerance, ig.max_steps, radius, centre, length);
    let n = pixel_direction(&scene.image, i, j);
    let p = camera.covariant(&camera.ray(&n));
    let path = null_path(&st, camera.x, p, &settings, samples);
    let t = scene.camera.time;
    let holes = scene
        .black_holes
        .iter()
        .map(|b| {
            let a = b.spin * b.mass;
            (b.position_at(t), b.mass + (b.mass * b.mass - a * a).sqrt())
        })
        .collect();
    Ok((path, holes))
}

fn row(lambda: f64, y: &[f64; 8]) -> [f64; 9] {
    [lambda, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]]
}

impl Path {
    /// The path as CSV: a header row of [`COLUMNS`], then one row per sample, each number
    /// written so that it reads back exactly.
    pub fn csv(&self) -> String {
        let mut out = COLUMNS.join(",");
        out.push('\n');
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// The path as a NumPy `.npy` array of shape `(samples, 9)`, float64, columns [`COLUMNS`].
    pub fn npy(&self) -> Vec<u8> {
        let flat: Vec<f64> = self.rows.iter().flatten().copied().collect();
        crate::npy::encode(&[self.rows.len(), COLUMNS.len()], &flat)
    }

    /// The samples' Cartesian positions (the chart's `x, y, z`, or `r, θ, φ` converted).
    pub fn cartesian(&self) -> Vec<[f64; 3]> {
        self.rows
            .iter()
            .map(|r| match self.chart {
                Chart::Cartesian => [r[2], r[3], r[4]],
                Chart::Spherical => {
                    let (rr, th, ph) = (r[2], r[3], r[4]);
                    [
                        rr * th.sin() * ph.cos(),
                        rr * th.sin() * ph.sin(),
                        rr * th.cos(),
                    ]
                }
            })
            .collect()
    }
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Draws `path` in the x-y and x-z planes side by side, with the holes (`(centre, radius)`,
/// drawn as black disks at their horizon radius), in a window about the holes and the path's
/// start (without holes, about the whole path). PNG bytes.
pub fn plot(path: &Path, holes: &[([f64; 3], f64)], title: &str) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let pts = path.cartesian();
    let (w, h) = (1200u32, 600u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((1, 2));
        for (panel, (axis, name)) in panels.iter().zip([(1usize, "y"), (2usize, "z")]) {
            // A square window about the holes that holds the path's start (the camera) and
            // the holes with room around them: the far part of an escaping ray runs off it.
            let first = pts.first().copied().unwrap_or([0.0; 3]);
            let (mut lo, mut hi) = ([first[0], first[axis]], [first[0], first[axis]]);
            for (c, r) in holes {
                for (q, d) in [(c[0], 4.0 * r), (c[axis], 4.0 * r)].iter().zip([0, 1]) {
                    lo[d] = lo[d].min(q.0 - q.1);
                    hi[d] = hi[d].max(q.0 + q.1);
                }
            }
            if holes.is_empty() {
                for p in &pts {
                    lo = [lo[0].min(p[0]), lo[1].min(p[axis])];
                    hi = [hi[0].max(p[0]), hi[1].max(p[axis])];
                }
            }
            let half = 0.6 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
            let mid = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
            let mut chart = ChartBuilder::on(panel)
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(mid[0] - half..mid[0] + half, mid[1] - half..mid[1] + half)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("x")
                .y_desc(name)
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(|e| e.to_string())?;
            for (c, r) in holes {
                let n = 64;
                let disk: Vec<(f64, f64)> = (0..=n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        (c[0] + r * a.cos(), c[axis] + r * a.sin())
                    })
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(disk, BLACK.filled())))
                    .map_err(|e| e.to_string())?;
            }
            // The path in pieces inside the window (a line to a point outside would be drawn
            // along the border).
            let inside =
                |p: &[f64; 3]| (p[0] - mid[0]).abs() <= half && (p[axis] - mid[1]).abs() <= half;
            let mut run: Vec<(f64, f64)> = Vec::new();
            for p in pts.iter().chain(std::iter::once(&[f64::INFINITY; 3])) {
                if inside(p) {
                    run.push((p[0], p[axis]));
                } else if !run.is_empty() {
                    chart
                        .draw_series(LineSeries::new(run.drain(..), RED.stroke_width(2)))
                        .map_err(|e| e.to_string())?;
                }
            }
            if let Some(p) = pts.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (p[0], p[axis]),
                        5,
                        BLUE.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or("plot buffer")?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(png)
}

/// The Cartesian direction of a path's velocity at its last sample (for checks).
pub fn final_direction(path: &Path, st: &impl Spacetime) -> Option<[f64; 3]> {
    let r = path.rows.last()?;
    let (dx, _) = st.hamiltonian_rhs(&[r[1], r[2], r[3], r[4]], &[r[5], r[6], r[7], r[8]]);
    let v = chart_to_cartesian(
        path.chart,
        &[r[1], r[2], r[3], r[4]],
        &[dx[1], dx[2], dx[3]],
    );
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    Some([v[0] / n, v[1] / n, v[2] / n])
}
