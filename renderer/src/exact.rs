//! Independent analytic truths to test the tracer against: Carlson's elliptic integral
//! [`carlson_rf`], Schwarzschild null geodesics in closed form ([`Schwarzschild`],
//! [`StaticRay`]) and the constants of motion of a photon in Kerr ([`KerrChart`]).
//!
//! Invariant: nothing here integrates an ODE or evaluates a generated kernel; every number is
//! a closed form (up to the convergent duplication algorithm of `R_F` and a root polish by
//! Newton's method), so agreement with the tracer is evidence about the tracer.
//!
//! Units `G = c = 1`, signature `(-, +, +, +)`, Kerr-Schild Cartesian coordinates
//! `(t, x, y, z)` as in `kernels/metrics/*.metric`. For Schwarzschild the spatial Kerr-Schild
//! coordinates are Schwarzschild's `r, theta, phi` in Cartesian form (only `t` differs), so the
//! spatial path of a ray, and the direction of its coordinate velocity `dx^i/dλ`, are those of
//! the Schwarzschild orbit equation `(du/dphi)^2 = 1/b^2 - u^2 + 2 M u^3`, `u = 1/r`.

use std::f64::consts::{FRAC_PI_2, PI};
use std::ops::{Add, Div, Mul, Sub};

/// A complex number, for [`carlson_rf`] on conjugate pairs (private: nothing else needs it).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const fn real(re: f64) -> Complex {
        Complex { re, im: 0.0 }
    }

    fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    fn conj(self) -> Complex {
        Complex {
            re: self.re,
            im: -self.im,
        }
    }

    /// The principal square root (branch cut along the negative real axis), without
    /// cancellation for either sign of the real part.
    fn sqrt(self) -> Complex {
        if self.re == 0.0 && self.im == 0.0 {
            return Complex::real(0.0);
        }
        let t = ((self.re.abs() + self.abs()) / 2.0).sqrt();
        if self.re >= 0.0 {
            Complex {
                re: t,
                im: self.im / (2.0 * t),
            }
        } else {
            Complex {
                re: self.im.abs() / (2.0 * t),
                im: t.copysign(self.im),
            }
        }
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex {
            re: self.re - o.re,
            im: self.im - o.im,
        }
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
}

impl Mul<f64> for Complex {
    type Output = Complex;
    fn mul(self, s: f64) -> Complex {
        Complex {
            re: self.re * s,
            im: self.im * s,
        }
    }
}

impl Div for Complex {
    type Output = Complex;
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        Complex {
            re: (self.re * o.re + self.im * o.im) / d,
            im: (self.im * o.re - self.re * o.im) / d,
        }
    }
}

/// Carlson's `R_F` for complex arguments in the plane cut along the negative real axis, at
/// most one of them 0: the duplication algorithm of Carlson, *Numerical computation of real or
/// complex elliptic integrals*, Numer. Algorithms 10 (1995), with the fifth-order series at the
/// end, iterated until its truncation error is below 2^-53 relative.
fn rf_complex(x: Complex, y: Complex, z: Complex) -> Complex {
    let a0 = (x + y + z) * (1.0 / 3.0);
    // Q = (3 r)^(-1/6) max |A0 - x_i| with r = 2^-53: the series' error is below r once
    // 4^-n Q < |A_n|.
    let spread = (a0 - x).abs().max((a0 - y).abs()).max((a0 - z).abs());
    let mut q = (3.0 * f64::EPSILON / 2.0).powf(-1.0 / 6.0) * spread;
    let (mut xn, mut yn, mut zn, mut an) = (x, y, z, a0);
    let mut pow4 = 1.0;
    for _ in 0..100 {
        if q < an.abs() {
            break;
        }
        let (sx, sy, sz) = (xn.sqrt(), yn.sqrt(), zn.sqrt());
        let lam = sx * sy + sx * sz + sy * sz;
        xn = (xn + lam) * 0.25;
        yn = (yn + lam) * 0.25;
        zn = (zn + lam) * 0.25;
        an = (an + lam) * 0.25;
        q *= 0.25;
        pow4 *= 4.0;
    }
    let scale = Complex::real(1.0) / (an * pow4);
    let xx = (a0 - x) * scale;
    let yy = (a0 - y) * scale;
    let zz = Complex::real(0.0) - xx - yy;
    let e2 = xx * yy - zz * zz;
    let e3 = xx * yy * zz;
    let series =
        Complex::real(1.0) - e2 * (1.0 / 10.0) + e3 * (1.0 / 14.0) + e2 * e2 * (1.0 / 24.0)
            - e2 * e3 * (3.0 / 44.0);
    series / an.sqrt()
}

