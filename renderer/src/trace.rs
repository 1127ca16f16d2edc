//! Tracing photons through a [`Spacetime`] with Hamilton's equations.
//!
//! The state is `y = (x^0..x^3, p_0..p_3)` with covariant momentum; the right-hand side is the
//! spacetime's `hamiltonian_rhs`, integrated by [`crate::ode::Dopri5`] with the error norm
//! [`PhotonNorm`]. After every accepted step the ray is tested, in this order:
//! 1. NaN or infinity anywhere: fate [`Fate::Nan`] (never drawn as a colour).
//! 2. It ended outside the escape sphere (radius `escape_radius` about `centre` in a Cartesian
//!    chart, `r > escape_radius` in a spherical one, see [`kernels::Chart`]): the crossing
//!    is located inside the step on the dense output (safeguarded Newton on
//!    `|x - centre|^2 - R^2`, or `r - R`), so where the ray meets the sphere does not depend on
//!    where the steps happen to fall; fate [`Fate::Escaped`] into sky 0.
//! 3. The spacetime's `escaped` gives `Some(i)` at the end of the step (the metric file's
//!    `escape` statements; `None` by default, and then this test compiles to nothing): the
//!    first point of the step where it holds is located on the dense output by bisection (to
//!    rounding of the step fraction), and the ray is [`Fate::Escaped`] into sky `i`, the one
//!    `escaped` gives there. (When a step both leaves the escape sphere and enters an escape
//!    region, the one it meets first wins; a region that a step enters and leaves again is
//!    not seen: the regions are meant to be the far ends of the chart, like the sphere.)
//!
//!    Either way the sky direction is the direction of the coordinate velocity `dx^i/dλ`
//!    where the ray escaped ([`Crossing::direction`]; `docs/scenes.md`, "What a pixel shows"), converted to a
//!    Cartesian direction in a spherical chart: `(dr, dθ, dφ)` at `(r, θ, φ)` is
//!    `dr r̂ + r dθ θ̂ + r sin θ dφ φ̂`.
//! 4. The spacetime's `is_captured` holds at the end of the step: [`Fate::Captured`] by
//!    [`CaptureRule::Predicate`]. This is the rule whenever it fires (a ray that really
//!    crosses the horizon: a camera falling inward, or a chart that continues through the
//!    horizon).
//! 5. The ray is frozen at the horizon: [`Fate::Captured`] by [`CaptureRule::Frozen`]. A ray
//!    traced backwards in time into the shadow of a hole in ingoing (Kerr-Schild) coordinates
//!    never crosses the horizon, so the predicate `r < r_+` never fires for it (except by
//!    rounding, after the momentum has grown by ~1e9): what it meets is the past horizon, which
//!    this chart does not cover; in it the ray approaches `r_+` from outside as `t -> -inf`, at
//!    a finite affine parameter, with `dx^0/dλ` and the momentum growing without bound, like
//!    `e^{κ |t|}` (κ the surface gravity). So a ray whose `|dx^0/dλ|` has grown past
//!    [`FREEZE_FACTOR`] = 1000 times its reference rate (the larger of `|dx^0/dλ|` and `|p_0|`
//!    at the camera; `|p_0|` is the conserved energy in a stationary spacetime) counts as
//!    captured. The test is one comparison on the FSAL derivative the step already has.
//!
//!    Why it is safe: an escaping ray turns round outside the photon orbits, and its
//!    `|dx^0/dλ|` is largest there, bounded by its value on the innermost (prograde) photon
//!    orbit. Measured on escaping rays bisected to within 1e-15 of the critical curve (they
//!    circle the prograde photon orbit dozens of times before leaving), the largest growth is
//!    3 for spin 0, 8 for 0.9, 25 for 0.99, 55 for 0.998 (an orbit 0.011 M outside the
//!    horizon) and 250 for 0.9999; over the scenes of `scenes/` and the benchmark it is at most
//!    15. 1000 leaves a factor 18 at spin 0.998 and 4 at 0.9999 (`cargo run --release -p
//!    renderer --example freeze`, table in `renderer/README.md`); beyond spin ~0.99999 the
//!    prograde photon orbit hugs the horizon so closely that rays grazing it would be taken for
//!    captured.
//!
//!    What it costs: close to the horizon a Kerr ray also winds round the hole with the
//!    horizon's angular velocity Ω_H, so each revolution (about 100 steps at tolerance 1e-8)
//!    multiplies `dx^0/dλ` by only `e^{2πκ/Ω_H} = e^{π (r_+ - r_-) / a}`: 2.4 at spin 0.99,
//!    1.5 at 0.998 (Schwarzschild does not wind: a factor 10 takes ~35 steps). A decade of
//!    [`FREEZE_FACTOR`] costs a captured ray ~60 steps at spin 0.9, 140 to 200 at 0.99, 180 to
//!    390 at 0.998; 1000 is the smallest round factor with a margin over the spins the tests
//!    use.
//! 6. After `max_steps` accepted steps, or when the step size underflows: [`Fate::Undecided`].
//!
//! The null constraint `H = 1/2 g^ab p_a p_b = 1/2 p_a dx^a/dλ` is monitored for free from the
//! FSAL derivative; its maximum relative to `max(E^2, sum_a p_a^2)` is recorded, `E = |p_0|` at
//! the start. Far from the hole that is `|H| / E^2`; near a horizon, where the momentum
//! components diverge, it stays relative to their size (rounding alone makes `|H| / E^2` grow
//! like `|p|^2` there).
//!
//! Speed: [`trace_many`] advances [`LANES`] rays in lockstep, stage by stage, and evaluates
//! the four rays' right-hand sides of a stage with one call of the spacetime's four-lane
//! kernel ([`Spacetime::hamiltonian_rhs_x4`]), which does the four lanes' arithmetic in SIMD
//! instructions (one right-hand side is a long chain of dependent operations, square roots and
//! divisions among them: alone it leaves much of the core idle). A lane whose ray is decided
//! takes the next ray at once; when the rays run out, idle lanes compute a copy of a busy
//! lane's input, and a lone ray the scalar kernel. The loop is compiled twice, for the baseline
//! instruction set and for AVX2 (four lanes in one register), chosen at run time; all give the
//! same bits as tracing each ray alone with the scalar kernel.

