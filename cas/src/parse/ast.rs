//! Syntax tree of a `.metric` file, as written by [`super::parse`].
//!
//! Invariant: the tree mirrors the source, nothing is resolved. Names are not checked against
//! declarations, numbers keep their literal text, and every node a later stage may complain
//! about carries the [`Span`] of the text it came from. The only decision the parser takes is
//! how to split identifiers such as `l_a` into a tensor name and index letters (see
//! [`super`]).
//!
//! Sums and products are n-ary and keep their operators in source order: `a / b c` is
//! `Product [(Mul, a), (Div, b), (Mul, c)]`, read left to right as `(a / b) * c`.

use std::fmt;

pub use crate::source::Span;

/// A whole `.metric` file: its statements in source order.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricFile {
    /// The statements, in the order they appear.
    pub statements: Vec<Statement>,
}

/// One statement (one line, plus an indented `such that` continuation line for `let`).
#[derive(Clone, Debug, PartialEq)]
pub struct Statement {
    /// What the statement says.
    pub kind: StatementKind,
    /// From the statement's first token to its last.
    pub span: Span,
}

/// The statements of the language.
#[derive(Clone, Debug, PartialEq)]
pub enum StatementKind {
    /// `metric NAME`.
    Metric {
        /// The metric's name.
        name: Ident,
    },
    /// `coordinates t x y z` (at least one name).
    Coordinates {
        /// The coordinate names, in order.
        names: Vec<Ident>,
    },
    /// `parameters M a` (possibly none).
    Parameters {
        /// The parameter names, in order.
        names: Vec<Ident>,
    },
    /// `function f(r, theta)`: an opaque function of the listed arguments.
    Function {
        /// The function's name.
        name: Ident,
        /// Its arguments (normally coordinate names), in order.
        args: Vec<Ident>,
    },
    /// `let NAME = EXPR` or `let NAME_ab = EXPR`, optionally with `such that LHS = RHS`.
    Let {
        /// The defined name (for a tensor, without its indices: `l` for `let l_a = ...`).
        name: Ident,
        /// The indices on the left-hand side; empty for a scalar.
        indices: Vec<Index>,
        /// The defining expression.
        value: Expr,
        /// The `such that LHS = RHS` condition, if any.
        such_that: Option<(Expr, Expr)>,
    },
    /// `g[t,phi] = EXPR`: one component of a tensor, named by coordinates or integers.
    Component {
        /// The tensor (`g`).
        tensor: Ident,
        /// The component's indices, in order.
        components: Vec<ComponentIndex>,
        /// The component's value.
        value: Expr,
    },
    /// `g_ab = EXPR`: a tensor given by an index formula.
    IndexFormula {
        /// The tensor, without its indices.
        tensor: Ident,
        /// The indices on the left-hand side.
        indices: Vec<Index>,
        /// The formula.
        value: Expr,
    },
    /// `capture LHS CMP RHS`: when a ray counts as captured.
    Capture {
        /// Left side of the comparison.
        lhs: Expr,
        /// The comparison.
        op: CmpOp,
        /// Right side of the comparison.
        rhs: Expr,
    },
    /// `chart NAME`: how the coordinates map to the renderer's scene (`cartesian` or
    /// `spherical`; checked when lowering).
    Chart {
        /// The chart's name.
        name: Ident,
    },
    /// `escape LHS CMP RHS`: when a ray counts as escaped (any number of them).
    Escape {
        /// Left side of the comparison.
        lhs: Expr,
        /// The comparison.
        op: CmpOp,
        /// Right side of the comparison.
        rhs: Expr,
    },
}

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Ident {
    /// The name (ASCII letters, digits and `_`).
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

/// A number literal as written (`2`, `0.5`, `1e-3`), with its span. Never signed: `-2` is
/// [`Expr::Neg`] of `2`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Number {
    /// The literal text: digits, optionally `.` and digits, optionally `e`/`E`, a sign and digits.
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

/// One abstract index letter: the `b` of `T^a_bc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Index {
    /// The letter (an ASCII letter).
    pub letter: char,
    /// `true` for an upper (contravariant, `^a`) index, `false` for a lower one (`_a`).
    pub upper: bool,
    /// Where the letter was written.
    pub span: Span,
}

/// One entry of a component assignment's brackets: `g[t, 0]`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum ComponentIndex {
    /// A coordinate name.
    Coordinate(Ident),
    /// A non-negative integer (position in the coordinate list, as written).
    Integer(Number),
}

impl ComponentIndex {
    /// Where the entry was written.
    pub fn span(&self) -> Span {
        match self {
            ComponentIndex::Coordinate(i) => i.span,
            ComponentIndex::Integer(n) => n.span,
        }
    }
}

/// `<`, `<=`, `>` or `>=` in `capture` and `escape`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl CmpOp {
    /// The operator as written.
    pub fn as_str(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

/// The operator in front of a term of an [`Expr::Sum`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AddOp {
    /// `+` (also used for the first term).
    Add,
    /// `-`
    Sub,
}

