//! Rust emission: straight-line programs become `#[inline]`, allocation-free `f64` functions,
//! built as token streams with `quote` (never as strings) and formatted with `prettyplease`.
//!
//! A register used more than once becomes a `let`; one used once is inlined into its single
//! use, with parentheses exactly where the evaluation order needs them, so the compiled code
//! performs the program's operations in the program's order (and `metricgen eval`, which runs
//! the program, agrees with it to the last bit).
//!
//! A function marked for lanes ([`KernelFn::lanes`]) is emitted a second time as `NAME_x4`
//! over `::kernels::lanes::F64x4`: the same body, token for token, evaluated at four points at
//! once. The coordinates and extra vectors become lane values; the parameters stay scalars, so
//! does every value computed from them alone (the lane type's operators accept mixed operands),
//! and a returned scalar is splatted. Each lane therefore performs the scalar function's
//! operations in the same order and gets the same bits.

use crate::derive::kernels::{Fill, KernelFn, Kernels, Shape};
use crate::expr::rational::Q;
use crate::expr::{Arena, Func};
use crate::model::{Chart, Cmp, Metric};
use crate::optimize::cse::{compile, CompileError, CseOptions};
use crate::optimize::program::{Inst, Program, Reg};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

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
}

/// What was emitted, for reports.
#[derive(Clone, Debug, Default)]
pub struct EmitReport {
    /// Functions skipped in raw mode, with their raw operation counts.
    pub skipped: Vec<(String, u64)>,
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

fn ident(name: &str) -> Ident {
    if syn::parse_str::<syn::Ident>(name).is_ok() {
        Ident::new(name, Span::call_site())
    } else {
        Ident::new_raw(name, Span::call_site())
    }
}

fn lit(q: &Q) -> TokenStream {
    let v = q.to_f64();
    let l = Literal::f64_unsuffixed(v.abs());
    if v < 0.0 {
        quote!(-#l)
    } else {
        quote!(#l)
    }
}

/// Operator precedence of an emitted expression, to place parentheses.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum = 1,
    Product = 2,
    Unary = 3,
    Atom = 4,
}

struct Body<'p> {
    prog: &'p Program,
    names: Vec<Option<Ident>>,
    inputs: Vec<Ident>,
    inline_all: bool,
    /// Additions emitted as one `fma`: `(product, addend, negate the product, negate the
    /// addend)`, the product being a multiplication used only there.
    fuse: Vec<Option<(Reg, Reg, bool, bool)>>,
}

impl Body<'_> {
    /// The expression for a register and its precedence.
    fn expr(&self, r: Reg) -> (TokenStream, Prec) {
        if let Some(n) = &self.names[r.index()] {
            return (self.leaf(quote!(#n)), Prec::Atom);
        }
        self.def(r)
    }

    /// A variable reference. In raw code every reference is opaque to the optimiser, so that
    /// the compiler evaluates the expression trees as written instead of finding the shared
    /// subexpressions itself (which, given hash-consed identical subtrees, it otherwise does).
    fn leaf(&self, v: TokenStream) -> TokenStream {
        if self.inline_all {
            quote!(opaque(&#v))
        } else {
            v
        }
    }

    fn operand(&self, r: Reg, min: Prec) -> TokenStream {
        let (e, p) = self.expr(r);
        if p < min {
            quote!((#e))
        } else {
            e
        }
    }

    /// The defining expression of a register (ignoring its own name).
    fn def(&self, r: Reg) -> (TokenStream, Prec) {
        match &self.prog.insts[r.index()] {
            Inst::Input(k) => {
                let n = &self.inputs[*k];
                (self.leaf(quote!(#n)), Prec::Atom)
            }
            Inst::Const(q) => {
                let l = lit(q);
                (
                    l,
                    if q.is_negative() {
                        Prec::Unary
                    } else {
                        Prec::Atom
                    },
                )
            }
            Inst::Add(..) | Inst::Sub(..) if self.fuse[r.index()].is_some() => {
                let (m, c, neg_m, neg_c) = self.fuse[r.index()].expect("fused");
                let Inst::Mul(x, y) = self.prog.insts[m.index()] else {
                    unreachable!("a fused product is a multiplication")
                };
                let x = if neg_m {
                    let x = self.operand(x, Prec::Unary);
                    quote!(-#x)
                } else {
                    self.expr(x).0
                };
                let (y, _) = self.expr(y);
                let c = if neg_c {
                    let c = self.operand(c, Prec::Unary);
                    quote!(-#c)
                } else {
                    self.expr(c).0
                };
                (quote!(::kernels::lanes::fma(#x, #y, #c)), Prec::Atom)
            }
            Inst::Add(a, b) => {
                let (a, b) = (self.operand(*a, Prec::Sum), self.operand(*b, Prec::Product));
                (quote!(#a + #b), Prec::Sum)
            }
            Inst::Sub(a, b) => {
                let (a, b) = (self.operand(*a, Prec::Sum), self.operand(*b, Prec::Product));
                (quote!(#a - #b), Prec::Sum)
            }
            Inst::Mul(a, b) => {
                let (a, b) = (
                    self.operand(*a, Prec::Product),
                    self.operand(*b, Prec::Unary),
                );
                (quote!(#a * #b), Prec::Product)
            }
            Inst::Div(a, b) => {
                let (a, b) = (
                    self.operand(*a, Prec::Product),
                    self.operand(*b, Prec::Unary),
                );
                (quote!(#a / #b), Prec::Product)
            }
            Inst::Neg(a) => {
                let a = self.operand(*a, Prec::Unary);
                (quote!(-#a), Prec::Unary)
            }
            Inst::Sqrt(a) => {
                let a = self.operand(*a, Prec::Atom);
                (quote!(#a.sqrt()), Prec::Atom)
            }
            Inst::Powf(a, q) => {
                let a = self.operand(*a, Prec::Atom);
                let l = lit(q);
                (quote!(#a.powf(#l)), Prec::Atom)
            }
            Inst::Call(f, a) => {
                let a = self.operand(*a, Prec::Atom);
                let m = match f {
                    Func::Sin => quote!(sin),
                    Func::Cos => quote!(cos),
                    Func::Tan => quote!(tan),
                    Func::Exp => quote!(exp),
                    Func::Log => quote!(ln),
                };
                (quote!(#a.#m()), Prec::Atom)
            }
        }
    }
}

/// The additions to emit as fused multiply-adds ([`kernels::lanes::fma`]): `a ± x·y` and
/// `x·y ± a` where the product is used only there. With `dep` (a function that also has a
/// four-lane variant), only where the three operands all differ between lanes or all do not,
/// so that the scalar and four-lane kernels fuse the same operations.
fn fusions(
    prog: &Program,
    uses: &[u32],
    dep: Option<&[bool]>,
) -> Vec<Option<(Reg, Reg, bool, bool)>> {
    let product = |m: Reg, other: Reg| -> bool {
        let Inst::Mul(x, y) = prog.insts[m.index()] else {
            return false;
        };
        uses[m.index()] == 1
            && dep.is_none_or(|d| d[x.index()] == d[y.index()] && d[y.index()] == d[other.index()])
    };
    prog.insts
        .iter()
        .map(|inst| match *inst {
            Inst::Add(a, b) if product(b, a) => Some((b, a, false, false)),
            Inst::Add(a, b) if product(a, b) => Some((a, b, false, false)),
            Inst::Sub(a, b) if product(b, a) => Some((b, a, true, false)),
            Inst::Sub(a, b) if product(a, b) => Some((a, b, false, true)),
            _ => None,
        })
        .collect()
}

/// The four-lane value type of the `_x4` kernels.
fn lane_type() -> TokenStream {
    quote!(::kernels::lanes::F64x4)
}

/// The body of one function: `let` statements and the returned expression. With `lanes`
/// (for every register, whether it differs between lanes), the body of the four-lane variant:
/// returned values that are the same in every lane are splatted.
fn function_body(
    prog: &Program,
    f: &KernelFn,
    input_names: &[Ident],
    raw: bool,
    lanes: Option<&[bool]>,
    fuse_dep: Option<&[bool]>,
) -> TokenStream {
    let mut uses = prog.use_counts();
    // Outputs used at several positions of the result (symmetric fills) count each time.
    let mut fill_uses = vec![0u32; prog.outputs.len()];
    for fl in &f.fill {
        if let Fill::Value(i) | Fill::Neg(i) = fl {
            fill_uses[*i] += 1;
        }
    }
    for (i, r) in prog.outputs.iter().enumerate() {
        uses[r.index()] += fill_uses[i].saturating_sub(1);
    }
    let used_names: Vec<String> = input_names.iter().map(|i| i.to_string()).collect();
    let prefix = ["t", "tmp", "w", "v"]
        .into_iter()
        .find(|p| !used_names.iter().any(|n| n.starts_with(p)))
        .unwrap_or("tmp_");
    let names: Vec<Option<Ident>> = vec![None; prog.insts.len()];
    let mut lets = Vec::new();
    let mut next = 0usize;
    let fuse = if raw {
        vec![None; prog.insts.len()]
    } else {
        fusions(prog, &uses, fuse_dep)
    };
    let mut body = Body {
        prog,
        names,
        inputs: input_names.to_vec(),
        inline_all: raw,
        fuse,
    };
    for (i, inst) in prog.insts.iter().enumerate() {
        let named = match inst {
            Inst::Input(_) | Inst::Const(_) => false,
            _ if body.inline_all => prog.prelude[i] && uses[i] > 1,
            _ => uses[i] > 1,
        };
        if named {
            let (e, _) = body.def(Reg(i as u32));
            let n = format_ident!("{}{}", prefix, next);
            next += 1;
            lets.push(quote!(let #n = #e;));
            body.names[i] = Some(n);
        }
    }
    let value = |i: usize| -> TokenStream {
        let (e, _) = body.expr(prog.outputs[i]);
        e
    };
    let lane = lane_type();
    let fill_expr = |fl: &Fill| -> TokenStream {
        let e = match fl {
            Fill::Zero => quote!(0.0),
            Fill::Value(i) => value(*i),
            Fill::Neg(i) => {
                let e = body.operand(prog.outputs[*i], Prec::Unary);
                quote!(-#e)
            }
        };
        let scalar = match fl {
            Fill::Zero => true,
            Fill::Value(i) | Fill::Neg(i) => lanes.is_some_and(|v| !v[prog.outputs[*i].index()]),
        };
        match lanes {
            Some(_) if scalar => quote!(#lane::splat(#e)),
            _ => e,
        }
    };
    let result = match &f.shape {
        Shape::Bool(op) => {
            debug_assert!(lanes.is_none(), "no four-lane variant of a predicate");
            let a = body.operand(prog.outputs[0], Prec::Sum);
            let b = body.operand(prog.outputs[1], Prec::Sum);
            match op {
                Cmp::Lt => quote!(#a < #b),
                Cmp::Le => quote!(#a <= #b),
                Cmp::Gt => quote!(#a > #b),
                Cmp::Ge => quote!(#a >= #b),
            }
        }
        Shape::FirstOf(ops) => {
            let mut chain = quote!(::core::option::Option::None);
            for (i, op) in ops.iter().enumerate().rev() {
                let a = body.operand(prog.outputs[2 * i], Prec::Sum);
                let b = body.operand(prog.outputs[2 * i + 1], Prec::Sum);
                let cond = match op {
                    Cmp::Lt => quote!(#a < #b),
                    Cmp::Le => quote!(#a <= #b),
                    Cmp::Gt => quote!(#a > #b),
                    Cmp::Ge => quote!(#a >= #b),
                };
                let index = Literal::usize_unsuffixed(i);
                chain = quote! {
                    if #cond {
                        ::core::option::Option::Some(#index)
                    } else {
                        #chain
                    }
                };
            }
            chain
        }
        Shape::Pair(n) => {
            let first: Vec<TokenStream> = f.fill[..*n].iter().map(&fill_expr).collect();
            let second: Vec<TokenStream> = f.fill[*n..].iter().map(&fill_expr).collect();
            quote!(([#(#first),*], [#(#second),*]))
        }
        Shape::Array(dims) => nested(
            &dims[..],
            &f.fill.iter().map(&fill_expr).collect::<Vec<_>>(),
        ),
    };
    quote! {
        #(#lets)*
        #result
    }
}

fn nested(dims: &[usize], flat: &[TokenStream]) -> TokenStream {
    if dims.len() <= 1 {
        return quote!([#(#flat),*]);
    }
    let stride: usize = dims[1..].iter().product();
    let parts: Vec<TokenStream> = flat.chunks(stride).map(|c| nested(&dims[1..], c)).collect();
    quote!([#(#parts),*])
}

/// The nested array type `[[elem; d0]; d1]...` for `dims = [d0, d1, ...]`.
fn array_type(dims: &[usize], elem: &TokenStream) -> TokenStream {
    match dims.split_last() {
        None => elem.clone(),
        Some((last, rest)) => {
            let inner = array_type(rest, elem);
            let l = Literal::usize_unsuffixed(*last);
            quote!([#inner; #l])
        }
    }
}

/// Emits the kernel module items for a metric (without the file header).
pub fn emit_module(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    opts: &EmitOptions,
) -> Result<(TokenStream, EmitReport), CompileError> {
    let n = metric.coords.len();
    let camel = camel_case(&metric.name);
    let params_ty = format_ident!("{}Params", camel);
    let struct_ty = ident(&camel);
    let coord_names: Vec<String> = metric
        .coords
        .iter()
        .map(|&c| arena.symbol(c).name.clone())
        .collect();
    let param_names: Vec<String> = metric
        .params
        .iter()
        .map(|&p| arena.symbol(p).name.clone())
        .collect();
    let coord_idents: Vec<Ident> = coord_names.iter().map(|s| ident(s)).collect();
    let param_idents: Vec<Ident> = param_names.iter().map(|s| ident(s)).collect();
    let nl = Literal::usize_unsuffixed(n);
    let mut items = Vec::new();
    let mut report = EmitReport::default();

    let params_doc = format!(
        " Parameters of the `{}` metric ({}).",
        metric.name,
        if param_names.is_empty() {
            "none".to_string()
        } else {
            param_names.join(", ")
        }
    );
    if opts.raw {
        // The raw variants live beside the CSE'd module in the kernels crate and share its
        // parameter type, so benchmarks call both with the same value.
        let module = ident(&metric.name);
        items.push(quote! {
            pub use ::kernels::#module::#params_ty;

            /// A variable read the optimiser cannot merge with another read of it (a volatile
            /// load), so each expression tree is evaluated as written.
            #[inline(always)]
            fn opaque(v: &f64) -> f64 {
                // SAFETY: `v` is a valid, aligned reference to an initialised f64.
                unsafe { ::core::ptr::read_volatile(v) }
            }
        });
    } else {
        items.push(quote! {
            #[doc = #params_doc]
            #[derive(Clone, Copy, Debug, Default, PartialEq)]
            #[allow(non_snake_case)]
            pub struct #params_ty {
                #(pub #param_idents: f64,)*
            }
        });
    }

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
    if !opts.raw {
        items.push(quote! {
        #[doc = #coords_doc]
        pub const COORDINATES: [&str; #nl] = [#(#names_lits),*];
        /// Parameter names, in the order of the parameter struct's fields.
        pub const PARAMETERS: [&str; #np] = [#(#pnames_lits),*];
        #[doc = #chart_doc]
        pub const CHART: ::kernels::Chart = #chart;
        });
    }

    let opts_c = CseOptions {
        enable_cse: !opts.raw,
        refine_implicit: 0,
    };
    // The functions are compiled side by side (compilation only reads the arena).
    let arena_ref: &Arena = arena;
    let programs: Vec<Result<Program, CompileError>> = std::thread::scope(|scope| {
        let jobs: Vec<_> = kernels
            .functions
            .iter()
            .map(|f| {
                let inputs = kernels.inputs(metric, f);
                let opts_c = opts_c.clone();
                // The raw variant computes the expressions as derived.
                let roots = if opts_c.enable_cse {
                    &f.roots
                } else {
                    f.derived_roots()
                };
                scope.spawn(move || compile(arena_ref, roots, &inputs, &opts_c))
            })
            .collect();
        jobs.into_iter()
            .map(|j| j.join().expect("a compile thread panicked"))
            .collect()
    });
    for (f, prog) in kernels.functions.iter().zip(programs) {
        let inputs = kernels.inputs(metric, f);
        let prog = prog?;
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
        // The scalar function, then (for a function marked for lanes) its four-lane variant.
        for lanes in [false, true] {
            if lanes && (opts.raw || !f.lanes) {
                continue;
            }
            let elem = if lanes { lane_type() } else { quote!(f64) };
            let mut input_names: Vec<Ident> = coord_idents.clone();
            input_names.extend(param_idents.iter().cloned());
            let mut extra_args = Vec::new();
            let mut extra_binds = Vec::new();
            for e in &f.extra {
                let syms = &kernels
                    .extra_symbols
                    .iter()
                    .find(|(x, _)| x == e)
                    .expect("extra symbols")
                    .1;
                let names: Vec<Ident> =
                    syms.iter().map(|&s| ident(&arena.symbol(s).name)).collect();
                let arg = ident(e);
                extra_args.push(quote!(#arg: &[#elem; #nl]));
                extra_binds.push(quote!(let [#(#names),*] = *#arg;));
                input_names.extend(names);
            }
            // Inputs that differ between lanes: all but the parameters.
            let varying: Vec<bool> = (0..input_names.len())
                .map(|k| k < n || k >= n + param_idents.len())
                .collect();
            let dep = prog.depends_on(&varying);
            let lane_values = lanes.then_some(&dep[..]);
            let fuse_dep = f.lanes.then_some(&dep[..]);
            let body = function_body(&prog, f, &input_names, opts.raw, lane_values, fuse_dep);
            let ret = match &f.shape {
                Shape::Array(d) => array_type(&d.iter().rev().copied().collect::<Vec<_>>(), &elem),
                Shape::Pair(k) => {
                    let l = Literal::usize_unsuffixed(*k);
                    quote!(([#elem; #l], [#elem; #l]))
                }
                Shape::Bool(_) => quote!(bool),
                Shape::FirstOf(_) => quote!(::core::option::Option<usize>),
            };
            let (body_ops, prelude_ops) = prog.counts();
            let doc = if lanes {
                format!(
                    " [`{}`] at four independent points at once, one per lane of \
                     `kernels::lanes::F64x4` (`x[a].0[l]` is coordinate `a` of point `l`): \
                     lane by lane the same operations in the same order, so the same bits. \
                     The coordinates and vectors are lane values, the parameters scalars.",
                    f.name
                )
            } else {
                format!(
                    " {} Computes {} independent component(s) in {} operations (plus {} in the prelude).",
                    f.doc,
                    f.components(arena),
                    body_ops.total(),
                    prelude_ops.total()
                )
            };
            let name = if lanes {
                ident(&format!("{}_x4", f.name))
            } else {
                ident(f.name)
            };
            let p_bind = if param_idents.is_empty() {
                quote!(let _ = params;)
            } else {
                quote!(let #params_ty { #(#param_idents),* } = *params;)
            };
            // A four-lane kernel is always inlined, so that it is compiled for its caller's
            // instruction set (the renderer's AVX2 loop) and vectorised together with it.
            let inline = if lanes {
                quote!(#[inline(always)])
            } else {
                quote!(#[inline])
            };
            items.push(quote! {
                #[doc = #doc]
                #inline
                #[allow(unused_variables, non_snake_case, clippy::all)]
                pub fn #name(x: &[#elem; #nl], params: &#params_ty #(, #extra_args)*) -> #ret {
                    #p_bind
                    #(#extra_binds)*
                    let [#(#coord_idents),*] = *x;
                    #body
                }
            });
        }
    }

    if !opts.raw {
        let ri = &kernels.riemann_basis.independent;
        let rows: Vec<TokenStream> = ri
            .iter()
            .map(|ix| {
                let ls = ix.iter().map(|&i| Literal::usize_unsuffixed(i));
                quote!([#(#ls),*])
            })
            .collect();
        let count = Literal::usize_unsuffixed(ri.len());
        items.push(quote! {
            /// Index tuples `(a, b, c, d)` of the independent `R_abcd` returned by [`riemann`].
            pub const RIEMANN_INDICES: [[usize; 4]; #count] = [#(#rows),*];
        });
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
        items.push(quote! {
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
        });
    }
    let _ = &opts.source_name;
    Ok((quote!(#(#items)*), report))
}

/// The whole generated file: header comment and the formatted module.
pub fn emit_file(
    arena: &Arena,
    metric: &Metric,
    kernels: &Kernels,
    opts: &EmitOptions,
) -> Result<(String, EmitReport), CompileError> {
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
