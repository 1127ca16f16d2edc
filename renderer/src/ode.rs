//! Adaptive Dormand-Prince 5(4) for autonomous systems `y' = f(y)` of fixed size `N`.
//!
//! Invariant: between steps a [`Dopri5`] holds `y` and `f(y)` (first same as last, so an
//! attempted step costs 6 evaluations of `f`), and after an accepted step it can give that
//! step's 4th-order continuous extension ([`Dopri5::dense`]; Hairer, Norsett & Wanner, *Solving
//! ODEs I*, II.6, the `CONTD5` of `dopri5`).
//!
//! A step is driven from outside, stage by stage ([`Dopri5::stage_input`] /
//! [`Dopri5::set_stage`], then [`Dopri5::conclude`]), so that a caller can advance several
//! independent integrators in lockstep and let the processor overlap their right-hand sides
//! (see `crate::trace`); [`Dopri5::advance`] is the one-integrator loop.
//!
//! Error control: the embedded 4th-order solution gives the error estimate `err = y5 - y4`; a
//! [`Norm`] scales it (and its meaning is the caller's: [`MixedNorm`] is Hairer's
//! `sqrt(1/N sum (err_i / (atol + rtol max(|y0_i|, |y1_i|)))^2)`); the step is accepted when
//! the scaled error is `<= 1`.
//!
//! Step size: the smaller of two proposals, as in Hairer's `RADAU5` with its `PRED` option:
//! the PI controller of `dopri5`, `h err^-0.17 err_old^0.04`, and Gustafsson's predictive
//! controller, `h (h / h_old) (err_old / err^2)^(1/5)`, which extrapolates the trend of the
//! last two steps (a photon falling toward a hole needs steps that shrink step after step: the
//! PI controller alone then overshoots and has about every other step rejected; the predictive
//! one keeps rejections rare). Both times a safety factor 0.95 (rather than 0.9: with few
//! rejections the steps can be bolder), limited to `[0.2 h, 10 h]`, never growing right after a
//! rejection. The powers are computed in base-2 logarithms by short polynomial approximations
//! (relative error below 3e-4, see [`pow_approx`]: the safety factor is a much coarser guess
//! than that), because the next step cannot start before its size is known.

const A21: f64 = 1.0 / 5.0;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// 5th-order weights (also the last row of the tableau: FSAL).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// `b - b*`: 5th minus embedded 4th order, for stages 1..7.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output coefficients of `CONTD5`.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The safety factor of the step-size controller (used as `LOG2_SAFETY`): 0.95 rather than
/// Hairer's 0.9, since the predictive controller already keeps rejections rare.
#[cfg(test)]
const SAFETY: f64 = 0.95;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// `log2(SAFETY)`.
const LOG2_SAFETY: f64 = -0.07400058144377693;
/// `log2(1e-4)`: Hairer's lower bound on the remembered error.
const LOG2_ERR_OLD_MIN: f64 = -13.287712379549449;
/// `log2(1e-2)`: the predictive controller's lower bound on the remembered error (`RADAU5`).
const LOG2_ERR_ACC_MIN: f64 = -6.643856189774724;

/// `log2(x)` for finite `x > 0` (normal numbers), absolute error below 1.2e-4: the exponent
/// bits plus a degree-4 polynomial in the mantissa (interpolating `log2(1 + t)` at the Chebyshev
/// nodes of `[0, 1]`), no division.
#[inline]
fn log2_approx(x: f64) -> f64 {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let t = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000) - 1.0;
    let t2 = t * t;
    // Estrin's scheme: two independent halves, then one multiply-add.
    let lo = 1.145_799_603_823_922_5e-4 + 1.436_874_896_223_249_8 * t;
    let hi =
        -0.670_882_679_014_775_2 + 0.312_269_477_327_307_25 * t - 0.078_440_676_209_127_54 * t2;
    e as f64 + lo + t2 * hi
}

