//! A freely falling camera: its worldline, a timelike geodesic, and its axes,
//! parallel-transported along it, frame by frame (`docs/scenes.md`, `motion = "geodesic"`).
//!
//! Invariant: frame `k` of a [`CameraPath`] is the camera at proper time exactly `k dt` after the
//! first camera's event, its `e0` the geodesic's 4-velocity there and its axes the first
//! camera's axes parallel-transported along the geodesic; nothing is renormalised on the way,
//! so how far the tetrad is from orthonormal ([`FrameCamera::norm_error`],
//! [`FrameCamera::orthonormality_error`]) says how well the integration went.
//!
//! The worldline is Hamilton's equations for `H = 1/2 g^ab p_a p_b` with `p_a = g_ab u^b`, the
//! spacetime's own [`Spacetime::hamiltonian_rhs`]: for `g(u, u) = -1` the affine parameter is the
//! proper time `τ`, and `dx^a/dτ = g^ab p_b = u^a`. The axes `V` (forward, right, up) ride along
//! as contravariant components with `dV^a/dτ = -Γ^a_bc u^b V^c`, the spacetime's
//! [`Spacetime::christoffel`]. The 20 components (position, momentum, three axes) are one state
//! of the adaptive Dormand-Prince integrator of [`crate::ode`], with error control over all of
//! them ([`PathNorm`]), and the frames are read off its continuous extension at `τ = k dt`, so
//! the frame times do not disturb the step sizes. No metric formula is written here.
//!
//! Where the path stops ([`PathStop`]): the camera enters the capture region
//! ([`Spacetime::is_captured`], the horizon; rendering from inside a horizon is not supported, so
//! the frames end before it, and the entry's proper time is located on the continuous
//! extension), enters one of the metric's escape regions ([`Spacetime::escaped`]), the state
//! goes NaN or infinite or the step size underflows, or a frame takes more than
//! [`PathSettings::max_steps`] steps. The frames before the stop are kept.
//!
//! Charts: only Cartesian charts ([`Chart::Cartesian`], all the Kerr-Schild kernels a scene's
//! holes use) are supported. A spherical chart's axis `sin θ = 0` is a coordinate singularity
//! that a falling camera can cross, and in Boyer-Lindquist coordinates a camera falling in
//! takes infinite coordinate time to reach the horizon, so the path would stall there instead of
//! stopping: [`camera_path`] refuses a spherical chart ([`FreefallError::SphericalChart`]).
//!
//! Time-dependent spacetimes (moving and orbiting holes) need nothing special: the coordinates
//! are `(t, x, y, z)` and the kernels depend on `t`.

use crate::camera::Camera;
use crate::geometry::{dot, lower};
use crate::ode::{Dopri5, Norm, Outcome, StepFailure};
use crate::scene::{Scene, SceneError};
use kernels::{Chart, Spacetime};
use std::fmt;

/// Components of the integrated state: position, momentum and three axes.
const STATE: usize = 20;

/// How a camera path is integrated and sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSettings {
    /// Proper time between frames (`[animation] dt` for a geodesic camera), `> 0`.
    pub dt: f64,
    /// How many frames, the first camera's event being frame 0.
    pub frames: usize,
    /// Error target of the adaptive step (`[integrator] tolerance`), in `(0, 1)`: relative to
    /// the distance from [`PathSettings::centre`] for the position, to the length of the
    /// momentum and of each axis for those.
    pub tolerance: f64,
    /// The length scale of the spacetime (the holes' total mass): the absolute part of the
    /// position tolerance, `> 0`.
    pub length_scale: f64,
    /// The point whose distance sets the position tolerance (the holes' centre of mass).
    pub centre: [f64; 3],
    /// Accepted steps allowed from one frame to the next before the path stops
    /// ([`StopReason::StepLimit`]).
    pub max_steps: u64,
}

