//! Function bodies: a program printed as `let` statements and one returned expression.
//!
//! Invariant: the printed code performs the program's operations in the program's order. A
//! register used more than once is a `let`; one used once is inlined into its single use, with
//! parentheses exactly where the evaluation order needs them; an addition the optimiser chose
//! to fuse ([`crate::optimize::fma`]) is printed as one `::kernels::lanes::fma`.

use super::names::temporary_prefix;
use crate::derive::kernels::{Fill, KernelFn, Shape};
use crate::expr::rational::Q;
use crate::expr::Func;
use crate::model::Cmp;
use crate::optimize::fma::{self, Fma};
use crate::optimize::program::{Inst, Program, Reg};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

pub(super) fn lit(q: &Q) -> TokenStream {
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
    /// Additions emitted as one `fma`.
    fuse: Vec<Option<Fma>>,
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
                let Fma {
                    product: m,
                    addend: c,
                    neg_product: neg_m,
                    neg_addend: neg_c,
                } = self.fuse[r.index()].expect("fused");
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

/// The four-lane value type of the `_x4` kernels.
pub(super) fn lane_type() -> TokenStream {
    quote!(::kernels::lanes::F64x4)
}

/// The body of one function: `let` statements and the returned expression. With `lanes`
/// (for every register, whether it differs between lanes), the body of the four-lane variant:
/// returned values that are the same in every lane are splatted.
pub(super) fn function_body(
    prog: &Program,
    f: &KernelFn,
    input_names: &[Ident],
    raw: bool,
    lanes: Option<&[bool]>,
    fuse_dep: Option<&[bool]>,
) -> TokenStream {
    let uses = uses_with_fill(prog, f);
    let prefix = temporary_prefix(input_names);
    let names: Vec<Option<Ident>> = vec![None; prog.insts.len()];
    let mut lets = Vec::new();
    let mut next = 0usize;
    let fuse = if raw {
        vec![None; prog.insts.len()]
    } else {
        fma::select(prog, &uses, fuse_dep)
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
            comparison(*op, &a, &b)
        }
        Shape::FirstOf(ops) => {
            let mut chain = quote!(::core::option::Option::None);
            for (i, op) in ops.iter().enumerate().rev() {
                let a = body.operand(prog.outputs[2 * i], Prec::Sum);
                let b = body.operand(prog.outputs[2 * i + 1], Prec::Sum);
                let cond = comparison(*op, &a, &b);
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

/// How many times each register is used, counting an output once per position of the
/// result it fills (symmetric fills use one value at several positions).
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

/// `a op b` as a Rust comparison.
fn comparison(op: Cmp, a: &TokenStream, b: &TokenStream) -> TokenStream {
    match op {
        Cmp::Lt => quote!(#a < #b),
        Cmp::Le => quote!(#a <= #b),
        Cmp::Gt => quote!(#a > #b),
        Cmp::Ge => quote!(#a >= #b),
    }
}

/// A nested array literal of `flat` (row-major) with dimensions `dims`.
fn nested(dims: &[usize], flat: &[TokenStream]) -> TokenStream {
    if dims.len() <= 1 {
        return quote!([#(#flat),*]);
    }
    let stride: usize = dims[1..].iter().product();
    let parts: Vec<TokenStream> = flat.chunks(stride).map(|c| nested(&dims[1..], c)).collect();
    quote!([#(#parts),*])
}

/// The nested array type `[[elem; d0]; d1]...` for `dims = [d0, d1, ...]`.
pub(super) fn array_type(dims: &[usize], elem: &TokenStream) -> TokenStream {
    match dims.split_last() {
        None => elem.clone(),
        Some((last, rest)) => {
            let inner = array_type(rest, elem);
            let l = Literal::usize_unsuffixed(*last);
            quote!([#inner; #l])
        }
    }
}