/// Carlson's symmetric elliptic integral of the first kind,
/// `R_F(x, y, z) = 1/2 ∫_0^∞ dt / sqrt((t + x)(t + y)(t + z))`, for `x, y, z >= 0`, at most one
/// of them 0 (DLMF 19.16.1), to about 1e-15 relative (duplication algorithm, DLMF 19.36.1).
///
/// ```
/// use renderer::exact::carlson_rf;
/// // R_F(0, 1, 1) = pi / 2, R_F(x, x, x) = 1 / sqrt(x).
/// assert!((carlson_rf(0.0, 1.0, 1.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// assert!((carlson_rf(4.0, 4.0, 4.0) - 0.5).abs() < 1e-15);
/// ```
pub fn carlson_rf(x: f64, y: f64, z: f64) -> f64 {
    debug_assert!(
        x >= 0.0 && y >= 0.0 && z >= 0.0,
        "R_F wants non-negative arguments"
    );
    rf_complex(Complex::real(x), Complex::real(y), Complex::real(z)).re
}

/// The cubic `P(u) = 1/b^2 - u^2 + 2 M u^3 = 2 M (u - e1) (u^2 + beta u + gamma)` of the
/// Schwarzschild orbit equation, factored at its negative root `e1` (there is exactly one:
/// `P(0) > 0`, `P' > 0` for `u < 0`).
#[derive(Clone, Copy, Debug)]
struct OrbitCubic {
    m: f64,
    inv_b2: f64,
    e1: f64,
    beta: f64,
    gamma: f64,
}

impl OrbitCubic {
    fn new(m: f64, b: f64) -> OrbitCubic {
        let inv_b2 = 1.0 / (b * b);
        let p = |u: f64| inv_b2 + u * u * (2.0 * m * u - 1.0);
        let dp = |u: f64| u * (6.0 * m * u - 2.0);
        // P is increasing and concave on u < 0 and P(-1/b) = -2M/b^3 < 0: Newton's iterates
        // from -1/b increase monotonically to the root; stop when they no longer do.
        let mut u = -1.0 / b;
        for _ in 0..200 {
            let next = u - p(u) / dp(u);
            if next.is_nan() || next <= u {
                break;
            }
            u = next;
        }
        let e1 = u;
        // Matching coefficients: beta - e1 = -1/(2M), -2M gamma e1 = 1/b^2 (both without
        // cancellation: e1 < 0).
        let beta = e1 - 0.5 / m;
        let gamma = -inv_b2 / (2.0 * m * e1);
        OrbitCubic {
            m,
            inv_b2,
            e1,
            beta,
            gamma,
        }
    }

    fn p(&self, u: f64) -> f64 {
        self.inv_b2 + u * u * (2.0 * self.m * u - 1.0)
    }

    /// The positive roots `e2 <= e3` (`1/r0` and `1/r1`, the turning points of a ray outside
    /// and inside the photon sphere) when they are real (`b >= 3 sqrt(3) M`).
    fn positive_roots(&self) -> Option<(f64, f64)> {
        let disc = 0.25 * self.beta * self.beta - self.gamma;
        (disc >= 0.0).then(|| {
            let e3 = -0.5 * self.beta + disc.sqrt();
            (self.gamma / e3, e3)
        })
    }

    /// The three linear factors of `P / (2M)` at `t`, each positive (or a complex conjugate
    /// pair) for `t` between `e1` and the first positive root.
    fn factors(&self, t: f64) -> [Complex; 3] {
        let first = Complex::real((t - self.e1).max(0.0));
        match self.positive_roots() {
            Some((e2, e3)) => [
                first,
                Complex::real((e2 - t).max(0.0)),
                Complex::real(e3 - t),
            ],
            None => {
                let (wr, wi) = (
                    -0.5 * self.beta,
                    (self.gamma - 0.25 * self.beta * self.beta).sqrt(),
                );
                let f = Complex {
                    re: t - wr,
                    im: -wi,
                };
                [first, f, f.conj()]
            }
        }
    }

