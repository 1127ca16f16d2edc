//! The metric: its components (given one by one or by an index formula), chart and
//! conditions, and the checks of the whole metric once every statement is lowered.
//!
//! Invariant: a lowered [`Metric`] has a name, coordinates, a symmetric `g` with a determinant
//! that is not identically zero, and a chart with the number of coordinates it needs.

use super::{err, Error, LowerError, Lowered, Lowerer};
use crate::expr::matrix::determinant;
use crate::expr::NodeId;
use crate::model::{Chart, Cmp, Condition, KerrSchild, Metric};
use crate::parse::ast::{CmpOp, ComponentIndex, Expr, Ident, Index, MetricFile, Span};
use indexmap::IndexMap;

/// What the statements have said about the metric so far.
#[derive(Default)]
pub(super) struct Parts<'f> {
    /// The `metric NAME`.
    pub name: Option<String>,
    /// The index formula's matrix and Kerr-Schild terms, and where it was given.
    pub formula: Option<(Vec<Vec<NodeId>>, Vec<KerrSchild>, Span)>,
    /// Components given one by one, `(i, j)` with `i <= j`.
    pub components: IndexMap<(usize, usize), (NodeId, Span)>,
    /// The first component statement.
    pub first_component: Option<Span>,
    /// The `capture` condition.
    pub capture: Option<Condition>,
    /// The `escape` conditions, in order.
    pub escape: Vec<Condition>,
    /// The `chart` statement.
    pub chart: Option<(Chart, &'f Ident)>,
}

/// The start of the file, where a missing statement is reported.
const FILE_START: Span = Span {
    start: 0,
    end: 0,
    line: 1,
    col: 1,
};

impl<'f> Lowerer<'f> {
    /// The chart position of a component index (`t` or `0`).
    fn component_index(&mut self, c: &ComponentIndex) -> Option<usize> {
        match c {
            ComponentIndex::Coordinate(id) => {
                let pos = self
                    .coords
                    .iter()
                    .position(|&s| self.arena.symbol(s).name == id.text);
                if pos.is_none() {
                    self.errors.push(err(
                        id.span,
                        format!(
                            "unknown coordinate `{}`; declared coordinates are {}",
                            id.text,
                            self.coord_list()
                        ),
                    ));
                }
                pos
            }
            ComponentIndex::Integer(num) => match num.text.parse::<usize>() {
                Ok(i) if i < self.n => Some(i),
                _ => {
                    self.errors.push(err(
                        num.span,
                        format!("component index {} out of range; the chart has {} coordinates (0 to {})", num.text, self.n, self.n.saturating_sub(1)),
                    ));
                    None
                }
            },
        }
    }

    /// `g[i,j] = value` (also sets `g[j,i]`).
    pub(super) fn component(
        &mut self,
        span: Span,
        tensor: &Ident,
        idx: &[ComponentIndex],
        value: &Expr,
    ) {
        if tensor.text != "g" {
            self.errors.push(err(
                tensor.span,
                format!(
                    "unknown tensor `{}`; components can be given for the metric `g`",
                    tensor.text
                ),
            ));
            return;
        }
        if self.parts.formula.is_some() {
            self.errors
                .push(err(span, "the metric is already given by an index formula"));
            return;
        }
        self.parts.first_component.get_or_insert(span);
        if idx.len() != 2 {
            self.errors.push(err(
                tensor.span,
                format!("`g` takes two component indices, found {}", idx.len()),
            ));
            return;
        }
        let (Some(i), Some(j)) = (self.component_index(&idx[0]), self.component_index(&idx[1]))
        else {
            return;
        };
        let Some(v) = self.scalar(value) else { return };
        let key = (i.min(j), i.max(j));
        if let Some((old, _)) = self.parts.components.get(&key) {
            if *old != v {
                self.errors.push(err(
                    span,
                    format!(
                        "component g[{},{}] given twice with different values",
                        self.arena.coordinate_name(i),
                        self.arena.coordinate_name(j)
                    ),
                ));
            }
            return;
        }
        self.parts.components.insert(key, (v, span));
    }

    /// `g_ab = value`.
    pub(super) fn index_formula(
        &mut self,
        span: Span,
        tensor: &Ident,
        indices: &[Index],
        value: &Expr,
    ) {
        if tensor.text != "g" {
            self.errors.push(err(
                tensor.span,
                format!(
                    "unknown tensor `{0}` on the left; define tensors with `let {0}_... = ...`",
                    tensor.text
                ),
            ));
            return;
        }
        if self.parts.formula.is_some() || self.parts.first_component.is_some() {
            self.errors.push(LowerError::Duplicate {
                span,
                message: "the metric is given twice".into(),
            });
            return;
        }
        if indices.len() != 2
            || indices.iter().any(|i| i.upper)
            || indices[0].letter == indices[1].letter
        {
            self.errors.push(err(
                tensor.span,
                "the metric formula must have two different lower indices, as in `g_ab = ...`",
            ));
            return;
        }
        if let Some((m, ks)) = self.metric_formula(indices, value) {
            self.parts.formula = Some((m, ks, span));
        }
    }

