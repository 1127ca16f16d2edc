//! Several Kerr-Schild metrics added: `g_ab = η_ab + Σ_i s_i l_ia l_ib`.
//!
//! Each term is a generated kernel ([`KerrSchildTerm`]): one hole's `s = 2H` and `l_a`, at
//! rest or carried into the scene by a Lorentz boost, with their first derivatives (time
//! derivatives included). Nothing here knows a metric's formula; this module only adds the
//! terms and inverts the sum.
//!
//! The sum is not a solution of Einstein's equations: its Ricci tensor is not zero, about `M / d`
//! of the curvature for holes `d` apart (`docs/superposition.md`).
//!
//! The inverse. A single term's covector is null (`η^ab l_a l_b = 0`), which makes its inverse
//! `η − s l l`; two holes' covectors are not null for each other, so the sum is a rank-`N`
//! update of `η` and is inverted as one (Woodbury): with `u_i = η l_i` (the raised covectors),
//! `G_ij = u_i · l_j` and `S = diag(s_i)`,
//!
//! `g^-1 = η − U (I + S G)^-1 S Uᵀ`.
//!
//! Only the `N × N` matrix `A = I + S G` is inverted: in closed form for one or two terms
//! (Cramer's rule), by Gaussian elimination with partial pivoting for more; for one null term
//! `A = 1` and this is the single-hole inverse. With one or two terms four rays are advanced at
//! once ([`Spacetime::hamiltonian_rhs_x4`]): each term's four-lane kernel
//! ([`KerrSchildTerm::kerr_schild_term_lanes`]) and the closed form over lane vectors, the
//! scalar path's operations, so each lane has the scalar bits. `det g = det η ·
//! det A`, so `A` is singular exactly where the metric is, and the photon's momentum is
//! raised without forming `g^-1`: `k = g^-1 p = η p − Σ_j y_j u_j` with `A y = S Uᵀ p`.
//!
//! The Hamiltonian force. Since `∂g^-1 = −g^-1 ∂g g^-1`,
//! `−½ ∂_a g^bc p_b p_c = ½ k^b k^c ∂_a g_bc = Σ_i (½ ∂_a s_i λ_i² + s_i λ_i ∂_a l_ib k^b)` with
//! `λ_i = l_i · k`: per term a few dozen operations beyond its kernel.
//!
//! Curvature. The terms carry first derivatives only, so a superposition has the Christoffel
//! symbols but not the Riemann tensor: [`Spacetime::geodesic_deviation`] returns NaN, and a
//! caller that needs it (the renderer's intensity effect) must refuse such a spacetime first.

use crate::lanes::{transpose, unzip_rhs, F64x4};
use crate::{KerrSchildTerm, Spacetime};

/// The most terms a [`Superposition`] takes (its scratch space lives on the stack).
pub const MAX_TERMS: usize = 16;

/// `η_ab` (signature `−+++`), which is also `η^ab`.
const ETA: [f64; 4] = [-1.0, 1.0, 1.0, 1.0];

/// The sum `η + Σ_i s_i l_i l_i` of Kerr-Schild terms.
pub struct Superposition<'a> {
    terms: Vec<Box<dyn KerrSchildTerm + 'a>>,
}

impl std::fmt::Debug for Superposition<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Superposition")
            .field("terms", &self.terms.len())
            .finish()
    }
}

/// The terms evaluated at one point.
struct Terms {
    n: usize,
    /// `term[i]` as the kernel returns it: `[s, l_a]`, then `∂_c [s, l_a]`.
    t: [[[f64; 5]; 5]; MAX_TERMS],
}

impl Terms {
    #[inline]
    fn s(&self, i: usize) -> f64 {
        self.t[i][0][0]
    }
    #[inline]
    fn l(&self, i: usize) -> [f64; 4] {
        let r = &self.t[i][0];
        [r[1], r[2], r[3], r[4]]
    }
    /// `u_i = η l_i`.
    #[inline]
    fn u(&self, i: usize) -> [f64; 4] {
        let l = self.l(i);
        [-l[0], l[1], l[2], l[3]]
    }
}

