//! Tracing one photon through a [`Spacetime`] with Hamilton's equations.
//!
//! The state is `y = (x^0..x^3, p_0..p_3)` with covariant momentum; the right-hand side is the
//! spacetime's `hamiltonian_rhs`, integrated by [`crate::ode::Dopri5`]. After every accepted step
//! the ray is tested, in this order:
//! 1. NaN or infinity anywhere: fate [`Fate::Nan`] (never drawn as a colour).
//! 2. It ended outside the escape sphere (radius `escape_radius` about `centre`): the crossing
//!    is located inside the step on the dense output (safeguarded Newton on
//!    `|x - centre|^2 - R^2`), so where the ray meets the sphere does not depend on where the
//!    steps happen to fall; fate [`Fate::Escaped`].
//! 3. The spacetime's `is_captured` holds at the end of the step: [`Fate::Captured`].
//! 4. The ray has stalled at a horizon: [`Fate::Captured`]. A ray traced backwards in time into
//!    the shadow of a Kerr-Schild hole never crosses the (future) horizon: it approaches it from
//!    outside as `t -> -inf`, reaching it at finite affine parameter with `dx^0/dλ` and the
//!    momentum diverging there, so the steps shrink geometrically and `is_captured` alone would
//!    never fire. A ray whose coordinate-time rate `|dx^0/dλ|` grows past [`STALL_FACTOR`] times
//!    its starting value (an infinite-redshift surface) or whose step size underflows counts as
//!    captured. (The thesis' program did the same: "the step size approaches zero".)
//! 5. After `max_steps` accepted steps: [`Fate::Undecided`].
//!
//! The null constraint `H = 1/2 g^ab p_a p_b = 1/2 p_a dx^a/dλ` is monitored for free from the
//! FSAL derivative; its maximum relative to `max(E^2, sum_a p_a^2)` is recorded, `E = |p_0|` at
//! the start. Far from the hole that is `|H| / E^2`; near a horizon, where the momentum
//! components diverge, it stays relative to their size (rounding alone makes `|H| / E^2` grow
//! like `|p|^2` there).

use crate::ode::{Dense, Dopri5, StepFailure};
use kernels::Spacetime;
use std::cell::Cell;

/// A ray whose `|dx^0/dλ|` exceeds this many times its value at the camera has stalled at a
/// horizon (see the module documentation). Escaping rays never come near: even grazing the
/// prograde photon orbit of a spin-0.99 hole the factor stays below ~10^3.
pub const STALL_FACTOR: f64 = 1e6;

/// What became of a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fate {
    /// Reached the escape sphere: shows the sky.
    Escaped,
    /// Fell into the hole (or stalled at its horizon).
    Captured,
    /// Still neither after `max_steps`.
    Undecided,
    /// The state became NaN or infinite.
    Nan,
}

impl Fate {
    /// The ray-map code: 0 escaped, 1 captured, 2 undecided, 3 NaN (an extension of DESIGN.md).
    pub fn code(self) -> u8 {
        match self {
            Fate::Escaped => 0,
            Fate::Captured => 1,
            Fate::Undecided => 2,
            Fate::Nan => 3,
        }
    }
}

/// Integration settings for one ray.
#[derive(Clone, Copy, Debug)]
pub struct TraceSettings {
    /// Error target of the adaptive step (see [`crate::ode`]).
    pub tolerance: f64,
    /// Accepted steps after which the ray is undecided.
    pub max_steps: u64,
    /// Radius of the escape sphere.
    pub escape_radius: f64,
    /// Centre of the escape sphere (the hole's position).
    pub centre: [f64; 3],
}

/// Where a ray met the escape sphere.
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    /// Position on the sphere.
    pub x: [f64; 4],
    /// Covariant momentum there.
    pub p: [f64; 4],
    /// Coordinate velocity `dx^a/dλ` there.
    pub velocity: [f64; 4],
}

impl Crossing {
    /// Unit (Euclidean) direction of the spatial coordinate velocity: the sky direction.
    pub fn direction(&self) -> [f64; 3] {
        let v = [self.velocity[1], self.velocity[2], self.velocity[3]];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    }
}

/// The outcome of [`trace`].
#[derive(Clone, Copy, Debug)]
pub struct Traced {
    /// What became of the ray.
    pub fate: Fate,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Calls of `hamiltonian_rhs`.
    pub rhs_evaluations: u64,
    /// The escape-sphere crossing, when the ray escaped.
    pub crossing: Option<Crossing>,
    /// `max |H| / max(E^2, sum_a p_a^2)` over the accepted steps (`E = |p_0|` at the start).
    pub max_constraint: f64,
}