    /// `∫_y^x du / sqrt(P(u))` for `y < x` in `[e1, e2]`: DLMF 19.29.4 (cubic case: the fourth
    /// factor 1), `2 R_F(U12^2, U13^2, U23^2) / sqrt(2M)` with
    /// `U_ab = (X_a X_b Y_c + Y_a Y_b X_c) / (x - y)`, `X_a = sqrt(factor_a(x))`,
    /// `Y_a = sqrt(factor_a(y))`. Complex conjugate factors keep the segments off the cut, as
    /// DLMF requires, and give a real result.
    fn integral(&self, y: f64, x: f64) -> f64 {
        if x <= y {
            return 0.0;
        }
        let xs = self.factors(x).map(Complex::sqrt);
        let ys = self.factors(y).map(Complex::sqrt);
        let d = Complex::real(1.0 / (x - y));
        let u12 = (xs[0] * xs[1] * ys[2] + ys[0] * ys[1] * xs[2]) * d;
        let u13 = (xs[0] * xs[2] * ys[1] + ys[0] * ys[2] * xs[1]) * d;
        let u23 = (xs[1] * xs[2] * ys[0] + ys[1] * ys[2] * xs[0]) * d;
        let rf = rf_complex(u12 * u12, u13 * u13, u23 * u23);
        2.0 * rf.re / (2.0 * self.m).sqrt()
    }
}

/// Null geodesics of the Schwarzschild hole of mass `mass` (> 0), from the orbit equation
/// `(du/dphi)^2 = P(u) = 1/b^2 - u^2 + 2 M u^3`, `u = 1/r`, `b = L / E` the impact parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schwarzschild {
    /// The hole's mass `M`.
    pub mass: f64,
}

impl Schwarzschild {
    /// The critical impact parameter `b_c = 3 sqrt(3) M` (the photon sphere `r = 3M`): rays
    /// with `b < b_c` never turn.
    pub fn critical_impact_parameter(&self) -> f64 {
        3.0 * 3f64.sqrt() * self.mass
    }

    /// The impact parameter of the ray a static observer at radius `r_camera` sees at local
    /// angle `psi` from the outward radial direction: `b = r_c sin(psi) / sqrt(1 - 2M / r_c)`.
    pub fn impact_parameter(&self, r_camera: f64, psi: f64) -> f64 {
        r_camera * psi.sin() / (1.0 - 2.0 * self.mass / r_camera).sqrt()
    }

    /// The angular radius of the shadow a static observer at `r_camera > 2M` sees, about the
    /// direction toward the hole: `sin psi_c = 3 sqrt(3) M sqrt(1 - 2M / r_c) / r_c`, with
    /// `psi_c` past `pi/2` inside the photon sphere (`r_c < 3M`), where the shadow covers more
    /// than half the sky. The rays at `psi > pi - psi_c` from the outward direction are
    /// captured.
    pub fn shadow_angle(&self, r_camera: f64) -> f64 {
        let s =
            self.critical_impact_parameter() * (1.0 - 2.0 * self.mass / r_camera).sqrt() / r_camera;
        let psi = s.min(1.0).asin();
        if r_camera < 3.0 * self.mass {
            PI - psi
        } else {
            psi
        }
    }

    /// The periastron `r0` of a ray with impact parameter `b` coming from far away: the largest
    /// root of `r^3 - b^2 r + 2 M b^2 = 0`, when it has one (`b >= b_c`), else `None` (the ray
    /// falls in).
    pub fn periastron(&self, b: f64) -> Option<f64> {
        OrbitCubic::new(self.mass, b)
            .positive_roots()
            .map(|(e2, _)| 1.0 / e2)
    }

    /// `∫ du / sqrt(1/b^2 - u^2 + 2 M u^3)` from `u_lo` to `u_hi`, both in the part of the orbit
    /// connected to infinity: `0 <= u_lo <= u_hi`, and `u_hi <= 1 / r0` when the ray turns
    /// (`b >= b_c`). It is the azimuth a ray sweeps between the radii `1/u_hi` and `1/u_lo`.
    /// Carlson's reduction (DLMF 19.29.4) on the roots of the cubic.
    pub fn orbit_integral(&self, b: f64, u_lo: f64, u_hi: f64) -> f64 {
        OrbitCubic::new(self.mass, b).integral(u_lo, u_hi)
    }

