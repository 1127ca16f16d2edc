//! Numeric forms: the Rust functions that compute a metric's opaque functions.
//!
//! A metric may declare functions with no explicit form (`function A(r)`); the CAS keeps them
//! and their partial derivatives as symbols (`A`, `A_dr`, `A_drr`, `A_drtheta`, ...: the
//! function's name, `_d`, then one coordinate name per differentiation, in the order of the
//! function's arguments). To compute the kernels numerically, each of those symbols that a
//! kernel reads needs a Rust function `fn(f64, ...) -> f64` taking the function's arguments in
//! declaration order. [`NumericForms`] maps names to paths (`A = crate::a, A_dr = crate::da`);
//! the emitter calls them once per kernel call, after binding the coordinates.
//!
//! Invariant: every mapped name is an opaque function of the metric or one of its
//! derivatives, every path parses as a Rust path, and no name is mapped twice.

use crate::expr::{Arena, SymId, SymKind};
use crate::model::Metric;

/// Names of opaque symbols and the paths of the Rust functions computing them, as written.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NumericForms {
    /// `(name, path)`, in the order given.
    pub entries: Vec<(String, String)>,
}

/// A numeric form that does not fit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NumericError {
    /// An entry that is not `NAME = PATH`, or whose path is not a Rust path.
    Syntax {
        /// The entry as written.
        entry: String,
        /// What is wrong with it.
        message: String,
    },
    /// A name given twice.
    Twice(String),
    /// A name that is neither an opaque function of the metric nor a derivative of one.
    NotAFunction {
        /// The name.
        name: String,
        /// The metric's opaque functions.
        functions: Vec<String>,
    },
}

impl std::fmt::Display for NumericError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NumericError::Syntax { entry, message } => {
                write!(f, "numeric form `{entry}`: {message}")
            }
            NumericError::Twice(n) => write!(f, "`{n}` has two numeric forms"),
            NumericError::NotAFunction { name, functions } => {
                let known = if functions.is_empty() {
                    "the metric declares none".to_string()
                } else {
                    format!("the metric's are {}", functions.join(", "))
                };
                write!(
                    f,
                    "`{name}` is not a function with no explicit form or a derivative of one \
                     (`NAME_dCOORD...`); {known}"
                )
            }
        }
    }
}

impl std::error::Error for NumericError {}

impl NumericForms {
    /// Reads `NAME = PATH` entries separated by `,`, `;` or newlines
    /// (`"A = crate::a, A_dr = crate::da"`).
    pub fn parse(text: &str) -> Result<NumericForms, NumericError> {
        let mut entries = Vec::new();
        for entry in text.split([',', ';', '\n']).map(str::trim) {
            if entry.is_empty() {
                continue;
            }
            let syntax = |message: &str| NumericError::Syntax {
                entry: entry.to_string(),
                message: message.to_string(),
            };
            let (name, path) = entry
                .split_once('=')
                .ok_or_else(|| syntax("expected `NAME = PATH`, such as `f_dr = crate::df`"))?;
            let (name, path) = (name.trim(), path.trim());
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(syntax(
                    "expected the name of a function or derivative before `=`",
                ));
            }
            syn::parse_str::<syn::Path>(path)
                .map_err(|_| syntax("expected a Rust path after `=`, such as `crate::df`"))?;
            if entries.iter().any(|(n, _)| n == name) {
                return Err(NumericError::Twice(name.to_string()));
            }
            entries.push((name.to_string(), path.to_string()));
        }
        Ok(NumericForms { entries })
    }

    /// Whether no numeric form is given.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The opaque symbols of `arena` the entries name, with their paths. An entry for a
    /// derivative no kernel uses (so no symbol exists for it) is left out.
    pub fn resolve(
        &self,
        arena: &Arena,
        metric: &Metric,
    ) -> Result<Vec<(SymId, syn::Path)>, NumericError> {
        let opaque = |s: &&crate::expr::Symbol| matches!(s.kind, SymKind::Opaque { .. });
        let functions: Vec<String> = arena
            .symbols()
            .iter()
            .filter(opaque)
            .filter(|s| matches!(&s.kind, SymKind::Opaque { orders, .. } if orders.iter().all(|&o| o == 0)))
            .map(|s| s.name.clone())
            .collect();
        let mut out = Vec::new();
        for (name, path) in &self.entries {
            let path: syn::Path = syn::parse_str(path).map_err(|_| NumericError::Syntax {
                entry: format!("{name} = {path}"),
                message: "expected a Rust path after `=`".into(),
            })?;
            let found = arena
                .symbols()
                .iter()
                .enumerate()
                .find(|(_, s)| s.name == *name && matches!(s.kind, SymKind::Opaque { .. }));
            match found {
                Some((i, _)) => out.push((SymId(i as u32), path)),
                None => {
                    let derivative = functions.iter().any(|f| {
                        name.strip_prefix(f.as_str())
                            .and_then(|r| r.strip_prefix("_d"))
                            .is_some_and(|r| !r.is_empty())
                    });
                    if !derivative || metric.declared.contains_key(name) {
                        return Err(NumericError::NotAFunction {
                            name: name.clone(),
                            functions,
                        });
                    }
                }
            }
        }
        Ok(out)
    }
}