use crate::geometry::chart_to_cartesian;
use crate::ode::{Dense, Dopri5, Norm, Outcome, StepFailure};
use kernels::{Chart, Spacetime};

/// A ray whose `|dx^0/dλ|` exceeds this many times its reference rate is frozen at the horizon
/// (see the module documentation for why this is safe and what it costs).
pub const FREEZE_FACTOR: f64 = 1e3;

/// Rays traced in lockstep by [`trace_many`].
pub const LANES: usize = 4;

/// What became of a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fate {
    /// Reached the escape sphere or one of the metric's escape regions: shows a sky.
    Escaped,
    /// Fell into the hole (or froze at its horizon).
    Captured,
    /// Still neither after `max_steps`.
    Undecided,
    /// The state became NaN or infinite.
    Nan,
}

impl Fate {
    /// The ray-map code: 0 escaped, 1 captured, 2 undecided, 3 NaN (`docs/scenes.md`, "Outputs").
    pub fn code(self) -> u8 {
        match self {
            Fate::Escaped => 0,
            Fate::Captured => 1,
            Fate::Undecided => 2,
            Fate::Nan => 3,
        }
    }
}

/// Which rule decided that a ray was captured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CaptureRule {
    /// The metric's `is_captured`.
    Predicate,
    /// `|dx^0/dλ|` grew past [`FREEZE_FACTOR`] times its start: frozen at the horizon.
    Frozen,
}

/// Integration settings for one ray.
#[derive(Clone, Copy, Debug)]
pub struct TraceSettings {
    /// Error target of the adaptive step (see [`PhotonNorm`]).
    pub tolerance: f64,
    /// Accepted steps after which the ray is undecided.
    pub max_steps: u64,
    /// Radius of the escape sphere (in a spherical chart, the `r` beyond which rays escape).
    pub escape_radius: f64,
    /// Centre of the escape sphere (the hole's position; unused in a spherical chart, whose
    /// origin is the hole).
    pub centre: [f64; 3],
    /// The length scale of the spacetime (the hole's mass): the absolute part of the position
    /// tolerance.
    pub length_scale: f64,
    /// The freeze rule's factor ([`FREEZE_FACTOR`] unless experimenting).
    pub freeze_factor: f64,
}

impl TraceSettings {
    /// Settings for a hole of mass `length_scale` centred at `centre`, with [`FREEZE_FACTOR`].
    pub fn new(
        tolerance: f64,
        max_steps: u64,
        escape_radius: f64,
        centre: [f64; 3],
        length_scale: f64,
    ) -> Self {
        TraceSettings {
            tolerance,
            max_steps,
            escape_radius,
            centre,
            length_scale,
            freeze_factor: FREEZE_FACTOR,
        }
    }
}

