//! Explicit Runge-Kutta integrators for an accuracy-versus-time study of photon tracing.
//!
//! Invariant: [`trace_generic`] decides a ray by exactly the rules of [`crate::trace`], in the
//! same order, whatever the [`Method`]; only the integrator (and how the escape crossing is
//! located) differs, so that a method's accuracy and cost can be compared at equal footing.
//!
//! The state is `y = (x^0..x^3, p_0..p_3, ...)` of any size `N >= 8`: the photon in `y[0..8]`,
//! and after it anything that rides along (Jacobi fields, say), for an autonomous
//! `y' = f(y)`. The photon part is error-controlled in [`PhotonNorm`] (positions relative to
//! the distance from the hole, momenta relative to `|p|`); further components are carried with
//! the same steps but not error-controlled ([`PhotonPartNorm`]).
//!
//! The methods ([`Method`]):
//! - [`Method::Dopri5`]: Dormand-Prince 5(4), the integrator of `crate::trace` itself
//!   ([`crate::ode::Dopri5`]: same tableau, same controller, same first step), 6 evaluations of
//!   `f` per attempted step (FSAL).
//! - [`Method::Dop853`]: Hairer's DOP853 (Dormand-Prince 8(5,3); Hairer, Nørsett & Wanner,
//!   *Solving ODEs I*, II.5 and the code `dop853.f`): 12 stages, FSAL, the error estimate
//!   combining the embedded 5th- and 3rd-order ones as `dop853.f` does,
//!   `err = e5^2 / sqrt(e5^2 + 0.01 e3^2)` (each `e` the scaled norm of its error vector).
//!   Step control as `dop853.f` with `beta = 0`: `h_new = h clamp(0.9 err^(-1/8), 1/3, 6)`,
//!   never growing right after a rejection; first step by Hairer's starting-step algorithm for
//!   order 8, run in the ray's own time unit as [`crate::ode::Dopri5::new`] does. 11
//!   evaluations per attempted step, plus one (the FSAL stage) per accepted step.
//! - [`Method::Rk4`]: classical fixed-step 4th-order Runge-Kutta, with the step tied to the
//!   geometry rather than to an error estimate: `h = c (rho + M) / |dx/dλ|`, `rho` the
//!   distance from the hole's centre and `|dx/dλ|` the Euclidean length of the spatial
//!   coordinate velocity at the step's start, `M` the length scale. The knob `c` is the
//!   settings' `tolerance`: each step moves the ray by the fraction `c` of its distance from
//!   the hole (a fixed *relative* step). 4 evaluations per step.
//!
//! Escape: when a step ends outside the escape sphere, the crossing is found with the method
//! itself rather than an interpolant: the step is taken again from its start with a step size
//! `h*` chosen (from a cubic Hermite guess, then safeguarded Newton iterations, secant or
//! bisection where Newton would leave the bracket) so that `|x - centre| = R` to
//! [`CROSSING_TOLERANCE`] relative. The result holds the state there and `f` of it.

use crate::ode::{starting_step, Dopri5, Norm, Outcome, StepFailure};
use crate::trace::{dist2, p2, CaptureRule, Crossing, Fate, PhotonNorm, TraceSettings, Traced};
use kernels::Spacetime;
use std::cell::Cell;
use std::fmt;
use std::str::FromStr;

/// How closely the escape crossing of [`trace_generic`] is put on the escape sphere: `| |x -
/// centre| - R | <= CROSSING_TOLERANCE R`.
pub const CROSSING_TOLERANCE: f64 = 1e-13;

/// An explicit Runge-Kutta method (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Adaptive Dormand-Prince 5(4), the tracer's own integrator.
    Dopri5,
    /// Adaptive DOP853, Dormand-Prince 8(5,3).
    Dop853,
    /// Classical RK4 with the geometric step `h = c (rho + M) / |dx/dλ|`, `c` the tolerance.
    Rk4,
}

impl Method {
    /// Every method, in the order of the study.
    pub const ALL: [Method; 3] = [Method::Dopri5, Method::Dop853, Method::Rk4];

