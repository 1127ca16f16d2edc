//! Any metric file as a [`kernels::Spacetime`] at run time, with no Rust toolchain.
//!
//! [`JitSpacetime::from_source`] (or [`JitSpacetime::from_file`]) does in-process what
//! `metricgen` and `cargo build` do for a shipped metric: it loads the file (`cas::load`),
//! derives every kernel (`cas::kernels`), compiles each function the renderer's trait needs
//! into the same optimised straight-line program that `metricgen` emits as Rust
//! (`cas::optimize::cse::compile` with the options of `cas::optimize::compile_kernels`), and
//! turns those programs into machine code with Cranelift ([`codegen`]). The machine code
//! performs the program's operations in the program's order, so its values are those of the
//! compiled kernel of the same file, bit for bit on the tested machines (`tests/agree.rs`
//! allows a few ulps).
//!
//! # Why Cranelift
//!
//! Cranelift is a code generator written in Rust, so this crate builds with `cargo` alone:
//! no LLVM, no C++ toolchain, nothing to install on the machine that renders. It is made for
//! just-in-time compilation (compile time in microseconds per function, so a metric's kernels
//! are machine code in milliseconds once the CAS has derived them), its code for straight-line
//! floating-point arithmetic is close to an optimising compiler's, and it is maintained by the
//! Bytecode Alliance as Wasmtime's compiler, with regular releases and fuzzing.
//!
//! # What is compiled
//!
//! `metric`, `inverse_metric`, `metric_derivatives`, `christoffel`, `geodesic_acceleration`,
//! `hamiltonian_rhs` (and a two-lane variant for [`kernels::Spacetime::hamiltonian_rhs_x4`]),
//! `geodesic_deviation`, and `is_captured` and `escaped` where the file has `capture` and
//! `escape` statements (otherwise `false` and `None`, as the generated kernels do). The
//! `riemann` and `kerr_schild_term` programs are not compiled: the trait does not call them.
//! Each compiled function is `extern "C" fn(inputs: *const f64, out: *mut f64)`
//! ([`codegen::RawFn`]) over the program's registers in order, and writes the function's
//! whole row-major output, filled by symmetry. The program's inputs are the coordinates, the
//! parameters and the extra vectors `k`, `j` or `p`; the parameters are fixed per spacetime, so
//! they are compiled in as constants and `inputs` holds the coordinates and the vectors (a
//! call copies no parameters, and a metric may have any number of them).
//!
//! The four-lane right-hand side runs the program twice over Cranelift's widest `f64` vector,
//! `F64X2` (SSE2 on x86_64; Cranelift has no 256-bit vectors), two rays per call, with
//! `powf` and the elementary functions called lane by lane. Each lane performs the scalar
//! operations, so `hamiltonian_rhs_x4` returns the scalar bits, as the trait requires. The
//! benchmark (`benches/jit.rs`) compares it with four scalar calls.
//!
//! # Example
//!
//! ```
//! use kernels::Spacetime;
//! let src = metric_jit::shipped("kerr").unwrap();
//! let st = metric_jit::JitSpacetime::from_source(
//!     "kerr.metric",
//!     src,
//!     &[("M".to_owned(), 1.0), ("a".to_owned(), 0.5)],
//! )
//! .unwrap();
//! let g = st.metric(&[0.0, 10.0, 2.0, 3.0]);
//! assert!(g[0][0] < 0.0);
//! ```

#![warn(missing_docs)]

pub mod codegen;

use cas::derive::kernels::{Fill, KernelFn, Kernels, Shape};
use cas::model::Cmp;
use cas::optimize::cse::{compile, CseOptions};
use cas::optimize::fma;
use cas::optimize::program::{Inst, Program};
use cas::{Arena, Lowered, Metric, SymKind};
use codegen::{Jit, RawFn, Slot};
use cranelift_jit::JITModule;
use kernels::{Chart, Spacetime};
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

