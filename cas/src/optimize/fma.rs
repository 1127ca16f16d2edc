//! Which additions of a program become fused multiply-adds.
//!
//! Invariant: an addition or subtraction is fused only with a multiplication used nowhere
//! else, so fusing removes that multiplication's own rounding and nothing else changes; in a
//! function with a four-lane variant, only where the three operands all differ between lanes
//! or all do not, so that the scalar and four-lane kernels fuse the same operations and their
//! lanes keep the scalar bits. The emitter prints the choice (`kernels::lanes::fma`); it
//! decides nothing.

use crate::optimize::program::{Inst, Program, Reg};

/// `±x·y ± c` computed as one fused multiply-add.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fma {
    /// The multiplication `x·y`, used only here.
    pub product: Reg,
    /// The addend `c`.
    pub addend: Reg,
    /// Whether the product is subtracted.
    pub neg_product: bool,
    /// Whether the addend is subtracted.
    pub neg_addend: bool,
}

/// For every register, the fused multiply-add it is computed as, if any: `a ± x·y` and
/// `x·y ± a` where the product is used only there (`uses`: the use count of every register,
/// outputs counted as often as the result holds them). With `lanes` (for a function that also
/// has a four-lane variant: whether each register differs between lanes), only where the
/// operands agree in that.
pub fn select(prog: &Program, uses: &[u32], lanes: Option<&[bool]>) -> Vec<Option<Fma>> {
    let product = |m: Reg, other: Reg| -> bool {
        let Inst::Mul(x, y) = prog.insts[m.index()] else {
            return false;
        };
        uses[m.index()] == 1
            && lanes
                .is_none_or(|d| d[x.index()] == d[y.index()] && d[y.index()] == d[other.index()])
    };
    let fma = |product: Reg, addend: Reg, neg_product: bool, neg_addend: bool| {
        Some(Fma {
            product,
            addend,
            neg_product,
            neg_addend,
        })
    };
    prog.insts
        .iter()
        .map(|inst| match *inst {
            Inst::Add(a, b) if product(b, a) => fma(b, a, false, false),
            Inst::Add(a, b) if product(a, b) => fma(a, b, false, false),
            Inst::Sub(a, b) if product(b, a) => fma(b, a, true, false),
            Inst::Sub(a, b) if product(a, b) => fma(a, b, false, true),
            _ => None,
        })
        .collect()
}