/// The error norm of a photon's state `(x^a, p_a)`: Hairer's root mean square
/// `sqrt(1/8 sum_i (v_i / sc_i)^2)` over the eight components, with scales chosen per block
/// rather than per component: `sc = tol sqrt(rho^2 + L^2)` for the four position components
/// (`rho` the larger distance from the hole's centre at the two ends of the step, `L` the
/// length scale, the hole's mass: the absolute part) and `sc = tol |p|` for the four momentum
/// components (`|p|` the larger Euclidean length of `p_a` at the two ends).
///
/// So a step may move the ray by about `tol` of its distance from the hole and turn its
/// momentum by about `tol` radians: rotation invariant, and steps that grow faster than the
/// distance far from the hole, where the rays straighten (Hairer's per-component
/// `atol + rtol |y_i|` would hold a coordinate that happens to be near zero to `atol` while the
/// ray is hundreds of masses away).
///
/// In a spherical chart `(t, r, θ, φ)` the same measure in lengths: `rho^2 = r^2` (the larger at
/// the two ends), the angle errors counted as `sqrt(rho^2 + L^2)` times themselves (so an angle
/// may err by about `tol` radians), and the angular momenta `p_θ`, `p_φ` divided by
/// `sqrt(rho^2 + L^2)`, in the errors and in `|p|`, so they weigh as much as the linear
/// momenta they are far from the hole.
#[derive(Clone, Copy, Debug)]
pub struct PhotonNorm {
    /// The hole's centre.
    centre: [f64; 3],
    /// The square of the hole's mass.
    length2: f64,
    /// `1 / (8 tol^2)`.
    inv8tol2: f64,
    /// The chart the state is in.
    chart: Chart,
}

impl PhotonNorm {
    /// The norm for relative error target `tolerance` about a hole of mass `length_scale` at
    /// `centre`, in a Cartesian chart.
    pub fn new(tolerance: f64, centre: [f64; 3], length_scale: f64) -> Self {
        PhotonNorm::in_chart(Chart::Cartesian, tolerance, centre, length_scale)
    }

    /// [`PhotonNorm::new`] for a state in `chart` (`centre` is unused in a spherical chart).
    pub fn in_chart(chart: Chart, tolerance: f64, centre: [f64; 3], length_scale: f64) -> Self {
        PhotonNorm {
            centre,
            length2: length_scale * length_scale,
            inv8tol2: 1.0 / (8.0 * tolerance * tolerance),
            chart,
        }
    }
}

/// `|p|^2` of a spherical-chart state with the angular momenta divided by `rho2 = r^2 + L^2`.
#[inline]
fn p2_spherical<const N: usize>(y: &[f64; N], rho2: f64) -> f64 {
    y[4] * y[4] + y[5] * y[5] + (y[6] * y[6] + y[7] * y[7]) / rho2
}

#[inline]
pub(crate) fn dist2<const N: usize>(y: &[f64; N], c: &[f64; 3]) -> f64 {
    let (a, b, d) = (y[1] - c[0], y[2] - c[1], y[3] - c[2]);
    a * a + b * b + d * d
}

#[inline]
pub(crate) fn p2<const N: usize>(y: &[f64; N]) -> f64 {
    y[4] * y[4] + y[5] * y[5] + y[6] * y[6] + y[7] * y[7]
}

/// The photon's eight components are measured; any further ones (fields carried along with
/// the ray) are not error-controlled by this norm ([`crate::bundle::BundleNorm`] adds
/// [`crate::bundle`]'s Jacobi fields).
impl<const N: usize> Norm<N> for PhotonNorm {
    #[inline]
    fn scaled(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        self.scaled2(v, y0, y1).sqrt()
    }