impl PathSettings {
    /// `frames` frames `dt` apart in proper time at `tolerance`, about a unit mass at the
    /// origin, at most 100000 steps between frames.
    pub fn new(dt: f64, frames: usize, tolerance: f64) -> Self {
        PathSettings {
            dt,
            frames,
            tolerance,
            length_scale: 1.0,
            centre: [0.0; 3],
            max_steps: 100_000,
        }
    }
}

/// The camera of one frame.
#[derive(Clone, Debug)]
pub struct FrameCamera {
    /// The event, the metric there and the tetrad: `e0` the 4-velocity `u^a`, the axes
    /// parallel-transported (as integrated: not re-orthonormalised).
    pub camera: Camera,
    /// Proper time since frame 0: `k dt` for frame `k`.
    pub proper_time: f64,
    /// `g(u, u) + 1`: how far the 4-velocity has drifted from unit (0 exactly).
    pub norm_error: f64,
    /// `max |g(e_a, e_b) - η_ab|` over the tetrad `e0, forward, right, up`.
    pub orthonormality_error: f64,
}

/// Why a camera path ended before its last frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopReason {
    /// The camera entered the spacetime's capture region (a horizon).
    Captured,
    /// The camera entered the region of the metric's `i`-th `escape` statement (another
    /// asymptotic region).
    EscapeRegion(usize),
    /// The integrator could not go on (NaN or infinity, or a step size below rounding).
    Failed(StepFailure),
    /// More than [`PathSettings::max_steps`] steps between two frames.
    StepLimit(u64),
}

/// Where and why a camera path ended early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathStop {
    /// The first frame not produced (the number of frames produced).
    pub frame: usize,
    /// The proper time at which it happened: where the camera entered the region (located to
    /// rounding on the integrator's continuous extension), or where the integration stopped.
    pub proper_time: f64,
    /// What happened.
    pub reason: StopReason,
}

impl fmt::Display for PathStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (k, tau) = (self.frame, self.proper_time);
        match self.reason {
            StopReason::Captured => write!(
                f,
                "the freely falling camera enters the black hole's capture region (horizon) at \
                 proper time {tau}, before frame {k}; rendering from inside a horizon is not \
                 supported: ask for fewer frames or a shorter dt"
            ),
            StopReason::EscapeRegion(i) => write!(
                f,
                "the freely falling camera enters the escape region of sky {i} at proper time \
                 {tau}, before frame {k}; rendering from there is not supported"
            ),
            StopReason::Failed(StepFailure::NonFinite) => write!(
                f,
                "the freely falling camera's worldline became NaN or infinite at proper time \
                 {tau}, before frame {k}"
            ),
            StopReason::Failed(StepFailure::Underflow) => write!(
                f,
                "the integrator's step size for the freely falling camera fell below rounding \
                 at proper time {tau}, before frame {k}"
            ),
            StopReason::StepLimit(n) => write!(
                f,
                "the freely falling camera's worldline needed more than {n} steps to reach \
                 frame {k} (at proper time {tau})"
            ),
        }
    }
}

/// A camera path that cannot be computed, or (from [`CameraPath::complete`]) one that ended
/// early.
#[derive(Clone, Debug, PartialEq)]
pub enum FreefallError {
    /// `dt` is not a positive finite number.
    Step(f64),
    /// The tolerance is not in `(0, 1)`.
    Tolerance(f64),
    /// The length scale is not a positive finite number, or the centre is not finite.
    Scale(f64),
    /// The spacetime's chart is spherical (see the module documentation).
    SphericalChart,
    /// The first camera's `e0` is not a future-directed unit timelike vector or its tetrad is
    /// not orthonormal: the largest `|g(e_a, e_b) - η_ab|`, or NaN.
    NotOrthonormal(f64),
    /// The path ended before its last frame.
    Stopped(PathStop),
}