#[inline]
fn dot(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

impl<'a> Superposition<'a> {
    /// The sum of `terms` (none: flat space).
    ///
    /// # Panics
    /// With more than [`MAX_TERMS`] terms.
    pub fn new(terms: Vec<Box<dyn KerrSchildTerm + 'a>>) -> Superposition<'a> {
        assert!(
            terms.len() <= MAX_TERMS,
            "a superposition takes at most {MAX_TERMS} terms, not {}",
            terms.len()
        );
        Superposition { terms }
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms (flat space).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Which term's `is_captured` holds at `x`, if any.
    pub fn captured_by(&self, x: &[f64; 4]) -> Option<usize> {
        self.terms.iter().position(|t| t.is_captured(x))
    }

    fn terms_at(&self, x: &[f64; 4]) -> Terms {
        let mut t = [[[0.0; 5]; 5]; MAX_TERMS];
        for (slot, term) in t.iter_mut().zip(&self.terms) {
            *slot = term.kerr_schild_term(x);
        }
        Terms {
            n: self.terms.len(),
            t,
        }
    }

    /// `y` with `A y = S Uᵀ p` (see the module documentation), for each of `rhs.len()`
    /// right-hand sides `p`.
    fn solve<const R: usize>(terms: &Terms, p: &[[f64; 4]; R]) -> [[f64; MAX_TERMS]; R] {
        let n = terms.n;
        let mut a = [[0.0; MAX_TERMS]; MAX_TERMS];
        let mut b = [[0.0; MAX_TERMS]; R];
        for i in 0..n {
            let (si, ui) = (terms.s(i), terms.u(i));
            for j in 0..n {
                let g = dot(&ui, &terms.l(j));
                a[i][j] = f64::from(u8::from(i == j)) + si * g;
            }
            for (bk, pk) in b.iter_mut().zip(p) {
                bk[i] = si * dot(&ui, pk);
            }
        }
        eliminate(&mut a, &mut b, n);
        b
    }

    /// `g^ab p_b` for each `p`.
    fn raise_all<const R: usize>(terms: &Terms, p: &[[f64; 4]; R]) -> [[f64; 4]; R] {
        let y = Self::solve(terms, p);
        std::array::from_fn(|k| {
            let mut out = [0, 1, 2, 3].map(|a| ETA[a] * p[k][a]);
            for i in 0..terms.n {
                let u = terms.u(i);
                for a in 0..4 {
                    out[a] -= y[k][i] * u[a];
                }
            }
            out
        })
    }
}

impl Superposition<'_> {
    /// [`Spacetime::hamiltonian_rhs`] with `N` terms (`N == self.len()`).
    #[inline(always)]
    fn rhs_n<const N: usize>(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let t: [[[f64; 5]; 5]; N] = std::array::from_fn(|i| self.terms[i].kerr_schild_term(x));
        if N <= 2 {
            return combine_small(&t, p);
        }
        let (sc, l, u) = unpack(&t);
        // A y = S Uᵀ p, A = I + S G (module documentation), by elimination with partial
        // pivoting.
        let mut a = [[0.0; N]; N];
        let mut y = [[0.0; N]];
        for i in 0..N {
            for j in 0..N {
                a[i][j] = f64::from(u8::from(i == j)) + sc[i] * dot(&u[i], &l[j]);
            }
            y[0][i] = sc[i] * dot(&u[i], p);
        }
        eliminate(&mut a, &mut y, N);
        raise_and_force(&t, &sc, &l, &u, &y[0], p)
    }
}

/// Solves `a y = b` for each right-hand side `b[k]` in place (`b[k]` becomes `y`), on the
/// leading `n × n` block: Gaussian elimination with partial pivoting, then back substitution.
fn eliminate<const M: usize, const R: usize>(
    a: &mut [[f64; M]; M],
    b: &mut [[f64; M]; R],
    n: usize,
) {
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        for bk in b.iter_mut() {
            bk.swap(col, piv);
        }
        let d = 1.0 / a[col][col];
        for row in col + 1..n {
            let f = a[row][col] * d;
            if f != 0.0 {
                for c in col..n {
                    a[row][c] -= f * a[col][c];
                }
                for bk in b.iter_mut() {
                    bk[row] -= f * bk[col];
                }
            }
        }
    }
    for bk in b.iter_mut() {
        for row in (0..n).rev() {
            let mut v = bk[row];
            for c in row + 1..n {
                v -= a[row][c] * bk[c];
            }
            bk[row] = v / a[row][row];
        }
    }
}

impl Superposition<'_> {
    /// [`Spacetime::hamiltonian_rhs_x4`] with `N <= 2` terms, in lanes: each term's four-lane
    /// kernel and [`combine_small`] over lane vectors, the operations of the scalar path.
    #[inline(always)]
    fn rhs_lanes<const N: usize>(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        let (xl, pl) = (transpose(x), transpose(p));
        let t: [[[F64x4; 5]; 5]; N] =
            std::array::from_fn(|i| self.terms[i].kerr_schild_term_lanes(&xl));
        unzip_rhs(combine_small(&t, &pl))
    }
}

