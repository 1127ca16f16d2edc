//! `metricgen`: metric files in; Rust kernels, operation counts and curvature values out.
//!
//! - `metricgen kerr.metric > kernels/src/kerr.rs` prints the generated kernel module
//!   (`--no-cse` for the raw expression trees, `-o FILE` to write a file atomically);
//! - `metricgen stats kerr.metric [--json]` prints operation counts per function;
//! - `metricgen eval kerr.metric --at 0,3,4,5 --set M=1 --set a=0.9 --quantity riemann --json`
//!   evaluates a quantity by running the same optimised programs that are emitted;
//! - `metricgen show kerr.metric --quantity christoffel [--latex] [--expand]` prints a
//!   quantity's independent components as formulas.

use cas::derive::kernels::Kernels;
use cas::emit::{emit_file, EmitOptions};
use cas::kernels;
use cas::optimize::cse::{compile, raw_counts, CompileError, CseOptions};
use cas::optimize::show::{show, ShowOptions, ShowQuantity};
use cas::{load_file, Lowered, SymKind};
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "metricgen",
    version,
    about = "Exact curvature and optimised Rust kernels from a metric file",
    args_conflicts_with_subcommands = true,
    after_help = "With a FILE and no subcommand, prints the generated Rust kernel module."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// The metric file to generate kernels for.
    file: Option<PathBuf>,
    /// Emit the raw expression trees (no common-subexpression elimination).
    #[arg(long)]
    no_cse: bool,
    /// Write to this file (a temporary file renamed into place) instead of stdout.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a derived quantity at a point, running the optimised programs.
    Eval(EvalArgs),
    /// Operation counts per generated function, raw and CSE'd.
    Stats(StatsArgs),
    /// Print a quantity's nonzero independent components as formulas.
    Show(ShowArgs),
}

#[derive(clap::Args)]
struct ShowArgs {
    /// The metric file.
    file: PathBuf,
    /// What to print (index positions as in `eval`).
    #[arg(long, value_enum)]
    quantity: ShowQuantity,
    /// LaTeX instead of the metric-file language.
    #[arg(long)]
    latex: bool,
    /// Substitute the file's named definitions (`let`), leaving coordinates and parameters.
    #[arg(long)]
    expand: bool,
}