/// `2^y` for `|y| < 1000`, relative error below 1e-4: the integer part into the exponent bits,
/// a degree-3 polynomial for the fraction (Chebyshev interpolation of `2^f` on `[0, 1]`).
#[inline]
fn exp2_approx(y: f64) -> f64 {
    // floor(y) by truncation of a positive number (`f64::floor` is a libm call without SSE4.1).
    let n = ((y + 1024.0) as i64 - 1024) as f64;
    let f = y - n;
    let f2 = f * f;
    let p = (0.999_900_288_172_767_9 + 0.696_324_771_091_582_4 * f)
        + f2 * (0.224_693_155_763_997_6 + 0.078_967_257_042_170_93 * f);
    p * f64::from_bits(((n as i64 + 1023) as u64) << 52)
}

/// `x^e` for `x` in `[1e-300, 1e300]` and `|e| <= 1`, relative error below 3e-4; what the
/// step-size controller needs (its safety factor is a far coarser guess), at a fraction of
/// the cost and latency of `powf`.
#[inline]
pub fn pow_approx(x: f64, e: f64) -> f64 {
    exp2_approx(e * log2_approx(x))
}

/// `sum_i v_i` by pairwise halving (short dependency chains).
#[inline]
fn tree_sum<const N: usize>(v: &[f64; N]) -> f64 {
    let mut w = *v;
    let mut n = N;
    while n > 1 {
        let half = n / 2;
        for i in 0..half {
            w[i] += w[n - 1 - i];
        }
        n -= half;
    }
    if N == 0 {
        0.0
    } else {
        w[0]
    }
}

/// How large a vector of the state's size is, relative to what is acceptable near a state.
pub trait Norm<const N: usize> {
    /// The size of `v` (an error estimate, a state or a derivative) measured in the tolerance
    /// scales belonging to the states `y0` and `y1` (the start and the end of a step; both
    /// `y0` when there is no step yet). 1 is exactly acceptable.
    fn scaled(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64;

    /// The square of [`Norm::scaled`] (what the controller uses: it saves a square root).
    #[inline]
    fn scaled2(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        let s = self.scaled(v, y0, y1);
        s * s
    }
}

/// Hairer's mixed absolute/relative norm: `sqrt(1/N sum_i (v_i / sc_i)^2)` with
/// `sc_i = atol + rtol max(|y0_i|, |y1_i|)`.
#[derive(Clone, Copy, Debug)]
pub struct MixedNorm {
    /// Absolute tolerance.
    pub atol: f64,
    /// Relative tolerance.
    pub rtol: f64,
}

impl<const N: usize> Norm<N> for MixedNorm {
    fn scaled(&self, v: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        let mut s = 0.0;
        for i in 0..N {
            let sc = self.atol + self.rtol * y0[i].abs().max(y1[i].abs());
            s += (v[i] / sc) * (v[i] / sc);
        }
        (s / N as f64).sqrt()
    }
}

/// The continuous extension of one step from `y0` (at `theta = 0`) to `y1` (`theta = 1`):
/// `y(theta) = r0 + theta (r1 + (1 - theta) (r2 + theta (r3 + (1 - theta) r4)))`, 4th order.
#[derive(Clone, Debug)]
pub struct Dense<const N: usize> {
    r: [[f64; N]; 5],
    /// The step size the extension covers.
    pub h: f64,
}

impl<const N: usize> Dense<N> {
    /// The extension of the step of size `h` from `y0` to `y1` with stage derivatives `k`
    /// (`k[0] = f(y0)`, `k[6] = f(y1)`).
    pub fn new(y0: &[f64; N], y1: &[f64; N], k: &[&[f64; N]; 7], h: f64) -> Self {
        let mut r = [[0.0; N]; 5];
        for i in 0..N {
            let dy = y1[i] - y0[i];
            let bspl = h * k[0][i] - dy;
            r[0][i] = y0[i];
            r[1][i] = dy;
            r[2][i] = bspl;
            r[3][i] = dy - h * k[6][i] - bspl;
            r[4][i] = h * (0..7).map(|j| D[j] * k[j][i]).sum::<f64>();
        }
        Dense { r, h }
    }

    /// The interpolated state at fraction `theta` of the step.
    pub fn eval(&self, theta: f64) -> [f64; N] {
        let s = 1.0 - theta;
        let r = &self.r;
        std::array::from_fn(|i| {
            r[0][i] + theta * (r[1][i] + s * (r[2][i] + theta * (r[3][i] + s * r[4][i])))
        })
    }