fn split(y: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
    ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]])
}

fn join(a: [f64; 4], b: [f64; 4]) -> [f64; 8] {
    [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
}

fn dist2(y: &[f64; 8], c: &[f64; 3]) -> f64 {
    (y[1] - c[0]).powi(2) + (y[2] - c[1]).powi(2) + (y[3] - c[2]).powi(2)
}

/// The fraction `theta` of the step at which the dense output crosses the sphere, given that
/// it starts inside and ends outside.
pub fn crossing_fraction(dense: &Dense<8>, centre: &[f64; 3], radius: f64) -> f64 {
    let r2 = radius * radius;
    let g = |th: f64| {
        let y = dense.eval(th);
        let d = dense.eval_dtheta(th);
        let v = dist2(&y, centre) - r2;
        let dv = 2.0 * ((y[1] - centre[0]) * d[1] + (y[2] - centre[1]) * d[2] + (y[3] - centre[2]) * d[3]);
        (v, dv)
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (g0, g1) = (g(0.0).0, g(1.0).0);
    let mut th = if g1 > g0 { (-g0 / (g1 - g0)).clamp(0.0, 1.0) } else { 0.5 };
    for _ in 0..60 {
        let (v, dv) = g(th);
        if v == 0.0 {
            return th;
        }
        if v < 0.0 {
            lo = th;
        } else {
            hi = th;
        }
        let newton = th - v / dv;
        let next = if dv != 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - th).abs() <= 4.0 * f64::EPSILON || hi - lo <= 4.0 * f64::EPSILON {
            return next;
        }
        th = next;
    }
    th
}

/// Traces the photon starting at `x0` with covariant momentum `p0` forward in the affine
/// parameter until it escapes, is captured, goes NaN or runs out of steps.
pub fn trace<S: Spacetime>(st: &S, x0: [f64; 4], p0: [f64; 4], settings: &TraceSettings) -> Traced {
    let evaluations = Cell::new(0u64);
    let rhs = |y: &[f64; 8]| {
        evaluations.set(evaluations.get() + 1);
        let (x, p) = split(y);
        let (dx, dp) = st.hamiltonian_rhs(&x, &p);
        join(dx, dp)
    };
    let mut f = rhs;
    let e2 = (p0[0] * p0[0]).max(f64::MIN_POSITIVE);
    let constraint = |y: &[f64; 8], k: &[f64; 8]| {
        let scale = e2.max(y[4] * y[4] + y[5] * y[5] + y[6] * y[6] + y[7] * y[7]);
        0.5 * (y[4] * k[0] + y[5] * k[1] + y[6] * k[2] + y[7] * k[3]).abs() / scale
    };
    let mut ig = Dopri5::new(&mut f, join(x0, p0), settings.tolerance);
    let rate0 = ig.f[0].abs().max(1e-300);
    let mut max_constraint = constraint(&ig.y, &ig.f);
    let r2 = settings.escape_radius * settings.escape_radius;
    let mut crossing = None;
    let fate = loop {
        if ig.steps >= settings.max_steps {
            break Fate::Undecided;
        }
        let dense = match ig.advance(&mut f) {
            Ok(d) => d,
            Err(StepFailure::NonFinite) => break Fate::Nan,
            Err(StepFailure::Underflow) => break Fate::Captured,
        };
        max_constraint = max_constraint.max(constraint(&ig.y, &ig.f));
        if dist2(&ig.y, &settings.centre) >= r2 {
            let th = crossing_fraction(&dense, &settings.centre, settings.escape_radius);
            let y = dense.eval(th);
            let k = f(&y);
            if y.iter().chain(&k).any(|v| !v.is_finite()) {
                break Fate::Nan;
            }
            let (x, p) = split(&y);
            let (velocity, _) = split(&k);
            crossing = Some(Crossing { x, p, velocity });
            break Fate::Escaped;
        }
        if st.is_captured(&[ig.y[0], ig.y[1], ig.y[2], ig.y[3]]) || ig.f[0].abs() > STALL_FACTOR * rate0 {
            break Fate::Captured;
        }
    };
    Traced { fate, steps: ig.steps, rhs_evaluations: evaluations.get(), crossing, max_constraint }
}
