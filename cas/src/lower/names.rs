//! Declarations: the metric's name, coordinates, parameters, functions and definitions.
//!
//! Invariant: a name is declared at most once, is not reserved, and from its declaration on is
//! both an arena symbol (for scalars) and a head of the lowering's context with its
//! components bound, so that expressions after it can use it.

use super::{err, Flow, LowerError, Lowerer, MAX_COORDINATES};
use crate::expr::{SymId, SymKind};
use crate::parse::ast::{Expr, Ident, Index, Span};
use crate::tensor::{Components, HeadKind, HeadSymmetry, Role};

/// Names that the language gives a meaning to.
const RESERVED: [&str; 11] = [
    "eta", "delta", "g", "d", "sqrt", "sin", "cos", "tan", "exp", "log", "pi",
];

/// The letters that are index letters.
const INDEX_LETTERS: &str = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";

impl Lowerer<'_> {
    /// The coordinate names, comma-separated (`none` before any).
    pub(super) fn coord_list(&self) -> String {
        let v: Vec<String> = self
            .coords
            .iter()
            .map(|&c| self.arena.symbol(c).name.clone())
            .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    }

    /// Checks that `id` may be declared, and records where it is.
    pub(super) fn check_fresh(&mut self, id: &Ident) -> bool {
        if RESERVED.contains(&id.text.as_str()) {
            self.errors.push(err(
                id.span,
                format!("`{}` is reserved and cannot be declared", id.text),
            ));
            return false;
        }
        if self.declared.contains_key(&id.text) {
            self.errors.push(LowerError::Duplicate {
                span: id.span,
                message: format!("`{}` is already declared", id.text),
            });
            return false;
        }
        self.declared.insert(id.text.clone(), id.span);
        true
    }

    /// Declares a fresh scalar: its arena symbol, and a head of kind `head` whose component is
    /// the symbol.
    fn declare_scalar(&mut self, id: &Ident, kind: SymKind, head: HeadKind) -> SymId {
        let s = self.arena.new_symbol(id.text.clone(), kind);
        self.scalars.insert(id.text.clone(), s);
        match self
            .ctx
            .add_head(&id.text, vec![], HeadSymmetry::none(), head)
        {
            Ok(h) => self.bindings.set(h, Components::scalar(self.arena.sym(s))),
            Err(e) => self.errors.push(err(id.span, e.message())),
        }
        s
    }

    pub(super) fn metric_name(&mut self, id: &Ident) {
        if self.parts.name.is_some() {
            self.errors.push(err(
                id.span,
                "a second `metric` statement; a file defines one metric",
            ));
        }
        self.parts.name = Some(id.text.clone());
    }

    /// `coordinates ...`: the coordinate symbols, and the index kind whose values they are.
    pub(super) fn coordinates(&mut self, span: Span, names: &[Ident]) -> Flow {
        if !self.coords.is_empty() {
            self.errors.push(LowerError::Duplicate {
                span,
                message: "coordinates declared twice".into(),
            });
            return Flow::Continue;
        }
        for (i, id) in names.iter().enumerate() {
            if self.check_fresh(id) {
                let s = self.declare_scalar(id, SymKind::Coord(i), HeadKind::Field);
                self.coords.push(s);
            }
        }
        self.n = self.coords.len();
        if self.n > MAX_COORDINATES {
            self.errors.push(err(
                names[MAX_COORDINATES].span,
                format!(
                    "at most {MAX_COORDINATES} coordinates are supported, found {}",
                    self.n
                ),
            ));
            return Flow::Stop;
        }
        self.bindings.coords = self.coords.clone();
        if self.n > 0 {
            let kind = self.ctx.add_kind(
                "spacetime",
                self.n,
                INDEX_LETTERS,
                Role::Spacetime,
                Some((0..self.n).collect()),
            );
            if let Err(e) = kind {
                self.errors.push(err(span, e.message()));
            }
        }
        Flow::Continue
    }

    pub(super) fn parameters(&mut self, names: &[Ident]) {
        for id in names {
            if self.check_fresh(id) {
                let s = self.declare_scalar(id, SymKind::Param, HeadKind::Constant);
                self.params.push(s);
            }
        }
    }

    /// `function f(r, theta)`: an opaque function of the listed coordinates.
    pub(super) fn function(&mut self, id: &Ident, args: &[Ident]) {
        let mut deps = vec![];
        for a in args {
            match self
                .coords
                .iter()
                .position(|&c| self.arena.symbol(c).name == a.text)
            {
                Some(i) => deps.push(i),
                None => self.errors.push(err(
                    a.span,
                    format!(
                        "unknown coordinate `{}` in the arguments of `{}`; declared coordinates are {}",
                        a.text,
                        id.text,
                        self.coord_list()
                    ),
                )),
            }
        }
        if !self.check_fresh(id) {
            return;
        }
        let orders = vec![0; deps.len()];
        let kind = SymKind::Opaque {
            // `base` must be the symbol itself: the one `declare_scalar` creates next.
            base: SymId(self.arena.symbols().len() as u32),
            deps,
            orders,
        };
        let s = self.declare_scalar(id, kind, HeadKind::Function);
        debug_assert!(
            matches!(self.arena.symbol(s).kind, SymKind::Opaque { base, .. } if base == s)
        );
    }

    /// `let NAME = ...` (with an optional `such that`) or `let NAME_ab = ...`.
    pub(super) fn let_statement(
        &mut self,
        id: &Ident,
        indices: &[Index],
        value: &Expr,
        such_that: Option<&(Expr, Expr)>,
    ) {
        if !indices.is_empty() {
            if let Some((lhs, _)) = such_that {
                self.errors.push(err(
                    lhs.span(),
                    "`such that` applies to scalar definitions only",
                ));
                return;
            }
            return self.tensor_let(id, indices, value);
        }
        let value = self.scalar(value);
        if !self.check_fresh(id) {
            return;
        }
        let Some(v) = value else {
            // The value's error is recorded; the name is still declared (as zero, which no
            // kernel will see: the file does not load), so that its uses add no errors of
            // their own.
            let zero = self.arena.int(0);
            let kind = SymKind::Def {
                value: zero,
                relation: None,
            };
            self.declare_scalar(id, kind, HeadKind::Field);
            return;
        };
        let kind = SymKind::Def {
            value: v,
            relation: None,
        };
        let s = self.declare_scalar(id, kind, HeadKind::Field);
        if let Some((lhs, rhs)) = such_that {
            self.such_that(id, s, v, lhs, rhs);
        }
    }

    /// Attaches the implicit relation `lhs = rhs` to the definition `s`.
    fn such_that(
        &mut self,
        id: &Ident,
        s: SymId,
        value: crate::expr::NodeId,
        lhs: &Expr,
        rhs: &Expr,
    ) {
        let (Some(l), Some(r)) = (self.scalar(lhs), self.scalar(rhs)) else {
            return;
        };
        let rel = self.arena.sub(l, r);
        if !self.arena.depends_on(rel, s) {
            self.errors.push(err(
                lhs.span(),
                format!("the relation after `such that` must involve `{}`", id.text),
            ));
            return;
        }
        self.arena.set_symbol_kind(
            s,
            SymKind::Def {
                value,
                relation: Some(rel),
            },
        );
        self.arena.implicit(s);
    }
}
