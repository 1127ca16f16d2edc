//! Derived quantities as formulas people read: each independent component of a tensor printed
//! in the metric-file language or as LaTeX (`metricgen show`).
//!
//! A tensor is printed by its independent components, in the order of its basis, with the
//! symmetries that give the rest stated once above them; components that vanish are left out.
//! Named definitions of the file (`r`, `H`) stay names unless the caller expands them. Each
//! component is printed in its derived form or rationally simplified
//! ([`super::simplify::RationalSimplifier`]: common factors cancelled), whichever is shorter.

use super::simplify::RationalSimplifier;
use crate::derive::{Derivation, DeriveError, Stored};
use crate::expr::{Arena, NodeId};
use crate::model::Metric;
use crate::symmetry::Symmetry;

/// What `metricgen show` prints (and `metricgen eval` evaluates), with its index positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ShowQuantity {
    /// `g_ab`.
    Metric,
    /// `g^ab`.
    InverseMetric,
    /// `Γ^a_bc`.
    Christoffel,
    /// `R^a_bcd = ∂_c Γ^a_db − ∂_d Γ^a_cb + Γ^a_ce Γ^e_db − Γ^a_de Γ^e_cb`.
    Riemann,
    /// `R_abcd = g_ae R^e_bcd`.
    RiemannDown,
    /// `R_bd = R^a_bad`.
    Ricci,
    /// `R = g^bd R_bd`.
    RicciScalar,
    /// `G_ab = R_ab − ½ g_ab R`.
    Einstein,
    /// `C_abcd`, the trace-free part of `R_abcd`.
    Weyl,
    /// `K = R_abcd R^abcd`.
    Kretschmann,
}

impl ShowQuantity {
    /// Every quantity, in the order `--help` lists them.
    pub const ALL: [ShowQuantity; 10] = [
        ShowQuantity::Metric,
        ShowQuantity::InverseMetric,
        ShowQuantity::Christoffel,
        ShowQuantity::Riemann,
        ShowQuantity::RiemannDown,
        ShowQuantity::Ricci,
        ShowQuantity::RicciScalar,
        ShowQuantity::Einstein,
        ShowQuantity::Weyl,
        ShowQuantity::Kretschmann,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ShowQuantity::Metric => "metric",
            ShowQuantity::InverseMetric => "inverse-metric",
            ShowQuantity::Christoffel => "christoffel",
            ShowQuantity::Riemann => "riemann",
            ShowQuantity::RiemannDown => "riemann-down",
            ShowQuantity::Ricci => "ricci",
            ShowQuantity::RicciScalar => "ricci-scalar",
            ShowQuantity::Einstein => "einstein",
            ShowQuantity::Weyl => "weyl",
            ShowQuantity::Kretschmann => "kretschmann",
        }
    }

    /// The symbol and index positions (`true` upper): text form and LaTeX form.
    fn symbol(self) -> (&'static str, &'static str, &'static [bool]) {
        match self {
            ShowQuantity::Metric => ("g", "g", &[false, false]),
            ShowQuantity::InverseMetric => ("g", "g", &[true, true]),
            ShowQuantity::Christoffel => ("Gamma", "\\Gamma", &[true, false, false]),
            ShowQuantity::Riemann => ("R", "R", &[true, false, false, false]),
            ShowQuantity::RiemannDown => ("R", "R", &[false, false, false, false]),
            ShowQuantity::Ricci => ("R", "R", &[false, false]),
            ShowQuantity::RicciScalar => ("R", "R", &[]),
            ShowQuantity::Einstein => ("G", "G", &[false, false]),
            ShowQuantity::Weyl => ("C", "C", &[false, false, false, false]),
            ShowQuantity::Kretschmann => ("K", "K", &[]),
        }
    }
}

/// How [`show`] prints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShowOptions {
    /// LaTeX instead of the metric-file language.
    pub latex: bool,
    /// Substitute the file's named definitions, so that only coordinates and parameters remain.
    pub expand: bool,
}

