//! Hand-written Kerr-Schild Kerr used only until the generated kernels land; replaced by
//! `kernels::kerr`.
//!
//! This is the one place in the renderer that contains a metric formula, and it exists only so
//! that the renderer can be built and tested before `metricgen` emits `kernels/src/kerr.rs`.
//! The formulas are those of DESIGN.md ("Kerr-Schild Kerr"), spin along +z, hole at the origin:
//!
//! ```text
//! g_ab = eta_ab + 2 H l_a l_b,   g^ab = eta^ab - 2 H l^a l^b,   l^a = eta^ab l_b
//! R2 = x^2 + y^2 + z^2,  r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0,  H = M r^3 / (r^4 + a^2 z^2)
//! l_a = (1, (r x + a y)/(r^2 + a^2), (r y - a x)/(r^2 + a^2), z/r)
//! ```
//!
//! The derivatives needed by Hamilton's equations are analytic (no finite differences), so the
//! right-hand side is accurate to rounding: with `L = l^a p_a`,
//! `g^ab p_a p_b = eta^ab p_a p_b - 2 H L^2` and
//! `dp_i/dλ = -1/2 ∂_i (g^ab p_a p_b) = (∂_i H) L^2 + 2 H L ∂_i L`, `∂_i L = p_j ∂_i l_j`.
//! The radius is differentiated implicitly through its quartic:
//! `∂_x r = x r / D`, `∂_y r = y r / D`, `∂_z r = z (r^2 + a^2) / (r D)` with
//! `D = (r^4 + a^2 z^2) / r^2`.

use kernels::Spacetime;

/// Kerr-Schild Kerr with mass `M` and spin parameter `a` (not `a/M`), spin along +z.
/// A stand-in for the generated `kernels::kerr`; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KerrStandin {
    /// Mass `M` (> 0).
    pub mass: f64,
    /// Spin parameter `a` with `0 <= a < M` (angular momentum per unit mass).
    pub a: f64,
}

/// `r`, `H`, `l_i` (spatial, lower = upper) and their spatial derivatives at one point.
struct Fields {
    h: f64,
    dh: [f64; 3],
    l: [f64; 3],
    /// `dl[i][j] = ∂_i l_j`.
    dl: [[f64; 3]; 3],
}

impl KerrStandin {
    /// A hole of mass `mass` and dimensionless spin `spin = a / M`.
    pub fn new(mass: f64, spin: f64) -> Self {
        debug_assert!(mass > 0.0 && (0.0..1.0).contains(&spin), "stand-in needs M > 0, 0 <= a/M < 1");
        KerrStandin { mass, a: spin * mass }
    }

    /// Outer horizon radius `r_+ = M + sqrt(M^2 - a^2)`.
    pub fn horizon_radius(&self) -> f64 {
        self.mass + (self.mass * self.mass - self.a * self.a).sqrt()
    }

    /// The Kerr-Schild radius `r` (the positive root of `r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0`).
    pub fn radius(&self, x: &[f64; 4]) -> f64 {
        let a2 = self.a * self.a;
        let (px, py, pz) = (x[1], x[2], x[3]);
        let b = 0.5 * (px * px + py * py + pz * pz - a2);
        let s = (b * b + a2 * pz * pz).sqrt();
        // r^2 = b + s, written without cancellation when b < 0 (inside the ring's disc).
        let r2 = if b >= 0.0 { b + s } else if s > 0.0 { a2 * pz * pz / (s - b) } else { 0.0 };
        r2.sqrt()
    }

    fn fields(&self, x: &[f64; 4]) -> Fields {
        let (m, a) = (self.mass, self.a);
        let a2 = a * a;
        let (px, py, pz) = (x[1], x[2], x[3]);
        let r = self.radius(x);
        let r2 = r * r;
        let q = r2 * r2 + a2 * pz * pz; // r^4 + a^2 z^2
        let d = q / r2; // 2 r^2 - R2 + a^2
        let dr = [px * r / d, py * r / d, pz * (r2 + a2) / (r * d)];

        let h = m * r2 * r / q;
        let dz = [0.0, 0.0, 1.0];
        let mut dh = [0.0; 3];
        for i in 0..3 {
            let dq = 4.0 * r2 * r * dr[i] + 2.0 * a2 * pz * dz[i];
            dh[i] = m * (3.0 * r2 * dr[i] * q - r2 * r * dq) / (q * q);
        }

        let p = r2 + a2;
        let nx = r * px + a * py;
        let ny = r * py - a * px;
        let l = [nx / p, ny / p, pz / r];
        let mut dl = [[0.0; 3]; 3];
        let ex = [1.0, 0.0, 0.0];
        let ey = [0.0, 1.0, 0.0];
        for i in 0..3 {
            let dp = 2.0 * r * dr[i];
            dl[i][0] = (dr[i] * px + r * ex[i] + a * ey[i]) / p - nx * dp / (p * p);
            dl[i][1] = (dr[i] * py + r * ey[i] - a * ex[i]) / p - ny * dp / (p * p);
            dl[i][2] = dz[i] / r - pz * dr[i] / r2;
        }
        Fields { h, dh, l, dl }
    }
}

const ETA: [f64; 4] = [-1.0, 1.0, 1.0, 1.0];

