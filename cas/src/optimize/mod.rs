//! The optimiser: from a kernel's expressions to a short straight-line program.
//!
//! [`cse`] numbers values and extracts a program with shared subexpressions (sums and
//! products shared under associativity and commutativity, not only exact repeats);
//! [`scales`] moves numeric factors to where they cost nothing; [`program`] is the program
//! itself, which `metricgen eval` runs and the emitter prints.

pub mod cse;
pub mod fma;
pub mod program;
pub mod roots;
pub mod scales;
pub mod show;
pub mod simplify;

use crate::derive::kernels::{assemble, Fill, Kernels};
use crate::derive::DeriveError;
use crate::expr::Arena;
use crate::model::Metric;
use cse::{compile, CompileError, CseOptions};
use program::Program;

/// Every kernel function of `metric`: derived ([`assemble`]), then with the roots that
/// compile shortest ([`roots::choose_roots`]). This is what the emitter, `metricgen` and the
/// macro compile.
pub fn kernels(arena: &mut Arena, metric: &Metric) -> Result<Kernels, DeriveError> {
    let derived = assemble(arena, metric)?;
    Ok(roots::choose_roots(arena, metric, derived))
}

/// Runs the optimised program of the kernel function `name` at `inputs` (coordinates, then
/// parameters, then the function's extra vectors) and returns its full output, row-major,
/// filled by symmetry: what `metricgen eval` prints and what the emitted function returns.
/// `None` if `metric` has no such function.
pub fn evaluate(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    name: &str,
    inputs: &[f64],
) -> Option<Result<Vec<f64>, CompileError>> {
    let f = kernels.get(name)?;
    let symbols = kernels.inputs(metric, f);
    let program = match compile(arena, &f.roots, &symbols, &CseOptions::default()) {
        Ok(p) => p,
        Err(e) => return Some(Err(e)),
    };
    let v = program.eval(inputs);
    Some(Ok(f
        .fill
        .iter()
        .map(|fill| match fill {
            Fill::Zero => 0.0,
            Fill::Value(i) => v[*i],
            Fill::Neg(i) => -v[*i],
        })
        .collect()))
}

/// Every kernel function's program, compiled side by side (compilation only reads the arena):
/// with `cse` the optimised program of its roots, otherwise the plain program of its roots as
/// derived (the raw variant). The inputs are [`Kernels::inputs_with_opaque`].
pub fn compile_kernels(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    cse: bool,
) -> Vec<Result<Program, CompileError>> {
    let opts = CseOptions {
        enable_cse: cse,
        refine_implicit: 0,
    };
    std::thread::scope(|scope| {
        let jobs: Vec<_> = kernels
            .functions
            .iter()
            .map(|f| {
                let inputs = kernels.inputs_with_opaque(arena, metric, f);
                let opts = opts.clone();
                let roots = if cse { &f.roots } else { f.derived_roots() };
                scope.spawn(move || compile(arena, roots, &inputs, &opts))
            })
            .collect();
        jobs.into_iter()
            .map(|j| j.join().expect("a compile thread panicked"))
            .collect()
    })
}
