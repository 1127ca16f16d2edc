//! Every identifier the generated code uses, chosen once per metric.
//!
//! Invariant: each name a metric file declares (coordinates, parameters, the metric's own name,
//! opaque functions) becomes a valid Rust identifier, and no name the generated code binds can
//! collide with another or with the generated code's own names:
//!
//! - a declared name is written as itself, as a raw identifier when it is a Rust keyword
//!   (`r#type`), or, for the names no Rust identifier can carry (`self`, `Self`, `super`,
//!   `crate`, `_`), with `_` appended (`self_`), with further `_`s until it is unique;
//! - a local variable is never one of the module's constants or a prelude variant
//!   ([`RESERVED`]: it would be read as a pattern, not a binding) nor the first segment of a
//!   numeric form's path, and no two locals of a function are equal;
//! - the generated code's own names (the arguments `x`, `k`, `p`, `j`, the vector components
//!   `k0`, `k1`, ..., the temporaries) give way to the metric's: they take `_`s (`x_`, `k_0`)
//!   until nothing they could shadow, or be shadowed by, has their name.
//!
//! A function binds, in this order: the parameters (from `params`), the vector components (from
//! `k`, `p`, `j`), the coordinates (from `x`), the values of opaque functions, the temporaries.
//! So an argument only has to differ from the locals bound before it is read (the coordinate
//! `x` of `t x y z` is bound from the argument `x` in the statement that reads it), and the
//! shipped kernels keep the names they always had.

use crate::expr::{Arena, SymId};
use crate::model::Metric;
use proc_macro2::{Ident, Span};
use std::collections::HashSet;

/// Value-namespace names in scope in the generated module that a `let` pattern would read as a
/// constant or a variant instead of binding a variable: the module's constants, the prelude's
/// variants, and the raw variants' `opaque` helper (a local of that name would hide it).
pub const RESERVED: [&str; 9] = [
    "CHART",
    "COORDINATES",
    "PARAMETERS",
    "RIEMANN_INDICES",
    "None",
    "Some",
    "Ok",
    "Err",
    "opaque",
];

/// Names that are not identifiers even in raw form (`r#self` is not Rust).
const NOT_RAW: [&str; 5] = ["self", "Self", "super", "crate", "_"];

/// The identifier for `bare`: itself, or the raw identifier of a keyword. `bare` must not be
/// one of the names [`declared_base`] mangles.
pub fn ident(bare: &str) -> Ident {
    if syn::parse_str::<syn::Ident>(bare).is_ok() {
        Ident::new(bare, Span::call_site())
    } else {
        Ident::new_raw(bare, Span::call_site())
    }
}

/// A declared name as the text of an identifier (without `r#`): the name itself, or with `_`
/// appended where no Rust identifier can carry it (`self` → `self_`).
pub fn declared_base(name: &str) -> String {
    if NOT_RAW.contains(&name) {
        format!("{name}_")
    } else {
        name.to_string()
    }
}

/// `base`, or `base` with as many `_` appended as make `free` hold.
fn first_free(base: &str, free: impl Fn(&str) -> bool) -> String {
    let mut s = base.to_string();
    while !free(&s) {
        s.push('_');
    }
    s
}

/// The module of a metric (`kerr_bl`; `self_` for a metric named `self`).
pub fn module_ident(metric_name: &str) -> Ident {
    ident(&declared_base(metric_name))
}

/// The struct of a metric: the name in camel case (`kerr_bl` → `KerrBl`), with `Metric`
/// before a name that does not start with a letter (`_1` → `Metric1`, `_` → `Metric`) and after
/// `Self` (`SelfMetric`).
pub fn struct_ident(metric_name: &str) -> Ident {
    let camel = super::camel_case(metric_name);
    let camel = match camel.chars().next() {
        _ if camel == "Self" => "SelfMetric".to_string(),
        Some(c) if c.is_alphabetic() => camel,
        _ => format!("Metric{camel}"),
    };
    ident(&camel)
}

/// The parameter struct of a metric (`KerrBlParams`).
pub fn params_ident(metric_name: &str) -> Ident {
    ident(&format!("{}Params", struct_ident(metric_name)))
}

/// One extra vector argument: its name in the kernels, its argument and its components.
#[derive(Clone, Debug)]
pub struct Vector {
    /// The name [`crate::derive::kernels::KernelFn::extra`] uses (`k`).
    pub name: &'static str,
    /// The argument (`k`, or `k_` if a parameter is named `k`).
    pub arg: Ident,
    /// The component variables (`k0`, ..., or `k_0`, ... if the metric uses such a name).
    pub components: Vec<Ident>,
}

/// The identifiers of one metric's generated module.
#[derive(Clone, Debug)]
pub struct Names {
    /// The module (`kerr`).
    pub module: Ident,
    /// The spacetime struct (`Kerr`).
    pub struct_ty: Ident,
    /// The parameter struct (`KerrParams`).
    pub params_ty: Ident,
    /// The parameter struct's fields, one per parameter: the public names.
    pub fields: Vec<Ident>,
    /// The parameters' variables inside the kernels.
    pub params: Vec<Ident>,
    /// The coordinates' variables, in chart order.
    pub coords: Vec<Ident>,
    /// The point argument (`x`).
    pub x: Ident,
    /// The parameter argument (`params`).
    pub params_arg: Ident,
    /// The extra vectors, in the order [`crate::derive::kernels::Kernels::extra_symbols`] has them.
    pub vectors: Vec<Vector>,
    /// The variables holding opaque functions' values, by symbol.
    pub opaque: Vec<(SymId, Ident)>,
}