    #[inline]
    fn scaled2(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        match self.chart {
            Chart::Cartesian => {
                let rho2 = dist2(y0, &self.centre).max(dist2(y1, &self.centre)) + self.length2;
                let pp2 = p2(y0).max(p2(y1));
                let ex2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3];
                // ex2 / rho2 + ep2 / pp2 with one division.
                (ex2 * pp2 + p2(v) * rho2) / (rho2 * pp2) * self.inv8tol2
            }
            Chart::Spherical => {
                let rho2 = (y0[1] * y0[1]).max(y1[1] * y1[1]) + self.length2;
                let pp2 = p2_spherical(y0, rho2).max(p2_spherical(y1, rho2));
                let ex2 = v[0] * v[0] + v[1] * v[1] + rho2 * (v[2] * v[2] + v[3] * v[3]);
                (ex2 * pp2 + p2_spherical(v, rho2) * rho2) / (rho2 * pp2) * self.inv8tol2
            }
        }
    }
}

/// The distance from the hole: `|x - centre|` in a Cartesian chart, `|r|` in a spherical one.
#[inline]
fn distance<const N: usize>(chart: Chart, y: &[f64; N], centre: &[f64; 3]) -> f64 {
    match chart {
        Chart::Cartesian => dist2(y, centre).sqrt(),
        Chart::Spherical => y[1].abs(),
    }
}

/// Whether the state is outside the escape sphere.
#[inline]
pub(crate) fn outside<const N: usize>(
    chart: Chart,
    y: &[f64; N],
    settings: &TraceSettings,
) -> bool {
    match chart {
        Chart::Cartesian => {
            dist2(y, &settings.centre) >= settings.escape_radius * settings.escape_radius
        }
        Chart::Spherical => y[1] >= settings.escape_radius,
    }
}

/// Where a ray escaped: its crossing of the escape sphere, or the first point of one of the
/// metric's escape regions.
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    /// Position there (chart coordinates).
    pub x: [f64; 4],
    /// Covariant momentum there.
    pub p: [f64; 4],
    /// Coordinate velocity `dx^a/dλ` there.
    pub velocity: [f64; 4],
    /// The chart of `x` and `velocity`.
    pub chart: Chart,
    /// The sky the ray shows: 0 for the escape sphere, `i` for the spacetime's `escaped`
    /// giving `Some(i)`.
    pub sky: usize,
}

impl Crossing {
    /// Unit (Euclidean) direction of the spatial coordinate velocity, as a Cartesian vector
    /// (converted from `(dr, dθ, dφ)` in a spherical chart): the sky direction.
    pub fn direction(&self) -> [f64; 3] {
        let v = [self.velocity[1], self.velocity[2], self.velocity[3]];
        let v = chart_to_cartesian(self.chart, &self.x, &v);
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    }
}

/// The outcome of [`trace`].
#[derive(Clone, Copy, Debug)]
pub struct Traced {
    /// What became of the ray.
    pub fate: Fate,
    /// For a captured ray, the rule that caught it.
    pub capture: Option<CaptureRule>,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Calls of `hamiltonian_rhs`.
    pub rhs_evaluations: u64,
    /// Where the ray escaped (and into which sky), when it did.
    pub crossing: Option<Crossing>,
    /// `max |H| / max(E^2, sum_a p_a^2)` over the accepted steps (`E = |p_0|` at the start).
    pub max_constraint: f64,
    /// The largest `|dx^0/dλ|` over the accepted steps, relative to the reference rate of the
    /// freeze rule (the quantity [`FREEZE_FACTOR`] bounds).
    pub max_rate: f64,
    /// The event where the ray was decided: its position after the last accepted step (for a
    /// captured ray, which says which hole took it and, when frozen, where that hole's horizon
    /// is).
    pub end: [f64; 4],
}

#[inline(always)]
fn split(y: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
    ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]])
}