#[derive(clap::Args)]
struct StatsArgs {
    /// The metric file.
    file: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct EvalArgs {
    /// The metric file.
    file: PathBuf,
    /// The point: one comma-separated value per coordinate, in the file's order.
    #[arg(long, allow_hyphen_values = true)]
    at: String,
    /// A parameter value, `NAME=VALUE` (repeat for each parameter).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// What to evaluate.
    #[arg(long, value_enum)]
    quantity: ShowQuantity,
    /// Print JSON `{"quantity": Q, "value": V}` (the only format).
    #[arg(long)]
    json: bool,
    /// Print components that are not finite at the point as the strings "NaN", "inf" and
    /// "-inf" instead of failing.
    #[arg(long)]
    allow_nonfinite: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Eval(args)) => eval(args),
        Some(Command::Stats(args)) => stats(args),
        Some(Command::Show(args)) => show_formulas(args),
        None => match cli.file {
            Some(file) => generate(&file, cli.no_cse, cli.output.as_deref()),
            None => Err("error: no metric file given; try `metricgen --help`".into()),
        },
    };
    match result {
        Ok(out) => {
            if !out.is_empty() {
                let mut stdout = std::io::stdout().lock();
                if let Err(e) = stdout
                    .write_all(out.as_bytes())
                    .and_then(|_| stdout.flush())
                {
                    if e.kind() != std::io::ErrorKind::BrokenPipe {
                        eprintln!("error: cannot write the output: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            }
            ExitCode::SUCCESS
        }
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}

/// Derives every kernel of a loaded metric.
fn derive_kernels(
    arena: &mut cas::Arena,
    metric: &cas::Metric,
    file: &Path,
) -> Result<Kernels, String> {
    kernels(arena, metric).map_err(|e| located(&e, file))
}

/// A located error, rendered against the file it points into.
fn located(e: &impl cas::source::Located, file: &Path) -> String {
    let src = std::fs::read_to_string(file).unwrap_or_default();
    e.render(&file_name(file), &src)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Generates the kernel module; returns it for stdout, or writes it atomically to `output`.
fn generate(file: &Path, no_cse: bool, output: Option<&Path>) -> Result<String, String> {
    let Lowered { mut arena, metric } = load_file(file).map_err(|e| e.to_string())?;
    let ks = derive_kernels(&mut arena, &metric, file)?;
    let opts = EmitOptions {
        raw: no_cse,
        raw_limit: 0,
        source_name: file_name(file),
        ..EmitOptions::default()
    };
    let (text, report) = emit_file(&arena, &metric, &ks, &opts).map_err(|e| located(&e, file))?;
    for (name, ops) in &report.skipped {
        eprintln!("note: raw `{name}` not emitted: {ops} operations, over the 50,000 limit");
    }
    match output {
        None => Ok(text),
        Some(path) => {
            write_atomically(path, text.as_bytes())
                .map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))?;
            Ok(String::new())
        }
    }
}

/// Writes to a temporary file beside `path`, then renames it into place.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let tmp = dir.join(format!(".{}.{}.tmp", file_name(path), std::process::id()));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn stats(args: StatsArgs) -> Result<String, String> {
    let Lowered { mut arena, metric } = load_file(&args.file).map_err(|e| e.to_string())?;
    let ks = derive_kernels(&mut arena, &metric, &args.file)?;
    let mut rows = Vec::new();
    let mut prelude_total = 0;
    for f in &ks.functions {
        // Opaque functions' values count as inputs, as in the emitted code.
        let inputs = ks.inputs_with_opaque(&arena, &metric, f);
        let prog = compile(&arena, &f.roots, &inputs, &CseOptions::default())
            .map_err(|e| format!("error: {e}"))?;
        let (cse, prelude) = prog.counts();
        prelude_total = prelude_total.max(prelude.total());
        let raw =
            raw_counts(&arena, f.derived_roots(), &inputs).map_err(|e| format!("error: {e}"))?;
        rows.push((f.name, f.components(&arena), raw, cse));
    }
    if args.json {
        let counts = |c: &cas::optimize::program::OpCounts| serde_json::json!({"add": c.add, "mul": c.mul, "div": c.div, "call": c.call, "total": c.total()});
        let functions: Vec<serde_json::Value> = rows
            .iter()
            .map(|(name, n, raw, cse)| {
                serde_json::json!({"name": name, "components": n, "raw": counts(raw), "cse": counts(cse)})
            })
            .collect();
        let v = serde_json::json!({"metric": metric.name, "functions": functions, "prelude": prelude_total});
        return Ok(format!("{v}\n"));
    }
    let mut out = format!(
        "metric {} (counts exclude the {prelude_total}-operation prelude)\n",
        metric.name
    );
    out.push_str(&format!(
        "{:<24} {:>10} {:>12} {:>8} {:>22} {:>8}\n",
        "function", "components", "raw", "cse", "cse add/mul/div/call", "ratio"
    ));
    for (name, n, raw, cse) in &rows {
        out.push_str(&format!(
            "{:<24} {:>10} {:>12} {:>8} {:>22} {:>7.1}x\n",
            name,
            n,
            raw.total(),
            cse.total(),
            format!("{}/{}/{}/{}", cse.add, cse.mul, cse.div, cse.call),
            raw.total() as f64 / cse.total().max(1) as f64
        ));
    }
    Ok(out)
}

/// Runs a kernel's optimised program and returns its full (filled) output.
fn run(
    arena: &cas::Arena,
    metric: &cas::Metric,
    ks: &Kernels,
    name: &str,
    inputs: &[f64],
    file: &Path,
) -> Result<Vec<f64>, String> {
    cas::optimize::evaluate(arena, metric, ks, name, inputs)
        .ok_or_else(|| format!("error: no `{name}` kernel"))?
        .map_err(|e| match e {
            CompileError::NoValue(symbol) => no_value(arena, metric, &symbol, file),
        })
}

/// A symbol with no value (an opaque function or one of its derivatives), located at the
/// function's declaration.
fn no_value(arena: &cas::Arena, metric: &cas::Metric, symbol: &str, file: &Path) -> String {
    // The function the symbol belongs to (itself, or the function it is a derivative of).
    let function = arena
        .symbol_by_name(symbol)
        .and_then(|s| match arena.symbol(s).kind {
            SymKind::Opaque { base, .. } => Some(arena.symbol(base).name.as_str()),
            _ => None,
        });
    let declared = function.and_then(|f| metric.declared.get(f));
    let message = format!(
        "`{symbol}` belongs to a function with no explicit form, which `metricgen eval` cannot \
         compute; write the function out in the file, or use the kernels from `#[metric(..., \
         numeric = \"...\")]` with a Rust function for it"
    );
    match declared {
        Some(span) => {
            let src = std::fs::read_to_string(file).unwrap_or_default();
            cas::source::render(*span, &message, &file_name(file), &src)
        }
        None => format!("error: {}: {message}", file.display()),
    }
}

/// The `--at` point: one finite number per coordinate.
fn parse_point(at: &str, arena: &cas::Arena, metric: &cas::Metric) -> Result<Vec<f64>, String> {
    let n = metric.coords.len();
    let point: Vec<f64> = at
        .split(',')
        .map(|s| match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("error: `--at`: `{s}` is not a finite number")),
            Err(_) => Err(format!("error: `--at`: `{s}` is not a number")),
        })
        .collect::<Result<_, _>>()?;
    if point.len() != n {
        return Err(format!(
            "error: `--at` has {} values; the metric has {n} coordinates ({})",
            point.len(),
            metric
                .coords
                .iter()
                .map(|&c| arena.symbol(c).name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(point)
}

/// The `--set NAME=VALUE` parameters, in the metric's order: each parameter exactly once,
/// finite.
fn parse_params(
    set: &[String],
    arena: &cas::Arena,
    metric: &cas::Metric,
) -> Result<Vec<f64>, String> {
    let mut params = vec![None; metric.params.len()];
    for s in set {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("error: `--set {s}`: expected NAME=VALUE"))?;
        let value: f64 = match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            Ok(_) => {
                return Err(format!(
                    "error: `--set {s}`: `{value}` is not a finite number"
                ))
            }
            Err(_) => return Err(format!("error: `--set {s}`: `{value}` is not a number")),
        };
        let k = metric
            .params
            .iter()
            .position(|&p| arena.symbol(p).name == name.trim())
            .ok_or_else(|| {
                let names: Vec<&str> = metric
                    .params
                    .iter()
                    .map(|&p| arena.symbol(p).name.as_str())
                    .collect();
                format!(
                    "error: `--set {s}`: the metric has no parameter `{name}`; its parameters are {}",
                    if names.is_empty() { "none".to_string() } else { names.join(", ") }
                )
            })?;
        if let Some(earlier) = params[k] {
            return Err(format!(
                "error: `--set {s}`: `{}` is already set to {earlier} by an earlier `--set`",
                name.trim()
            ));
        }
        params[k] = Some(value);
    }
    let missing: Vec<String> = metric
        .params
        .iter()
        .zip(&params)
        .filter(|(_, g)| g.is_none())
        .map(|(&p, _)| arena.symbol(p).name.clone())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "error: no value for parameter(s) {}; pass `--set NAME=VALUE`",
            missing.join(", ")
        ));
    }
    Ok(params.into_iter().flatten().collect())
}