/// The metric files shipped in `kernels/metrics/`, by name, their text embedded in the
/// binary: a scene can name them bare (`file = "kerr_newman"`) from any directory.
pub const SHIPPED: [(&str, &str); 14] = [
    ("kerr", include_str!("../../kernels/metrics/kerr.metric")),
    (
        "kerr_bl",
        include_str!("../../kernels/metrics/kerr_bl.metric"),
    ),
    (
        "kerr_moving",
        include_str!("../../kernels/metrics/kerr_moving.metric"),
    ),
    (
        "kerr_newman",
        include_str!("../../kernels/metrics/kerr_newman.metric"),
    ),
    (
        "kerr_orbit",
        include_str!("../../kernels/metrics/kerr_orbit.metric"),
    ),
    (
        "kerr_pair",
        include_str!("../../kernels/metrics/kerr_pair.metric"),
    ),
    (
        "kerr_tilted",
        include_str!("../../kernels/metrics/kerr_tilted.metric"),
    ),
    (
        "minkowski",
        include_str!("../../kernels/metrics/minkowski.metric"),
    ),
    (
        "reissner_nordstrom",
        include_str!("../../kernels/metrics/reissner_nordstrom.metric"),
    ),
    (
        "schwarzschild",
        include_str!("../../kernels/metrics/schwarzschild.metric"),
    ),
    (
        "schwarzschild_ks",
        include_str!("../../kernels/metrics/schwarzschild_ks.metric"),
    ),
    (
        "schwarzschild_moving",
        include_str!("../../kernels/metrics/schwarzschild_moving.metric"),
    ),
    (
        "schwarzschild_orbit",
        include_str!("../../kernels/metrics/schwarzschild_orbit.metric"),
    ),
    (
        "schwarzschild_pair",
        include_str!("../../kernels/metrics/schwarzschild_pair.metric"),
    ),
];

/// The text of the shipped metric `name` (`"kerr_newman"`), if there is one.
pub fn shipped(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The most values a compiled function reads from its `inputs`: four coordinates and two
/// extra vectors (the parameters are compiled in).
const MAX_INPUTS: usize = 12;

/// The most `escape` statements a metric may have here.
pub const MAX_ESCAPES: usize = 32;

/// Why a metric could not be compiled. Every message is complete as printed; those about the
/// metric file point into it as `file:line:col: error: message`, the line and a caret, as
/// `metricgen` prints them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum JitError {
    /// The metric file cannot be read.
    Read(String),
    /// The file does not parse or lower, or its kernels cannot be derived: the rendered,
    /// located errors.
    Metric(String),
    /// A parameter is missing, unknown or not a finite number.
    Parameter(String),
    /// The metric is valid but cannot be compiled here (not four coordinates, a function with
    /// no explicit form, too many inputs).
    Unsupported(String),
    /// Cranelift failed (a bug, or a host it does not support).
    Codegen(String),
}