/// One printed component: its coordinate indices and the expression.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShownComponent {
    /// Coordinate index per slot.
    pub indices: Vec<usize>,
    /// The expression's node (expanded if asked).
    pub node: NodeId,
    /// The whole line: `Gamma^t_rt = ...` or `\Gamma^{t}{}_{r t} = ...`.
    pub line: String,
}

/// A quantity's nonzero independent components, and the text `metricgen show` prints.
#[derive(Clone, Debug)]
pub struct Shown {
    /// The components, in basis order.
    pub components: Vec<ShownComponent>,
    /// The header, the symmetry statement and one line per component.
    pub text: String,
}

/// Derives `quantity` of `metric` and prints its nonzero independent components.
pub fn show(
    arena: &mut Arena,
    metric: &Metric,
    quantity: ShowQuantity,
    opts: ShowOptions,
) -> Result<Shown, DeriveError> {
    let mut d = Derivation::new(arena, metric)?;
    let n = metric.coords.len();
    let letters = ["a", "b", "c", "d", "e", "f"];
    // `(independent index tuples, their nodes, the symmetries that give the rest)`.
    let (tuples, nodes, stated): (Vec<Vec<usize>>, Vec<NodeId>, Vec<String>) = match quantity {
        ShowQuantity::Metric | ShowQuantity::InverseMetric => {
            let m = match quantity {
                ShowQuantity::Metric => metric.g.clone(),
                _ => d.inverse.matrix.clone(),
            };
            let mut t = Vec::new();
            let mut v = Vec::new();
            for a in 0..n {
                for b in a..n {
                    t.push(vec![a, b]);
                    v.push(m[a][b]);
                }
            }
            (t, v, vec!["symmetric in a b".to_owned()])
        }
        ShowQuantity::RicciScalar => (vec![vec![]], vec![d.ricci_scalar(arena)?], vec![]),
        ShowQuantity::Kretschmann => (vec![vec![]], vec![d.kretschmann(arena)?], vec![]),
        q => {
            let st: Stored = match q {
                ShowQuantity::Christoffel => d.christoffel().clone(),
                ShowQuantity::Riemann => d.riemann_up(arena)?.clone(),
                ShowQuantity::RiemannDown => d.riemann().clone(),
                ShowQuantity::Ricci => d.ricci(arena)?.clone(),
                ShowQuantity::Einstein => d.einstein(arena)?.clone(),
                _ => d.weyl(arena)?.clone(),
            };
            let stated = describe(&st.symmetry, &letters);
            (st.basis.independent.clone(), st.values.clone(), stated)
        }
    };
    let (text_sym, latex_sym, upper) = quantity.symbol();
    let coord = |i: usize| arena.coordinate_name(i);
    let head = |ix: &[usize]| -> String {
        if opts.latex {
            latex_head(
                latex_sym,
                upper,
                &ix.iter().map(|&i| coord(i)).collect::<Vec<_>>(),
            )
        } else {
            text_head(
                text_sym,
                upper,
                &ix.iter().map(|&i| coord(i)).collect::<Vec<_>>(),
            )
        }
    };
    let heads: Vec<String> = tuples.iter().map(|t| head(t)).collect();
    let mut components = Vec::new();
    let mut simplifier = RationalSimplifier::new(arena, true);
    for ((ix, &node), h) in tuples.iter().zip(&nodes).zip(&heads) {
        let node = if opts.expand {
            arena.expand_definitions(node)
        } else {
            node
        };
        if arena.is_zero(node) {
            continue;
        }
        let node = match simplifier.simplify(arena, node) {
            Some(s) if arena.to_text(s).len() < arena.to_text(node).len() => s,
            _ => node,
        };
        if arena.is_zero(node) {
            continue;
        }
        let body = if opts.latex {
            arena.to_latex(node)
        } else {
            arena.to_text(node)
        };
        components.push(ShownComponent {
            indices: ix.clone(),
            node,
            line: format!("{h} = {body}"),
        });
    }
    let comment = if opts.latex { "%" } else { "#" };
    let mut text = format!(
        "{comment} {} of {}: {} nonzero of {} independent component(s)",
        quantity.name(),
        metric.name,
        components.len(),
        tuples.len(),
    );
    if !stated.is_empty() {
        text.push_str(&format!(
            "; the others are zero or follow from: {}",
            stated.join("; ")
        ));
    }
    text.push('\n');
    if !opts.expand {
        for (name, value) in definitions(arena, metric) {
            let v = if opts.latex {
                arena.to_latex(value)
            } else {
                arena.to_text(value)
            };
            let name = if opts.latex {
                Arena::latex_name(&name)
            } else {
                name
            };
            text.push_str(&format!("{comment} where {name} = {v}\n"));
        }
    }
    for c in &components {
        text.push_str(&c.line);
        text.push('\n');
    }
    Ok(Shown { components, text })
}