    /// The deflection of a ray from infinity to infinity with impact parameter `b > b_c`,
    /// `alpha(b) = 2 ∫_0^{1/r0} du / sqrt(P(u)) - pi` (Darwin's formula, here in Carlson's
    /// form); `None` for `b <= b_c`, where the ray is captured. For large `b` it tends to
    /// [`Schwarzschild::weak_deflection`]; as `b -> b_c` it grows like `-ln(b - b_c)`.
    pub fn deflection(&self, b: f64) -> Option<f64> {
        let cubic = OrbitCubic::new(self.mass, b);
        let (e2, e3) = cubic.positive_roots()?;
        (e2 < e3).then(|| 2.0 * cubic.integral(0.0, e2) - PI)
    }

    /// The weak-field (Einstein) deflection `4 M / b`.
    pub fn weak_deflection(&self, b: f64) -> f64 {
        4.0 * self.mass / b
    }

    /// The ray a static observer at `r_camera > 2M` sees at local angle `psi` in `(0, pi)`
    /// from the outward radial direction.
    pub fn static_ray(&self, r_camera: f64, psi: f64) -> StaticRay {
        StaticRay {
            hole: *self,
            r_camera,
            psi,
            b: self.impact_parameter(r_camera, psi),
        }
    }
}

/// A ray seen by a static observer in Schwarzschild, followed (as the renderer follows it)
/// from the camera outward along its spatial path: starting radially outward for
/// `psi < pi/2`, inward for `psi > pi/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticRay {
    /// The hole.
    pub hole: Schwarzschild,
    /// The observer's radius (> 2M).
    pub r_camera: f64,
    /// The local angle from the outward radial direction, in `(0, pi)`.
    pub psi: f64,
    /// The impact parameter ([`Schwarzschild::impact_parameter`]).
    pub b: f64,
}

impl StaticRay {
    /// Whether the ray ends in the hole: `b < b_c` heading inward, or `b > b_c` inside the
    /// photon sphere (trapped between the hole and the inner turning point), or `b = b_c`
    /// (it winds onto the photon orbit forever). Equivalently, `psi > pi - psi_c`
    /// ([`Schwarzschild::shadow_angle`]).
    pub fn is_captured(&self) -> bool {
        let bc = self.hole.critical_impact_parameter();
        if self.b > bc {
            self.r_camera <= 3.0 * self.hole.mass
        } else if self.b < bc {
            self.psi >= FRAC_PI_2
        } else {
            true
        }
    }

    /// The periastron when the ray turns on its way out (it starts inward and escapes), else
    /// `None`.
    pub fn periastron(&self) -> Option<f64> {
        if self.is_captured() || self.psi <= FRAC_PI_2 {
            return None;
        }
        self.hole.periastron(self.b)
    }

    /// The total azimuth (in the orbit plane, from the camera's position) the ray sweeps from
    /// the camera to radius `radius >= r_camera`; `None` when it is captured or the radius is
    /// inside the camera's. Outward: `∫_{1/R}^{1/r_c} du / sqrt(P)`; inward, turning at `r0`:
    /// `∫_{1/r_c}^{1/r0} + ∫_{1/R}^{1/r0}`.
    pub fn azimuth(&self, radius: f64) -> Option<f64> {
        if self.is_captured() || radius < self.r_camera {
            return None;
        }
        let cubic = OrbitCubic::new(self.hole.mass, self.b);
        let (uc, ur) = (1.0 / self.r_camera, 1.0 / radius);
        if self.psi <= FRAC_PI_2 {
            return Some(cubic.integral(ur, uc));
        }
        let (u0, _) = cubic.positive_roots()?;
        let uc = uc.min(u0);
        Some(cubic.integral(uc, u0) + cubic.integral(ur, u0))
    }

    /// The angle between the ray's coordinate velocity and the outward radial direction where
    /// it crosses radius `radius` (outward bound, after any turning point):
    /// `tan beta = r dphi/dr = 1 / (R sqrt(P(1/R)))`; `None` as for [`StaticRay::azimuth`].
    pub fn escape_angle(&self, radius: f64) -> Option<f64> {
        self.azimuth(radius)?;
        let u = 1.0 / radius;
        let p = OrbitCubic::new(self.hole.mass, self.b).p(u).max(0.0);
        Some(1f64.atan2(radius * p.sqrt()))
    }

