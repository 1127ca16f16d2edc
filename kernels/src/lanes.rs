//! Four `f64` lanes computed together: the value type of the generated four-lane kernels
//! (`hamiltonian_rhs_x4` in every generated module, behind [`crate::Spacetime::hamiltonian_rhs_x4`]).
//!
//! Invariant: every operation is the scalar operation applied to each lane on its own, so lane
//! `i` of a four-lane kernel performs exactly the operations of the scalar kernel, in the same
//! order, and gives the same bits (IEEE 754 rounds `+ - * /` and `sqrt` correctly, and Rust
//! never contracts `a * b + c` into a fused multiply-add). The operations are written as four
//! independent lane expressions, which LLVM's vectoriser turns into packed instructions: two
//! SSE2 instructions per operation on the baseline x86-64 target, one AVX2 instruction where
//! the caller is compiled for AVX2. Transcendental functions (`sin`, `exp`, `powf`, ...) call
//! the scalar function once per lane.
//!
//! Multiply-adds in the generated kernels go through [`fma`]: one fused, singly rounded
//! instruction where the build targets FMA (`-C target-cpu=native` on any recent x86-64 or
//! ARM core), `a * b + c` otherwise; a four-lane kernel fuses exactly where its scalar kernel
//! does, so the lanes keep the scalar bits in either build.
//!
//! Mixed operands are allowed (`F64x4 * f64`, `f64 / F64x4`, ...): the scalar is used in every
//! lane, so values that depend only on the metric's parameters stay scalar in a four-lane kernel
//! and are computed once.
//!
//! ```
//! use kernels::lanes::F64x4;
//! let r = F64x4([1.0, 4.0, 9.0, 2.0]);
//! let v = 1.0 / (r.sqrt() * 2.0) - 0.5;
//! for i in 0..4 {
//!     assert_eq!(v.0[i].to_bits(), (1.0 / (r.0[i].sqrt() * 2.0) - 0.5).to_bits());
//! }
//! ```

use core::ops::{Add, Div, Mul, Neg, Sub};

/// Four `f64` lanes (one AVX2 register, two SSE2 registers); lane `i` is `self.0[i]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; 4]);

impl F64x4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> F64x4 {
        F64x4([v; 4])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F64x4 {
        let a = self.0;
        F64x4([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }

    /// Square root of each lane (correctly rounded, like [`f64::sqrt`]).
    #[inline(always)]
    pub fn sqrt(self) -> F64x4 {
        self.map(f64::sqrt)
    }

    /// [`f64::powf`] of each lane.
    #[inline(always)]
    pub fn powf(self, n: f64) -> F64x4 {
        self.map(|v| v.powf(n))
    }

    /// [`f64::sin`] of each lane.
    #[inline(always)]
    pub fn sin(self) -> F64x4 {
        self.map(f64::sin)
    }

    /// [`f64::cos`] of each lane.
    #[inline(always)]
    pub fn cos(self) -> F64x4 {
        self.map(f64::cos)
    }

    /// [`f64::tan`] of each lane.
    #[inline(always)]
    pub fn tan(self) -> F64x4 {
        self.map(f64::tan)
    }

    /// [`f64::exp`] of each lane.
    #[inline(always)]
    pub fn exp(self) -> F64x4 {
        self.map(f64::exp)
    }

    /// [`f64::ln`] of each lane.
    #[inline(always)]
    pub fn ln(self) -> F64x4 {
        self.map(f64::ln)
    }
}

/// `a · b + c`, as one fused multiply-add rounded once where the build targets FMA, as a
/// multiplication and an addition otherwise (so a build decides once for every kernel, and a
/// four-lane kernel's lanes match its scalar kernel bit for bit).
#[inline(always)]
pub fn fma<T: MulAdd>(a: T, b: T, c: T) -> T {
    a.mul_add_(b, c)
}

/// The values [`fma`] works on: `f64` and [`F64x4`].
pub trait MulAdd: Copy {
    /// `self · b + c` (see [`fma`]).
    fn mul_add_(self, b: Self, c: Self) -> Self;
}

impl MulAdd for f64 {
    #[inline(always)]
    fn mul_add_(self, b: f64, c: f64) -> f64 {
        #[cfg(target_feature = "fma")]
        {
            self.mul_add(b, c)
        }
        #[cfg(not(target_feature = "fma"))]
        {
            self * b + c
        }
    }
}

impl MulAdd for F64x4 {
    #[inline(always)]
    fn mul_add_(self, b: F64x4, c: F64x4) -> F64x4 {
        let (x, y, z) = (self.0, b.0, c.0);
        F64x4([
            x[0].mul_add_(y[0], z[0]),
            x[1].mul_add_(y[1], z[1]),
            x[2].mul_add_(y[2], z[2]),
            x[3].mul_add_(y[3], z[3]),
        ])
    }
}

impl From<f64> for F64x4 {
    #[inline(always)]
    fn from(v: f64) -> F64x4 {
        F64x4::splat(v)
    }
}

impl From<[f64; 4]> for F64x4 {
    #[inline(always)]
    fn from(v: [f64; 4]) -> F64x4 {
        F64x4(v)
    }
}

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        let a = self.0;
        F64x4([-a[0], -a[1], -a[2], -a[3]])
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, b: F64x4) -> F64x4 {
                let (a, b) = (self.0, b.0);
                F64x4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $tr<f64> for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, b: f64) -> F64x4 {
                let a = self.0;
                F64x4([a[0] $op b, a[1] $op b, a[2] $op b, a[3] $op b])
            }
        }
        impl $tr<F64x4> for f64 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, b: F64x4) -> F64x4 {
                let b = b.0;
                F64x4([self $op b[0], self $op b[1], self $op b[2], self $op b[3]])
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);
binary!(Div, div, /);

/// Four points, one per lane (`v[lane][component]`), as four lane vectors
/// (`out[component].0[lane]`): the input side of a four-lane kernel.
#[inline(always)]
pub fn transpose(v: &[[f64; 4]; 4]) -> [F64x4; 4] {
    core::array::from_fn(|c| F64x4([v[0][c], v[1][c], v[2][c], v[3][c]]))
}

/// The inverse of [`transpose`]: four lane vectors back to four points, one per lane.
#[inline(always)]
pub fn untranspose(v: &[F64x4; 4]) -> [[f64; 4]; 4] {
    core::array::from_fn(|l| [v[0].0[l], v[1].0[l], v[2].0[l], v[3].0[l]])
}

/// A four-lane Hamiltonian right-hand side `(dx, dp)` split into one `(dx, dp)` per lane.
///
/// The lane vectors are first stored as they are (an optimisation barrier,
/// [`core::hint::black_box`]): LLVM's vectoriser starts from stores of consecutive values, and
/// without the barrier the only stores it would see are the per-lane ones after the transpose,
/// whose neighbours are different components of one lane; it then leaves the inlined kernel
/// mostly scalar. With the barrier it sees the four lanes of each component side by side and
/// vectorises the whole kernel. The cost is a store and a reload of eight vectors.
#[inline(always)]
pub fn unzip_rhs(v: ([F64x4; 4], [F64x4; 4])) -> [([f64; 4], [f64; 4]); 4] {
    let mut v = v;
    core::hint::black_box(&mut v);
    let (dx, dp) = (untranspose(&v.0), untranspose(&v.1));
    core::array::from_fn(|l| (dx[l], dp[l]))
}