    /// `d y(theta) / d theta` (divide by `h` for the derivative in the independent variable).
    pub fn eval_dtheta(&self, theta: f64) -> [f64; N] {
        let s = 1.0 - theta;
        let r = &self.r;
        let c2 = s - theta;
        let c3 = theta * (2.0 - 3.0 * theta);
        let c4 = 2.0 * theta * s * (s - theta);
        std::array::from_fn(|i| r[1][i] + c2 * r[2][i] + c3 * r[3][i] + c4 * r[4][i])
    }
}

/// Why an integrator could not take a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// A stage or the error estimate was NaN or infinite.
    NonFinite,
    /// The step size fell below rounding level of the independent variable.
    Underflow,
}

/// What [`Dopri5::conclude`] made of an attempted step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The step was accepted: the integrator holds its end.
    Accepted,
    /// The step was rejected; a smaller one is set up.
    Rejected,
    /// It cannot go on.
    Failed(StepFailure),
}

/// Hairer's starting step (*Solving ODEs I*, II.4, the `HINIT` of `dopri5`) for a method of
/// order `order`, in the time unit `time_scale` (see [`Dopri5::new`]): one evaluation of `f`.
///
/// Hairer's algorithm guesses the local error from the norms of `f` and of its derivative as
/// if the solution varied on a unit time scale; `time_scale` (`tau`) runs it on
/// `dy/ds = tau f(y)` with `s = t / tau` instead.
pub fn starting_step<const N: usize>(
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y0: &[f64; N],
    f0: &[f64; N],
    norm: &impl Norm<N>,
    time_scale: f64,
    order: u32,
) -> f64 {
    let tau = time_scale;
    // In s = t / tau: f_s = tau f, so d1_s = tau d1 and d2_s = tau^2 d2; h = tau h_s.
    let (d0, d1) = (norm.scaled(y0, y0, y0), tau * norm.scaled(f0, y0, y0));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let y1 = std::array::from_fn(|i| y0[i] + tau * h0 * f0[i]);
    let f1 = f(&y1);
    let d2 = tau * norm.scaled(&std::array::from_fn(|i| f1[i] - f0[i]), y0, y0) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        pow_approx((0.01 / dm).clamp(1e-300, 1e300), 1.0 / order as f64)
    };
    tau * (100.0 * h0).min(h1)
}