impl fmt::Display for JitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JitError::Read(m)
            | JitError::Metric(m)
            | JitError::Parameter(m)
            | JitError::Unsupported(m)
            | JitError::Codegen(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for JitError {}

/// How long each stage of [`JitSpacetime::from_source`] took.
#[derive(Clone, Copy, Debug, Default)]
pub struct StartupTimes {
    /// Parsing and lowering the file.
    pub load: Duration,
    /// Deriving every kernel (`cas::kernels`).
    pub derive: Duration,
    /// Optimising the needed functions into programs and compiling those to machine code,
    /// a thread per function (wall time).
    pub compile: Duration,
    /// Of `compile`, the optimisation's time summed over the functions (CPU time).
    pub optimise: Duration,
    /// Of `compile`, Cranelift's time summed over the functions (CPU time).
    pub jit: Duration,
}

impl StartupTimes {
    /// All stages (wall time).
    pub fn total(&self) -> Duration {
        self.load + self.derive + self.compile
    }
}

/// The machine code (a module per function), freed with the spacetime.
struct Code(Vec<JITModule>);

impl Drop for Code {
    fn drop(&mut self) {
        for m in self.0.drain(..) {
            // SAFETY: the function pointers into these modules live in the same
            // `JitSpacetime` and are dropped with it; none is called after this.
            unsafe { m.free_memory() };
        }
    }
}

/// One compiled function and the size of its input buffer.
#[derive(Clone, Copy)]
struct Compiled {
    f: RawFn,
}

/// A comparison of two compiled values.
fn holds(op: Cmp, a: f64, b: f64) -> bool {
    match op {
        Cmp::Lt => a < b,
        Cmp::Le => a <= b,
        Cmp::Gt => a > b,
        Cmp::Ge => a >= b,
    }
}

/// A metric compiled to machine code at run time, with fixed parameters: a
/// [`kernels::Spacetime`] like the generated structs.
pub struct JitSpacetime {
    name: String,
    chart: Chart,
    /// The parameter values in the file's order.
    params: Vec<f64>,
    param_names: Vec<String>,
    metric: Compiled,
    inverse_metric: Compiled,
    metric_derivatives: Compiled,
    christoffel: Compiled,
    geodesic_acceleration: Compiled,
    hamiltonian_rhs: Compiled,
    hamiltonian_rhs_x2: Compiled,
    geodesic_deviation: Compiled,
    is_captured: Option<(Compiled, Cmp)>,
    escaped: Option<(Compiled, Vec<Cmp>)>,
    times: StartupTimes,
    _code: Code,
}

// SAFETY: after `finalize_definitions` the module's code and data are immutable; the compiled
// functions read only their arguments (and call the pure shims), so calling them from any
// number of threads at once is safe, and the module may be dropped on any thread.
unsafe impl Send for JitSpacetime {}
// SAFETY: as above: `&JitSpacetime` only calls pure, immutable machine code.
unsafe impl Sync for JitSpacetime {}

impl fmt::Debug for JitSpacetime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JitSpacetime")
            .field("name", &self.name)
            .field("chart", &self.chart)
            .field("parameters", &self.parameters())
            .finish()
    }
}

/// The functions of the trait, by kernel name, in the order they are compiled.
const NEEDED: [&str; 9] = [
    "metric",
    "inverse_metric",
    "metric_derivatives",
    "christoffel",
    "geodesic_acceleration",
    "hamiltonian_rhs",
    "geodesic_deviation",
    "is_captured",
    "escaped",
];

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