    /// The polar angle, in the orbit plane and measured from the camera's outward radial
    /// direction toward the ray's initial tangential direction, of the sky direction at the
    /// escape sphere of radius `radius` (the direction of the coordinate velocity there, as the
    /// renderer defines it): [`StaticRay::azimuth`] plus [`StaticRay::escape_angle`].
    pub fn sky_angle(&self, radius: f64) -> Option<f64> {
        Some(self.azimuth(radius)? + self.escape_angle(radius)?)
    }

    /// The unit sky direction at the escape sphere, `cos(a) e_r + sin(a) e_t` with `a` the
    /// [`StaticRay::sky_angle`], given the camera's outward radial unit vector `e_r` and the
    /// unit tangential vector `e_t` (orthogonal to `e_r`) toward which `psi` is measured.
    pub fn sky_direction(&self, radius: f64, e_r: &[f64; 3], e_t: &[f64; 3]) -> Option<[f64; 3]> {
        let (s, c) = self.sky_angle(radius)?.sin_cos();
        Some(std::array::from_fn(|i| c * e_r[i] + s * e_t[i]))
    }
}

/// The constants of motion of a photon in Kerr.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KerrConstants {
    /// `E = -p_t`. The renderer traces past-directed rays, so for its rays this is minus the
    /// physical photon's energy (`p_t = +E` of the photon).
    pub energy: f64,
    /// `L_z = x p_y - y p_x`, the momentum conjugate to the Kerr-Schild (and Boyer-Lindquist)
    /// azimuth (its sign flips with the direction of time, too).
    pub angular_momentum: f64,
    /// Carter's constant `Q = p_theta^2 + cos^2(theta) (L_z^2 / sin^2(theta) - a^2 E^2)` (even in
    /// `p`: the same for a ray and its time reverse).
    pub carter: f64,
}

/// The Kerr-Schild Cartesian chart of a Kerr hole of spin `a` (mass irrelevant here), as in
/// `kernels/metrics/kerr.metric`: `x + i y = (r + i a) e^{i phi} sin(theta)`,
/// `z = r cos(theta)`, with `r` the root of `r^4 - (rho^2 - a^2) r^2 - a^2 z^2 = 0`
/// (`rho^2 = x^2 + y^2 + z^2`). `r` and `theta` are Boyer-Lindquist's; `phi` differs from
/// Boyer-Lindquist's by a function of `r` alone, as the time coordinates do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KerrChart {
    /// The spin parameter `a = J / M`.
    pub a: f64,
}

impl KerrChart {
    /// The spheroidal radius `r` at `x`: `r^2 = (s + sqrt(s^2 + 4 a^2 z^2)) / 2` with
    /// `s = rho^2 - a^2` (the other form of the same root, `2 a^2 z^2 / (sqrt(..) - s)`, when
    /// `s < 0`, against cancellation).
    pub fn radius(&self, x: &[f64; 3]) -> f64 {
        let a2 = self.a * self.a;
        let s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - a2;
        let w = (s * s + 4.0 * a2 * x[2] * x[2]).sqrt();
        let r2 = if s >= 0.0 {
            0.5 * (s + w)
        } else {
            2.0 * a2 * x[2] * x[2] / (w - s)
        };
        r2.sqrt()
    }

    /// The Cartesian point of spheroidal `(r, theta, phi)`.
    pub fn cartesian(&self, r: f64, theta: f64, phi: f64) -> [f64; 3] {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        [
            st * (r * cp - self.a * sp),
            st * (r * sp + self.a * cp),
            r * ct,
        ]
    }

    /// `(r, theta, phi)` of the Cartesian point `x` (off the axis and the ring `r = 0`), `phi`
    /// in `(-pi, pi]` up to the shift `atan2(a, r)`: `phi = atan2(y, x) - atan2(a, r)`.
    pub fn spheroidal(&self, x: &[f64; 3]) -> [f64; 3] {
        let r = self.radius(x);
        let sin_t = (x[0] * x[0] + x[1] * x[1]).sqrt() / (r * r + self.a * self.a).sqrt();
        let cos_t = x[2] / r;
        [r, sin_t.atan2(cos_t), x[1].atan2(x[0]) - self.a.atan2(r)]
    }