/// An adaptive Dormand-Prince integrator holding the current state.
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    /// Current state.
    pub y: [f64; N],
    /// `f(y)`.
    pub f: [f64; N],
    /// Current value of the independent variable.
    pub lambda: f64,
    /// Size of the next step to try.
    pub h: f64,
    /// Accepted steps so far.
    pub steps: u64,
    /// Evaluations of `f` so far (rejected steps included).
    pub evaluations: u64,
    /// `log2 max(err_old, 1e-4)` of the last accepted step.
    log_err_old: f64,
    /// `log2 max(err_old, 1e-2)` and `log2 h` of the last accepted step (the predictive
    /// controller's memory).
    log_err_acc: f64,
    log_h_acc: f64,
    rejected_last: bool,
    /// Stages 2..7 of the step being attempted (or, after acceptance, of the accepted one).
    k: [[f64; N]; 6],
    /// The 5th-order end of the step being attempted.
    y_new: [f64; N],
    /// Start of the last accepted step and `f` there.
    y_prev: [f64; N],
    f_prev: [f64; N],
    h_prev: f64,
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `y0` with `f(y0) = f0` and the first step size `h`.
    pub fn with_step(y0: [f64; N], f0: [f64; N], h: f64) -> Self {
        Dopri5 {
            y: y0,
            f: f0,
            lambda: 0.0,
            h,
            steps: 0,
            evaluations: 0,
            log_err_old: LOG2_ERR_OLD_MIN,
            log_err_acc: 0.0,
            log_h_acc: 0.0,
            rejected_last: false,
            k: [[0.0; N]; 6],
            y_new: y0,
            y_prev: y0,
            f_prev: f0,
            h_prev: 0.0,
        }
    }

    /// Starts at `y0`, choosing the first step size with Hairer's starting-step algorithm
    /// (*Solving ODEs I*, II.4, the `HINIT` of `dopri5`) in the given norm: 2 evaluations of
    /// `f`.
    ///
    /// Hairer's algorithm guesses the local error from the norms of `f` and of its derivative as
    /// if the solution varied on a unit time scale; `time_scale` (`tau`) runs it in the unit of
    /// the problem's own time scale instead, i.e. on `dy/ds = tau f(y)` with `s = t / tau`
    /// (`tau = 1` is the original). A ray far from the hole moves on the time scale of its
    /// distance from it, hundreds of units: in unit time Hairer's guess is about 300 times too
    /// small and the controller, growing steps at most tenfold, needs three steps to catch up.
    pub fn new(
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        y0: [f64; N],
        norm: &impl Norm<N>,
        time_scale: f64,
    ) -> Self {
        let f0 = f(&y0);
        Self::starting(f, y0, f0, norm, time_scale)
    }

    /// [`Dopri5::new`] when `f0 = f(y0)` is known already (one evaluation of `f` instead of two;
    /// both are counted in [`Dopri5::evaluations`]).
    pub fn starting(
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        y0: [f64; N],
        f0: [f64; N],
        norm: &impl Norm<N>,
        time_scale: f64,
    ) -> Self {
        let h = starting_step(f, &y0, &f0, norm, time_scale, 5);
        let mut ig = Self::with_step(y0, f0, h);
        ig.evaluations = 2;
        ig
    }

    /// The argument of stage `S + 2` (`S` in `0..6`) of the step of size `h` being attempted;
    /// stage 7's is the step's 5th-order end.
    #[inline(always)]
    pub fn stage_input<const S: usize>(&mut self) -> [f64; N] {
        let (y, h, k1, k) = (&self.y, self.h, &self.f, &self.k);
        let out: [f64; N] = std::array::from_fn(|i| {
            let s = match S {
                0 => A21 * k1[i],
                1 => A3[0] * k1[i] + A3[1] * k[0][i],
                2 => A4[0] * k1[i] + A4[1] * k[0][i] + A4[2] * k[1][i],
                3 => A5[0] * k1[i] + A5[1] * k[0][i] + A5[2] * k[1][i] + A5[3] * k[2][i],
                4 => {
                    A6[0] * k1[i]
                        + A6[1] * k[0][i]
                        + A6[2] * k[1][i]
                        + A6[3] * k[2][i]
                        + A6[4] * k[3][i]
                }
                _ => {
                    B[0] * k1[i] + B[2] * k[1][i] + B[3] * k[2][i] + B[4] * k[3][i] + B[5] * k[4][i]
                }
            };
            y[i] + h * s
        });
        if S == 5 {
            self.y_new = out;
        }
        out
    }

    /// Records `f` at stage `S + 2`'s argument.
    #[inline(always)]
    pub fn set_stage<const S: usize>(&mut self, v: [f64; N]) {
        self.k[S] = v;
    }

    /// Whether the next attempt's step is too small to make progress (the caller should stop).
    #[inline]
    pub fn underflow(&self) -> bool {
        self.h.is_nan() || self.h.abs() <= 1e-14 * self.lambda.abs().max(1e-3)
    }

    /// Judges the attempted step whose six stages have been set: accepts it (the integrator
    /// then holds its end) or sets up a smaller one.
    #[inline]
    pub fn conclude(&mut self, norm: &impl Norm<N>) -> Outcome {
        self.evaluations += 6;
        let (h, k1, k) = (self.h, &self.f, &self.k);
        let est: [f64; N] = std::array::from_fn(|i| {
            h * (E[0] * k1[i]
                + E[2] * k[1][i]
                + E[3] * k[2][i]
                + E[4] * k[3][i]
                + E[5] * k[4][i]
                + E[6] * k[5][i])
        });
        let err2 = norm.scaled2(&est, &self.y, &self.y_new);
        // NaN if any component of the new state or its derivative is NaN or infinite (a
        // balanced sum, so the check adds no long chain of dependent additions).
        // (x - x is 0 for finite x and NaN otherwise.)
        #[allow(clippy::eq_op)]
        let c: [f64; N] =
            std::array::from_fn(|i| (self.y_new[i] - self.y_new[i]) + (k[5][i] - k[5][i]));
        let check = tree_sum(&c);
        if !err2.is_finite() || !check.is_finite() {
            return Outcome::Failed(StepFailure::NonFinite);
        }
        // The controller in base-2 logarithms: log2 err^ALPHA = ALPHA log2 err, and so on.
        let log_err = 0.5 * log2_approx(err2.clamp(1e-24, 1e24));
        if err2 <= 1.0 {
            let mut log_fac = LOG2_SAFETY - ALPHA * log_err + BETA * self.log_err_old;
            let log_h = log2_approx(h);
            if self.steps > 0 {
                // Gustafsson's predictive controller: extrapolate the trend of the last two
                // steps, h_new = 0.95 h (h / h_acc) (err_acc / err^2)^(1/5); take the smaller.
                let pred = LOG2_SAFETY + (log_h - self.log_h_acc)
                    - 0.2 * (2.0 * log_err - self.log_err_acc);
                log_fac = log_fac.min(pred);
            }
            self.log_h_acc = log_h;
            self.log_err_acc = log_err.max(LOG2_ERR_ACC_MIN);
            let mut factor = exp2_approx(log_fac.clamp(-60.0, 60.0)).clamp(FAC_MIN, FAC_MAX);
            if self.rejected_last {
                factor = factor.min(1.0);
            }
            self.log_err_old = log_err.max(LOG2_ERR_OLD_MIN);
            self.rejected_last = false;
            self.y_prev = self.y;
            self.f_prev = self.f;
            self.h_prev = h;
            self.y = self.y_new;
            self.f = self.k[5];
            self.lambda += h;
            self.steps += 1;
            self.h = h * factor;
            Outcome::Accepted
        } else {
            self.rejected_last = true;
            self.h =
                h * exp2_approx((LOG2_SAFETY - ALPHA * log_err).clamp(-60.0, 60.0)).max(FAC_MIN);
            Outcome::Rejected
        }
    }

    /// The continuous extension of the last accepted step (valid until the next attempt).
    pub fn dense(&self) -> Dense<N> {
        let k = &self.k;
        Dense::new(
            &self.y_prev,
            &self.y,
            &[&self.f_prev, &k[0], &k[1], &k[2], &k[3], &k[4], &k[5]],
            self.h_prev,
        )
    }

    /// Attempts one step of the current size: its six stages, then [`Dopri5::conclude`].
    #[inline(always)]
    pub fn attempt(
        &mut self,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        norm: &impl Norm<N>,
    ) -> Outcome {
        let v = f(&self.stage_input::<0>());
        self.set_stage::<0>(v);
        let v = f(&self.stage_input::<1>());
        self.set_stage::<1>(v);
        let v = f(&self.stage_input::<2>());
        self.set_stage::<2>(v);
        let v = f(&self.stage_input::<3>());
        self.set_stage::<3>(v);
        let v = f(&self.stage_input::<4>());
        self.set_stage::<4>(v);
        let v = f(&self.stage_input::<5>());
        self.set_stage::<5>(v);
        self.conclude(norm)
    }

    /// Attempts steps until one is accepted.
    pub fn advance(
        &mut self,
        f: &mut impl FnMut(&[f64; N]) -> [f64; N],
        norm: &impl Norm<N>,
    ) -> Result<(), StepFailure> {
        loop {
            if self.underflow() {
                return Err(StepFailure::Underflow);
            }
            match self.attempt(f, norm) {
                Outcome::Accepted => return Ok(()),
                Outcome::Rejected => {}
                Outcome::Failed(e) => return Err(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y'' = -y as a first-order system; exact solution (cos, -sin).
    fn osc(y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }

    fn one_step(y0: [f64; 2], h: f64) -> Dopri5<2> {
        let mut f = osc;
        let mut ig = Dopri5::with_step(y0, osc(&y0), h);
        // A norm that accepts everything.
        struct Any;
        impl Norm<2> for Any {
            fn scaled(&self, _: &[f64; 2], _: &[f64; 2], _: &[f64; 2]) -> f64 {
                0.0
            }
        }
        ig.advance(&mut f, &Any).unwrap();
        ig
    }

    fn fixed_step_error(n: usize) -> f64 {
        let t_end = 2.0;
        let h = t_end / n as f64;
        let mut y = [1.0, 0.0];
        for _ in 0..n {
            y = one_step(y, h).y;
        }
        ((y[0] - t_end.cos()).powi(2) + (y[1] + t_end.sin()).powi(2)).sqrt()
    }

    #[test]
    fn fifth_order_convergence() {
        let errs: Vec<f64> = [10, 20, 40].iter().map(|&n| fixed_step_error(n)).collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (4.7..5.5).contains(&order),
                "observed order {order} from errors {errs:?}"
            );
        }
    }

    #[test]
    fn dense_output_fourth_order() {
        // Local interpolation error over one step from t = 0.3 scales as h^5.
        let err_at = |h: f64| {
            let t0: f64 = 0.3;
            let y0 = [t0.cos(), -t0.sin()];
            let ig = one_step(y0, h);
            let dense = ig.dense();
            let mut worst = 0.0f64;
            for k in 1..10 {
                let th = k as f64 / 10.0;
                let y = dense.eval(th);
                let t = t0 + th * h;
                worst = worst
                    .max((y[0] - t.cos()).abs())
                    .max((y[1] + t.sin()).abs());
            }
            // The endpoints are the step itself.
            assert_eq!(dense.eval(0.0), y0);
            assert!((dense.eval(1.0)[0] - ig.y[0]).abs() < 1e-15);
            worst
        };
        let (e1, e2, e3) = (err_at(0.4), err_at(0.2), err_at(0.1));
        for (a, b) in [(e1, e2), (e2, e3)] {
            let order = (a / b).log2();
            assert!(
                (4.6..5.6).contains(&order),
                "local dense error order {order} (4th-order interpolant gives 5)"
            );
        }
    }

    #[test]
    fn dense_derivative_matches_finite_difference() {
        let dense = one_step([1.0, 0.0], 0.5).dense();
        for th in [0.1, 0.45, 0.9] {
            let d = dense.eval_dtheta(th);
            let e = 1e-6;
            let (a, b) = (dense.eval(th + e), dense.eval(th - e));
            for i in 0..2 {
                assert!((d[i] - (a[i] - b[i]) / (2.0 * e)).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn adaptive_meets_tolerance() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut f = osc;
            let norm = MixedNorm {
                atol: tol,
                rtol: tol,
            };
            let mut ig = Dopri5::new(&mut f, [1.0, 0.0], &norm, 1.0);
            while ig.lambda < 10.0 {
                ig.advance(&mut f, &norm).unwrap();
            }
            let t = ig.lambda;
            let err = (ig.y[0] - t.cos()).abs().max((ig.y[1] + t.sin()).abs());
            assert!(
                err < 100.0 * tol && err > 1e-3 * tol,
                "tol {tol}: error {err} after {} steps",
                ig.steps
            );
            assert_eq!(
                ig.evaluations % 6,
                2,
                "FSAL: 6 evaluations per attempted step"
            );
        }
    }

    #[test]
    fn nan_is_reported() {
        let mut f = |y: &[f64; 1]| [if y[0] > 2.0 { f64::NAN } else { 1.0 }];
        let norm = MixedNorm {
            atol: 1e-8,
            rtol: 1e-8,
        };
        let mut ig = Dopri5::with_step([0.0], [1.0], 0.5);
        let mut out = Ok(());
        for _ in 0..10 {
            out = ig.advance(&mut f, &norm);
            if out.is_err() {
                break;
            }
        }
        assert_eq!(out.unwrap_err(), StepFailure::NonFinite);
    }

    #[test]
    fn tree_sum_adds_everything() {
        assert_eq!(tree_sum(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]), 28.0);
        assert_eq!(tree_sum(&[1.0; 8]), 8.0);
        assert!(tree_sum(&[1.0, f64::NAN, 2.0]).is_nan());
    }

    #[test]
    fn log_constants() {
        assert!((LOG2_SAFETY - SAFETY.log2()).abs() < 1e-15);
        assert!((LOG2_ERR_OLD_MIN - 1e-4f64.log2()).abs() < 1e-14);
    }

    #[test]
    fn fast_powers_are_accurate() {
        let mut worst = 0.0f64;
        let mut x = 1e-12;
        while x < 1e12 {
            for e in [ALPHA, BETA, -ALPHA, 0.2, 1.0] {
                let (a, b) = (pow_approx(x, e), x.powf(e));
                worst = worst.max((a / b - 1.0).abs());
            }
            x *= 1.37;
        }
        assert!(worst < 3e-4, "pow_approx relative error {worst}");
    }
}