    /// The method's name: `"dopri5"`, `"dop853"` or `"rk4"` (what [`FromStr`] accepts).
    pub fn name(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Rk4 => "rk4",
        }
    }

    /// The order of the propagated solution: 5, 8 and 4.
    pub fn order(self) -> u32 {
        match self {
            Method::Dopri5 => 5,
            Method::Dop853 => 8,
            Method::Rk4 => 4,
        }
    }

    /// Evaluations of `f` per accepted step that was not preceded by a rejection (and per
    /// [`fixed_step`]): 6, 12 and 4.
    pub fn evaluations_per_step(self) -> u64 {
        match self {
            Method::Dopri5 => 6,
            Method::Dop853 => 12,
            Method::Rk4 => 4,
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a [`Method`]'s.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownMethod {
    /// The name given.
    pub name: String,
}

impl fmt::Display for UnknownMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown integration method `{}`; expected dopri5, dop853 or rk4",
            self.name
        )
    }
}

impl std::error::Error for UnknownMethod {}

impl FromStr for Method {
    type Err = UnknownMethod;

    fn from_str(s: &str) -> Result<Method, UnknownMethod> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod { name: s.to_owned() })
    }
}

/// [`PhotonNorm`] on the photon part `v[0..8]` of a state of any size `N >= 8`; components
/// beyond the eighth are not error-controlled.
#[derive(Clone, Copy, Debug)]
pub struct PhotonPartNorm(pub PhotonNorm);

#[inline(always)]
fn photon<const N: usize>(y: &[f64; N]) -> [f64; 8] {
    std::array::from_fn(|i| y[i])
}

impl<const N: usize> Norm<N> for PhotonPartNorm {
    #[inline]
    fn scaled(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        self.scaled2(v, y0, y1).sqrt()
    }

    #[inline]
    fn scaled2(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        <PhotonNorm as Norm<8>>::scaled2(&self.0, &photon(v), &photon(y0), &photon(y1))
    }
}

/// The DOP853 tableau (Hairer's `dop853.f`; the numbers as published there, to 30 digits).
mod tableau;

/// The stages of one DOP853 step of size `h` from `y` (`k0 = f(y)`): the 8th-order end and
/// the 12 stage derivatives. 11 evaluations of `f`.
#[inline(always)]
fn dop853_stages<const N: usize>(
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    k0: &[f64; N],
    h: f64,
) -> ([f64; N], [[f64; N]; tableau::STAGES]) {
    let mut k = [[0.0; N]; tableau::STAGES];
    k[0] = *k0;
    for s in 1..tableau::STAGES {
        let row = tableau::A[s];
        let arg: [f64; N] = std::array::from_fn(|i| {
            let mut acc = 0.0;
            for &(j, a) in row {
                acc += a * k[j][i];
            }
            y[i] + h * acc
        });
        k[s] = f(&arg);
    }
    let y_new = std::array::from_fn(|i| {
        let mut acc = 0.0;
        for &(j, b) in &tableau::B {
            acc += b * k[j][i];
        }
        y[i] + h * acc
    });
    (y_new, k)
}