impl JitSpacetime {
    /// Reads the metric file at `path` and compiles it ([`JitSpacetime::from_source`], errors
    /// naming the file by its name as `metricgen` does).
    pub fn from_file(path: &Path, params: &[(String, f64)]) -> Result<JitSpacetime, JitError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| JitError::Read(format!("cannot read `{}`: {e}", path.display())))?;
        JitSpacetime::from_source(&file_name(path), &text, params)
    }

    /// Compiles the metric file text `text` (named `name` in error messages, e.g.
    /// `"wormhole.metric"`) with the parameter values `params`: each of the file's parameters
    /// exactly once, by name, and nothing else.
    pub fn from_source(
        name: &str,
        text: &str,
        params: &[(String, f64)],
    ) -> Result<JitSpacetime, JitError> {
        let mut times = StartupTimes::default();
        let t0 = Instant::now();
        let Lowered { mut arena, metric } = cas::load(text)
            .map_err(|errs| JitError::Metric(cas::lower::render_errors(&errs, name, text)))?;
        times.load = t0.elapsed();
        let param_names: Vec<String> = metric
            .params
            .iter()
            .map(|&p| arena.symbol(p).name.clone())
            .collect();
        let values = parameter_values(&metric.name, &param_names, params)?;
        if metric.coords.len() != 4 {
            return Err(JitError::Unsupported(format!(
                "metric `{}` has {} coordinates; the renderer traces four-dimensional \
                 spacetimes (four coordinates)",
                metric.name,
                metric.coords.len()
            )));
        }
        if metric.escape.len() > MAX_ESCAPES {
            return Err(JitError::Unsupported(format!(
                "metric `{}` has {} `escape` statements; at most {MAX_ESCAPES} can be \
                 compiled",
                metric.name,
                metric.escape.len()
            )));
        }
        let t1 = Instant::now();
        let ks = cas::kernels(&mut arena, &metric)
            .map_err(|e| JitError::Metric(e.render(name, text)))?;
        times.derive = t1.elapsed();

        // Each function is optimised and compiled to machine code on a thread of its own, into
        // a module of its own: the longest function (the geodesic deviation) sets the time.
        let t2 = Instant::now();
        let fns: Vec<&KernelFn> = NEEDED.iter().filter_map(|n| ks.get(n)).collect();
        let built = build_all(&arena, &metric, &ks, &fns, &values)?;
        if built.iter().any(|b| b.code.is_none()) {
            let programs: Vec<Program> = built.iter().map(|b| b.prog.clone()).collect();
            check_opaque(&arena, &metric, &ks, &fns, &programs, name, text)?;
        }
        times.compile = t2.elapsed();
        let mut modules = Vec::new();
        let mut kinds: Vec<(&'static str, bool, RawFn)> = Vec::new();
        for (f, b) in fns.iter().zip(built) {
            times.optimise += b.optimise;
            times.jit += b.jit;
            let Some((module, ptrs)) = b.code else {
                return Err(JitError::Codegen(format!("`{}` was not compiled", f.name)));
            };
            for (lanes, p) in [false, true].into_iter().zip(ptrs) {
                kinds.push((f.name, lanes, p));
            }
            modules.push(module);
        }

        let get = |n: &str, lanes: bool| -> Option<Compiled> {
            kinds
                .iter()
                .find(|&&(k, l, _)| k == n && l == lanes)
                .map(|&(_, _, f)| Compiled { f })
        };
        let need = |n: &str, lanes: bool| -> Result<Compiled, JitError> {
            get(n, lanes)
                .ok_or_else(|| JitError::Codegen(format!("the CAS derived no `{n}` kernel")))
        };
        let is_captured = match ks.get("is_captured").map(|f| &f.shape) {
            Some(Shape::Bool(op)) => Some((need("is_captured", false)?, *op)),
            _ => None,
        };
        let escaped = match ks.get("escaped").map(|f| &f.shape) {
            Some(Shape::FirstOf(ops)) => Some((need("escaped", false)?, ops.clone())),
            _ => None,
        };
        Ok(JitSpacetime {
            name: metric.name.clone(),
            chart: metric.chart,
            params: values,
            param_names,
            metric: need("metric", false)?,
            inverse_metric: need("inverse_metric", false)?,
            metric_derivatives: need("metric_derivatives", false)?,
            christoffel: need("christoffel", false)?,
            geodesic_acceleration: need("geodesic_acceleration", false)?,
            hamiltonian_rhs: need("hamiltonian_rhs", false)?,
            hamiltonian_rhs_x2: need("hamiltonian_rhs", true)?,
            geodesic_deviation: need("geodesic_deviation", false)?,
            is_captured,
            escaped,
            times,
            _code: Code(modules),
        })
    }

    /// The metric's name (its `metric` statement).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The parameters by name, in the file's order, with their values.
    pub fn parameters(&self) -> Vec<(&str, f64)> {
        self.param_names
            .iter()
            .map(|s| s.as_str())
            .zip(self.params.iter().copied())
            .collect()
    }

    /// How long loading, deriving, optimising and compiling took.
    pub fn startup_times(&self) -> StartupTimes {
        self.times
    }

    /// Runs `f` on the inputs `x`, the parameters and `extra` (concatenated vectors), writing
    /// `out`.
    #[inline(always)]
    fn call(&self, f: Compiled, x: &[f64; 4], extra: &[&[f64; 4]], out: &mut [f64]) {
        let mut inp = [0.0f64; MAX_INPUTS];
        inp[..4].copy_from_slice(x);
        for (i, v) in extra.iter().enumerate() {
            inp[4 + 4 * i..8 + 4 * i].copy_from_slice(*v);
        }
        // SAFETY: `f` reads its program's inputs but the parameters (4 coordinates and 4 per
        // extra vector, at most two: within `inp`) and writes exactly its
        // output's length, which every caller's `out` has.
        unsafe { (f.f)(inp.as_ptr(), out.as_mut_ptr()) }
    }
}