fn show_formulas(args: ShowArgs) -> Result<String, String> {
    let Lowered { mut arena, metric } = load_file(&args.file).map_err(|e| e.to_string())?;
    let opts = ShowOptions {
        latex: args.latex,
        expand: args.expand,
    };
    show(&mut arena, &metric, args.quantity, opts)
        .map(|s| s.text)
        .map_err(|e| located(&e.at(metric.g_span), &args.file))
}

fn eval(args: EvalArgs) -> Result<String, String> {
    let Lowered { mut arena, metric } = load_file(&args.file).map_err(|e| e.to_string())?;
    let n = metric.coords.len();
    let point = parse_point(&args.at, &arena, &metric)?;
    let params = parse_params(&args.set, &arena, &metric)?;
    let mut inputs = point.clone();
    inputs.extend(params);
    let ks = derive_kernels(&mut arena, &metric, &args.file)?;
    let nested = |flat: &[f64], dims: &[usize]| -> serde_json::Value { nest(flat, dims) };
    let value = match args.quantity {
        ShowQuantity::Metric => nested(
            &run(&arena, &metric, &ks, "metric", &inputs, &args.file)?,
            &[n, n],
        ),
        ShowQuantity::InverseMetric => nested(
            &run(&arena, &metric, &ks, "inverse_metric", &inputs, &args.file)?,
            &[n, n],
        ),
        ShowQuantity::Christoffel => nested(
            &run(&arena, &metric, &ks, "christoffel", &inputs, &args.file)?,
            &[n, n, n],
        ),
        q => {
            let g_inv = run(&arena, &metric, &ks, "inverse_metric", &inputs, &args.file)?;
            let stored = run(&arena, &metric, &ks, "riemann", &inputs, &args.file)?;
            // The generated `riemann` returns the independent components of the detected
            // basis; every other component is rebuilt from it with its sign.
            let basis = &ks.riemann_basis;
            let mut r_low = vec![0.0; n * n * n * n];
            for (flat, v) in r_low.iter_mut().enumerate() {
                *v = basis.rebuild[flat]
                    .iter()
                    .map(|&(s, i)| s as f64 * stored[i])
                    .sum();
            }
            let at = |a: usize, b: usize, c: usize, d: usize| r_low[((a * n + b) * n + c) * n + d];
            let gi = |a: usize, b: usize| g_inv[a * n + b];
            let mut ric = vec![0.0; n * n];
            for b in 0..n {
                for d in 0..n {
                    let mut s = 0.0;
                    for a in 0..n {
                        for c in 0..n {
                            s += gi(a, c) * at(a, b, c, d);
                        }
                    }
                    ric[b * n + d] = s;
                }
            }
            let scalar: f64 = (0..n * n).map(|i| g_inv[i] * ric[i]).sum();
            match q {
                ShowQuantity::Riemann => nested(&raise_index(&r_low, &g_inv, n, 0), &[n, n, n, n]),
                ShowQuantity::RiemannDown => nested(&r_low, &[n, n, n, n]),
                ShowQuantity::Ricci => nested(&ric, &[n, n]),
                ShowQuantity::RicciScalar => json_number(scalar),
                ShowQuantity::Einstein => {
                    let g = run(&arena, &metric, &ks, "metric", &inputs, &args.file)?;
                    let ein: Vec<f64> = (0..n * n).map(|i| ric[i] - 0.5 * scalar * g[i]).collect();
                    nested(&ein, &[n, n])
                }
                ShowQuantity::Weyl => {
                    let g = run(&arena, &metric, &ks, "metric", &inputs, &args.file)?;
                    let (p, q) = (
                        (n as f64 - 2.0).max(1.0),
                        ((n as f64 - 1.0) * (n as f64 - 2.0)).max(1.0),
                    );
                    let gg = |a: usize, b: usize| g[a * n + b];
                    let rc = |a: usize, b: usize| ric[a * n + b];
                    let mut w = vec![0.0; n * n * n * n];
                    for a in 0..n {
                        for b in 0..n {
                            for c in 0..n {
                                for d in 0..n {
                                    w[((a * n + b) * n + c) * n + d] = at(a, b, c, d)
                                        - (gg(a, c) * rc(b, d) - gg(a, d) * rc(b, c)
                                            + gg(b, d) * rc(a, c)
                                            - gg(b, c) * rc(a, d))
                                            / p
                                        + scalar * (gg(a, c) * gg(b, d) - gg(a, d) * gg(b, c)) / q;
                                }
                            }
                        }
                    }
                    nested(&w, &[n, n, n, n])
                }
                _ => {
                    // K = R_abcd R^abcd with all indices raised numerically.
                    let mut up = r_low.clone();
                    for slot in 0..4 {
                        up = raise_index(&up, &g_inv, n, slot);
                    }
                    let k: f64 = r_low.iter().zip(&up).map(|(a, b)| a * b).sum();
                    json_number(k)
                }
            }
        }
    };
    let _ = args.json;
    let bad = nonfinite(&value, args.quantity.name());
    if !bad.is_empty() && !args.allow_nonfinite {
        const SHOWN: usize = 8;
        let more = if bad.len() > SHOWN {
            format!(" and {} more", bad.len() - SHOWN)
        } else {
            String::new()
        };
        return Err(format!(
            "error: {} component(s) are not finite at --at {}: {}{more}; \
             pass --allow-nonfinite to print them as \"NaN\", \"inf\" or \"-inf\"",
            bad.len(),
            args.at,
            bad[..bad.len().min(SHOWN)].join(", ")
        ));
    }
    let out = serde_json::json!({ "quantity": args.quantity.name(), "value": value });
    Ok(format!("{out}\n"))
}