impl fmt::Display for FreefallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FreefallError::Step(dt) => write!(
                f,
                "proper time between frames dt = {dt}: expected a positive finite number"
            ),
            FreefallError::Tolerance(t) => {
                write!(f, "tolerance = {t}: expected a number in (0, 1)")
            }
            FreefallError::Scale(l) => write!(
                f,
                "length scale = {l} (or a centre that is not finite): expected a positive \
                 finite number"
            ),
            FreefallError::SphericalChart => write!(
                f,
                "a freely falling camera needs a Cartesian chart: this metric's chart is \
                 spherical, whose axis and (Boyer-Lindquist) horizon are coordinate \
                 singularities on a falling worldline; use a Kerr-Schild metric"
            ),
            FreefallError::NotOrthonormal(e) => write!(
                f,
                "the first camera's tetrad is not orthonormal with a future-directed e0 \
                 (largest |g(e_a, e_b) - eta_ab| = {e})"
            ),
            FreefallError::Stopped(stop) => stop.fmt(f),
        }
    }
}

impl std::error::Error for FreefallError {}

impl From<FreefallError> for SceneError {
    fn from(e: FreefallError) -> SceneError {
        let reason = e.to_string();
        match e {
            FreefallError::Step(dt) => SceneError::Invalid {
                field: "animation.dt".to_owned(),
                value: format!("{dt:?}"),
                allowed: "expected a positive finite proper time".to_owned(),
            },
            FreefallError::Tolerance(t) => SceneError::Invalid {
                field: "integrator.tolerance".to_owned(),
                value: format!("{t:?}"),
                allowed: "expected a number in (0, 1)".to_owned(),
            },
            _ => SceneError::Unsupported {
                field: "camera.motion".to_owned(),
                reason,
            },
        }
    }
}

/// The frames of a freely falling camera and, if it ended early, why.
#[derive(Clone, Debug)]
pub struct CameraPath {
    /// Frame `k` at proper time `k dt`; all that were asked for unless `stop` says otherwise.
    pub frames: Vec<FrameCamera>,
    /// `None` when every frame was produced.
    pub stop: Option<PathStop>,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Evaluations of the right-hand side (each one `hamiltonian_rhs` and one `christoffel`).
    pub evaluations: u64,
}

impl CameraPath {
    /// All the frames, or the reason there are fewer ([`FreefallError::Stopped`]): what a
    /// renderer that must draw every frame asks for.
    pub fn complete(self) -> Result<Vec<FrameCamera>, FreefallError> {
        match self.stop {
            None => Ok(self.frames),
            Some(stop) => Err(FreefallError::Stopped(stop)),
        }
    }
}

/// The error norm of the state `(x^a, p_a, forward^a, right^a, up^a)`: Hairer's root mean
/// square over the 20 components with one scale per block, `tol sqrt(rho^2 + L^2)` for the
/// position (`rho` the larger distance from the centre at the two ends of the step, `L` the
/// length scale) and `tol |w|` for the momentum and for each axis (`|w|` the larger Euclidean
/// length of that block's four components at the two ends). So a step may move the camera by
/// about `tol` of its distance and turn its momentum and axes by about `tol` radians.
#[derive(Clone, Copy, Debug)]
pub struct PathNorm {
    centre: [f64; 3],
    length2: f64,
    /// `1 / (20 tol^2)`.
    inv_n_tol2: f64,
}

impl PathNorm {
    /// The norm for relative error target `tolerance` about a mass `length_scale` at `centre`.
    pub fn new(tolerance: f64, centre: [f64; 3], length_scale: f64) -> Self {
        PathNorm {
            centre,
            length2: length_scale * length_scale,
            inv_n_tol2: 1.0 / (STATE as f64 * tolerance * tolerance),
        }
    }

    fn rho2(&self, y: &[f64; STATE]) -> f64 {
        let c = &self.centre;
        (y[1] - c[0]).powi(2) + (y[2] - c[1]).powi(2) + (y[3] - c[2]).powi(2)
    }
}