/// The file's named definitions (`let`) in declaration order, with their values.
fn definitions(arena: &Arena, metric: &Metric) -> Vec<(String, NodeId)> {
    metric
        .declared
        .keys()
        .filter_map(|name| {
            let s = arena.symbol_by_name(name)?;
            match arena.symbol(s).kind {
                crate::expr::SymKind::Def { value, .. } => Some((name.clone(), value)),
                _ => None,
            }
        })
        .collect()
}

/// `Gamma^t_rt`: upper and lower runs of indices, coordinate names juxtaposed.
fn text_head(symbol: &str, upper: &[bool], names: &[String]) -> String {
    let mut out = symbol.to_owned();
    let mut last: Option<bool> = None;
    for (u, name) in upper.iter().zip(names) {
        if last != Some(*u) {
            out.push(if *u { '^' } else { '_' });
        } else if names.iter().any(|n| n.chars().count() > 1) {
            out.push(',');
        }
        out.push_str(name);
        last = Some(*u);
    }
    out
}

/// `\Gamma^{t}{}_{r t}`.
fn latex_head(symbol: &str, upper: &[bool], names: &[String]) -> String {
    let mut out = symbol.to_owned();
    let mut i = 0;
    let mut first = true;
    while i < upper.len() {
        let u = upper[i];
        let mut run = Vec::new();
        while i < upper.len() && upper[i] == u {
            run.push(latex_coordinate(&names[i]));
            i += 1;
        }
        if !first {
            out.push_str("{}");
        }
        out.push_str(&format!(
            "{}{{{}}}",
            if u { "^" } else { "_" },
            run.join(" ")
        ));
        first = false;
    }
    out
}

fn latex_coordinate(name: &str) -> String {
    Arena::latex_name(name)
}

/// The symmetries in words, slots named by `letters`.
fn describe(sym: &Symmetry, letters: &[&str]) -> Vec<String> {
    let slots = |s: &[usize]| -> String {
        s.iter()
            .map(|&i| letters.get(i).copied().unwrap_or("?"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut out = Vec::new();
    for g in &sym.symmetric {
        out.push(format!("symmetric in {}", slots(g)));
    }
    for g in &sym.antisymmetric {
        out.push(format!("antisymmetric in {}", slots(g)));
    }
    for e in &sym.exchanges {
        out.push(format!(
            "{} under exchanging ({}) with ({})",
            if e.sign > 0 {
                "symmetric"
            } else {
                "antisymmetric"
            },
            slots(&e.first),
            slots(&e.second)
        ));
    }
    for c in &sym.cyclic {
        out.push(format!("the cyclic sum over {} vanishes", slots(c)));
    }
    for (i, j) in &sym.traces {
        out.push(format!("trace-free in {}", slots(&[*i, *j])));
    }
    out
}