#[inline(always)]
fn join(a: [f64; 4], b: [f64; 4]) -> [f64; 8] {
    [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
}

#[inline(always)]
fn rhs<S: Spacetime>(st: &S, y: &[f64; 8]) -> [f64; 8] {
    // The two halves by reference, not copied.
    let (x, p) = y.split_at(4);
    let (dx, dp) = st.hamiltonian_rhs(x.try_into().expect("4 of 8"), p.try_into().expect("4 of 8"));
    join(dx, dp)
}

/// Stage `STAGE` of the rays in a group of four lanes. With two or more busy lanes, one
/// four-lane right-hand side ([`Spacetime::hamiltonian_rhs_x4`]) serves them all, an idle lane
/// computing a copy of a busy lane's input whose result is dropped; a lone ray takes the scalar
/// kernel. Either way each ray gets exactly the bits of the scalar kernel.
#[inline(always)]
fn stage_x4<S: Spacetime, const STAGE: usize>(st: &S, group: &mut [Option<Ray<8>>]) {
    let busy = group.iter().filter(|l| l.is_some()).count();
    if busy < 2 {
        for ray in group.iter_mut().flatten() {
            let v = rhs(st, &ray.ig.stage_input::<STAGE>());
            ray.ig.set_stage::<STAGE>(v);
        }
        return;
    }
    let mut x = [[0.0; 4]; 4];
    let mut p = [[0.0; 4]; 4];
    let mut first = None;
    for (l, lane) in group.iter_mut().enumerate() {
        if let Some(ray) = lane {
            (x[l], p[l]) = split(&ray.ig.stage_input::<STAGE>());
            first.get_or_insert(l);
        }
    }
    let first = first.expect("a busy lane");
    for (l, lane) in group.iter().enumerate() {
        if lane.is_none() {
            (x[l], p[l]) = (x[first], p[first]);
        }
    }
    let v = st.hamiltonian_rhs_x4(&x, &p);
    for (lane, (dx, dp)) in group.iter_mut().zip(v) {
        if let Some(ray) = lane {
            ray.ig.set_stage::<STAGE>(join(dx, dp));
        }
    }
}

/// The fraction `theta` of the step at which the dense output crosses the sphere, given that
/// it starts inside and ends outside.
pub fn crossing_fraction<const N: usize>(dense: &Dense<N>, centre: &[f64; 3], radius: f64) -> f64 {
    let r2 = radius * radius;
    root_fraction(|th: f64| {
        let y = dense.eval(th);
        let d = dense.eval_dtheta(th);
        let v = dist2(&y, centre) - r2;
        let dv = 2.0
            * ((y[1] - centre[0]) * d[1] + (y[2] - centre[1]) * d[2] + (y[3] - centre[2]) * d[3]);
        (v, dv)
    })
}

/// [`crossing_fraction`] in a spherical chart: where the dense output's `r` reaches `radius`.
pub fn crossing_fraction_spherical<const N: usize>(dense: &Dense<N>, radius: f64) -> f64 {
    root_fraction(|th: f64| (dense.eval(th)[1] - radius, dense.eval_dtheta(th)[1]))
}

/// The root in `[0, 1]` of `g(theta) = (value, derivative)`, negative at 0 and positive at 1:
/// Newton's method safeguarded by bisection.
fn root_fraction(g: impl Fn(f64) -> (f64, f64)) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (g0, g1) = (g(0.0).0, g(1.0).0);
    let mut th = if g1 > g0 {
        (-g0 / (g1 - g0)).clamp(0.0, 1.0)
    } else {
        0.5
    };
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
        let next = if dv != 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - th).abs() <= 4.0 * f64::EPSILON || hi - lo <= 4.0 * f64::EPSILON {
            return next;
        }
        th = next;
    }
    th
}

/// One ray in flight: the photon `y[0..8]` and whatever rides along in `y[8..N]`.
struct Ray<const N: usize> {
    ig: Dopri5<N>,
    /// Index of the ray in the batch.
    index: usize,
    /// The freeze rule's reference rate.
    rate0: f64,
    /// `E^2` of the null-constraint scale.
    e2: f64,
    max_constraint: f64,
    max_rate: f64,
}

impl<const N: usize> Ray<N> {
    fn start(
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        index: usize,
        y0: [f64; N],
        norm: &PhotonNorm,
        error: &impl Norm<N>,
    ) -> Ray<N> {
        // The ray's own time scale: the affine time to cross its distance from the hole at its
        // initial coordinate speed (see `Dopri5::new`).
        let p0 = [y0[4], y0[5], y0[6], y0[7]];
        let k = f(&y0);
        let v = chart_to_cartesian(
            norm.chart,
            &[y0[0], y0[1], y0[2], y0[3]],
            &[k[1], k[2], k[3]],
        );
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let tau = (distance(norm.chart, &y0, &norm.centre) + norm.length2.sqrt()) / speed;
        let tau = if tau.is_finite() && tau > 0.0 {
            tau
        } else {
            1.0
        };
        let ig = Dopri5::starting(f, y0, k, error, tau);
        let rate0 = ig.f[0].abs().max(p0[0].abs()).max(f64::MIN_POSITIVE);
        let e2 = (p0[0] * p0[0]).max(f64::MIN_POSITIVE);
        let mut ray = Ray {
            ig,
            index,
            rate0,
            e2,
            max_constraint: 0.0,
            max_rate: 0.0,
        };
        ray.monitor();
        ray
    }

