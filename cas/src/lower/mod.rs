//! Lowering: from the syntax tree to symbols and expressions in an [`Arena`], checking names,
//! indices and the metric itself, with every error located in the source.
//!
//! Invariant: the lowering has no index notation of its own. Every name the file declares
//! becomes a head of one [`tensor::Context`](crate::tensor::Context) (coordinates, parameters,
//! definitions and functions as scalars, `let l_a = ...` as tensors) with its explicit
//! components in one [`Bindings`](crate::tensor::Bindings), and every expression is read by
//! [`TensorExpr::from_ast`](crate::tensor::TensorExpr::from_ast) and expanded by
//! [`tensor::expand`](crate::tensor::expand): the same index rules, summation and
//! differentiation as the curvature formulas of [`crate::derive`].
//!
//! A formula of the shape `g_ab = F_ab + S l_a l_b` with `F` constant is recorded as a
//! Kerr-Schild structure, so the inverse metric can use it.
//!
//! The statements are lowered in source order (a name is known from the statement that
//! declares it on), each by one step: [`names`] declares coordinates, parameters, functions
//! and scalar definitions, [`formulas`] reads expressions and tensors, [`metric`] collects the
//! metric's components, chart and conditions and checks the metric at the end.

pub mod error;
mod formulas;
mod metric;
mod names;

use crate::expr::{Arena, SymId};
use crate::model::Metric;
use crate::parse::ast::{MetricFile, Span, Statement, StatementKind};
use crate::tensor::{Bindings, Context};
pub use error::{LoadError, LowerError};
use indexmap::IndexMap;

/// A located error of this layer.
pub type Error = LowerError;

/// Most coordinates a chart may have (the metric's determinant is checked by cofactors).
pub const MAX_COORDINATES: usize = 6;

/// Most explicit components one indexed definition may expand to.
pub const MAX_COMPONENTS: usize = 4096;

fn err(span: Span, message: impl Into<String>) -> Error {
    LowerError::Invalid {
        span,
        message: message.into(),
    }
}

/// The result of lowering a metric file.
pub struct Lowered {
    /// The arena holding every expression.
    pub arena: Arena,
    /// The metric.
    pub metric: Metric,
}

/// The state of a lowering: the arena, the file's names as tensor heads with their
/// components, and the errors found so far.
struct Lowerer<'f> {
    arena: Arena,
    /// Every declared name as a head: scalars, the file's tensors, `eta` and `delta`.
    ctx: Context,
    /// The components of the file's heads, and the coordinates.
    bindings: Bindings,
    /// Number of coordinates (0 before the `coordinates` statement).
    n: usize,
    coords: Vec<SymId>,
    params: Vec<SymId>,
    /// The scalar names (coordinates, parameters, definitions, functions) in declaration order.
    scalars: IndexMap<String, SymId>,
    /// Where each declared name, scalar or tensor, was declared.
    declared: IndexMap<String, Span>,
    errors: Vec<Error>,
    /// What the statements have said about the metric so far.
    parts: metric::Parts<'f>,
}

/// Whether the statements after one may still be lowered.
enum Flow {
    Continue,
    Stop,
}

/// Lowers a parsed file. All errors found are returned together.
pub fn lower(file: &MetricFile) -> Result<Lowered, Vec<Error>> {
    let mut lw = Lowerer {
        arena: Arena::new(),
        ctx: Context::new(),
        bindings: Bindings::default(),
        n: 0,
        coords: vec![],
        params: vec![],
        scalars: IndexMap::new(),
        declared: IndexMap::new(),
        errors: vec![],
        parts: metric::Parts::default(),
    };
    for st in &file.statements {
        if let Flow::Stop = lw.statement(st) {
            return Err(lw.errors);
        }
    }
    lw.finish(file)
}

impl<'f> Lowerer<'f> {
    /// Lowers one statement.
    fn statement(&mut self, st: &'f Statement) -> Flow {
        match &st.kind {
            StatementKind::Metric { name } => self.metric_name(name),
            StatementKind::Coordinates { names } => return self.coordinates(st.span, names),
            StatementKind::Parameters { names } => self.parameters(names),
            StatementKind::Function { name, args } => self.function(name, args),
            StatementKind::Let {
                name,
                indices,
                value,
                such_that,
            } => self.let_statement(name, indices, value, such_that.as_ref()),
            StatementKind::Component {
                tensor,
                components,
                value,
            } => self.component(st.span, tensor, components, value),
            StatementKind::IndexFormula {
                tensor,
                indices,
                value,
            } => self.index_formula(st.span, tensor, indices, value),
            StatementKind::Capture { lhs, op, rhs } => {
                if let Some(c) = self.condition(lhs, *op, rhs) {
                    self.parts.capture = Some(c);
                }
            }
            StatementKind::Escape { lhs, op, rhs } => {
                if let Some(c) = self.condition(lhs, *op, rhs) {
                    self.parts.escape.push(c);
                }
            }
            StatementKind::Chart { name } => self.chart(name),
        }
        Flow::Continue
    }
}

/// Parses and lowers a metric file's text.
pub fn load(src: &str) -> Result<Lowered, Vec<LowerError>> {
    let file = crate::parse::parse(src)
        .map_err(|errs| errs.into_iter().map(LowerError::from).collect::<Vec<_>>())?;
    lower(&file)
}

/// Formats errors as `file:line:col: error: message`, the source line, and a caret.
pub fn render_errors(errors: &[LowerError], file_name: &str, src: &str) -> String {
    crate::source::render_all(errors, file_name, src)
}

/// Reads, parses and lowers a metric file.
pub fn load_file(path: &std::path::Path) -> Result<Lowered, LoadError> {
    let src = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    load(&src).map_err(|errors| LoadError::Invalid {
        file_name,
        src,
        errors,
    })
}