impl Spacetime for KerrStandin {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let f = self.fields(x);
        let l = [1.0, f.l[0], f.l[1], f.l[2]];
        let mut g = [[0.0; 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                g[a][b] = 2.0 * f.h * l[a] * l[b];
            }
            g[a][a] += ETA[a];
        }
        g
    }

    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let f = self.fields(x);
        let l = [-1.0, f.l[0], f.l[1], f.l[2]];
        let mut g = [[0.0; 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                g[a][b] = -2.0 * f.h * l[a] * l[b];
            }
            g[a][a] += ETA[a];
        }
        g
    }

    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let f = self.fields(x);
        let lu = [-1.0, f.l[0], f.l[1], f.l[2]];
        let big_l = lu[0] * p[0] + lu[1] * p[1] + lu[2] * p[2] + lu[3] * p[3];
        let mut dx = [0.0; 4];
        for a in 0..4 {
            dx[a] = ETA[a] * p[a] - 2.0 * f.h * big_l * lu[a];
        }
        let mut dp = [0.0; 4];
        for i in 0..3 {
            let dl_i = f.dl[i][0] * p[1] + f.dl[i][1] * p[2] + f.dl[i][2] * p[3];
            dp[i + 1] = f.dh[i] * big_l * big_l + 2.0 * f.h * big_l * dl_i;
        }
        (dx, dp)
    }

    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.radius(x) < self.horizon_radius()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<[f64; 4]> {
        vec![
            [0.0, 7.0, -3.0, 2.5],
            [1.0, 2.1, 0.4, -1.3],
            [0.0, -30.0, 4.0, 0.2],
            [0.0, 0.3, 0.2, 1.9],
            [0.0, 1.2, -1.1, 0.0],
        ]
    }

    #[test]
    fn inverse_is_inverse() {
        let st = KerrStandin::new(1.3, 0.9);
        for x in points() {
            let g = st.metric(&x);
            let gi = st.inverse_metric(&x);
            for a in 0..4 {
                for c in 0..4 {
                    let s: f64 = (0..4).map(|b| g[a][b] * gi[b][c]).sum();
                    let want = if a == c { 1.0 } else { 0.0 };
                    assert!((s - want).abs() < 1e-13, "g g^-1 [{a}][{c}] = {s} at {x:?}");
                }
            }
        }
    }

    #[test]
    fn radius_solves_its_quartic() {
        let st = KerrStandin::new(1.0, 0.7);
        for x in points().into_iter().chain([[0.0, 0.1, 0.2, 0.05], [0.0, 0.0, 0.0, 0.3]]) {
            let r = st.radius(&x);
            let r2b = x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
            let res = r.powi(4) - (r2b - st.a * st.a) * r * r - st.a * st.a * x[3] * x[3];
            assert!(res.abs() < 1e-13 * (1.0 + r2b * r2b), "residual {res} at {x:?}");
        }
    }

    /// Hamilton's equations against 6th-order central differences of `g^ab p_a p_b`.
    #[test]
    fn rhs_matches_finite_differences() {
        let st = KerrStandin::new(1.0, 0.9);
        let p = [-1.0, 0.3, -0.7, 0.45];
        let ham = |x: &[f64; 4]| {
            let gi = st.inverse_metric(x);
            let mut s = 0.0;
            for a in 0..4 {
                for b in 0..4 {
                    s += 0.5 * gi[a][b] * p[a] * p[b];
                }
            }
            s
        };
        for x in points() {
            let (dx, dp) = st.hamiltonian_rhs(&x, &p);
            let gi = st.inverse_metric(&x);
            for a in 0..4 {
                let want: f64 = (0..4).map(|b| gi[a][b] * p[b]).sum();
                assert!((dx[a] - want).abs() < 1e-14, "dx[{a}]");
            }
            assert_eq!(dp[0], 0.0);
            for i in 1..4 {
                let h = 1e-3;
                let at = |s: f64| {
                    let mut y = x;
                    y[i] += s * h;
                    ham(&y)
                };
                let d = (45.0 * (at(1.0) - at(-1.0)) - 9.0 * (at(2.0) - at(-2.0)) + (at(3.0) - at(-3.0)))
                    / (60.0 * h);
                assert!((dp[i] + d).abs() < 1e-9, "dp[{i}] = {} vs {} at {x:?}", dp[i], -d);
            }
        }
    }

    /// With a = 0 the metric is Schwarzschild in Kerr-Schild form: g = eta + 2M/r l l, l = (1, x/r).
    #[test]
    fn zero_spin_is_schwarzschild() {
        let st = KerrStandin::new(2.0, 0.0);
        let x = [0.0, 3.0, -4.0, 12.0];
        let r = 13.0;
        let l = [1.0, 3.0 / r, -4.0 / r, 12.0 / r];
        let g = st.metric(&x);
        for a in 0..4 {
            for b in 0..4 {
                let want = if a == b { ETA[a] } else { 0.0 } + 4.0 / r * l[a] * l[b];
                assert!((g[a][b] - want).abs() < 1e-15);
            }
        }
        assert!(!st.is_captured(&x));
        assert!(st.is_captured(&[0.0, 3.99, 0.0, 0.0]));
    }
}
