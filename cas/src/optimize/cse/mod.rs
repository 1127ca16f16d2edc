//! Common-subexpression elimination past hash-consing, and compilation of expressions into
//! straight-line [`Program`]s.
//!
//! Hash-consing already makes every structurally equal subexpression one node. This module
//! goes further, in the spirit of an expression hierarchy: every subexpression of the roots is
//! numbered once in an intermediate form whose sums are `Σ cᵢ tᵢ` and products `Π tᵢ^eᵢ`
//! with their operands' ids (so occurrence counts and parent-child links are explicit), and then
//!
//! 1. **coefficients are split off terms**, so `2 x y` and `x y` share `x y`, and `-t` is `t`
//!    negated for free;
//! 2. **common factors of sums are pulled out** (`a x + a y = a (x + y)`, also for
//!    denominators: `p/D + q/D = (p + q)/D`), recursively, greedily by the most frequent factor;
//! 3. **shared sub-sums and sub-products are extracted** under associativity and commutativity:
//!    pairs of operands that occur together in two or more sums (`a+b` in `a+b+c` and `a+b+d`,
//!    also scaled: `2a+2b`) or products (`x y` in `x y z` and `w x y`; `x/y` with `y/x`; `x y`
//!    with `x² y²`) become one node, most frequent pair first. Only pairs are ever counted
//!    (the subset-size bound is 2, so the work is quadratic in the operand count of a sum, never
//!    exponential); larger shared subsets arise by repeating the step, since an extracted
//!    pair is an operand like any other, and nothing is counted twice because a pair's
//!    occurrences are removed from the counts when it is extracted;
//! 4. the result is lowered to binary operations with **integer powers built from each other**
//!    (`r⁴ = (r²)²`, `r³ = r² r`, one division per product), hash-consed again, and temporaries
//!    used once are inlined back by the emitter.
//!
//! Each step has its own file: `build` converts arena expressions into the intermediate
//! form of `ir`, `normalize` folds coefficients locally, `value_numbering` merges equal
//! nodes, `factor` pulls common factors out of sums (step 2), `shared_pairs` extracts shared
//! sub-sums and sub-products (step 3), `denominators` shares divisions, and `lower` emits
//! the binary instructions of the [`Program`] (step 4).

mod build;
mod denominators;
mod factor;
mod ir;
mod lower;
mod normalize;
mod shared_pairs;
mod value_numbering;

use crate::expr::{Arena, NodeId, SymId};
use crate::optimize::program::{OpCounts, Program, Reg};
use build::Builder;
use ir::IrId;
use lower::Lowerer;
use rustc_hash::FxHashSet;

/// Options for [`compile`].
#[derive(Clone, Debug)]
pub struct CseOptions {
    /// Factor sums and extract shared sub-sums and sub-products (off: plain hash-consing).
    pub enable_cse: bool,
    /// Newton steps appended to implicit definitions (the Kerr-Schild `r`) in the prelude.
    pub refine_implicit: usize,
}

impl Default for CseOptions {
    fn default() -> CseOptions {
        CseOptions {
            enable_cse: true,
            refine_implicit: 0,
        }
    }
}

/// Why expressions could not be compiled.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CompileError {
    /// A symbol that is neither an input nor a definition (an opaque function).
    NoValue(String),
}

impl std::fmt::Display for CompileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CompileError::NoValue(n) => write!(
                f,
                "`{n}` has no explicit form, so it cannot be computed numerically"
            ),
        }
    }
}

impl std::error::Error for CompileError {}

/// Compiles `roots` into a program whose inputs are `inputs` (in order).
pub fn compile(
    arena: &Arena,
    roots: &[NodeId],
    inputs: &[SymId],
    opts: &CseOptions,
) -> Result<Program, CompileError> {
    let mut b = Builder::new(arena, inputs, opts.refine_implicit);
    let mut outs: Vec<IrId> = roots
        .iter()
        .map(|&r| b.convert(r))
        .collect::<Result<_, _>>()?;
    let mut ir = b.into_graph();
    if opts.enable_cse {
        ir.normalize(&outs);
        ir.dedup(&mut outs);
        ir.normalize(&outs);
        ir.factor_sums(&outs);
        ir.normalize(&outs);
        ir.dedup(&mut outs);
        ir.normalize(&outs);
        ir.extract_pairs(&outs);
        ir.dedup(&mut outs);
        ir.divide_by_roots(&outs);
    }
    let lower = |recip: FxHashSet<IrId>| {
        let mut low = Lowerer::new(&ir);
        low.recip = recip;
        let outputs: Vec<Reg> = outs.iter().map(|&o| low.lower(o)).collect();
        let mut p = Program {
            insts: low.insts,
            outputs,
            prelude: low.prelude,
        };
        if opts.enable_cse {
            p.share_reciprocals();
        }
        p.dead_code_elimination();
        p
    };
    let plain = lower(FxHashSet::default());
    if !opts.enable_cse {
        return Ok(plain);
    }
    // Also lower with the reciprocal of every base that two or more products divide by, and
    // keep whichever program is cheaper, a division weighing as four operations (a division
    // takes several times the latency and throughput of a multiplication).
    let shared = lower(ir.shared_denominators(&outs));
    let cost = |p: &Program| {
        let (body, pre) = p.counts();
        (p.weighted_cost(), body.div + pre.div)
    };
    // Numeric factors are placed in the winner only (the placement is the slowest step).
    let mut best = if cost(&shared) < cost(&plain) {
        shared
    } else {
        plain
    };
    best.fold_scales();
    best.dead_code_elimination();
    Ok(best)
}

/// The operation count of the roots as plain expression trees: every use of a subexpression
/// counted again (definitions inlined), except implicit definitions, which are computed once
/// in the prelude. This is what code without any sharing would cost.
pub fn raw_counts(
    arena: &Arena,
    roots: &[NodeId],
    inputs: &[SymId],
) -> Result<OpCounts, CompileError> {
    let p = compile(
        arena,
        roots,
        inputs,
        &CseOptions {
            enable_cse: false,
            refine_implicit: 0,
        },
    )?;
    // Tree cost per register: own cost plus the tree cost of each operand use, except prelude
    // registers, which cost nothing to use.
    let mut cost: Vec<OpCounts> = Vec::with_capacity(p.insts.len());
    for (i, inst) in p.insts.iter().enumerate() {
        let mut c = OpCounts::of(inst);
        if p.prelude[i] {
            cost.push(OpCounts::default());
            continue;
        }
        for r in inst.operands() {
            c += cost[r.index()];
        }
        cost.push(c);
    }
    let mut total = OpCounts::default();
    for r in &p.outputs {
        total += cost[r.index()];
    }
    Ok(total)
}
