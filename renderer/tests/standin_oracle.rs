//! An independent test oracle for the generated Kerr kernel: a hand-written Kerr-Schild Kerr,
//! kept here (and only here: no production code uses it) to cross-check the generated `metric`, `inverse_metric`, `hamiltonian_rhs` and
//! `is_captured` against formulas derived by hand, and to check those formulas themselves
//! against finite differences.
//!
//! The formulas are those of `kernels/metrics/kerr.metric`, written out by hand, spin along
//! +z, hole at the origin:
//!
//! ```text
//! g_ab = eta_ab + 2 H l_a l_b,   g^ab = eta^ab - 2 H l^a l^b,   l^a = eta^ab l_b
//! R2 = x^2 + y^2 + z^2,  r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0,  H = M r^3 / (r^4 + a^2 z^2)
//! l_a = (1, (r x + a y)/(r^2 + a^2), (r y - a x)/(r^2 + a^2), z/r)
//! ```
//!
//! With `L = l^a p_a`: `g^ab p_a p_b = eta^ab p_a p_b - 2 H L^2` and
//! `dp_i/dλ = -1/2 ∂_i (g^ab p_a p_b) = (∂_i H) L^2 + 2 H L ∂_i L`, `∂_i L = p_j ∂_i l_j`; the
//! radius is differentiated implicitly through its quartic: `∂_x r = x r / D`,
//! `∂_y r = y r / D`, `∂_z r = z (r^2 + a^2) / (r D)` with `D = (r^4 + a^2 z^2) / r^2`.

#![allow(clippy::needless_range_loop)]

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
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
        KerrStandin {
            mass,
            a: spin * mass,
        }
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
        let r2 = if b >= 0.0 {
            b + s
        } else if s > 0.0 {
            a2 * pz * pz / (s - b)
        } else {
            0.0
        };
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

impl KerrStandin {
    pub fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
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

    pub fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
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

    pub fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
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

    pub fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.radius(x) < self.horizon_radius()
    }
}

fn points() -> Vec<[f64; 4]> {
    vec![
        [0.0, 7.0, -3.0, 2.5],
        [1.0, 2.1, 0.4, -1.3],
        [0.0, -30.0, 4.0, 0.2],
        [0.0, 0.3, 0.2, 1.9],
        [0.0, 1.2, -1.1, 0.0],
        [0.0, 100.0, 0.0, 8.0],
        [-50.0, 900.0, -300.0, 40.0],
    ]
}

fn momenta() -> Vec<[f64; 4]> {
    vec![
        [-1.0, 0.3, -0.7, 0.45],
        [1.0, -0.9, 0.1, 0.2],
        [1.3, 0.0, 0.0, -1.1],
    ]
}

fn close(a: f64, b: f64, scale: f64, eps: f64) -> bool {
    (a - b).abs() <= eps * scale.max(1.0)
}

#[test]
fn oracle_inverse_is_inverse() {
    let st = KerrStandin::new(1.3, 0.9);
    for x in points() {
        let g = st.metric(&x);
        let gi = st.inverse_metric(&x);
        for a in 0..4 {
            for c in 0..4 {
                let s: f64 = (0..4).map(|b| g[a][b] * gi[b][c]).sum();
                let want = if a == c { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-12, "g g^-1 [{a}][{c}] = {s} at {x:?}");
            }
        }
    }
}

/// The oracle's Hamilton equations against 6th-order central differences of `g^ab p_a p_b`.
#[test]
fn oracle_rhs_matches_finite_differences() {
    let st = KerrStandin::new(1.0, 0.9);
    for p in momenta() {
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
        for x in points().into_iter().take(5) {
            let (dx, dp) = st.hamiltonian_rhs(&x, &p);
            let gi = st.inverse_metric(&x);
            for a in 0..4 {
                let want: f64 = (0..4).map(|b| gi[a][b] * p[b]).sum();
                assert!((dx[a] - want).abs() < 1e-13, "dx[{a}]");
            }
            assert_eq!(dp[0], 0.0);
            for i in 1..4 {
                let h = 1e-3;
                let at = |s: f64| {
                    let mut y = x;
                    y[i] += s * h;
                    ham(&y)
                };
                let d = (45.0 * (at(1.0) - at(-1.0)) - 9.0 * (at(2.0) - at(-2.0))
                    + (at(3.0) - at(-3.0)))
                    / (60.0 * h);
                assert!(
                    (dp[i] + d).abs() < 1e-8,
                    "dp[{i}] = {} vs {} at {x:?}",
                    dp[i],
                    -d
                );
            }
        }
    }
}