    #[inline]
    fn monitor(&mut self) {
        let (y, k) = (&self.ig.y, &self.ig.f);
        let scale = self.e2.max(p2(y));
        let h = 0.5 * (y[4] * k[0] + y[5] * k[1] + y[6] * k[2] + y[7] * k[3]).abs();
        // Maxima of ratios, dividing only when one grows (the divider is the kernel's
        // bottleneck; see `renderer/README.md`).
        if h > self.max_constraint * scale {
            self.max_constraint = h / scale;
        }
        let rate = k[0].abs();
        if rate > self.max_rate * self.rate0 {
            self.max_rate = rate / self.rate0;
        }
    }

    fn done(
        &self,
        fate: Fate,
        capture: Option<CaptureRule>,
        crossing: Option<Crossing>,
        extra: u64,
    ) -> Traced {
        Traced {
            fate,
            capture,
            steps: self.ig.steps,
            rhs_evaluations: self.ig.evaluations + extra,
            crossing,
            max_constraint: self.max_constraint,
            max_rate: self.max_rate,
            end: [self.ig.y[0], self.ig.y[1], self.ig.y[2], self.ig.y[3]],
        }
    }

    /// The tests after an accepted step (module documentation); `Some` when the ray is decided.
    #[inline(always)]
    fn after_step<S: Spacetime>(
        &mut self,
        st: &S,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        settings: &TraceSettings,
    ) -> Option<(Traced, Option<[f64; N]>)> {
        self.monitor();
        let y = &self.ig.y;
        let chart = st.chart();
        if outside(chart, y, settings) {
            return Some(self.escape(st, f, settings));
        }
        let x = [y[0], y[1], y[2], y[3]];
        if st.escaped(&x).is_some() {
            return Some(self.escape_region(st, f, 1.0));
        }
        let decided = if st.is_captured(&x) {
            self.done(Fate::Captured, Some(CaptureRule::Predicate), None, 0)
        } else if self.ig.f[0].abs() > settings.freeze_factor * self.rate0 {
            self.done(Fate::Captured, Some(CaptureRule::Frozen), None, 0)
        } else if self.ig.steps >= settings.max_steps {
            self.done(Fate::Undecided, None, None, 0)
        } else {
            return None;
        };
        Some((decided, None))
    }

    /// The ray's last step left the escape sphere: where it crossed, and its velocity there
    /// (with the whole state's derivative there).
    /// If the step entered one of the spacetime's escape regions before it crossed the sphere,
    /// the ray escaped there instead (the earlier of the two in the step wins).
    #[cold]
    #[inline(never)]
    fn escape<S: Spacetime>(
        &self,
        st: &S,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        settings: &TraceSettings,
    ) -> (Traced, Option<[f64; N]>) {
        let chart = st.chart();
        let dense = self.ig.dense();
        let th = match chart {
            Chart::Cartesian => crossing_fraction(&dense, &settings.centre, settings.escape_radius),
            Chart::Spherical => crossing_fraction_spherical(&dense, settings.escape_radius),
        };
        let y = dense.eval(th);
        if st.escaped(&[y[0], y[1], y[2], y[3]]).is_some() {
            return self.escape_region(st, f, th);
        }
        self.escaped_at(chart, f, y, 0)
    }

    /// The ray's last step is in one of the spacetime's escape regions at the fraction `end`:
    /// the first point of the step in one (bisection on the dense output, from the step's
    /// start, which was in none), and the sky of the region there.
    #[cold]
    #[inline(never)]
    fn escape_region<S: Spacetime>(
        &self,
        st: &S,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        end: f64,
    ) -> (Traced, Option<[f64; N]>) {
        let dense = self.ig.dense();
        let region = |th: f64| {
            let y = dense.eval(th);
            st.escaped(&[y[0], y[1], y[2], y[3]])
        };
        let (mut lo, mut hi) = (0.0f64, end);
        let mut sky = region(hi);
        while hi - lo > 4.0 * f64::EPSILON {
            let mid = 0.5 * (lo + hi);
            match region(mid) {
                Some(i) => {
                    hi = mid;
                    sky = Some(i);
                }
                None => lo = mid,
            }
        }
        // `sky` is `Some`: it held at `end` and is only replaced by `Some`.
        self.escaped_at(st.chart(), f, dense.eval(hi), sky.unwrap_or(0))
    }