/// `sum of squares of v[4 b..4 b + 4]`.
fn block2(v: &[f64; STATE], b: usize) -> f64 {
    v[4 * b..4 * b + 4].iter().map(|c| c * c).sum()
}

impl Norm<STATE> for PathNorm {
    fn scaled(&self, v: &[f64; STATE], y0: &[f64; STATE], y1: &[f64; STATE]) -> f64 {
        self.scaled2(v, y0, y1).sqrt()
    }

    fn scaled2(&self, v: &[f64; STATE], y0: &[f64; STATE], y1: &[f64; STATE]) -> f64 {
        let rho2 = self.rho2(y0).max(self.rho2(y1)) + self.length2;
        let mut s = block2(v, 0) / rho2;
        for b in 1..5 {
            let w2 = block2(y0, b).max(block2(y1, b)).max(f64::MIN_POSITIVE);
            s += block2(v, b) / w2;
        }
        s * self.inv_n_tol2
    }
}

/// Four components of the state from `4 b`.
fn part(y: &[f64; STATE], b: usize) -> [f64; 4] {
    [y[4 * b], y[4 * b + 1], y[4 * b + 2], y[4 * b + 3]]
}

/// The right-hand side: Hamilton's equations and the parallel transport of the three axes.
fn rhs<S: Spacetime>(st: &S, y: &[f64; STATE]) -> [f64; STATE] {
    let x = part(y, 0);
    let (u, dp) = st.hamiltonian_rhs(&x, &part(y, 1));
    let gamma = st.christoffel(&x);
    // m[a][c] = Γ^a_bc u^b, so dV^a/dτ = -m[a][c] V^c.
    let mut m = [[0.0; 4]; 4];
    for a in 0..4 {
        for c in 0..4 {
            m[a][c] = (0..4).map(|b| gamma[a][b][c] * u[b]).sum();
        }
    }
    let mut out = [0.0; STATE];
    out[..4].copy_from_slice(&u);
    out[4..8].copy_from_slice(&dp);
    for axis in 2..5 {
        let v = part(y, axis);
        for a in 0..4 {
            out[4 * axis + a] = -(0..4).map(|c| m[a][c] * v[c]).sum::<f64>();
        }
    }
    out
}

/// `max |g(e_a, e_b) - η_ab|` over the tetrad (NaN if any product is).
fn orthonormality(g: &[[f64; 4]; 4], legs: &[[f64; 4]; 4]) -> f64 {
    let mut worst = 0.0f64;
    for a in 0..4 {
        for b in a..4 {
            let eta = match (a, b) {
                (0, 0) => -1.0,
                _ if a == b => 1.0,
                _ => 0.0,
            };
            let e = (dot(g, &legs[a], &legs[b]) - eta).abs();
            if e.is_nan() {
                return f64::NAN;
            }
            worst = worst.max(e);
        }
    }
    worst
}

/// The camera of the state `y` at proper time `tau`.
fn frame_of<S: Spacetime>(st: &S, y: &[f64; STATE], tau: f64) -> FrameCamera {
    let x = part(y, 0);
    let (u, _) = st.hamiltonian_rhs(&x, &part(y, 1));
    let g = st.metric(&x);
    let camera = Camera {
        x,
        g,
        e0: u,
        forward: part(y, 2),
        right: part(y, 3),
        up: part(y, 4),
    };
    FrameCamera {
        norm_error: dot(&g, &u, &u) + 1.0,
        orthonormality_error: orthonormality(
            &g,
            &[camera.e0, camera.forward, camera.right, camera.up],
        ),
        camera,
        proper_time: tau,
    }
}

