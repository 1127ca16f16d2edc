//! Rust emission: straight-line programs become `#[inline]`, allocation-free `f64` functions,
//! built as token streams with `quote` (never as strings) and formatted with `prettyplease`.
//!
//! Invariant: emission decides nothing about the arithmetic. The programs, and which of their
//! additions are fused, come from [`crate::optimize`]; this layer chooses the names
//! ([`names`]: every identifier valid and none colliding) and prints ([`body`]): a register
//! used more than once becomes a `let`, one used once is inlined into its single use, with
//! parentheses exactly where the evaluation order needs them, so the compiled code performs
//! the program's operations in the program's order (and `metricgen eval`, which runs the
//! program, agrees with it to the last bit).
//!
//! A function marked for lanes ([`KernelFn::lanes`]) is emitted a second time as `NAME_x4`
//! over `::kernels::lanes::F64x4`: the same body, token for token, evaluated at four points at
//! once. The coordinates and extra vectors become lane values; the parameters stay scalars, so
//! does every value computed from them alone (the lane type's operators accept mixed operands),
//! and a returned scalar is splatted. Each lane therefore performs the scalar function's
//! operations in the same order and gets the same bits.
//!
//! The module is assembled by a pipeline of named steps ([`emit_module`]): the parameter
//! struct, the constants, each kernel function, the Riemann index table, and the spacetime
//! struct with its `kernels::Spacetime` implementation.

mod body;
pub mod names;
pub mod numeric;

use crate::derive::kernels::{KernelFn, Kernels, Shape};
use crate::expr::{Arena, SymId, SymKind};
use crate::model::{Chart, Metric};
use crate::optimize::cse::CompileError;
use crate::optimize::program::{Inst, Program};
use crate::source::{Located, Span};
use body::{array_type, function_body, lane_type};
use names::Names;
pub use numeric::NumericForms;
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

/// Options for [`emit_module`].
#[derive(Clone, Debug, Default)]
pub struct EmitOptions {
    /// Emit the raw (unshared) expression trees instead of the CSE'd programs, skipping
    /// functions whose raw form exceeds `raw_limit` operations.
    pub raw: bool,
    /// The raw-form size limit in operations (0: 50,000).
    pub raw_limit: u64,
    /// The file the metric came from, named in the docs.
    pub source_name: String,
    /// The Rust functions that compute the metric's opaque functions and their derivatives.
    pub numeric: NumericForms,
}

/// What was emitted, for reports.
#[derive(Clone, Debug, Default)]
pub struct EmitReport {
    /// Functions skipped in raw mode, with their raw operation counts.
    pub skipped: Vec<(String, u64)>,
}

/// An opaque function whose values, or derivatives' values, the kernels need but have no
/// numeric form for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NoNumericForm {
    /// The function as declared (`f`).
    pub function: String,
    /// Where it was declared.
    pub span: Span,
    /// The symbols with no numeric form (`f`, `f_dr`, ...), each with the kernels that need it.
    pub missing: Vec<(String, Vec<&'static str>)>,
}

impl std::fmt::Display for NoNumericForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list: Vec<String> = self
            .missing
            .iter()
            .map(|(s, by)| {
                let by: Vec<String> = by.iter().map(|k| format!("`{k}`")).collect();
                format!("`{s}` (needed by {})", by.join(", "))
            })
            .collect();
        let example: Vec<String> = self
            .missing
            .iter()
            .map(|(s, _)| format!("{s} = crate::PATH"))
            .collect();
        write!(
            f,
            "`{}` is a function with no explicit form, so the kernels cannot compute {} \
             numerically; give each a Rust function `fn({}) -> f64` with \
             `#[metric(..., numeric = \"{}\")]`",
            self.function,
            list.join(", "),
            "f64 per argument",
            example.join(", ")
        )
    }
}

impl Located for NoNumericForm {
    fn span(&self) -> Span {
        self.span
    }
}