/// One classical RK4 step: the end and `f` there. 4 evaluations of `f` (3 stages and the end).
#[inline(always)]
fn rk4_step<const N: usize>(
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
) -> ([f64; N], [f64; N]) {
    let k2 = f(&std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
    let k3 = f(&std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
    let k4 = f(&std::array::from_fn(|i| y[i] + h * k3[i]));
    let y_new = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
    let f_new = f(&y_new);
    (y_new, f_new)
}

fn finite<const N: usize>(a: &[f64; N]) -> bool {
    a.iter().all(|v| v.is_finite())
}

fn all_finite<const N: usize>(a: &[f64; N], b: &[f64; N]) -> bool {
    finite(a) && finite(b)
}

/// A norm that accepts every step (fixed steps of [`Dopri5`]).
struct AcceptAll;

impl<const N: usize> Norm<N> for AcceptAll {
    fn scaled(&self, _: &[f64; N], _: &[f64; N], _: &[f64; N]) -> f64 {
        0.0
    }
}

/// One step of `method` of size `h` from `y` (`fy = f(y)`), not error-controlled: the end of
/// the step and `f` there ([`Method::evaluations_per_step`] evaluations of `f`), or
/// [`StepFailure::NonFinite`] when either is NaN or infinite.
///
/// ```
/// use renderer::methods::{fixed_step, Method};
/// // y' = y from y = 1: one step of size 0.1 is e^0.1 to the method's order.
/// let mut f = |y: &[f64; 1]| [y[0]];
/// let (y, fy) = fixed_step(Method::Dop853, &mut f, &[1.0], &[1.0], 0.1).unwrap();
/// assert!((y[0] - 0.1f64.exp()).abs() < 1e-15 && fy == y);
/// ```
pub fn fixed_step<const N: usize>(
    method: Method,
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    fy: &[f64; N],
    h: f64,
) -> Result<([f64; N], [f64; N]), StepFailure> {
    let (y1, f1) = match method {
        Method::Dopri5 => {
            let mut ig = Dopri5::with_step(*y, *fy, h);
            match ig.attempt(f, &AcceptAll) {
                Outcome::Accepted => (ig.y, ig.f),
                Outcome::Failed(e) => return Err(e),
                Outcome::Rejected => unreachable!("a norm of 0 accepts every step"),
            }
        }
        Method::Dop853 => {
            let (y1, _) = dop853_stages(f, y, fy, h);
            let f1 = f(&y1);
            (y1, f1)
        }
        Method::Rk4 => rk4_step(f, y, fy, h),
    };
    if all_finite(&y1, &f1) {
        Ok((y1, f1))
    } else {
        Err(StepFailure::NonFinite)
    }
}

/// Whether `h` is too small to make progress at `lambda` (the test of [`Dopri5::underflow`]).
#[inline]
fn too_small(h: f64, lambda: f64) -> bool {
    h.is_nan() || h.abs() <= 1e-14 * lambda.abs().max(1e-3)
}

/// DOP853 safety factor, step-ratio limits and error exponent (`dop853.f` with `beta = 0`).
const DOP853_SAFETY: f64 = 0.9;
const DOP853_FAC_MIN: f64 = 1.0 / 3.0;
const DOP853_FAC_MAX: f64 = 6.0;
const DOP853_EXPONENT: f64 = 1.0 / 8.0;

/// An integrator of one of the methods, holding the current state and `f` there.
enum Stepper<const N: usize> {
    Dopri5(Dopri5<N>),
    Dop853 {
        y: [f64; N],
        f: [f64; N],
        lambda: f64,
        h: f64,
        steps: u64,
        rejected_last: bool,
    },
    Rk4 {
        y: [f64; N],
        f: [f64; N],
        lambda: f64,
        steps: u64,
        /// The relative step `c`.
        c: f64,
        centre: [f64; 3],
        length: f64,
    },
}

impl<const N: usize> Stepper<N> {
    fn y(&self) -> &[f64; N] {
        match self {
            Stepper::Dopri5(ig) => &ig.y,
            Stepper::Dop853 { y, .. } | Stepper::Rk4 { y, .. } => y,
        }
    }

    fn f(&self) -> &[f64; N] {
        match self {
            Stepper::Dopri5(ig) => &ig.f,
            Stepper::Dop853 { f, .. } | Stepper::Rk4 { f, .. } => f,
        }
    }

    fn lambda(&self) -> f64 {
        match self {
            Stepper::Dopri5(ig) => ig.lambda,
            Stepper::Dop853 { lambda, .. } | Stepper::Rk4 { lambda, .. } => *lambda,
        }
    }

    fn steps(&self) -> u64 {
        match self {
            Stepper::Dopri5(ig) => ig.steps,
            Stepper::Dop853 { steps, .. } | Stepper::Rk4 { steps, .. } => *steps,
        }
    }

    /// The geometric step of RK4 at `y`.
    #[inline]
    fn rk4_h(y: &[f64; N], fy: &[f64; N], c: f64, centre: &[f64; 3], length: f64) -> f64 {
        let speed = (fy[1] * fy[1] + fy[2] * fy[2] + fy[3] * fy[3]).sqrt();
        c * (dist2(y, centre).sqrt() + length) / speed
    }

    /// Whether the next step would be too small to make progress.
    fn underflow(&self) -> bool {
        match self {
            Stepper::Dopri5(ig) => ig.underflow(),
            Stepper::Dop853 { h, lambda, .. } => too_small(*h, *lambda),
            Stepper::Rk4 {
                y,
                f,
                lambda,
                c,
                centre,
                length,
                ..
            } => {
                let h = Self::rk4_h(y, f, *c, centre, *length);
                !h.is_finite() || too_small(h, *lambda)
            }
        }
    }

    /// Attempts steps until one is accepted; returns its size.
    fn advance(
        &mut self,
        func: &mut impl FnMut(&[f64; N]) -> [f64; N],
        norm: &impl Norm<N>,
    ) -> Result<f64, StepFailure> {
        match self {
            Stepper::Dopri5(ig) => loop {
                if ig.underflow() {
                    return Err(StepFailure::Underflow);
                }
                let h = ig.h;
                match ig.attempt(func, norm) {
                    Outcome::Accepted => return Ok(h),
                    Outcome::Rejected => {}
                    Outcome::Failed(e) => return Err(e),
                }
            },
            Stepper::Dop853 {
                y,
                f,
                lambda,
                h,
                steps,
                rejected_last,
            } => loop {
                if too_small(*h, *lambda) {
                    return Err(StepFailure::Underflow);
                }
                let (y_new, k) = dop853_stages(func, y, f, *h);
                let mut e5 = [0.0; N];
                let mut e3 = [0.0; N];
                for i in 0..N {
                    let (mut a5, mut a3) = (0.0, 0.0);
                    for &(j, e) in &tableau::ER {
                        a5 += e * k[j][i];
                    }
                    for &(j, b) in &tableau::B {
                        a3 += b * k[j][i];
                    }
                    for &(j, b) in &tableau::BHH {
                        a3 -= b * k[j][i];
                    }
                    e5[i] = *h * a5;
                    e3[i] = *h * a3;
                }
                let (s5, s3) = (norm.scaled2(&e5, y, &y_new), norm.scaled2(&e3, y, &y_new));
                let deno = s5 + 0.01 * s3;
                let err = if deno > 0.0 { s5 / deno.sqrt() } else { 0.0 };
                if !err.is_finite() || !finite(&y_new) {
                    return Err(StepFailure::NonFinite);
                }
                // h_new = h / fac with fac = clamp(err^(1/8) / safety, 1 / fac_max, 1 / fac_min).
                let grow = if err > 0.0 {
                    DOP853_SAFETY * err.powf(-DOP853_EXPONENT)
                } else {
                    DOP853_FAC_MAX
                };
                if err <= 1.0 {
                    let f_new = func(&y_new);
                    if !finite(&f_new) {
                        return Err(StepFailure::NonFinite);
                    }
                    let mut factor = grow.clamp(DOP853_FAC_MIN, DOP853_FAC_MAX);
                    if *rejected_last {
                        factor = factor.min(1.0);
                    }
                    let taken = *h;
                    *y = y_new;
                    *f = f_new;
                    *lambda += taken;
                    *steps += 1;
                    *h = taken * factor;
                    *rejected_last = false;
                    return Ok(taken);
                }
                *rejected_last = true;
                *h *= grow.max(DOP853_FAC_MIN);
            },
            Stepper::Rk4 {
                y,
                f,
                lambda,
                steps,
                c,
                centre,
                length,
            } => {
                let h = Self::rk4_h(y, f, *c, centre, *length);
                if !h.is_finite() || too_small(h, *lambda) {
                    return Err(StepFailure::Underflow);
                }
                let (y_new, f_new) = rk4_step(func, y, f, h);
                if !all_finite(&y_new, &f_new) {
                    return Err(StepFailure::NonFinite);
                }
                *y = y_new;
                *f = f_new;
                *lambda += h;
                *steps += 1;
                Ok(h)
            }
        }
    }
}

/// The outcome of [`trace_generic`]: [`Traced`] for a state of any size, with the final state.
#[derive(Clone, Copy, Debug)]
pub struct GenericTraced<const N: usize> {
    /// What became of the ray.
    pub fate: Fate,
    /// For a captured ray, the rule that caught it.
    pub capture: Option<CaptureRule>,
    /// Accepted integrator steps (the crossing search's steps not counted).
    pub steps: u64,
    /// Calls of `f`, all of them: starting step, rejected steps, the crossing search.
    pub rhs_evaluations: u64,
    /// The affine parameter at the end (at the crossing, for an escaped ray).
    pub lambda: f64,
    /// The final state: on the escape sphere for an escaped ray, else where the ray was
    /// decided.
    pub y: [f64; N],
    /// `f(y)`.
    pub f: [f64; N],
    /// `max |H| / max(E^2, sum_a p_a^2)` over the accepted steps, as [`Traced::max_constraint`].
    pub max_constraint: f64,
    /// The largest `|dx^0/dλ|` relative to the freeze rule's reference rate, as
    /// [`Traced::max_rate`].
    pub max_rate: f64,
}

impl<const N: usize> GenericTraced<N> {
    /// The escape-sphere crossing of the photon part, when the ray escaped.
    pub fn crossing(&self) -> Option<Crossing> {
        (self.fate == Fate::Escaped).then(|| Crossing {
            x: [self.y[0], self.y[1], self.y[2], self.y[3]],
            p: [self.y[4], self.y[5], self.y[6], self.y[7]],
            velocity: [self.f[0], self.f[1], self.f[2], self.f[3]],
            chart: kernels::Chart::Cartesian,
            sky: 0,
        })
    }

    /// The photon's result in the form [`crate::trace::trace`] gives it (what does not depend on
    /// `N`).
    pub fn to_traced(&self) -> Traced {
        Traced {
            fate: self.fate,
            capture: self.capture,
            steps: self.steps,
            rhs_evaluations: self.rhs_evaluations,
            crossing: self.crossing(),
            max_constraint: self.max_constraint,
            max_rate: self.max_rate,
            end: [self.y[0], self.y[1], self.y[2], self.y[3]],
        }
    }
}

/// The photon part of Hamilton's equations in `st`, as `f` for [`trace_generic`] with `N = 8`.
pub fn photon_rhs<S: Spacetime>(st: &S) -> impl Fn(&[f64; 8]) -> [f64; 8] + '_ {
    move |y: &[f64; 8]| {
        let (dx, dp) = st.hamiltonian_rhs(&[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]]);
        [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
    }
}

/// [`trace_generic`] of the photon at `x0` with covariant momentum `p0` alone (Hamilton's
/// equations of `st`): [`crate::trace::trace`] with another integrator.
pub fn trace_method<S: Spacetime>(
    st: &S,
    x0: [f64; 4],
    p0: [f64; 4],
    settings: &TraceSettings,
    method: Method,
) -> Traced {
    let y0 = [x0[0], x0[1], x0[2], x0[3], p0[0], p0[1], p0[2], p0[3]];
    trace_generic(st, photon_rhs(st), y0, settings, method).to_traced()
}

/// The running maxima of a ray (as `crate::trace` keeps them).
struct Monitor {
    rate0: f64,
    e2: f64,
    max_constraint: f64,
    max_rate: f64,
}

impl Monitor {
    fn see<const N: usize>(&mut self, y: &[f64; N], k: &[f64; N]) {
        let scale = self.e2.max(p2(y));
        let h = 0.5 * (y[4] * k[0] + y[5] * k[1] + y[6] * k[2] + y[7] * k[3]).abs();
        self.max_constraint = self.max_constraint.max(h / scale);
        self.max_rate = self.max_rate.max(k[0].abs() / self.rate0);
    }

    /// The result of a ray decided where `ig` stands.
    fn done<const N: usize>(
        &self,
        fate: Fate,
        capture: Option<CaptureRule>,
        ig: &Stepper<N>,
        rhs_evaluations: u64,
    ) -> GenericTraced<N> {
        GenericTraced {
            fate,
            capture,
            steps: ig.steps(),
            rhs_evaluations,
            lambda: ig.lambda(),
            y: *ig.y(),
            f: *ig.f(),
            max_constraint: self.max_constraint,
            max_rate: self.max_rate,
        }
    }
}

/// Traces the state `y0` (a photon `(x^a, p_a)` in `y0[0..8]`, anything riding along after it)
/// with the right-hand side `f` and the integrator `method`, by the rules of
/// [`crate::trace`] (module documentation of both): after every accepted step, NaN, escape,
/// `st.is_captured`, the freeze rule, `max_steps`, step underflow, in that order. `N >= 8`
/// (checked at compile time). For the accuracy study: Cartesian charts and the escape sphere
/// only (a metric's `escape` statements are not tested).
///
/// For [`Method::Rk4`], `settings.tolerance` is the relative step `c` of
/// `h = c (rho + M) / |dx/dλ|`, not an error target.
pub fn trace_generic<S: Spacetime, const N: usize>(
    st: &S,
    mut f: impl FnMut(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    settings: &TraceSettings,
    method: Method,
) -> GenericTraced<N> {
    const {
        assert!(
            N >= 8,
            "the state holds the photon in its first 8 components"
        )
    };
    debug_assert_eq!(
        st.chart(),
        kernels::Chart::Cartesian,
        "trace_generic traces in Cartesian charts only"
    );
    let calls = Cell::new(0u64);
    let mut g = |y: &[f64; N]| {
        calls.set(calls.get() + 1);
        f(y)
    };
    let norm = PhotonPartNorm(PhotonNorm::new(
        settings.tolerance,
        settings.centre,
        settings.length_scale,
    ));
    let f0 = g(&y0);
    let mut mon = Monitor {
        rate0: f0[0].abs().max(y0[4].abs()).max(f64::MIN_POSITIVE),
        e2: (y0[4] * y0[4]).max(f64::MIN_POSITIVE),
        max_constraint: 0.0,
        max_rate: 0.0,
    };
    if !all_finite(&y0, &f0) {
        return GenericTraced {
            fate: Fate::Nan,
            capture: None,
            steps: 0,
            rhs_evaluations: calls.get(),
            lambda: 0.0,
            y: y0,
            f: f0,
            max_constraint: 0.0,
            max_rate: 0.0,
        };
    }
    mon.see(&y0, &f0);
    // The ray's own time scale (as `crate::trace`): the affine time to cross its distance from
    // the hole at its initial coordinate speed.
    let speed = (f0[1] * f0[1] + f0[2] * f0[2] + f0[3] * f0[3]).sqrt();
    let tau = (dist2(&y0, &settings.centre).sqrt() + settings.length_scale) / speed;
    let tau = if tau.is_finite() && tau > 0.0 {
        tau
    } else {
        1.0
    };
    let mut ig = match method {
        Method::Dopri5 => Stepper::Dopri5(Dopri5::starting(&mut g, y0, f0, &norm, tau)),
        Method::Dop853 => Stepper::Dop853 {
            y: y0,
            f: f0,
            lambda: 0.0,
            h: starting_step(&mut g, &y0, &f0, &norm, tau, 8),
            steps: 0,
            rejected_last: false,
        },
        Method::Rk4 => Stepper::Rk4 {
            y: y0,
            f: f0,
            lambda: 0.0,
            steps: 0,
            c: settings.tolerance,
            centre: settings.centre,
            length: settings.length_scale,
        },
    };
    let r2 = settings.escape_radius * settings.escape_radius;
    loop {
        if ig.underflow() {
            return mon.done(Fate::Undecided, None, &ig, calls.get());
        }
        let (ys, fs, lambda_s) = (*ig.y(), *ig.f(), ig.lambda());
        let h = match ig.advance(&mut g, &norm) {
            Ok(h) => h,
            Err(StepFailure::NonFinite) => return mon.done(Fate::Nan, None, &ig, calls.get()),
            Err(StepFailure::Underflow) => {
                return mon.done(Fate::Undecided, None, &ig, calls.get())
            }
        };
        let (y, fy) = (ig.y(), ig.f());
        mon.see(y, fy);
        if dist2(y, &settings.centre) >= r2 {
            let ends = Ends {
                ys: &ys,
                fs: &fs,
                ye: y,
                fe: fy,
                h,
            };
            let crossing = cross_sphere(
                method,
                &mut g,
                ends,
                &settings.centre,
                settings.escape_radius,
            );
            return match crossing {
                Ok((eta, yc, fc)) => GenericTraced {
                    lambda: lambda_s + eta,
                    y: yc,
                    f: fc,
                    ..mon.done(Fate::Escaped, None, &ig, calls.get())
                },
                Err(_) => mon.done(Fate::Nan, None, &ig, calls.get()),
            };
        }
        if st.is_captured(&[y[0], y[1], y[2], y[3]]) {
            let rule = Some(CaptureRule::Predicate);
            return mon.done(Fate::Captured, rule, &ig, calls.get());
        }
        if fy[0].abs() > settings.freeze_factor * mon.rate0 {
            let rule = Some(CaptureRule::Frozen);
            return mon.done(Fate::Captured, rule, &ig, calls.get());
        }
        if ig.steps() >= settings.max_steps {
            return mon.done(Fate::Undecided, None, &ig, calls.get());
        }
    }
}

/// The two ends of the step that left the escape sphere.
struct Ends<'a, const N: usize> {
    ys: &'a [f64; N],
    fs: &'a [f64; N],
    ye: &'a [f64; N],
    fe: &'a [f64; N],
    h: f64,
}

/// The fraction `theta` in `[0, 1]` of the step at which the cubic Hermite interpolant of the
/// position (values and derivatives at both ends) meets the sphere (bisection; the guess of
/// [`cross_sphere`]).
fn hermite_guess<const N: usize>(e: &Ends<'_, N>, centre: &[f64; 3], radius: f64) -> f64 {
    let q = |th: f64| {
        let (t2, t3) = (th * th, th * th * th);
        let (h00, h10) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + th);
        let (h01, h11) = (-2.0 * t3 + 3.0 * t2, t3 - t2);
        let mut d2 = 0.0;
        for i in 1..4 {
            let x = h00 * e.ys[i] + h10 * e.h * e.fs[i] + h01 * e.ye[i] + h11 * e.h * e.fe[i];
            d2 += (x - centre[i - 1]) * (x - centre[i - 1]);
        }
        d2 - radius * radius
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if q(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Where the step `e` (inside the sphere at its start, outside at its end) crosses the sphere,
/// found by re-taking it from its start with `method` (module documentation): the step size
/// `eta`, the state there and `f` of it.
fn cross_sphere<const N: usize>(
    method: Method,
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    e: Ends<'_, N>,
    centre: &[f64; 3],
    radius: f64,
) -> Result<(f64, [f64; N], [f64; N]), StepFailure> {
    let gap = |y: &[f64; N]| dist2(y, centre).sqrt() - radius;
    let goal = CROSSING_TOLERANCE * radius;
    let (ge, gs) = (gap(e.ye), gap(e.ys));
    let mut best = (e.h, *e.ye, *e.fe, ge.abs());
    if ge.abs() <= goal {
        return Ok((best.0, best.1, best.2));
    }
    // The bracket: gap < 0 at `lo`, > 0 at `hi`.
    let (mut lo, mut g_lo, mut hi, mut g_hi) = (0.0, gs, e.h, ge);
    let mut eta = e.h * hermite_guess(&e, centre, radius);
    if !(eta > lo && eta < hi) {
        eta = 0.5 * (lo + hi);
    }
    for _ in 0..60 {
        let (y, fy) = fixed_step(method, f, e.ys, e.fs, eta)?;
        let d = dist2(&y, centre).sqrt();
        let g = d - radius;
        if g.abs() < best.3 {
            best = (eta, y, fy, g.abs());
        }
        if g.abs() <= goal {
            break;
        }
        if g < 0.0 {
            (lo, g_lo) = (eta, g);
        } else {
            (hi, g_hi) = (eta, g);
        }
        if hi - lo <= 4.0 * f64::EPSILON * e.h {
            break;
        }
        // d gap / d eta, with the flow's velocity standing in for the step map's derivative
        // (they differ by the method's local error).
        let slope =
            ((y[1] - centre[0]) * fy[1] + (y[2] - centre[1]) * fy[2] + (y[3] - centre[2]) * fy[3])
                / d;
        let newton = eta - g / slope;
        eta = if slope > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            let secant = lo - g_lo * (hi - lo) / (g_hi - g_lo);
            if secant > lo && secant < hi {
                secant
            } else {
                0.5 * (lo + hi)
            }
        };
    }
    Ok((best.0, best.1, best.2))
}

#[cfg(test)]
mod tests;