impl Names {
    /// The names for `metric`, whose kernels take the extra vectors `vectors` (name and
    /// dimension), compute the opaque symbols `opaque`, and call numeric forms whose paths
    /// start with the segments `path_heads`.
    pub fn new(
        arena: &Arena,
        metric: &Metric,
        vectors: &[(&'static str, usize)],
        opaque: &[SymId],
        path_heads: &[String],
    ) -> Names {
        let name = |s: SymId| arena.symbol(s).name.clone();
        let reserved = |s: &str| RESERVED.contains(&s) || path_heads.iter().any(|h| h == s);
        // Public names: the parameter fields, unique among themselves.
        let mut field_set: HashSet<String> = HashSet::new();
        let mut fields = Vec::new();
        for &p in &metric.params {
            let f = first_free(&declared_base(&name(p)), |s| !field_set.contains(s));
            field_set.insert(f.clone());
            fields.push(f);
        }
        // The user's locals: coordinates, then parameters, each its public name where it can.
        let mut locals: HashSet<String> = HashSet::new();
        let local = |base: &str, locals: &mut HashSet<String>| {
            let l = first_free(base, |s| !reserved(s) && !locals.contains(s));
            locals.insert(l.clone());
            l
        };
        let coords: Vec<String> = metric
            .coords
            .iter()
            .map(|&c| local(&declared_base(&name(c)), &mut locals))
            .collect();
        let params: Vec<String> = fields.iter().map(|f| local(f, &mut locals)).collect();
        // The vector components: `k0`, ... unless the metric has such a name.
        let mut components: HashSet<String> = HashSet::new();
        let vectors_c: Vec<(&'static str, Vec<String>)> = vectors
            .iter()
            .map(|&(v, n)| {
                let base = first_free(v, |b| {
                    (0..n).all(|i| {
                        let c = format!("{b}{i}");
                        !reserved(&c) && !locals.contains(&c) && !components.contains(&c)
                    })
                });
                let cs: Vec<String> = (0..n).map(|i| format!("{base}{i}")).collect();
                components.extend(cs.iter().cloned());
                (v, cs)
            })
            .collect();
        // Arguments are read before the coordinates are bound: they differ from the parameter
        // variables and the components.
        let param_set: HashSet<&String> = params.iter().collect();
        let arg = |base: &str| {
            first_free(base, |s| {
                !reserved(s) && !param_set.contains(&s.to_string()) && !components.contains(s)
            })
        };
        let vectors = vectors_c
            .into_iter()
            .map(|(v, cs)| Vector {
                name: v,
                arg: ident(&arg(v)),
                components: cs.iter().map(|c| ident(c)).collect(),
            })
            .collect();
        let x = ident(&arg("x"));
        // Opaque values are bound after everything else and must hide nothing.
        let mut taken: HashSet<String> = locals.clone();
        taken.extend(components.iter().cloned());
        let opaque = opaque
            .iter()
            .map(|&s| {
                let l = first_free(&declared_base(&name(s)), |c| {
                    !reserved(c) && !taken.contains(c)
                });
                taken.insert(l.clone());
                (s, ident(&l))
            })
            .collect();
        Names {
            module: module_ident(&metric.name),
            struct_ty: struct_ident(&metric.name),
            params_ty: params_ident(&metric.name),
            fields: fields.iter().map(|f| ident(f)).collect(),
            params: params.iter().map(|p| ident(p)).collect(),
            coords: coords.iter().map(|c| ident(c)).collect(),
            x,
            params_arg: ident("params"),
            vectors,
            opaque,
        }
    }

    /// An extra vector by its kernel name.
    pub fn vector(&self, name: &str) -> &Vector {
        self.vectors
            .iter()
            .find(|v| v.name == name)
            .expect("a vector of the kernels")
    }

    /// The variable of an opaque symbol.
    pub fn opaque_local(&self, s: SymId) -> Option<&Ident> {
        self.opaque.iter().find(|(o, _)| *o == s).map(|(_, i)| i)
    }
}

/// A prefix for temporaries that no variable of the function starts with: the first of `t`,
/// `tmp`, `w`, `v`, else `tmp_` with as many further `_` as needed.
pub fn temporary_prefix(locals: &[Ident]) -> String {
    let used: Vec<String> = locals
        .iter()
        .map(|i| i.to_string().trim_start_matches("r#").to_string())
        .collect();
    let free = |p: &str| !used.iter().any(|n| n.starts_with(p));
    ["t", "tmp", "w", "v"]
        .into_iter()
        .find(|p| free(p))
        .map(str::to_string)
        .unwrap_or_else(|| first_free("tmp_", free))
}