    /// `∂x^i/∂theta` at fixed `r` and Kerr-Schild `phi` (off the axis): from the map of
    /// [`KerrChart::cartesian`], `(cos(theta) (r cos(phi) - a sin(phi)),
    /// cos(theta) (r sin(phi) + a cos(phi)), -r sin(theta)) = (x cot(theta), y cot(theta),
    /// -r sin(theta))`, with `cos(theta) = z / r` and
    /// `sin(theta) = sqrt(x^2 + y^2) / sqrt(r^2 + a^2)`.
    pub fn dx_dtheta(&self, x: &[f64; 3]) -> [f64; 3] {
        let r = self.radius(x);
        let rho_xy = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let ra = (r * r + self.a * self.a).sqrt();
        let (sin_t, cos_t) = (rho_xy / ra, x[2] / r);
        let cot = cos_t / sin_t;
        [x[0] * cot, x[1] * cot, -r * sin_t]
    }

    /// The energy, axial angular momentum and Carter constant of the photon at `x` (Kerr-Schild
    /// `[t, x, y, z]`) with covariant momentum `p`. `p_theta = p_i ∂x^i/∂theta`
    /// ([`KerrChart::dx_dtheta`]): the Kerr-Schild `t` and `phi` differ from Boyer-Lindquist's
    /// by functions of `r` alone, so `∂/∂theta` at fixed `(t, r, phi)` is the same vector in
    /// both charts and so is `p_theta`.
    pub fn constants(&self, x: &[f64; 4], p: &[f64; 4]) -> KerrConstants {
        let xs = [x[1], x[2], x[3]];
        let e = -p[0];
        let lz = x[1] * p[2] - x[2] * p[1];
        let d = self.dx_dtheta(&xs);
        let p_theta = d[0] * p[1] + d[1] * p[2] + d[2] * p[3];
        let r = self.radius(&xs);
        let cos2 = (x[3] / r) * (x[3] / r);
        let sin2 = (x[1] * x[1] + x[2] * x[2]) / (r * r + self.a * self.a);
        let carter = p_theta * p_theta + cos2 * (lz * lz / sin2 - self.a * self.a * e * e);
        KerrConstants {
            energy: e,
            angular_momentum: lz,
            carter,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::excessive_precision)] // the reference values as published
    fn rf_of_a_conjugate_pair() {
        // Carlson (1995), table of test values: R_F(i, -i, 0) = 1.8540746773013719184.
        let i = Complex { re: 0.0, im: 1.0 };
        let v = rf_complex(i, i.conj(), Complex::real(0.0));
        assert!((v.re - 1.8540746773013719184).abs() < 2e-15, "{v:?}");
        assert!(v.im.abs() < 1e-15, "{v:?}");
        // R_F(-1 + i, i, 1 - i) = 0.93912050218619371... - 0.53296252018635269... i (mpmath,
        // 30 digits): arguments on three sides of the cut.
        let v = rf_complex(
            Complex { re: -1.0, im: 1.0 },
            i,
            Complex { re: 1.0, im: -1.0 },
        );
        assert!((v.re - 0.939120502186193711).abs() < 2e-15, "{v:?}");
        assert!((v.im + 0.532962520186352693).abs() < 2e-15, "{v:?}");
    }

    #[test]
    fn cubic_factorisation() {
        for b in [0.5, 3.0, 5.0, 5.2, 5.3, 8.0, 1e3, 1e6] {
            let c = OrbitCubic::new(1.0, b);
            assert!(
                c.p(c.e1).abs() < 1e-14 * c.inv_b2.max(c.e1.abs().powi(3)),
                "b = {b}"
            );
            for u in [-0.3, 0.0, 0.1, 0.4] {
                let direct = c.p(u);
                let factored = 2.0 * (u - c.e1) * (u * u + c.beta * u + c.gamma);
                assert!(
                    (direct - factored).abs() < 1e-13 * (1.0 + direct.abs()),
                    "b = {b}"
                );
            }
            if let Some((e2, e3)) = c.positive_roots() {
                assert!(c.p(e2).abs() < 1e-14 && c.p(e3).abs() < 1e-13, "b = {b}");
            }
        }
    }
}
