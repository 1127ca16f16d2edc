//! `metricgen`: metric files in; curvature values, operation counts and kernels out.
//!
//! `metricgen eval FILE.metric --at t,x,y,z --set M=1 --quantity riemann --json` evaluates a
//! derived quantity at a point (every component, including those rebuilt from symmetries).

use cas::curvature::Curvature;
use cas::eval::{Env, Evaluator};
use cas::metric::{load_file, Lowered};
use cas::NodeId;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "metricgen",
    version,
    about = "Exact curvature and numeric kernels from a metric file"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a derived quantity at a point.
    Eval(EvalArgs),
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
    quantity: Quantity,
    /// Print JSON `{"quantity": Q, "value": V}` (the default and only format for now).
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum Quantity {
    Metric,
    InverseMetric,
    Christoffel,
    Riemann,
    Ricci,
    Kretschmann,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Metric => "metric",
            Quantity::InverseMetric => "inverse-metric",
            Quantity::Christoffel => "christoffel",
            Quantity::Riemann => "riemann",
            Quantity::Ricci => "ricci",
            Quantity::Kretschmann => "kretschmann",
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval(args),
    };
    match result {
        Ok(out) => {
            println!("{out}");
            ExitCode::SUCCESS
        }
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}

/// A nested array of nodes of any rank.
enum Tree {
    Leaf(NodeId),
    List(Vec<Tree>),
}

fn tree2(m: &[Vec<NodeId>]) -> Tree {
    Tree::List(
        m.iter()
            .map(|r| Tree::List(r.iter().map(|&x| Tree::Leaf(x)).collect()))
            .collect(),
    )
}

fn tree3(m: &[Vec<Vec<NodeId>>]) -> Tree {
    Tree::List(m.iter().map(|r| tree2(r)).collect())
}

fn to_json(t: &Tree, ev: &mut Evaluator) -> serde_json::Value {
    match t {
        Tree::Leaf(id) => serde_json::json!(ev.eval(*id)),
        Tree::List(v) => serde_json::Value::Array(v.iter().map(|x| to_json(x, ev)).collect()),
    }
}

fn eval(args: EvalArgs) -> Result<String, String> {
    let Lowered { mut arena, metric } = load_file(&args.file)?;
    let point: Vec<f64> = args
        .at
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("error: `--at`: `{s}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if point.len() != metric.coords.len() {
        return Err(format!(
            "error: `--at` has {} values; the metric has {} coordinates ({})",
            point.len(),
            metric.coords.len(),
            metric
                .coords
                .iter()
                .map(|&c| arena.symbol(c).name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let mut env = Env::new();
    for (&c, &v) in metric.coords.iter().zip(&point) {
        env.set(c, v);
    }
    let mut given = vec![false; metric.params.len()];
    for s in &args.set {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("error: `--set {s}`: expected NAME=VALUE"))?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("error: `--set {s}`: `{value}` is not a number"))?;
        let k = metric
            .params
            .iter()
            .position(|&p| arena.symbol(p).name == name.trim())
            .ok_or_else(|| format!("error: `--set {s}`: the metric has no parameter `{name}`"))?;
        env.set(metric.params[k], value);
        given[k] = true;
    }
    let missing: Vec<String> = metric
        .params
        .iter()
        .zip(&given)
        .filter(|(_, g)| !**g)
        .map(|(&p, _)| arena.symbol(p).name.clone())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "error: no value for parameter(s) {}; pass `--set NAME=VALUE`",
            missing.join(", ")
        ));
    }
    let tree = match args.quantity {
        Quantity::Metric => tree2(&metric.g),
        q => {
            let c = Curvature::derive(&mut arena, &metric);
            match q {
                Quantity::InverseMetric => tree2(&c.g_inv),
                Quantity::Christoffel => tree3(&c.gamma),
                Quantity::Riemann => {
                    let r = c.riemann_up(&mut arena);
                    Tree::List(r.iter().map(|x| tree3(x)).collect())
                }
                Quantity::Ricci => tree2(&c.ricci(&mut arena)),
                Quantity::Kretschmann => Tree::Leaf(c.kretschmann(&mut arena)),
                Quantity::Metric => unreachable!(),
            }
        }
    };
    if let Some(s) = arena
        .symbols()
        .iter()
        .find(|s| matches!(s.kind, cas::SymKind::Opaque { .. }))
    {
        return Err(format!(
            "error: the metric uses the function `{}`, which has no explicit form and cannot be evaluated",
            s.name
        ));
    }
    let _ = args.json;
    let mut ev = Evaluator::new(&arena, env);
    let value = to_json(&tree, &mut ev);
    let out = serde_json::json!({ "quantity": args.quantity.name(), "value": value });
    Ok(out.to_string())
}