/// The first fraction of `[0, 1]` at which `inside` holds, given that it holds at 1 and not
/// at 0: bisection to rounding.
fn entry_fraction(inside: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if inside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Why the camera may not be at `x`, if it may not.
fn forbidden<S: Spacetime>(st: &S, x: &[f64; 4]) -> Option<StopReason> {
    if st.is_captured(x) {
        Some(StopReason::Captured)
    } else {
        st.escaped(x).map(StopReason::EscapeRegion)
    }
}

/// Times in a row an attempt that went NaN or infinite is retried with a quarter of the step
/// before the path stops (a trial step that overshoots into a singularity says nothing about
/// the worldline; a worldline that runs into one ends when its steps underflow there).
const NONFINITE_RETRIES: u32 = 8;

/// The freely falling camera through `first`'s event with 4-velocity `first.e0`: `frames`
/// frames `dt` apart in proper time, integrated to `tolerance` about a unit mass at the origin.
/// [`camera_path_with`] with [`PathSettings::new`].
///
/// ```
/// use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
/// use renderer::freefall::camera_path;
/// use renderer::scene::CameraSettings;
/// use renderer::Camera;
/// let hole = SchwarzschildKs { params: SchwarzschildKsParams { M: 1.0 } };
/// // At rest at r = 20 M, looking at the hole: it falls straight in.
/// let settings = CameraSettings { position: [20.0, 0.0, 0.0], ..CameraSettings::default() };
/// let first = Camera::new(&hole, &settings).unwrap();
/// let path = camera_path(&hole, &first, 10.0, 5, 1e-10).unwrap();
/// assert!(path.stop.is_none() && path.frames.len() == 5);
/// let last = &path.frames[4];
/// assert_eq!(last.proper_time, 40.0);
/// assert!(last.camera.x[1] < 20.0 && last.norm_error.abs() < 1e-9);
/// ```
pub fn camera_path<S: Spacetime>(
    spacetime: &S,
    first: &Camera,
    dt: f64,
    frames: usize,
    tolerance: f64,
) -> Result<CameraPath, FreefallError> {
    camera_path_with(spacetime, first, &PathSettings::new(dt, frames, tolerance))
}

/// The freely falling camera through `first`'s event with 4-velocity `first.e0` and axes
/// `first`'s, parallel-transported: frame `k` at proper time `k settings.dt`, up to
/// `settings.frames` frames (see the module documentation for the method and where it stops).
///
/// Errors (nothing integrated): `dt`, the tolerance or the length scale out of range, a
/// spherical chart, a first tetrad that is not orthonormal to 1e-6 with `e0` future-directed.
/// A camera path that ends early is not an error: [`CameraPath::stop`] says why (and
/// [`CameraPath::complete`] makes it one).
pub fn camera_path_with<S: Spacetime>(
    spacetime: &S,
    first: &Camera,
    settings: &PathSettings,
) -> Result<CameraPath, FreefallError> {
    let PathSettings {
        dt,
        frames,
        tolerance,
        length_scale,
        centre,
        max_steps,
    } = *settings;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(FreefallError::Step(dt));
    }
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(FreefallError::Tolerance(tolerance));
    }
    if !(length_scale.is_finite() && length_scale > 0.0 && centre.iter().all(|c| c.is_finite())) {
        return Err(FreefallError::Scale(length_scale));
    }
    if spacetime.chart() == Chart::Spherical {
        return Err(FreefallError::SphericalChart);
    }
    let g = spacetime.metric(&first.x);
    let legs = [first.e0, first.forward, first.right, first.up];
    let error = orthonormality(&g, &legs);
    let future = first.e0[0] > 0.0;
    if !(error <= 1e-6 && future && first.x.iter().all(|c| c.is_finite())) {
        return Err(FreefallError::NotOrthonormal(error));
    }

    let mut y0 = [0.0; STATE];
    y0[..4].copy_from_slice(&first.x);
    y0[4..8].copy_from_slice(&lower(&g, &first.e0));
    for (b, leg) in legs.iter().enumerate().skip(1) {
        y0[4 * (b + 1)..4 * (b + 2)].copy_from_slice(leg);
    }

    let mut path = CameraPath {
        frames: Vec::with_capacity(frames),
        stop: None,
        steps: 0,
        evaluations: 0,
    };
    let stop = |k: usize, tau: f64, reason: StopReason| {
        Some(PathStop {
            frame: k,
            proper_time: tau,
            reason,
        })
    };
    if frames == 0 {
        return Ok(path);
    }
    if let Some(reason) = forbidden(spacetime, &first.x) {
        path.stop = stop(0, 0.0, reason);
        return Ok(path);
    }
    path.frames.push(frame_of(spacetime, &y0, 0.0));

    let norm = PathNorm::new(tolerance, centre, length_scale);
    let mut f = |y: &[f64; STATE]| rhs(spacetime, y);
    // The camera's own time scale for the first step: the light-crossing time of its distance.
    let time_scale = (norm.rho2(&y0) + norm.length2).sqrt();
    let mut ig = Dopri5::new(&mut f, y0, &norm, time_scale);
    let mut steps_since_frame = 0u64;
    let mut retries = 0u32;
    // Whether a trial step went NaN or infinite since the last frame: steps that keep shrinking
    // toward a point where the spacetime is not finite end in an underflow, reported as NaN.
    let mut nonfinite = false;
    while path.frames.len() < frames {
        let k = path.frames.len();
        if steps_since_frame >= max_steps {
            path.stop = stop(k, ig.lambda, StopReason::StepLimit(max_steps));
            break;
        }
        if ig.underflow() {
            let failure = if nonfinite {
                StepFailure::NonFinite
            } else {
                StepFailure::Underflow
            };
            path.stop = stop(k, ig.lambda, StopReason::Failed(failure));
            break;
        }
        let start = ig.lambda;
        match ig.attempt(&mut f, &norm) {
            Outcome::Rejected => continue,
            Outcome::Failed(failure) => {
                nonfinite = true;
                if retries < NONFINITE_RETRIES {
                    retries += 1;
                    ig.h *= 0.25;
                    continue;
                }
                path.stop = stop(k, ig.lambda, StopReason::Failed(failure));
                break;
            }
            Outcome::Accepted => {}
        }
        retries = 0;
        steps_since_frame += 1;
        let end = ig.lambda;
        let dense = ig.dense();
        let x_end = part(&ig.y, 0);
        // Where in this step the camera entered a forbidden region, if it did.
        let entry = forbidden(spacetime, &x_end).map(|reason| {
            let theta =
                entry_fraction(|th| forbidden(spacetime, &part(&dense.eval(th), 0)).is_some());
            (start + theta * dense.h, reason)
        });
        // The frames inside this step, each at exactly k dt.
        while path.frames.len() < frames {
            let k = path.frames.len();
            let tau = k as f64 * dt;
            if tau > end {
                break;
            }
            if let Some((tau_in, reason)) = entry {
                if tau >= tau_in {
                    path.stop = stop(k, tau_in, reason);
                    break;
                }
            }
            let theta = ((tau - start) / dense.h).clamp(0.0, 1.0);
            let y = if tau == end { ig.y } else { dense.eval(theta) };
            if let Some(reason) = forbidden(spacetime, &part(&y, 0)) {
                path.stop = stop(k, tau, reason);
                break;
            }
            path.frames.push(frame_of(spacetime, &y, tau));
            steps_since_frame = 0;
            nonfinite = false;
        }
        if path.stop.is_some() {
            break;
        }
        if let Some((tau_in, reason)) = entry {
            path.stop = stop(path.frames.len(), tau_in, reason);
            break;
        }
    }
    path.steps = ig.steps;
    path.evaluations = ig.evaluations;
    Ok(path)
}

