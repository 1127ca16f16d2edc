//! Expressions of the file, read and expanded by the tensor layer: scalars, tensor
//! definitions, the metric's index formula and its Kerr-Schild structure.
//!
//! Invariant: every expression is checked by [`TensorExpr::from_ast`] against the heads
//! declared so far and expanded with their bound components; nothing here interprets indices.

use super::{err, LowerError, Lowerer, MAX_COMPONENTS};
use crate::expr::matrix::block_inverse;
use crate::expr::rational::Q;
use crate::expr::NodeId;
use crate::model::KerrSchild;
use crate::parse::ast::{Expr, Ident, Index, MulOp, Span};
use crate::tensor::{expand, Components, HeadSymmetry, Idx, Slot, TensorExpr, Tree};

/// `^a _b`, or `none`.
fn show_indices(v: &[(char, bool)]) -> String {
    if v.is_empty() {
        return "none".to_string();
    }
    v.iter()
        .map(|(c, u)| format!("{}{c}", if *u { '^' } else { '_' }))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Lowerer<'_> {
    /// An expression checked against the heads declared so far.
    fn checked(&mut self, e: &Expr) -> Option<TensorExpr> {
        match TensorExpr::from_ast(e, &self.ctx) {
            Ok(t) => Some(t),
            Err(e) => {
                self.errors.push(e.into());
                None
            }
        }
    }

    /// The components of a checked expression, slots in the order of its free indices.
    fn expanded(&mut self, t: &TensorExpr) -> Option<Components> {
        match expand(&mut self.arena, &self.ctx, &self.bindings, t) {
            Ok(c) => Some(c),
            Err(e) => {
                self.errors.push(e.into());
                None
            }
        }
    }

    /// A scalar expression (no free indices).
    pub(super) fn scalar(&mut self, e: &Expr) -> Option<NodeId> {
        let t = self.checked(e)?;
        if let Some(i) = t.free().first() {
            self.errors.push(err(
                i.span,
                format!("free index `{}` in a scalar expression", i.letter),
            ));
            return None;
        }
        let value = self.expanded(&t)?.data[0];
        self.no_zero_divisor(e, &[value]).then_some(value)
    }

    /// Whether `values`, lowered from `e`, divide by nothing that is exactly zero; if they do,
    /// records a located error at the innermost divisor (or base of a negative power) of `e`
    /// that is exactly zero.
    fn no_zero_divisor(&mut self, e: &Expr, values: &[NodeId]) -> bool {
        if !self.arena.divides_by_zero(values) {
            return true;
        }
        let span = self.zero_divisor(e).unwrap_or_else(|| e.span());
        self.errors.push(LowerError::ZeroDivision { span });
        false
    }

    /// The innermost divisor of `e` (a `/` operand, or the base of a negative power) whose
    /// value is exactly zero. Only called for expressions that divide by zero, so the extra
    /// nodes it makes do not touch the common case.
    fn zero_divisor(&mut self, e: &Expr) -> Option<Span> {
        let children: Vec<&Expr> = match e {
            Expr::Number(_) | Expr::Name(_) | Expr::Tensor { .. } => vec![],
            Expr::Call { args, .. } => args.iter().collect(),
            Expr::Vector { elements, .. } => elements.iter().collect(),
            Expr::Neg { arg, .. } | Expr::Deriv { arg, .. } => vec![&**arg],
            Expr::Sum { terms, .. } => terms.iter().map(|(_, t)| t).collect(),
            Expr::Product { factors, .. } => factors.iter().map(|(_, f)| f).collect(),
            Expr::Pow { base, exp, .. } => vec![&**base, &**exp],
        };
        if let Some(span) = children.into_iter().find_map(|c| self.zero_divisor(c)) {
            return Some(span);
        }
        let divisors: Vec<&Expr> = match e {
            Expr::Product { factors, .. } => factors
                .iter()
                .filter(|(op, _)| *op == MulOp::Div)
                .map(|(_, f)| f)
                .collect(),
            Expr::Pow { base, exp, .. }
                if self.exact_value(exp).is_some_and(|q| q.is_negative()) =>
            {
                vec![&**base]
            }
            _ => vec![],
        };
        divisors
            .into_iter()
            .find(|d| self.exact_value(d).is_some_and(|q| q.is_zero()))
            .map(Expr::span)
    }

    /// The exact number a scalar expression is, if it is one (errors are not recorded).
    fn exact_value(&mut self, e: &Expr) -> Option<Q> {
        let t = TensorExpr::from_ast(e, &self.ctx).ok()?;
        if !t.free().is_empty() {
            return None;
        }
        let c = expand(&mut self.arena, &self.ctx, &self.bindings, &t).ok()?;
        self.arena.as_num(c.data[0]).cloned()
    }

    /// The left-hand side's indices with their kind.
    fn lhs_indices(&mut self, lhs: &[Index]) -> Option<Vec<Idx>> {
        let mut out = Vec::with_capacity(lhs.len());
        for i in lhs {
            let Some(kind) = self.ctx.kind_of(i.letter) else {
                self.errors.push(err(
                    i.span,
                    format!(
                        "index `{}` before the `coordinates` statement; declare the coordinates first",
                        i.letter
                    ),
                ));
                return None;
            };
            out.push(Idx {
                letter: i.letter,
                upper: i.upper,
                kind,
                span: i.span,
            });
        }
        Some(out)
    }

    /// Explicit components (row-major in the order of `lhs`) of a value whose free indices
    /// must be `lhs`, and the checked expression (none for a vector literal).
    fn components(&mut self, lhs: &[Index], e: &Expr) -> Option<(Option<TensorExpr>, Vec<NodeId>)> {
        if let Expr::Vector { elements, span } = e {
            if lhs.len() != 1 {
                self.errors.push(err(
                    *span,
                    "a vector literal defines a tensor with one index",
                ));
                return None;
            }
            if elements.len() != self.n {
                self.errors.push(err(
                    *span,
                    format!(
                        "expected {} components (one per coordinate), found {}",
                        self.n,
                        elements.len()
                    ),
                ));
                return None;
            }
            let comps: Option<Vec<NodeId>> = elements.iter().map(|x| self.scalar(x)).collect();
            return Some((None, comps?));
        }
        let t = self.checked(e)?;
        let mut want: Vec<(char, bool)> = lhs.iter().map(|i| (i.letter, i.upper)).collect();
        let mut got: Vec<(char, bool)> = t.free().iter().map(Idx::key).collect();
        want.sort_unstable();
        got.sort_unstable();
        if want != got {
            self.errors.push(err(
                e.span(),
                format!(
                    "free indices {} on the right do not match {} on the left",
                    show_indices(&got),
                    show_indices(&want)
                ),
            ));
            return None;
        }
        if !matches!(self.n.checked_pow(lhs.len() as u32), Some(t) if t <= MAX_COMPONENTS) {
            self.errors.push(err(
                e.span(),
                format!("this tensor has more than {MAX_COMPONENTS} components"),
            ));
            return None;
        }
        let order = self.lhs_indices(lhs)?;
        let t = t.with_free_order(&order).ok()?;
        let c = self.expanded(&t)?;
        self.no_zero_divisor(e, &c.data)
            .then_some((Some(t), c.data))
    }

    /// `let NAME_ab = ...`: a tensor head with these slots and components.
    pub(super) fn tensor_let(&mut self, id: &Ident, indices: &[Index], value: &Expr) {
        let Some((_, comps)) = self.components(indices, value) else {
            return;
        };
        let Some(order) = self.lhs_indices(indices) else {
            return;
        };
        if !self.check_fresh(id) {
            return;
        }
        let slots: Vec<Slot> = order
            .iter()
            .map(|i| Slot {
                kind: i.kind,
                upper: i.upper,
            })
            .collect();
        let shape = vec![self.n; slots.len()];
        let upper = slots.iter().map(|s| s.upper).collect();
        let kind = crate::tensor::HeadKind::Field;
        match self
            .ctx
            .add_head(&id.text, slots, HeadSymmetry::none(), kind)
        {
            Ok(h) => self.bindings.set(h, Components::new(shape, upper, comps)),
            Err(e) => self.errors.push(err(id.span, e.message())),
        }
    }

    /// The metric's index formula: its components as a matrix, and its Kerr-Schild terms if it
    /// is written as a sum of them (empty otherwise).
    pub(super) fn metric_formula(
        &mut self,
        lhs: &[Index],
        e: &Expr,
    ) -> Option<(Vec<Vec<NodeId>>, Vec<KerrSchild>)> {
        let (t, comps) = self.components(lhs, e)?;
        let n = self.n;
        let m: Vec<Vec<NodeId>> = (0..n).map(|i| comps[i * n..(i + 1) * n].to_vec()).collect();
        let ks = t.and_then(|t| self.kerr_schild(&t)).unwrap_or_default();
        Some((m, ks))
    }

    /// Recognises `g_ab = F_ab + S_1 l_a l_b + S_2 m_a m_b + ...` (the constant term anywhere
    /// in the sum, the factors of each other term in any order) with `F` a constant tensor
    /// with a constant inverse: one [`KerrSchild`] per term, each with the same `F`.
    fn kerr_schild(&mut self, e: &TensorExpr) -> Option<Vec<KerrSchild>> {
        let Tree::Sum(terms) = e.tree() else {
            return None;
        };
        if terms.len() < 2 || terms.iter().any(|(sub, _)| *sub) {
            return None;
        }
        let n = self.n;
        let free = [e.free()[0].key(), e.free()[1].key()];
        // Each term as `(scalar factors, vector)` when it is `S v_a v_b`.
        let mut products = Vec::with_capacity(terms.len());
        for (_, term) in terms {
            let mut split = None;
            if let Tree::Product(factors) = term {
                // Exactly two factors carrying indices: one vector, with the formula's two
                // letters.
                let mut vecs = vec![];
                let mut scalars = vec![];
                for (div, f) in factors {
                    match f {
                        Tree::Atom { head, indices, .. } if indices.len() == 1 && !*div => {
                            vecs.push((*head, indices[0]))
                        }
                        _ => scalars.push((*div, f.clone())),
                    }
                }
                let letters = vecs.iter().map(|v| v.1.key()).collect::<Vec<_>>();
                if vecs.len() == 2
                    && vecs[0].0 == vecs[1].0
                    && (letters == free || letters == [free[1], free[0]])
                {
                    split = Some((scalars, vecs[0].0));
                }
            }
            products.push(split);
        }
        // Exactly one term is not of that form: the constant part.
        let mut flat_terms = products.iter().enumerate().filter(|(_, p)| p.is_none());
        let (flat_i, _) = flat_terms.next()?;
        if flat_terms.next().is_some() {
            return None;
        }
        let flat = TensorExpr::from_tree(terms[flat_i].1.clone(), &self.ctx).ok()?;
        let flat = flat.with_free_order(e.free()).ok()?;
        let flat_c = self.expanded(&flat)?.data;
        if flat_c.iter().any(|&c| self.arena.as_num(c).is_none()) {
            return None;
        }
        let flat: Vec<Vec<NodeId>> = (0..n)
            .map(|i| flat_c[i * n..(i + 1) * n].to_vec())
            .collect();
        // The flat part must be invertible for the shortcut to apply.
        let inv = block_inverse(&mut self.arena, &flat);
        if inv
            .iter()
            .flatten()
            .any(|&c| self.arena.as_num(c).is_none())
        {
            return None;
        }
        let mut out = Vec::with_capacity(terms.len() - 1);
        for (scalars, head) in products.into_iter().flatten() {
            let scale = TensorExpr::from_tree(Tree::Product(scalars), &self.ctx).ok()?;
            if scale.rank() != 0 {
                return None;
            }
            let scale = self.expanded(&scale)?.data[0];
            let l = self.bindings.get(head)?.data.clone();
            out.push(KerrSchild {
                flat: flat.clone(),
                scale,
                l,
            });
        }
        Some(out)
    }
}