/// The generated Kerr kernel agrees with the oracle: metric, inverse, Hamilton's equations and
/// the capture predicate, for several spins and masses, near and far (outside `r = M / 2`).
#[test]
fn generated_kerr_matches_oracle() {
    for (m, spin) in [
        (1.0, 0.0),
        (1.0, 0.5),
        (1.0, 0.9),
        (2.5, 0.99),
        (1.0, 0.998),
    ] {
        let oracle = KerrStandin::new(m, spin);
        let kerr = Kerr {
            params: KerrParams { M: m, a: spin * m },
        };
        for x in points() {
            // Inside the ring's disc (r -> 0) the kernel's closed form for r cancels
            // catastrophically; no ray is traced there (it is far inside the horizon).
            if oracle.radius(&x) < 0.5 * m {
                continue;
            }
            let (g, go) = (kerr.metric(&x), oracle.metric(&x));
            let (gi, gio) = (kerr.inverse_metric(&x), oracle.inverse_metric(&x));
            for a in 0..4 {
                for b in 0..4 {
                    assert!(
                        close(g[a][b], go[a][b], go[a][b].abs(), 1e-12),
                        "g[{a}][{b}] at {x:?}, spin {spin}"
                    );
                    assert!(
                        close(gi[a][b], gio[a][b], gio[a][b].abs(), 1e-12),
                        "g^[{a}][{b}] at {x:?}"
                    );
                }
            }
            for p in momenta() {
                let (dx, dp) = kerr.hamiltonian_rhs(&x, &p);
                let (dxo, dpo) = oracle.hamiltonian_rhs(&x, &p);
                let scale = dpo.iter().chain(&dxo).fold(0.0f64, |s, v| s.max(v.abs()));
                for a in 0..4 {
                    assert!(
                        close(dx[a], dxo[a], scale, 1e-12),
                        "dx[{a}] {} vs {} at {x:?}",
                        dx[a],
                        dxo[a]
                    );
                    assert!(
                        close(dp[a], dpo[a], scale, 1e-11),
                        "dp[{a}] {} vs {} at {x:?} spin {spin}",
                        dp[a],
                        dpo[a]
                    );
                }
            }
            assert_eq!(
                kerr.is_captured(&x),
                oracle.is_captured(&x),
                "capture at {x:?}"
            );
        }
        // Just inside and just outside the horizon on the equator and on the axis.
        let rh = oracle.horizon_radius();
        for (inside, f) in [(true, 0.999), (false, 1.001)] {
            let r = rh * f;
            let on_axis = [0.0, 0.0, 0.0, r];
            // On the equator the Kerr-Schild radius r is sqrt(x^2 + y^2 - a^2).
            let a = spin * m;
            let on_equator = [0.0, (r * r + a * a).sqrt(), 0.0, 0.0];
            for x in [on_axis, on_equator] {
                assert_eq!(oracle.is_captured(&x), inside, "oracle at {x:?}");
                assert_eq!(kerr.is_captured(&x), inside, "kernel at {x:?}");
            }
        }
    }
}

/// The spin-0 scenes use `SchwarzschildKs`, which must be Kerr with a = 0.
#[test]
fn generated_schwarzschild_matches_oracle() {
    for m in [1.0, 5.0] {
        let oracle = KerrStandin::new(m, 0.0);
        let st = SchwarzschildKs {
            params: SchwarzschildKsParams { M: m },
        };
        for x in points() {
            for p in momenta() {
                let (dx, dp) = st.hamiltonian_rhs(&x, &p);
                let (dxo, dpo) = oracle.hamiltonian_rhs(&x, &p);
                let scale = dpo.iter().chain(&dxo).fold(0.0f64, |s, v| s.max(v.abs()));
                for a in 0..4 {
                    assert!(
                        close(dx[a], dxo[a], scale, 1e-12) && close(dp[a], dpo[a], scale, 1e-11),
                        "at {x:?}"
                    );
                }
            }
            assert_eq!(st.is_captured(&x), oracle.is_captured(&x));
        }
    }
}