/// The values the small combination works on: `f64` and [`F64x4`].
trait Lane:
    Copy
    + From<f64>
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
{
}
impl Lane for f64 {}
impl Lane for F64x4 {}

#[inline(always)]
fn dot_l<T: Lane>(a: &[T; 4], b: &[T; 4]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// The right-hand side from one or two terms `t` (`N <= 2`): `A y = S Uᵀ p` solved in closed
/// form (`y = b / A` for one term, Cramer's rule for two; `det A = -det g` is positive where
/// the metric is Lorentzian), then `k` and the force as in [`combine`]. Generic over the lane
/// type, so the four-lane path performs the scalar path's operations.
#[inline(always)]
fn combine_small<T: Lane, const N: usize>(t: &[[[T; 5]; 5]; N], p: &[T; 4]) -> ([T; 4], [T; 4]) {
    let (s, l, u) = unpack(t);
    let one = T::from(1.0);
    let a = |i: usize, j: usize| {
        let g = s[i] * dot_l(&u[i], &l[j]);
        if i == j {
            one + g
        } else {
            g
        }
    };
    let b: [T; N] = std::array::from_fn(|i| s[i] * dot_l(&u[i], p));
    let y: [T; N] = match N {
        0 => std::array::from_fn(|_| T::from(0.0)),
        1 => std::array::from_fn(|_| b[0] / a(0, 0)),
        _ => {
            let (a00, a01, a10, a11) = (a(0, 0), a(0, 1), a(1, 0), a(1, 1));
            let det = a00 * a11 - a01 * a10;
            let y0 = (b[0] * a11 - a01 * b[1]) / det;
            let y1 = (a00 * b[1] - a10 * b[0]) / det;
            std::array::from_fn(|i| if i == 0 { y0 } else { y1 })
        }
    };
    raise_and_force(t, &s, &l, &u, &y, p)
}

/// The scales `s_i`, covectors `l_i` and raised covectors `u_i = η l_i` of the terms `t`.
#[inline(always)]
fn unpack<T: Lane, const N: usize>(t: &[[[T; 5]; 5]; N]) -> ([T; N], [[T; 4]; N], [[T; 4]; N]) {
    let s: [T; N] = std::array::from_fn(|i| t[i][0][0]);
    let l: [[T; 4]; N] = std::array::from_fn(|i| {
        let r = &t[i][0];
        [r[1], r[2], r[3], r[4]]
    });
    let u: [[T; 4]; N] = std::array::from_fn(|i| [-l[i][0], l[i][1], l[i][2], l[i][3]]);
    (s, l, u)
}

/// `k = η p − Σ_i y_i u_i` and the force `Σ_i λ_i (½ ∂s_i λ_i + s_i ∂l_i · k)`,
/// `λ_i = l_i · k`, from the solution `y` of `A y = S Uᵀ p`.
#[inline(always)]
fn raise_and_force<T: Lane, const N: usize>(
    t: &[[[T; 5]; 5]; N],
    s: &[T; N],
    l: &[[T; 4]; N],
    u: &[[T; 4]; N],
    y: &[T; N],
    p: &[T; 4],
) -> ([T; 4], [T; 4]) {
    let mut k = [-p[0], p[1], p[2], p[3]];
    for i in 0..N {
        for c in 0..4 {
            k[c] = k[c] - y[i] * u[i][c];
        }
    }
    let half = T::from(0.5);
    let mut f = [T::from(0.0); 4];
    for i in 0..N {
        let lambda = dot_l(&l[i], &k);
        for (c, fc) in f.iter_mut().enumerate() {
            let row = &t[i][1 + c];
            let dl_k = row[1] * k[0] + row[2] * k[1] + row[3] * k[2] + row[4] * k[3];
            *fc = *fc + lambda * (half * row[0] * lambda + s[i] * dl_k);
        }
    }
    (k, f)
}

impl Spacetime for Superposition<'_> {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let terms = self.terms_at(x);
        let mut g = [[0.0; 4]; 4];
        for a in 0..4 {
            g[a][a] = ETA[a];
        }
        for i in 0..terms.n {
            let (s, l) = (terms.s(i), terms.l(i));
            for a in 0..4 {
                for b in 0..4 {
                    g[a][b] += s * l[a] * l[b];
                }
            }
        }
        g
    }

    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let terms = self.terms_at(x);
        let unit: [[f64; 4]; 4] =
            std::array::from_fn(|a| std::array::from_fn(|b| f64::from(u8::from(a == b))));
        Self::raise_all(&terms, &unit)
    }

    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let terms = self.terms_at(x);
        let mut dg = [[[0.0; 4]; 4]; 4];
        for i in 0..terms.n {
            let (s, l) = (terms.s(i), terms.l(i));
            for (c, dgc) in dg.iter_mut().enumerate() {
                let row = &terms.t[i][1 + c];
                let ds = row[0];
                for a in 0..4 {
                    for b in 0..4 {
                        dgc[a][b] += ds * l[a] * l[b] + s * (row[1 + a] * l[b] + l[a] * row[1 + b]);
                    }
                }
            }
        }
        dg
    }

    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let dg = self.metric_derivatives(x);
        let g_inv = self.inverse_metric(x);
        // Γ_dbc = ½ (∂_b g_dc + ∂_c g_db − ∂_d g_bc), then raised.
        let mut first = [[[0.0; 4]; 4]; 4];
        for d in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    first[d][b][c] = 0.5 * (dg[b][d][c] + dg[c][d][b] - dg[d][b][c]);
                }
            }
        }
        let mut gamma = [[[0.0; 4]; 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    gamma[a][b][c] = (0..4).map(|d| g_inv[a][d] * first[d][b][c]).sum();
                }
            }
        }
        gamma
    }

    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        let gamma = self.christoffel(x);
        std::array::from_fn(|a| {
            let mut s = 0.0;
            for b in 0..4 {
                for c in 0..4 {
                    s += gamma[a][b][c] * k[b] * k[c];
                }
            }
            -s
        })
    }

    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        // Scratch space of exactly the terms' number (the right-hand side is the hot path).
        macro_rules! by_count {
            ($($n:literal)*) => {
                match self.terms.len() {
                    $($n => self.rhs_n::<$n>(x, p),)*
                    _ => unreachable!("at most MAX_TERMS terms"),
                }
            };
        }
        by_count!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }

    fn hamiltonian_rhs_x4(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        match self.terms.len() {
            1 => self.rhs_lanes::<1>(x, p),
            2 => self.rhs_lanes::<2>(x, p),
            _ => std::array::from_fn(|l| self.hamiltonian_rhs(&x[l], &p[l])),
        }
    }

    /// Not available from first-derivative terms: NaN (see the module documentation).
    fn geodesic_deviation(&self, _x: &[f64; 4], _k: &[f64; 4], _j: &[f64; 4]) -> [f64; 4] {
        [f64::NAN; 4]
    }

    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.captured_by(x).is_some()
    }
}