/// The freely falling camera of `scene` (`motion = "geodesic"`): `frames` frames `dt` apart in
/// proper time, from the camera of `scene.camera` (its tetrad as for a still picture), in the
/// spacetime [`crate::render_scene`] renders the scene's holes with ([`crate::holes`]: one hole
/// its kernel alone, two at rest their pair kernel, others their superposition, none flat
/// space), integrated to
/// `integrator.tolerance` about the holes' centre of mass with their total mass as the length
/// scale. Errors: the scene's ([`Scene::validate`]), the camera's ([`Camera::new`]) and
/// [`FreefallError`]'s, as scene errors.
pub fn scene_path(scene: &Scene, dt: f64, frames: usize) -> Result<CameraPath, SceneError> {
    scene.validate()?;
    let (boxed, (centre, _), length) = crate::scene_spacetime(scene)?;
    let settings = PathSettings {
        length_scale: length,
        centre,
        ..PathSettings::new(dt, frames, scene.integrator.tolerance)
    };
    let st: &dyn Spacetime = &*boxed;
    let first = Camera::new(&st, &scene.camera)?;
    Ok(camera_path_with(&st, &first, &settings)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::CameraSettings;
    use kernels::minkowski::Minkowski;

    #[test]
    fn flat_space_is_a_straight_line_with_fixed_axes() {
        let st = Minkowski::default();
        let settings = CameraSettings {
            position: [3.0, 1.0, -2.0],
            velocity: [0.3, -0.4, 0.5],
            ..CameraSettings::default()
        };
        let first = Camera::new(&st, &settings).unwrap();
        let path = camera_path(&st, &first, 0.7, 6, 1e-10).unwrap();
        assert!(path.stop.is_none());
        for (k, fr) in path.frames.iter().enumerate() {
            let tau = k as f64 * 0.7;
            assert_eq!(fr.proper_time, tau);
            for a in 0..4 {
                let want = first.x[a] + tau * first.e0[a];
                assert!((fr.camera.x[a] - want).abs() < 1e-12, "frame {k}");
                assert!((fr.camera.forward[a] - first.forward[a]).abs() < 1e-14);
                assert!((fr.camera.up[a] - first.up[a]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let st = Minkowski::default();
        let first = Camera::new(&st, &CameraSettings::default()).unwrap();
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = camera_path(&st, &first, dt, 3, 1e-8).unwrap_err();
            assert!(matches!(e, FreefallError::Step(_)), "{e}");
        }
        for tol in [0.0, 1.0, f64::NAN] {
            let e = camera_path(&st, &first, 1.0, 3, tol).unwrap_err();
            assert!(matches!(e, FreefallError::Tolerance(_)), "{e}");
        }
        let mut bent = first.clone();
        bent.forward[1] += 0.1;
        let e = camera_path(&st, &bent, 1.0, 3, 1e-8).unwrap_err();
        assert!(matches!(e, FreefallError::NotOrthonormal(_)), "{e}");
        let mut past = first.clone();
        past.e0 = past.e0.map(|c| -c);
        assert!(camera_path(&st, &past, 1.0, 3, 1e-8).is_err());
        let mut nan = first;
        nan.x[1] = f64::NAN;
        assert!(camera_path(&st, &nan, 1.0, 3, 1e-8).is_err());
        let e: SceneError = FreefallError::Step(-1.0).into();
        assert!(e.to_string().contains("animation.dt"), "{e}");
    }

    #[test]
    fn spherical_chart_is_refused() {
        let st = kernels::schwarzschild::Schwarzschild {
            params: kernels::schwarzschild::SchwarzschildParams { M: 1.0 },
        };
        let settings = CameraSettings {
            position: [10.0, 0.0, 1.0],
            ..CameraSettings::default()
        };
        let first = Camera::new(&st, &settings).unwrap();
        let e = camera_path(&st, &first, 1.0, 3, 1e-8).unwrap_err();
        assert_eq!(e, FreefallError::SphericalChart);
        let e: SceneError = e.into();
        assert!(e.to_string().contains("camera.motion"), "{e}");
    }

    /// Flat space that goes NaN after coordinate time `nan_after` and whose half `x < 0` is an
    /// escape region (sky 1).
    struct Trap {
        flat: Minkowski,
        nan_after: f64,
    }

    impl Trap {
        fn poison<T>(&self, x: &[f64; 4], v: T, nan: T) -> T {
            if x[0] > self.nan_after {
                nan
            } else {
                v
            }
        }
    }

    impl Spacetime for Trap {
        fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
            self.flat.metric(x)
        }
        fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
            self.flat.inverse_metric(x)
        }
        fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
            self.flat.metric_derivatives(x)
        }
        fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
            let nan = [[[f64::NAN; 4]; 4]; 4];
            self.poison(x, self.flat.christoffel(x), nan)
        }
        fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
            self.flat.geodesic_acceleration(x, k)
        }
        fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
            self.flat.hamiltonian_rhs(x, p)
        }
        fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
            self.flat.geodesic_deviation(x, k, j)
        }
        fn is_captured(&self, _: &[f64; 4]) -> bool {
            false
        }
        fn escaped(&self, x: &[f64; 4]) -> Option<usize> {
            (x[1] < 0.0).then_some(1)
        }
    }

    /// A camera at x = 3 moving at 0.6 c toward -x (so `dx/dτ = -0.75`, `dt/dτ = 1.25`).
    fn trap_path(nan_after: f64, settings: &PathSettings) -> CameraPath {
        let st = Trap {
            flat: Minkowski::default(),
            nan_after,
        };
        let cs = CameraSettings {
            position: [3.0, 0.0, 0.0],
            velocity: [-0.6, 0.0, 0.0],
            ..CameraSettings::default()
        };
        let first = Camera::new(&st, &cs).unwrap();
        camera_path_with(&st, &first, settings).unwrap()
    }

    #[test]
    fn stops_cleanly() {
        // Into the escape region at x = 0: proper time 3 / 0.75 = 4, so frames 0..=3 at dt 1.
        let path = trap_path(f64::INFINITY, &PathSettings::new(1.0, 10, 1e-10));
        let stop = path.stop.unwrap();
        assert_eq!((stop.frame, stop.reason), (4, StopReason::EscapeRegion(1)));
        assert!((stop.proper_time - 4.0).abs() < 1e-9, "{stop:?}");
        assert_eq!(path.frames.len(), 4);
        assert!(
            stop.to_string().contains("escape region of sky 1"),
            "{stop}"
        );
        // NaN after t = 2.5, i.e. tau = 2: the frames before it stay, and the path ends there.
        let path = trap_path(2.5, &PathSettings::new(0.5, 10, 1e-10));
        let stop = path.stop.unwrap();
        assert_eq!(stop.reason, StopReason::Failed(StepFailure::NonFinite));
        assert!(
            stop.frame >= 4 && stop.frame == path.frames.len(),
            "{stop:?}"
        );
        assert!(path.frames.iter().all(|f| f.camera.x[0] <= 2.5));
        assert!((stop.proper_time - 2.0).abs() < 1e-6, "{stop:?}");
        // Too few steps allowed per frame.
        let settings = PathSettings {
            max_steps: 1,
            ..PathSettings::new(3.9, 2, 1e-12)
        };
        let path = trap_path(f64::INFINITY, &settings);
        assert_eq!(path.stop.unwrap().reason, StopReason::StepLimit(1));
        assert_eq!(path.frames.len(), 1);
        let e = path.complete().unwrap_err().to_string();
        assert!(e.contains("more than 1 steps"), "{e}");
    }

    #[test]
    fn no_frames_is_an_empty_path() {
        let st = Minkowski::default();
        let first = Camera::new(&st, &CameraSettings::default()).unwrap();
        let path = camera_path(&st, &first, 1.0, 0, 1e-8).unwrap();
        assert!(path.frames.is_empty() && path.stop.is_none());
    }
}