/// The components of an evaluated quantity that are not finite, as `name[i][j]...` with
/// their value (`NaN`, `inf`, `-inf`).
fn nonfinite(value: &serde_json::Value, name: &str) -> Vec<String> {
    match value {
        serde_json::Value::Array(items) => items
            .iter()
            .enumerate()
            .flat_map(|(i, v)| nonfinite(v, &format!("{name}[{i}]")))
            .collect(),
        serde_json::Value::String(s) => vec![format!("{name} = {s}")],
        _ => vec![],
    }
}

/// A number as JSON: finite values as numbers, the others as the strings `"NaN"`, `"inf"`
/// and `"-inf"` (JSON has no such numbers).
fn json_number(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else if x.is_nan() {
        serde_json::json!("NaN")
    } else if x > 0.0 {
        serde_json::json!("inf")
    } else {
        serde_json::json!("-inf")
    }
}

/// Raises index `slot` of a rank-4 array `t` (row-major, dimension `n`) with `g_inv`.
fn raise_index(t: &[f64], g_inv: &[f64], n: usize, slot: usize) -> Vec<f64> {
    let stride = n.pow(3 - slot as u32);
    (0..t.len())
        .map(|flat| {
            let i = (flat / stride) % n;
            let base = flat - i * stride;
            (0..n)
                .map(|e| g_inv[i * n + e] * t[base + e * stride])
                .sum()
        })
        .collect()
}

fn nest(flat: &[f64], dims: &[usize]) -> serde_json::Value {
    if dims.len() == 1 {
        return serde_json::Value::Array(flat.iter().map(|&x| json_number(x)).collect());
    }
    let stride: usize = dims[1..].iter().product();
    serde_json::Value::Array(flat.chunks(stride).map(|c| nest(c, &dims[1..])).collect())
}