/// The operator in front of a factor of an [`Expr::Product`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MulOp {
    /// `*` or juxtaposition (also used for the first factor).
    Mul,
    /// `/`: divides by this one factor only.
    Div,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number literal.
    Number(Number),
    /// A plain name: coordinate, parameter, scalar `let`, or anything else; resolved later.
    Name(Ident),
    /// A tensor with abstract indices: `eta_ab`, `g^ad`, `T^a_bc` (indices in written order).
    Tensor {
        /// The tensor's name, without indices.
        name: Ident,
        /// The indices, in written order.
        indices: Vec<Index>,
        /// The name and all its indices.
        span: Span,
    },
    /// `func(arg, ...)`, written with no space before `(`; any name is accepted here.
    Call {
        /// The function's name.
        func: String,
        /// Where the function's name was written.
        func_span: Span,
        /// The arguments.
        args: Vec<Expr>,
        /// From the name to the closing `)`.
        span: Span,
    },
    /// A vector literal `[e1, e2, ...]` (at least one element).
    Vector {
        /// The elements.
        elements: Vec<Expr>,
        /// From `[` to `]`.
        span: Span,
    },
    /// Unary minus: `-x`.
    Neg {
        /// The negated expression.
        arg: Box<Expr>,
        /// From `-` to the end of the argument.
        span: Span,
    },
    /// `t1 + t2 - t3 ...`: at least two terms; the first one's operator is [`AddOp::Add`].
    Sum {
        /// The terms with their signs, in source order.
        terms: Vec<(AddOp, Expr)>,
        /// From the first term to the last.
        span: Span,
    },
    /// `f1 f2 * f3 / f4 ...`: at least two factors; the first one's operator is [`MulOp::Mul`].
    /// Evaluated left to right: each `/` divides by the one factor after it.
    Product {
        /// The factors with their operators, in source order.
        factors: Vec<(MulOp, Expr)>,
        /// From the first factor to the last.
        span: Span,
    },
    /// `base ^ exp` (right-associative; `-x^2` is `-(x^2)`).
    Pow {
        /// The base.
        base: Box<Expr>,
        /// The exponent (a number, `Neg` of a number, a parenthesised expression, ...).
        exp: Box<Expr>,
        /// From the base to the exponent.
        span: Span,
    },
    /// `d_b X`: the coordinate derivative ∂_b of the following factor.
    Deriv {
        /// The derivative's index (normally lower).
        index: Index,
        /// The differentiated factor.
        arg: Box<Expr>,
        /// From `d` to the end of the argument.
        span: Span,
    },
}

impl Expr {
    /// Where the expression was written (a parenthesised expression's span excludes the
    /// parentheses).
    pub fn span(&self) -> Span {
        match self {
            Expr::Number(n) => n.span,
            Expr::Name(i) => i.span,
            Expr::Tensor { span, .. }
            | Expr::Call { span, .. }
            | Expr::Vector { span, .. }
            | Expr::Neg { span, .. }
            | Expr::Sum { span, .. }
            | Expr::Product { span, .. }
            | Expr::Pow { span, .. }
            | Expr::Deriv { span, .. } => *span,
        }
    }
}

/// Writes index letters in groups: `^a_bc`.
fn write_indices(f: &mut fmt::Formatter<'_>, indices: &[Index]) -> fmt::Result {
    let mut position = None;
    for index in indices {
        if position != Some(index.upper) {
            f.write_str(if index.upper { "^" } else { "_" })?;
            position = Some(index.upper);
        }
        write!(f, "{}", index.letter)?;
    }
    Ok(())
}

/// Fully parenthesised infix, for tests and messages: `(eta_ab + (2 * H * l_a * l_b))`,
/// `(x ^ 2)`, `(-x)`, `(d_b g_dc)`, `sqrt(x)`, `[1, x]`.
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Number(n) => f.write_str(&n.text),
            Expr::Name(i) => f.write_str(&i.text),
            Expr::Tensor { name, indices, .. } => {
                f.write_str(&name.text)?;
                write_indices(f, indices)
            }
            Expr::Call { func, args, .. } => {
                write!(f, "{func}(")?;
                for (k, arg) in args.iter().enumerate() {
                    if k > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{arg}")?;
                }
                f.write_str(")")
            }
            Expr::Vector { elements, .. } => {
                f.write_str("[")?;
                for (k, e) in elements.iter().enumerate() {
                    if k > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{e}")?;
                }
                f.write_str("]")
            }
            Expr::Neg { arg, .. } => write!(f, "(-{arg})"),
            Expr::Sum { terms, .. } => {
                f.write_str("(")?;
                for (k, (op, term)) in terms.iter().enumerate() {
                    match (k, op) {
                        (0, AddOp::Add) => {}
                        (_, AddOp::Add) => f.write_str(" + ")?,
                        (0, AddOp::Sub) => f.write_str("- ")?,
                        (_, AddOp::Sub) => f.write_str(" - ")?,
                    }
                    write!(f, "{term}")?;
                }
                f.write_str(")")
            }
            Expr::Product { factors, .. } => {
                f.write_str("(")?;
                for (k, (op, factor)) in factors.iter().enumerate() {
                    match (k, op) {
                        (0, MulOp::Mul) => {}
                        (_, MulOp::Mul) => f.write_str(" * ")?,
                        (0, MulOp::Div) => f.write_str("1 / ")?,
                        (_, MulOp::Div) => f.write_str(" / ")?,
                    }
                    write!(f, "{factor}")?;
                }
                f.write_str(")")
            }
            Expr::Pow { base, exp, .. } => write!(f, "({base} ^ {exp})"),
            Expr::Deriv { index, arg, .. } => {
                f.write_str("(d")?;
                write_indices(f, std::slice::from_ref(index))?;
                write!(f, " {arg})")
            }
        }
    }
}
