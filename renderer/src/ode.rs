//! Adaptive Dormand-Prince 5(4) for autonomous systems `y' = f(y)` of fixed size `N`.
//!
//! Invariant: after every accepted step the integrator holds `y` and `f(y)` (first same as last,
//! so an accepted step costs 6 evaluations of `f`) and the step's 4th-order continuous extension
//! (Hairer, Norsett & Wanner, *Solving ODEs I*, II.6, the `CONTD5` of `dopri5`).
//!
//! Error control: the embedded 4th-order solution gives an error estimate `err_i`; a step is
//! accepted when `max_i |err_i| / (tol (1 + max(|y_i|, |y_new_i|))) <= 1`, i.e. a mixed
//! absolute/relative target of `tol`. The next step size comes from a PI controller
//! (`h_new = h * 0.9 * err^-0.17 * err_old^0.04`, limited to `[0.2 h, 10 h]`, never growing right
//! after a rejection).

const A21: f64 = 1.0 / 5.0;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0];
const A6: [f64; 5] = [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0];
/// 5th-order weights (also the last row of the tableau: FSAL).
const B: [f64; 6] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0];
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

const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;

/// The continuous extension of one step from `y0` (at `theta = 0`) to `y1` (`theta = 1`):
/// `y(theta) = r0 + theta (r1 + (1 - theta) (r2 + theta (r3 + (1 - theta) r4)))`, 4th order.
#[derive(Clone, Debug)]
pub struct Dense<const N: usize> {
    r: [[f64; N]; 5],
    /// The step size the extension covers.
    pub h: f64,
}