/// Why a metric's kernels could not be emitted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EmitError {
    /// Opaque functions without numeric forms, one entry per function, in declaration order.
    NoNumericForm(Vec<NoNumericForm>),
    /// A numeric form that does not fit the metric: its name is no opaque function or
    /// derivative of one, or its path is not a Rust path.
    Numeric(numeric::NumericError),
    /// A program could not be compiled.
    Compile(CompileError),
}

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmitError::NoNumericForm(v) => {
                let parts: Vec<String> = v.iter().map(|e| e.to_string()).collect();
                write!(f, "{}", parts.join("; "))
            }
            EmitError::Numeric(e) => write!(f, "{e}"),
            EmitError::Compile(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for EmitError {}

impl Located for EmitError {
    /// The first opaque function's declaration; otherwise the start of the file.
    fn span(&self) -> Span {
        match self {
            EmitError::NoNumericForm(v) => v.first().map(|e| e.span).unwrap_or_default(),
            EmitError::Numeric(_) | EmitError::Compile(_) => Span::default(),
        }
    }

    /// Several located errors render one after another.
    fn render(&self, file_name: &str, src: &str) -> String {
        match self {
            EmitError::NoNumericForm(v) => crate::source::render_all(v, file_name, src),
            _ => format!("{file_name}: error: {self}"),
        }
    }
}

impl From<CompileError> for EmitError {
    fn from(e: CompileError) -> EmitError {
        EmitError::Compile(e)
    }
}

/// `kerr_bl` → `KerrBl`.
pub fn camel_case(name: &str) -> String {
    name.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// One compiled kernel function with everything its items need.
struct Compiled<'k> {
    f: &'k KernelFn,
    prog: Program,
    /// The program's inputs: coordinates, parameters, extra vectors' components, opaque values.
    inputs: Vec<SymId>,
}

/// Emits the kernel module items for a metric (without the file header): the pipeline of
/// [`compiled_functions`], [`numeric_names`], [`params_item`], [`constant_items`],
/// [`function_items`], [`riemann_indices_item`] and [`spacetime_items`].
pub fn emit_module(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    opts: &EmitOptions,
) -> Result<(TokenStream, EmitReport), EmitError> {
    let mut report = EmitReport::default();
    let compiled = compiled_functions(arena, metric, kernels, opts, &mut report)?;
    let (names, calls) = numeric_names(arena, metric, kernels, &compiled, opts)?;
    let mut items = vec![
        params_item(arena, metric, &names, opts),
        constant_items(arena, metric, opts),
    ];
    for c in &compiled {
        items.extend(function_items(arena, metric, &names, &calls, c, opts));
    }
    if !opts.raw {
        items.push(riemann_indices_item(kernels));
        items.push(spacetime_items(metric, kernels, &names));
    }
    let _ = &opts.source_name;
    Ok((quote!(#(#items)*), report))
}

/// Every function's program, compiled side by side ([`crate::optimize::compile_kernels`]),
/// less the raw forms over the size limit (recorded in `report`).
fn compiled_functions<'k>(
    arena: &Arena,
    metric: &Metric,
    kernels: &'k Kernels,
    opts: &EmitOptions,
    report: &mut EmitReport,
) -> Result<Vec<Compiled<'k>>, EmitError> {
    let programs = crate::optimize::compile_kernels(arena, metric, kernels, !opts.raw);
    let mut out = Vec::new();
    for (f, prog) in kernels.functions.iter().zip(programs) {
        let prog = prog?;
        let inputs = kernels.inputs_with_opaque(arena, metric, f);
        if opts.raw {
            let raw = crate::optimize::cse::raw_counts(arena, f.derived_roots(), &inputs)?.total();
            let limit = if opts.raw_limit == 0 {
                50_000
            } else {
                opts.raw_limit
            };
            if raw > limit {
                report.skipped.push((f.name.to_string(), raw));
                continue;
            }
        }
        out.push(Compiled { f, prog, inputs });
    }
    Ok(out)
}

/// The opaque symbols the programs read, each with the kernels that read it.
fn opaque_uses(arena: &Arena, compiled: &[Compiled<'_>]) -> Vec<(SymId, Vec<&'static str>)> {
    let mut uses: Vec<(SymId, Vec<&'static str>)> = Vec::new();
    for c in compiled {
        for inst in &c.prog.insts {
            let Inst::Input(k) = inst else { continue };
            let s = c.inputs[*k];
            if !matches!(arena.symbol(s).kind, SymKind::Opaque { .. }) {
                continue;
            }
            match uses.iter_mut().find(|(o, _)| *o == s) {
                Some((_, by)) if by.contains(&c.f.name) => {}
                Some((_, by)) => by.push(c.f.name),
                None => uses.push((s, vec![c.f.name])),
            }
        }
    }
    uses.sort_by_key(|u| u.0);
    uses
}

/// The module's identifiers and, for every opaque symbol the programs read, the numeric form
/// that computes it; or which opaque functions have none.
fn numeric_names(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    compiled: &[Compiled<'_>],
    opts: &EmitOptions,
) -> Result<(Names, Vec<(SymId, syn::Path)>), EmitError> {
    let uses = opaque_uses(arena, compiled);
    let calls = opts
        .numeric
        .resolve(arena, metric)
        .map_err(EmitError::Numeric)?;
    let mut missing: Vec<NoNumericForm> = Vec::new();
    for (s, by) in &uses {
        if calls.iter().any(|(c, _)| c == s) {
            continue;
        }
        let SymKind::Opaque { base, .. } = arena.symbol(*s).kind else {
            continue;
        };
        let function = arena.symbol(base).name.clone();
        let entry = (arena.symbol(*s).name.clone(), by.clone());
        match missing.iter_mut().find(|m| m.function == function) {
            Some(m) => m.missing.push(entry),
            None => missing.push(NoNumericForm {
                span: metric.declared.get(&function).copied().unwrap_or_default(),
                function,
                missing: vec![entry],
            }),
        }
    }
    if !missing.is_empty() {
        missing.sort_by_key(|m| m.span.start);
        return Err(EmitError::NoNumericForm(missing));
    }
    let vectors: Vec<(&'static str, usize)> = kernels
        .extra_symbols
        .iter()
        .map(|(v, syms)| (*v, syms.len()))
        .collect();
    let opaque: Vec<SymId> = uses.iter().map(|u| u.0).collect();
    let heads: Vec<String> = calls
        .iter()
        .filter(|(_, p)| p.leading_colon.is_none())
        .filter_map(|(_, p)| p.segments.first().map(|s| s.ident.to_string()))
        .collect();
    let names = Names::new(arena, metric, &vectors, &opaque, &heads);
    Ok((names, calls))
}

/// The parameter struct (in raw mode: the checked-in module's, and the `opaque` helper).
fn params_item(arena: &Arena, metric: &Metric, names: &Names, opts: &EmitOptions) -> TokenStream {
    let params_ty = &names.params_ty;
    if opts.raw {
        // The raw variants live beside the CSE'd module in the kernels crate and share its
        // parameter type, so benchmarks call both with the same value.
        let module = &names.module;
        return quote! {
            pub use ::kernels::#module::#params_ty;

            /// A variable read. With the kernels crate's `opaque-leaves` feature it is a
            /// volatile load, which the optimiser cannot merge with another read of the same
            /// variable, so each expression tree is evaluated as written; without it, a plain
            /// read, and the compiler shares what it can find.
            #[cfg(feature = "opaque-leaves")]
            #[inline(always)]
            fn opaque(v: &f64) -> f64 {
                // SAFETY: `v` is a valid, aligned reference to an initialised f64.
                unsafe { ::core::ptr::read_volatile(v) }
            }

            /// A variable read (see the `opaque-leaves` feature).
            #[cfg(not(feature = "opaque-leaves"))]
            #[inline(always)]
            fn opaque(v: &f64) -> f64 {
                *v
            }
        };
    }
    let param_names: Vec<&str> = metric
        .params
        .iter()
        .map(|&p| arena.symbol(p).name.as_str())
        .collect();
    let params_doc = format!(
        " Parameters of the `{}` metric ({}).",
        metric.name,
        if param_names.is_empty() {
            "none".to_string()
        } else {
            param_names.join(", ")
        }
    );
    // A field whose name is not the parameter's own says so.
    let fields = names.fields.iter().zip(&param_names).map(|(f, p)| {
        if f.to_string().trim_start_matches("r#") == *p {
            quote!(pub #f: f64,)
        } else {
            let doc = format!(" The parameter `{p}`.");
            quote!(#[doc = #doc] pub #f: f64,)
        }
    });
    quote! {
        #[doc = #params_doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[allow(non_snake_case)]
        pub struct #params_ty {
            #(#fields)*
        }
    }
}

/// `COORDINATES`, `PARAMETERS` and `CHART` (none in raw mode).
fn constant_items(arena: &Arena, metric: &Metric, opts: &EmitOptions) -> TokenStream {
    if opts.raw {
        return quote!();
    }
    let n = metric.coords.len();
    let nl = Literal::usize_unsuffixed(n);
    let name = |s: &SymId| arena.symbol(*s).name.clone();
    let coord_names: Vec<String> = metric.coords.iter().map(name).collect();
    let param_names: Vec<String> = metric.params.iter().map(name).collect();
    let coords_doc = format!(" Coordinates in chart order: {}.", coord_names.join(", "));
    let names_lits: Vec<Literal> = coord_names.iter().map(|s| Literal::string(s)).collect();
    let pnames_lits: Vec<Literal> = param_names.iter().map(|s| Literal::string(s)).collect();
    let np = Literal::usize_unsuffixed(param_names.len());
    let (chart, chart_doc) = match metric.chart {
        Chart::Cartesian => (
            quote!(::kernels::Chart::Cartesian),
            " The chart: Cartesian `(t, x, y, z)`, the renderer's scene coordinates.",
        ),
        Chart::Spherical => (
            quote!(::kernels::Chart::Spherical),
            " The chart: spherical `(t, r, θ, φ)`, mapped to the renderer's Cartesian scene by \
             `x = r sin θ cos φ`, `y = r sin θ sin φ`, `z = r cos θ`.",
        ),
    };
    quote! {
        #[doc = #coords_doc]
        pub const COORDINATES: [&str; #nl] = [#(#names_lits),*];
        /// Parameter names, in the order of the parameter struct's fields.
        pub const PARAMETERS: [&str; #np] = [#(#pnames_lits),*];
        #[doc = #chart_doc]
        pub const CHART: ::kernels::Chart = #chart;
    }
}

/// The scalar function of a kernel, and for a function marked for lanes its four-lane variant.
fn function_items(
    arena: &Arena,
    metric: &Metric,
    names: &Names,
    calls: &[(SymId, syn::Path)],
    c: &Compiled<'_>,
    opts: &EmitOptions,
) -> Vec<TokenStream> {
    let f = c.f;
    let lanes_too = !opts.raw && f.lanes;
    [false, true]
        .into_iter()
        .filter(|&lanes| !lanes || lanes_too)
        .map(|lanes| kernel_function(arena, metric, names, calls, c, opts, lanes))
        .collect()
}

/// One kernel function: its signature, the bindings of its inputs, and its body.
fn kernel_function(
    arena: &Arena,
    metric: &Metric,
    names: &Names,
    calls: &[(SymId, syn::Path)],
    c: &Compiled<'_>,
    opts: &EmitOptions,
    lanes: bool,
) -> TokenStream {
    let (f, prog) = (c.f, &c.prog);
    let nl = Literal::usize_unsuffixed(metric.coords.len());
    let elem = if lanes { lane_type() } else { quote!(f64) };
    let bindings = input_bindings(arena, names, calls, c, &elem, lanes);
    let dep = prog.depends_on(&bindings.varying);
    let lane_values = lanes.then_some(&dep[..]);
    let fuse_dep = f.lanes.then_some(&dep[..]);
    let body = function_body(prog, f, &bindings.inputs, opts.raw, lane_values, fuse_dep);
    let ret = match &f.shape {
        Shape::Array(d) => array_type(&d.iter().rev().copied().collect::<Vec<_>>(), &elem),
        Shape::Pair(k) => {
            let l = Literal::usize_unsuffixed(*k);
            quote!(([#elem; #l], [#elem; #l]))
        }
        Shape::Bool(_) => quote!(bool),
        Shape::FirstOf(_) => quote!(::core::option::Option<usize>),
    };
    let doc = function_doc(arena, f, prog, lanes);
    let name = if lanes {
        names::ident(&format!("{}_x4", f.name))
    } else {
        names::ident(f.name)
    };
    // A four-lane kernel is always inlined, so that it is compiled for its caller's
    // instruction set (the renderer's AVX2 loop) and vectorised together with it.
    let inline = if lanes {
        quote!(#[inline(always)])
    } else {
        quote!(#[inline])
    };
    let (x, params, params_ty) = (&names.x, &names.params_arg, &names.params_ty);
    let Bindings {
        args, binds, calls, ..
    } = bindings;
    quote! {
        #[doc = #doc]
        #inline
        #[allow(unused_variables, non_snake_case, clippy::all)]
        pub fn #name(#x: &[#elem; #nl], #params: &#params_ty #(, #args)*) -> #ret {
            #(#binds)*
            #(#calls)*
            #body
        }
    }
}

/// A kernel function's doc comment.
fn function_doc(arena: &Arena, f: &KernelFn, prog: &Program, lanes: bool) -> String {
    if lanes {
        return format!(
            " [`{}`] at four independent points at once, one per lane of \
             `kernels::lanes::F64x4` (`x[a].0[l]` is coordinate `a` of point `l`): \
             lane by lane the same operations in the same order, so the same bits. \
             The coordinates and vectors are lane values, the parameters scalars.",
            f.name
        );
    }
    let (body_ops, prelude_ops) = prog.counts();
    format!(
        " {} Computes {} independent component(s) in {} operations (plus {} in the prelude).",
        f.doc,
        f.components(arena),
        body_ops.total(),
        prelude_ops.total()
    )
}

/// How a kernel function gets its program's inputs.
struct Bindings {
    /// The extra vector arguments (`k: &[f64; 4]`).
    args: Vec<TokenStream>,
    /// The parameters, the vectors' components and the coordinates, bound from the arguments.
    binds: Vec<TokenStream>,
    /// The values of opaque functions, computed by their numeric forms.
    calls: Vec<TokenStream>,
    /// The variable of every program input (a placeholder for an input the program never
    /// reads).
    inputs: Vec<Ident>,
    /// Whether each input differs between lanes (the parameters do not).
    varying: Vec<bool>,
}

/// The arguments and bindings of a kernel function, in the order [`names`] relies on:
/// parameters, vector components, coordinates, opaque values.
fn input_bindings(
    arena: &Arena,
    names: &Names,
    calls: &[(SymId, syn::Path)],
    c: &Compiled<'_>,
    elem: &TokenStream,
    lanes: bool,
) -> Bindings {
    let nl = Literal::usize_unsuffixed(names.coords.len());
    let (params_ty, params_arg, x) = (&names.params_ty, &names.params_arg, &names.x);
    let mut out = Bindings {
        args: Vec::new(),
        binds: Vec::new(),
        calls: Vec::new(),
        inputs: names.coords.iter().chain(&names.params).cloned().collect(),
        varying: names
            .coords
            .iter()
            .map(|_| true)
            .chain(names.params.iter().map(|_| false))
            .collect(),
    };
    out.binds.push(if names.params.is_empty() {
        quote!(let _ = #params_arg;)
    } else {
        let fields = names.fields.iter().zip(&names.params).map(|(f, l)| {
            if f == l {
                quote!(#f)
            } else {
                quote!(#f: #l)
            }
        });
        quote!(let #params_ty { #(#fields),* } = *#params_arg;)
    });
    for e in &c.f.extra {
        let v = names.vector(e);
        let (arg, comps) = (&v.arg, &v.components);
        out.args.push(quote!(#arg: &[#elem; #nl]));
        out.binds.push(quote!(let [#(#comps),*] = *#arg;));
        out.inputs.extend(comps.iter().cloned());
        out.varying.extend(comps.iter().map(|_| true));
    }
    let coords = &names.coords;
    out.binds.push(quote!(let [#(#coords),*] = *#x;));
    let read: Vec<bool> = {
        let mut r = vec![false; c.inputs.len()];
        for inst in &c.prog.insts {
            if let Inst::Input(k) = inst {
                r[*k] = true;
            }
        }
        r
    };
    for (k, &s) in c.inputs.iter().enumerate().skip(out.inputs.len()) {
        let SymKind::Opaque { deps, .. } = &arena.symbol(s).kind else {
            unreachable!("the inputs after the vectors are opaque symbols")
        };
        let local = match (read[k], names.opaque_local(s)) {
            (true, Some(l)) => l.clone(),
            _ => {
                out.inputs.push(names::ident("_unread"));
                out.varying.push(false);
                continue;
            }
        };
        let path = &calls
            .iter()
            .find(|(o, _)| *o == s)
            .expect("every opaque value read has a numeric form")
            .1;
        let args: Vec<&Ident> = deps.iter().map(|&d| &names.coords[d]).collect();
        out.calls.push(if lanes && !args.is_empty() {
            let lane = (0..4).map(|l| {
                let l = Literal::usize_unsuffixed(l);
                quote!(#path(#(#args.0[#l]),*))
            });
            quote!(let #local = ::kernels::lanes::F64x4([#(#lane),*]);)
        } else {
            quote!(let #local = #path(#(#args),*);)
        });
        out.inputs.push(local);
        out.varying.push(!deps.is_empty());
    }
    out
}

/// `RIEMANN_INDICES`: the index tuples of the independent `R_abcd`.
fn riemann_indices_item(kernels: &Kernels) -> TokenStream {
    let ri = &kernels.riemann_basis.independent;
    let rows: Vec<TokenStream> = ri
        .iter()
        .map(|ix| {
            let ls = ix.iter().map(|&i| Literal::usize_unsuffixed(i));
            quote!([#(#ls),*])
        })
        .collect();
    let count = Literal::usize_unsuffixed(ri.len());
    quote! {
        /// Index tuples `(a, b, c, d)` of the independent `R_abcd` returned by [`riemann`].
        pub const RIEMANN_INDICES: [[usize; 4]; #count] = [#(#rows),*];
    }
}

/// The spacetime struct and its `kernels::Spacetime` implementation, which calls the kernels.
fn spacetime_items(metric: &Metric, kernels: &Kernels, names: &Names) -> TokenStream {
    let nl = Literal::usize_unsuffixed(metric.coords.len());
    let (struct_ty, params_ty) = (&names.struct_ty, &names.params_ty);
    let struct_doc = format!(
        " The `{}` spacetime with fixed parameters: the generated kernels behind the renderer's trait.",
        metric.name
    );
    let captured = if kernels.get("is_captured").is_some() {
        quote!(is_captured(x, &self.params))
    } else {
        quote!(false)
    };
    let escaped = if kernels.get("escaped").is_some() {
        quote!(escaped(x, &self.params))
    } else {
        quote!(::core::option::Option::None)
    };
    // The four-lane right-hand side overrides the trait's default (four scalar calls).
    let rhs_x4 = if kernels.get("hamiltonian_rhs").is_some_and(|f| f.lanes) {
        quote! {
            #[inline(always)]
            fn hamiltonian_rhs_x4(&self, x: &[[f64; #nl]; 4], p: &[[f64; #nl]; 4]) -> [([f64; #nl], [f64; #nl]); 4] {
                ::kernels::lanes::unzip_rhs(hamiltonian_rhs_x4(
                    &::kernels::lanes::transpose(x),
                    &self.params,
                    &::kernels::lanes::transpose(p),
                ))
            }
        }
    } else {
        quote!()
    };
    // Kerr-Schild metrics also say how they add (`kernels::superposition`).
    let term = if let Some(f) = kernels.get("kerr_schild_term") {
        let lanes = if f.lanes {
            quote! {
                #[inline(always)]
                fn kerr_schild_term_lanes(
                    &self,
                    x: &[::kernels::lanes::F64x4; 4],
                ) -> [[::kernels::lanes::F64x4; 5]; 5] {
                    kerr_schild_term_x4(x, &self.params)
                }
            }
        } else {
            quote!()
        };
        quote! {
            #[automatically_derived]
            impl ::kernels::KerrSchildTerm for #struct_ty {
                #[inline]
                fn kerr_schild_term(&self, x: &[f64; 4]) -> [[f64; 5]; 5] {
                    kerr_schild_term(x, &self.params)
                }
                #lanes
            }
        }
    } else {
        quote!()
    };
    quote! {
        #[doc = #struct_doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct #struct_ty {
            /// The metric's parameters.
            pub params: #params_ty,
        }

        #[automatically_derived]
        impl ::kernels::Spacetime for #struct_ty {
            #[inline]
            fn metric(&self, x: &[f64; #nl]) -> [[f64; #nl]; #nl] {
                metric(x, &self.params)
            }
            #[inline]
            fn inverse_metric(&self, x: &[f64; #nl]) -> [[f64; #nl]; #nl] {
                inverse_metric(x, &self.params)
            }
            #[inline]
            fn metric_derivatives(&self, x: &[f64; #nl]) -> [[[f64; #nl]; #nl]; #nl] {
                metric_derivatives(x, &self.params)
            }
            #[inline]
            fn christoffel(&self, x: &[f64; #nl]) -> [[[f64; #nl]; #nl]; #nl] {
                christoffel(x, &self.params)
            }
            #[inline]
            fn geodesic_acceleration(&self, x: &[f64; #nl], k: &[f64; #nl]) -> [f64; #nl] {
                geodesic_acceleration(x, &self.params, k)
            }
            #[inline]
            fn hamiltonian_rhs(&self, x: &[f64; #nl], p: &[f64; #nl]) -> ([f64; #nl], [f64; #nl]) {
                hamiltonian_rhs(x, &self.params, p)
            }
            #rhs_x4
            #[inline]
            fn geodesic_deviation(&self, x: &[f64; #nl], k: &[f64; #nl], j: &[f64; #nl]) -> [f64; #nl] {
                geodesic_deviation(x, &self.params, k, j)
            }
            #[inline]
            fn is_captured(&self, x: &[f64; #nl]) -> bool {
                #captured
            }
            #[inline]
            fn escaped(&self, x: &[f64; #nl]) -> ::core::option::Option<usize> {
                #escaped
            }
            #[inline]
            fn chart(&self) -> ::kernels::Chart {
                CHART
            }
        }

        #term
    }
}

/// The whole generated file: header comment and the formatted module.
pub fn emit_file(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    opts: &EmitOptions,
) -> Result<(String, EmitReport), EmitError> {
    let (tokens, report) = emit_module(arena, metric, kernels, opts)?;
    let file: syn::File = syn::parse2(tokens).expect("emitted tokens form a Rust file");
    let mut out = format!(
        "// Generated by metricgen from {}{}. Do not edit.\n",
        opts.source_name,
        if opts.raw { " with --no-cse" } else { "" }
    );
    if !report.skipped.is_empty() {
        let s: Vec<String> = report
            .skipped
            .iter()
            .map(|(n, c)| format!("{n} ({c} ops)"))
            .collect();
        out.push_str(&format!(
            "// Raw forms over the size limit, not emitted: {}.\n",
            s.join(", ")
        ));
    }
    out.push_str(&prettyplease::unparse(&file));
    Ok((out, report))
}