    /// `capture` or `escape`: `lhs op rhs` over scalars.
    pub(super) fn condition(&mut self, lhs: &Expr, op: CmpOp, rhs: &Expr) -> Option<Condition> {
        let l = self.scalar(lhs)?;
        let r = self.scalar(rhs)?;
        let op = match op {
            CmpOp::Lt => Cmp::Lt,
            CmpOp::Le => Cmp::Le,
            CmpOp::Gt => Cmp::Gt,
            CmpOp::Ge => Cmp::Ge,
        };
        Some(Condition { lhs: l, op, rhs: r })
    }

    /// `chart cartesian` or `chart spherical`.
    pub(super) fn chart(&mut self, id: &'f Ident) {
        let c = match id.text.as_str() {
            "cartesian" => Chart::Cartesian,
            "spherical" => Chart::Spherical,
            other => {
                self.errors.push(err(
                    id.span,
                    format!("unknown chart `{other}`; expected `cartesian` or `spherical`"),
                ));
                return;
            }
        };
        if self.parts.chart.is_some() {
            self.errors.push(err(
                id.span,
                "a second `chart` statement; a metric has one chart",
            ));
        }
        self.parts.chart = Some((c, id));
    }

    /// After the last statement: the required statements, the chart, `g`, and the checks of
    /// the whole metric.
    pub(super) fn finish(mut self, file: &MetricFile) -> Result<Lowered, Vec<Error>> {
        self.check_required();
        let chart = self.resolve_chart();
        let end = file.statements.last().map(|s| s.span).unwrap_or_default();
        let Some((g, mut kerr_schild_sum, gspan)) = self.assemble_g(end) else {
            return Err(self.errors);
        };
        if !self.errors.is_empty() {
            return Err(self.errors);
        }
        self.check_symmetric(&g, gspan);
        self.check_nondegenerate(&g, gspan);
        if !self.errors.is_empty() {
            return Err(self.errors);
        }
        let kerr_schild = match kerr_schild_sum.len() {
            1 => kerr_schild_sum.pop(),
            _ => None,
        };
        let metric = Metric {
            name: self.parts.name.unwrap_or_default(),
            coords: self.coords,
            params: self.params,
            g,
            kerr_schild,
            kerr_schild_sum,
            capture: self.parts.capture,
            escape: self.parts.escape,
            chart,
            declared: self.declared,
            g_span: gspan,
        };
        Ok(Lowered {
            arena: self.arena,
            metric,
        })
    }

    /// `metric` and `coordinates` must be there.
    fn check_required(&mut self) {
        if self.parts.name.is_none() {
            self.errors.push(LowerError::Missing {
                span: FILE_START,
                message: "missing `metric NAME` statement".into(),
            });
        }
        if self.coords.is_empty() {
            self.errors.push(LowerError::Missing {
                span: FILE_START,
                message: "missing `coordinates` statement".into(),
            });
        }
    }

    /// The stated chart, checked against the coordinates, or the default for their names.
    fn resolve_chart(&mut self) -> Chart {
        let coord_names: Vec<String> = self
            .coords
            .iter()
            .map(|&c| self.arena.symbol(c).name.clone())
            .collect();
        let Some((c, id)) = self.parts.chart else {
            return Chart::default_for(&coord_names);
        };
        if !self.coords.is_empty() && self.coords.len() != 4 {
            let want = match c {
                Chart::Cartesian => "t, x, y, z",
                Chart::Spherical => "t, r, theta, phi",
            };
            self.errors.push(err(
                id.span,
                format!(
                    "`chart {}` needs 4 coordinates (time first, as in `{want}`); the metric has {}: {}",
                    c.name(),
                    coord_names.len(),
                    coord_names.join(", ")
                ),
            ));
        }
        c
    }

    /// `g` from the index formula or the components (zero where none was given), with its
    /// Kerr-Schild structure and where it was given; `None` (with an error unless there are
    /// others) when the file gives no metric.
    fn assemble_g(&mut self, end: Span) -> Option<(Vec<Vec<NodeId>>, Vec<KerrSchild>, Span)> {
        if let Some(f) = self.parts.formula.take() {
            return Some(f);
        }
        if self.parts.components.is_empty() {
            if self.errors.is_empty() {
                self.errors.push(err(
                    end,
                    "no metric given; write `g_ab = ...` or components `g[t,t] = ...`",
                ));
            }
            return None;
        }
        let n = self.n;
        let zero = self.arena.int(0);
        let mut m = vec![vec![zero; n]; n];
        for (&(i, j), &(v, _)) in &self.parts.components {
            m[i][j] = v;
            m[j][i] = v;
        }
        Some((m, Vec::new(), self.parts.first_component.unwrap_or(end)))
    }

    fn check_symmetric(&mut self, g: &[Vec<NodeId>], gspan: Span) {
        let n = g.len();
        for i in 0..n {
            for j in i + 1..n {
                if g[i][j] != g[j][i] {
                    self.errors.push(err(
                        gspan,
                        format!(
                            "the metric is not symmetric: g[{0},{1}] differs from g[{1},{0}]",
                            self.arena.coordinate_name(i),
                            self.arena.coordinate_name(j)
                        ),
                    ));
                }
            }
        }
    }

    fn check_nondegenerate(&mut self, g: &[Vec<NodeId>], gspan: Span) {
        let det = determinant(&mut self.arena, g);
        if self.arena.is_zero(det) {
            self.errors.push(err(
                gspan,
                "the metric is degenerate: its determinant is identically zero",
            ));
        }
    }
}