impl<const N: usize> Dense<N> {
    /// The interpolated state at fraction `theta` of the step.
    pub fn eval(&self, theta: f64) -> [f64; N] {
        let s = 1.0 - theta;
        let r = &self.r;
        std::array::from_fn(|i| r[0][i] + theta * (r[1][i] + s * (r[2][i] + theta * (r[3][i] + s * r[4][i]))))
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

/// The result of one Dormand-Prince step of size `h` (not yet judged by the controller).
#[derive(Clone, Debug)]
pub struct Step<const N: usize> {
    /// The 5th-order solution at the end of the step.
    pub y: [f64; N],
    /// `f(y)` at the end of the step (the first stage of the next step).
    pub f_end: [f64; N],
    /// 5th minus embedded 4th-order solution.
    pub err: [f64; N],
    /// Continuous extension over the step.
    pub dense: Dense<N>,
}

fn combo<const N: usize>(y: &[f64; N], h: f64, ks: &[&[f64; N]], w: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| {
        let mut s = 0.0;
        for (k, c) in ks.iter().zip(w) {
            s += c * k[i];
        }
        y[i] + h * s
    })
}

/// One Dormand-Prince 5(4) step from `y` (with `k1 = f(y)`) of size `h`: 6 evaluations of `f`.
pub fn dopri5_step<const N: usize>(
    f: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
) -> Step<N> {
    let k2 = f(&combo(y, h, &[k1], &[A21]));
    let k3 = f(&combo(y, h, &[k1, &k2], &A3));
    let k4 = f(&combo(y, h, &[k1, &k2, &k3], &A4));
    let k5 = f(&combo(y, h, &[k1, &k2, &k3, &k4], &A5));
    let k6 = f(&combo(y, h, &[k1, &k2, &k3, &k4, &k5], &A6));
    let y1 = combo(y, h, &[k1, &k2, &k3, &k4, &k5, &k6], &B);
    let k7 = f(&y1);
    let ks = [k1, &k2, &k3, &k4, &k5, &k6, &k7];
    let err = std::array::from_fn(|i| h * ks.iter().zip(E).map(|(k, e)| e * k[i]).sum::<f64>());
    let r4 = std::array::from_fn(|i| h * ks.iter().zip(D).map(|(k, d)| d * k[i]).sum::<f64>());
    let mut r = [[0.0; N]; 5];
    for i in 0..N {
        let dy = y1[i] - y[i];
        let bspl = h * k1[i] - dy;
        r[0][i] = y[i];
        r[1][i] = dy;
        r[2][i] = bspl;
        r[3][i] = dy - h * k7[i] - bspl;
    }
    r[4] = r4;
    Step { y: y1, f_end: k7, err, dense: Dense { r, h } }
}

/// `max_i |err_i| / (tol (1 + max(|y0_i|, |y1_i|)))`: accepted when `<= 1`. NaN stays NaN.
pub fn error_norm<const N: usize>(err: &[f64; N], y0: &[f64; N], y1: &[f64; N], tol: f64) -> f64 {
    let mut m = 0.0f64;
    for i in 0..N {
        let e = err[i].abs() / (tol * (1.0 + y0[i].abs().max(y1[i].abs())));
        if e.is_nan() {
            return f64::NAN;
        }
        m = m.max(e);
    }
    m
}

/// Why [`Dopri5::advance`] could not take a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// A stage or the error estimate was NaN or infinite.
    NonFinite,
    /// The step size fell below rounding level of the independent variable.
    Underflow,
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
    /// Error target (see the module documentation).
    pub tolerance: f64,
    /// Accepted steps so far.
    pub steps: u64,
    /// Evaluations of `f` so far (rejected steps included).
    pub evaluations: u64,
    err_old: f64,
    rejected_last: bool,
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `y0`, choosing the first step size with Hairer's `hinit` heuristic (2
    /// evaluations of `f`).
    pub fn new(f: &mut impl FnMut(&[f64; N]) -> [f64; N], y0: [f64; N], tolerance: f64) -> Self {
        let f0 = f(&y0);
        let rms = |v: &[f64; N]| {
            let s: f64 = (0..N).map(|i| (v[i] / (tolerance * (1.0 + y0[i].abs()))).powi(2)).sum();
            (s / N as f64).sqrt()
        };
        let (d0, d1) = (rms(&y0), rms(&f0));
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        let y1 = std::array::from_fn(|i| y0[i] + h0 * f0[i]);
        let f1 = f(&y1);
        let d2 = rms(&std::array::from_fn(|i| f1[i] - f0[i])) / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / dm).powf(0.2) };
        let h = (100.0 * h0).min(h1);
        Dopri5 {
            y: y0,
            f: f0,
            lambda: 0.0,
            h,
            tolerance,
            steps: 0,
            evaluations: 2,
            err_old: 1e-4,
            rejected_last: false,
        }
    }

    /// Starts at `y0` with a given first step size (no evaluations beyond `f(y0)`).
    pub fn with_step(f: &mut impl FnMut(&[f64; N]) -> [f64; N], y0: [f64; N], tolerance: f64, h: f64) -> Self {
        let f0 = f(&y0);
        Dopri5 { y: y0, f: f0, lambda: 0.0, h, tolerance, steps: 0, evaluations: 1, err_old: 1e-4, rejected_last: false }
    }

    /// Takes one accepted step (retrying with smaller steps as the controller demands) and
    /// returns its continuous extension; `self` then holds the new state.
    pub fn advance(&mut self, f: &mut impl FnMut(&[f64; N]) -> [f64; N]) -> Result<Dense<N>, StepFailure> {
        loop {
            let h = self.h;
            if h.is_nan() || h.abs() <= 1e-14 * self.lambda.abs().max(1e-3) {
                return Err(StepFailure::Underflow);
            }
            let step = dopri5_step(f, &self.y, &self.f, h);
            self.evaluations += 6;
            let err = error_norm(&step.err, &self.y, &step.y, self.tolerance);
            if !err.is_finite() || step.y.iter().chain(&step.f_end).any(|v| !v.is_finite()) {
                return Err(StepFailure::NonFinite);
            }
            let fac11 = err.powf(ALPHA);
            if err <= 1.0 {
                let fac = fac11 / self.err_old.powf(BETA);
                let mut factor = (SAFETY / fac).clamp(FAC_MIN, FAC_MAX);
                if self.rejected_last {
                    factor = factor.min(1.0);
                }
                self.err_old = err.max(1e-4);
                self.rejected_last = false;
                self.y = step.y;
                self.f = step.f_end;
                self.lambda += h;
                self.steps += 1;
                self.h = h * factor;
                return Ok(step.dense);
            }
            self.rejected_last = true;
            self.h = h * (SAFETY / fac11).max(FAC_MIN);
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

    fn fixed_step_error(n: usize) -> f64 {
        let t_end = 2.0;
        let h = t_end / n as f64;
        let mut y = [1.0, 0.0];
        let mut f = osc;
        for _ in 0..n {
            let k1 = osc(&y);
            y = dopri5_step(&mut f, &y, &k1, h).y;
        }
        ((y[0] - t_end.cos()).powi(2) + (y[1] + t_end.sin()).powi(2)).sqrt()
    }

    #[test]
    fn fifth_order_convergence() {
        let errs: Vec<f64> = [10, 20, 40].iter().map(|&n| fixed_step_error(n)).collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!((4.7..5.5).contains(&order), "observed order {order} from errors {errs:?}");
        }
    }

    #[test]
    fn dense_output_fourth_order() {
        // Local interpolation error over one step from t = 0.3 scales as h^5.
        let err_at = |h: f64| {
            let t0: f64 = 0.3;
            let y0 = [t0.cos(), -t0.sin()];
            let mut f = osc;
            let step = dopri5_step(&mut f, &y0, &osc(&y0), h);
            let mut worst = 0.0f64;
            for k in 1..10 {
                let th = k as f64 / 10.0;
                let y = step.dense.eval(th);
                let t = t0 + th * h;
                worst = worst.max((y[0] - t.cos()).abs()).max((y[1] + t.sin()).abs());
            }
            // The endpoints are the step itself.
            assert_eq!(step.dense.eval(0.0), y0);
            assert!((step.dense.eval(1.0)[0] - step.y[0]).abs() < 1e-15);
            worst
        };
        let (e1, e2, e3) = (err_at(0.4), err_at(0.2), err_at(0.1));
        for (a, b) in [(e1, e2), (e2, e3)] {
            let order = (a / b).log2();
            assert!((4.6..5.6).contains(&order), "local dense error order {order} (4th-order interpolant gives 5)");
        }
    }

    #[test]
    fn dense_derivative_matches_finite_difference() {
        let y0 = [1.0, 0.0];
        let mut f = osc;
        let step = dopri5_step(&mut f, &y0, &osc(&y0), 0.5);
        for th in [0.1, 0.45, 0.9] {
            let d = step.dense.eval_dtheta(th);
            let e = 1e-6;
            let (a, b) = (step.dense.eval(th + e), step.dense.eval(th - e));
            for i in 0..2 {
                assert!((d[i] - (a[i] - b[i]) / (2.0 * e)).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn adaptive_meets_tolerance() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut f = osc;
            let mut ig = Dopri5::new(&mut f, [1.0, 0.0], tol);
            while ig.lambda < 10.0 {
                ig.advance(&mut f).unwrap();
            }
            let t = ig.lambda;
            let err = (ig.y[0] - t.cos()).abs().max((ig.y[1] + t.sin()).abs());
            assert!(err < 100.0 * tol && err > 1e-3 * tol, "tol {tol}: error {err} after {} steps", ig.steps);
            assert_eq!(ig.evaluations % 6, 2, "FSAL: 6 evaluations per attempted step");
        }
    }

    #[test]
    fn nan_is_reported() {
        let mut f = |y: &[f64; 1]| [if y[0] > 2.0 { f64::NAN } else { 1.0 }];
        let mut ig = Dopri5::with_step(&mut f, [0.0], 1e-8, 0.5);
        let mut out = Ok(ig.clone().advance(&mut f).unwrap());
        for _ in 0..10 {
            out = ig.advance(&mut f);
            if out.is_err() {
                break;
            }
        }
        assert_eq!(out.unwrap_err(), StepFailure::NonFinite);
    }
}