    /// The escaped ray's result at the state `y` where it escaped into `sky`.
    fn escaped_at(
        &self,
        chart: Chart,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        y: [f64; N],
        sky: usize,
    ) -> (Traced, Option<[f64; N]>) {
        let k = f(&y);
        if y.iter().chain(&k).any(|v| !v.is_finite()) {
            return (self.done(Fate::Nan, None, None, 1), None);
        }
        let x = [y[0], y[1], y[2], y[3]];
        let p = [y[4], y[5], y[6], y[7]];
        let velocity = [k[0], k[1], k[2], k[3]];
        let crossing = Crossing {
            x,
            p,
            velocity,
            chart,
            sky,
        };
        (self.done(Fate::Escaped, None, Some(crossing), 1), Some(k))
    }
}

/// Traces the state `y0` (a photon `(x^a, p_a)` in `y0[0..8]`, and any fields carried along
/// with it after that) with the right-hand side `f` by the rules of [`trace`], one ray alone.
/// Returns the photon's result and, when it escaped, the derivative `f(y)` of the whole state
/// at the escape crossing.
///
/// The step is controlled by [`PhotonNorm`] on the photon alone; [`trace_state_with`] takes
/// another error norm (one that measures the fields too).
pub fn trace_state<S: Spacetime, const N: usize>(
    st: &S,
    f: impl FnMut(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    settings: &TraceSettings,
) -> (Traced, Option<[f64; N]>) {
    let norm = PhotonNorm::in_chart(
        st.chart(),
        settings.tolerance,
        settings.centre,
        settings.length_scale,
    );
    trace_state_with(st, f, y0, settings, &norm)
}

/// [`trace_state`] with the adaptive step controlled by the error norm `error` (over the whole
/// state, `N` components) instead of [`PhotonNorm`] on the photon alone. The initial step's
/// time scale and the rules of [`trace`] are the same.
pub fn trace_state_with<S: Spacetime, const N: usize>(
    st: &S,
    f: impl FnMut(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    settings: &TraceSettings,
    error: &impl Norm<N>,
) -> (Traced, Option<[f64; N]>) {
    trace_state_observed(st, f, y0, settings, error, |_| {})
}

/// [`trace_state_with`], calling `observe` with the integrator after every accepted step
/// (its [`Dopri5::dense`] output covers that step), before the step's tests decide the ray.
pub fn trace_state_observed<S: Spacetime, const N: usize>(
    st: &S,
    mut f: impl FnMut(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    settings: &TraceSettings,
    error: &impl Norm<N>,
    mut observe: impl FnMut(&Dopri5<N>),
) -> (Traced, Option<[f64; N]>) {
    let norm = PhotonNorm::in_chart(
        st.chart(),
        settings.tolerance,
        settings.centre,
        settings.length_scale,
    );
    let mut ray = Ray::start(&mut f, 0, y0, &norm, error);
    if ray.ig.y.iter().chain(&ray.ig.f).any(|v| !v.is_finite()) {
        return (ray.done(Fate::Nan, None, None, 0), None);
    }
    loop {
        if ray.ig.underflow() {
            return (ray.done(Fate::Undecided, None, None, 0), None);
        }
        match ray.ig.advance(&mut f, error) {
            Ok(()) => {
                observe(&ray.ig);
                if let Some(out) = ray.after_step(st, &mut f, settings) {
                    return out;
                }
            }
            Err(StepFailure::NonFinite) => return (ray.done(Fate::Nan, None, None, 0), None),
            Err(StepFailure::Underflow) => return (ray.done(Fate::Undecided, None, None, 0), None),
        }
    }
}

/// Traces the photon starting at `x0` with covariant momentum `p0` forward in the affine
/// parameter until it escapes, is captured, goes NaN or runs out of steps.
pub fn trace<S: Spacetime>(st: &S, x0: [f64; 4], p0: [f64; 4], settings: &TraceSettings) -> Traced {
    trace_many(st, &[(x0, p0)], settings)[0]
}

/// [`trace`] for every `(x0, p0)` of `rays`, [`LANES`] at a time; the results in order. Each
/// ray's result is exactly what [`trace`] gives it alone (lanes share nothing).
pub fn trace_many<S: Spacetime>(
    st: &S,
    rays: &[([f64; 4], [f64; 4])],
    settings: &TraceSettings,
) -> Vec<Traced> {
    let mut out: Vec<Option<Traced>> = vec![None; rays.len()];
    trace_each(st, rays, settings, |i, t| out[i] = Some(t));
    out.into_iter()
        .map(|t| t.expect("every ray is decided"))
        .collect()
}

/// [`trace_many`] handing each result to `sink(index, result)` as soon as its ray is decided
/// (in no particular order).
pub fn trace_each<S: Spacetime>(
    st: &S,
    rays: &[([f64; 4], [f64; 4])],
    settings: &TraceSettings,
    sink: impl FnMut(usize, Traced),
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { trace_lanes_avx2::<S, LANES>(st, rays, settings, sink) };
    }
    trace_lanes::<S, LANES>(st, rays, settings, sink)
}

/// [`trace_lanes`] compiled for AVX2 (the kernel inlined into it, too): the four-lane kernel
/// takes one 256-bit instruction per operation instead of two 128-bit ones, and three-operand
/// instructions save register copies.
/// Floating-point results are bit for bit those of the baseline build (Rust never contracts
/// `a * b + c` into a fused multiply-add on its own).
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn trace_lanes_avx2<S: Spacetime, const L: usize>(
    st: &S,
    rays: &[([f64; 4], [f64; 4])],
    settings: &TraceSettings,
    sink: impl FnMut(usize, Traced),
) {
    trace_lanes::<S, L>(st, rays, settings, sink)
}

/// [`trace_many`] with `L` lanes (`L = 1` traces one ray after the other), for the baseline
/// instruction set. When `L` is a multiple of 4, each group of four lanes uses the four-lane
/// kernel; otherwise every lane calls the scalar kernel.
#[inline(always)]
pub fn trace_lanes<S: Spacetime, const L: usize>(
    st: &S,
    rays: &[([f64; 4], [f64; 4])],
    settings: &TraceSettings,
    mut sink: impl FnMut(usize, Traced),
) {
    let norm = PhotonNorm::in_chart(
        st.chart(),
        settings.tolerance,
        settings.centre,
        settings.length_scale,
    );
    let mut lanes: [Option<Ray<8>>; L] = std::array::from_fn(|_| None);
    let mut next = 0;
    loop {
        for lane in lanes.iter_mut() {
            while lane.is_none() && next < rays.len() {
                let mut f = |y: &[f64; 8]| rhs(st, y);
                let ray = Ray::start(&mut f, next, join(rays[next].0, rays[next].1), &norm, &norm);
                let (y, f) = (&ray.ig.y, &ray.ig.f);
                if y.iter().chain(f).any(|v| !v.is_finite()) {
                    sink(next, ray.done(Fate::Nan, None, None, 0));
                } else if ray.ig.underflow() {
                    sink(next, ray.done(Fate::Undecided, None, None, 0));
                } else {
                    *lane = Some(ray);
                }
                next += 1;
            }
        }
        if lanes.iter().all(Option::is_none) {
            break;
        }
        macro_rules! stage {
            ($s:literal) => {
                if L % 4 == 0 {
                    for group in lanes.chunks_exact_mut(4) {
                        stage_x4::<S, $s>(st, group);
                    }
                } else {
                    for ray in lanes.iter_mut().flatten() {
                        let v = rhs(st, &ray.ig.stage_input::<$s>());
                        ray.ig.set_stage::<$s>(v);
                    }
                }
            };
        }
        stage!(0);
        stage!(1);
        stage!(2);
        stage!(3);
        stage!(4);
        stage!(5);
        for lane in lanes.iter_mut() {
            let Some(ray) = lane else { continue };
            let result = match ray.ig.conclude(&norm) {
                Outcome::Accepted => ray
                    .after_step(st, &mut |y: &[f64; 8]| rhs(st, y), settings)
                    .map(|(t, _)| t),
                Outcome::Rejected => None,
                Outcome::Failed(StepFailure::NonFinite) => Some(ray.done(Fate::Nan, None, None, 0)),
                Outcome::Failed(StepFailure::Underflow) => {
                    Some(ray.done(Fate::Undecided, None, None, 0))
                }
            };
            // A step size below rounding level of the affine parameter: the integrator cannot
            // decide (this is not taken as capture; see the module documentation).
            let result = result.or_else(|| {
                ray.ig
                    .underflow()
                    .then(|| ray.done(Fate::Undecided, None, None, 0))
            });
            if let Some(t) = result {
                sink(ray.index, t);
                *lane = None;
            }
        }
    }
}