/// The lane-interleaved input buffer of the two-lane right-hand side.
#[repr(C, align(16))]
struct Lanes<const N: usize>([f64; N]);

/// The parameter values in the file's order: every parameter exactly once, nothing else,
/// each finite.
fn parameter_values(
    metric: &str,
    names: &[String],
    given: &[(String, f64)],
) -> Result<Vec<f64>, JitError> {
    let list = if names.is_empty() {
        "it has none".to_owned()
    } else {
        format!(
            "its parameters are {}",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    for (i, (n, v)) in given.iter().enumerate() {
        if !names.contains(n) {
            return Err(JitError::Parameter(format!(
                "unknown parameter `{n}` for metric `{metric}`: {list}"
            )));
        }
        if given[..i].iter().any(|(m, _)| m == n) {
            return Err(JitError::Parameter(format!(
                "parameter `{n}` of metric `{metric}` is given twice"
            )));
        }
        if !v.is_finite() {
            return Err(JitError::Parameter(format!(
                "parameter `{n}` of metric `{metric}` is {v}: expected a finite number"
            )));
        }
    }
    names
        .iter()
        .map(|n| {
            given
                .iter()
                .find(|(m, _)| m == n)
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    JitError::Parameter(format!(
                        "missing parameter `{n}` for metric `{metric}`: {list}; give \
                         each a value"
                    ))
                })
        })
        .collect()
}

/// One function's program and, unless it reads a function with no explicit form, its machine
/// code (the scalar function, and for `hamiltonian_rhs` the two-lane one after it).
struct Built {
    prog: Program,
    code: Option<(JITModule, Vec<RawFn>)>,
    optimise: Duration,
    jit: Duration,
}

/// Every function of `fns` optimised (`cas::optimize::cse::compile` with the options of
/// `cas::optimize::compile_kernels`, so the program `metricgen` emits) and compiled, a thread
/// per function.
fn build_all(
    arena: &Arena,
    metric: &Metric,
    ks: &Kernels,
    fns: &[&KernelFn],
    values: &[f64],
) -> Result<Vec<Built>, JitError> {
    let results: Vec<Result<Built, JitError>> = std::thread::scope(|scope| {
        let jobs: Vec<_> = fns
            .iter()
            .map(|f| scope.spawn(move || build(arena, metric, ks, f, values)))
            .collect();
        jobs.into_iter()
            .zip(fns)
            .map(|(j, f)| match j.join() {
                Ok(r) => r,
                Err(_) => Err(JitError::Codegen(format!(
                    "compiling `{}` panicked",
                    f.name
                ))),
            })
            .collect()
    });
    results.into_iter().collect()
}

fn build(
    arena: &Arena,
    metric: &Metric,
    ks: &Kernels,
    f: &KernelFn,
    values: &[f64],
) -> Result<Built, JitError> {
    let t0 = Instant::now();
    let opts = CseOptions {
        enable_cse: true,
        refine_implicit: 0,
    };
    let inputs = ks.inputs_with_opaque(arena, metric, f);
    let prog = compile(arena, &f.roots, &inputs, &opts)
        .map_err(|e| JitError::Unsupported(format!("cannot compile `{}`: {e}", f.name)))?;
    let optimise = t0.elapsed();
    let regular = 4 + metric.params.len() + 4 * f.extra.len();
    if prog
        .insts
        .iter()
        .any(|i| matches!(i, Inst::Input(k) if *k >= regular))
    {
        return Ok(Built {
            prog,
            code: None,
            optimise,
            jit: Duration::ZERO,
        });
    }
    let t1 = Instant::now();
    let varying: Vec<bool> = inputs
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            if k < 4 {
                true
            } else if k < 4 + metric.params.len() {
                false
            } else {
                match &arena.symbol(s).kind {
                    SymKind::Opaque { deps, .. } => !deps.is_empty(),
                    _ => true,
                }
            }
        })
        .collect();
    let dep = prog.depends_on(&varying);
    let fuse = if cfg!(target_feature = "fma") {
        fma::select(
            &prog,
            &uses_with_fill(&prog, f),
            f.lanes.then_some(&dep[..]),
        )
    } else {
        vec![None; prog.insts.len()]
    };
    let slots = slots(&prog, f);
    let variants: &[bool] = if f.name == "hamiltonian_rhs" {
        &[false, true]
    } else {
        &[false]
    };
    let mut jit = Jit::new().map_err(JitError::Codegen)?;
    let mut ids = Vec::new();
    for &lanes in variants {
        let id = jit
            .define(f.name, &prog, &slots, &fuse, lanes, values)
            .map_err(JitError::Codegen)?;
        ids.push(id);
    }
    let code = jit.finish(&ids).map_err(JitError::Codegen)?;
    Ok(Built {
        prog,
        code: Some(code),
        optimise,
        jit: t1.elapsed(),
    })
}

/// Refuses programs that read a function with no explicit form: the generated kernels take
/// its numeric form from Rust (`#[metric(numeric = ...)]`), which a file read at run time
/// cannot give.
fn check_opaque(
    arena: &Arena,
    metric: &Metric,
    ks: &Kernels,
    fns: &[&KernelFn],
    programs: &[Program],
    name: &str,
    text: &str,
) -> Result<(), JitError> {
    let mut errors: Vec<String> = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    for (f, prog) in fns.iter().zip(programs) {
        let inputs = ks.inputs_with_opaque(arena, metric, f);
        for inst in &prog.insts {
            let Inst::Input(k) = inst else { continue };
            let s = inputs[*k];
            let SymKind::Opaque { base, .. } = arena.symbol(s).kind else {
                continue;
            };
            let function = arena.symbol(base).name.clone();
            if seen.contains(&function) {
                continue;
            }
            let span = metric.declared.get(&function).copied().unwrap_or_default();
            let message = format!(
                "`{function}` is a function with no explicit form, so `{}` (needed by `{}`) \
                 cannot be computed from the metric file alone; give `{function}` a formula \
                 (`let {function} = ...`) to render it at run time",
                arena.symbol(s).name,
                f.name
            );
            errors.push(cas::source::render(span, &message, name, text));
            seen.push(function);
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(JitError::Unsupported(errors.join("\n")))
    }
}

/// How many times each register is used, an output once per position of the result it fills
/// (as the emitter counts them to decide which products to fuse).
fn uses_with_fill(prog: &Program, f: &KernelFn) -> Vec<u32> {
    let mut uses = prog.use_counts();
    let mut fill_uses = vec![0u32; prog.outputs.len()];
    for fl in &f.fill {
        if let Fill::Value(i) | Fill::Neg(i) = fl {
            fill_uses[*i] += 1;
        }
    }
    for (i, r) in prog.outputs.iter().enumerate() {
        uses[r.index()] += fill_uses[i].saturating_sub(1);
    }
    uses
}

/// The output slots of a function: its full row-major output through its fill; for the
/// predicates, the compared values in order.
fn slots(prog: &Program, f: &KernelFn) -> Vec<Slot> {
    match f.shape {
        Shape::Bool(_) | Shape::FirstOf(_) => {
            prog.outputs.iter().map(|&r| Slot::Value(r)).collect()
        }
        Shape::Array(_) | Shape::Pair(_) => f
            .fill
            .iter()
            .map(|fl| match *fl {
                Fill::Zero => Slot::Zero,
                Fill::Value(i) => Slot::Value(prog.outputs[i]),
                Fill::Neg(i) => Slot::Neg(prog.outputs[i]),
            })
            .collect(),
    }
}

/// Reinterprets 16 values as a 4 x 4 array.
fn m4(v: [f64; 16]) -> [[f64; 4]; 4] {
    std::array::from_fn(|a| std::array::from_fn(|b| v[4 * a + b]))
}

/// Reinterprets 64 values as a 4 x 4 x 4 array.
fn t4(v: [f64; 64]) -> [[[f64; 4]; 4]; 4] {
    std::array::from_fn(|a| std::array::from_fn(|b| std::array::from_fn(|c| v[16 * a + 4 * b + c])))
}

impl Spacetime for JitSpacetime {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let mut out = [0.0; 16];
        self.call(self.metric, x, &[], &mut out);
        m4(out)
    }

    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let mut out = [0.0; 16];
        self.call(self.inverse_metric, x, &[], &mut out);
        m4(out)
    }

    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let mut out = [0.0; 64];
        self.call(self.metric_derivatives, x, &[], &mut out);
        t4(out)
    }

    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        let mut out = [0.0; 64];
        self.call(self.christoffel, x, &[], &mut out);
        t4(out)
    }

    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        self.call(self.geodesic_acceleration, x, &[k], &mut out);
        out
    }

    #[inline]
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let mut out = [0.0; 8];
        self.call(self.hamiltonian_rhs, x, &[p], &mut out);
        (
            [out[0], out[1], out[2], out[3]],
            [out[4], out[5], out[6], out[7]],
        )
    }

    /// Two calls of the two-lane (`F64X2`) program: rays 0 and 1, then 2 and 3.
    #[inline]
    fn hamiltonian_rhs_x4(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        let mut inp = Lanes([0.0f64; 16]);
        let mut res = [([0.0; 4], [0.0; 4]); 4];
        for half in 0..2 {
            for l in 0..2 {
                let ray = 2 * half + l;
                for a in 0..4 {
                    inp.0[2 * a + l] = x[ray][a];
                    inp.0[2 * (4 + a) + l] = p[ray][a];
                }
            }
            let mut out = Lanes([0.0f64; 16]);
            // SAFETY: the two-lane program reads 2 values per input but the parameters (4
            // coordinates and 4 momenta: the buffer), 16-byte aligned, and writes 2 per output (8), which `out` holds.
            unsafe { (self.hamiltonian_rhs_x2.f)(inp.0.as_ptr(), out.0.as_mut_ptr()) };
            for l in 0..2 {
                let ray = 2 * half + l;
                for a in 0..4 {
                    res[ray].0[a] = out.0[2 * a + l];
                    res[ray].1[a] = out.0[2 * (4 + a) + l];
                }
            }
        }
        res
    }

    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        self.call(self.geodesic_deviation, x, &[k, j], &mut out);
        out
    }

    fn is_captured(&self, x: &[f64; 4]) -> bool {
        match &self.is_captured {
            Some((f, op)) => {
                let mut out = [0.0; 2];
                self.call(*f, x, &[], &mut out);
                holds(*op, out[0], out[1])
            }
            None => false,
        }
    }

    fn escaped(&self, x: &[f64; 4]) -> Option<usize> {
        let (f, ops) = self.escaped.as_ref()?;
        let mut out = [0.0; 2 * MAX_ESCAPES];
        self.call(*f, x, &[], &mut out);
        ops.iter()
            .enumerate()
            .find(|(i, op)| holds(**op, out[2 * i], out[2 * i + 1]))
            .map(|(i, _)| i)
    }

    fn chart(&self) -> Chart {
        self.chart
    }
}
