//! Lowering: from the syntax tree to symbols and expressions in an [`Arena`], checking names,
//! indices and the metric itself, with every error located in the source.
//!
//! Index formulas are expanded into explicit components: each free index takes every value,
//! and an index repeated once up and once down (or any repeated index of `eta`/`delta`-style
//! flat contractions written in lower position on both sides is rejected) is summed over.
//! A formula of the shape `g_ab = F_ab + S l_a l_b` with `F` constant is recorded as a
//! Kerr-Schild structure, so the inverse metric can use it.

use crate::expr::matrix::{block_inverse, determinant};
use crate::expr::rational::Q;
use crate::expr::{Arena, Func, NodeId, SymId, SymKind};
use crate::model::{Chart, Cmp, Condition, KerrSchild, Metric};
use crate::parse::ast::{
    AddOp, CmpOp, ComponentIndex, Expr, Ident, Index, MetricFile, MulOp, Span, StatementKind,
};
use crate::parse::ParseError;
use indexmap::IndexMap;

/// A located error (the same shape as a syntax error).
pub type Error = ParseError;

/// Most coordinates a chart may have (the metric's determinant is checked by cofactors).
pub const MAX_COORDINATES: usize = 6;

/// Most explicit components one indexed definition may expand to.
pub const MAX_COMPONENTS: usize = 4096;

fn err(span: Span, message: impl Into<String>) -> Error {
    ParseError {
        span,
        message: message.into(),
    }
}

/// A tensor known to the lowering: index positions and explicit components (row-major).
#[derive(Clone, Debug)]
struct TensorDef {
    upper: Vec<bool>,
    comps: Vec<NodeId>,
}

/// What a name refers to.
#[derive(Clone, Copy, Debug)]
enum Name {
    Sym(SymId),
}

struct Lowerer {
    arena: Arena,
    n: usize,
    coords: Vec<SymId>,
    params: Vec<SymId>,
    names: IndexMap<String, Name>,
    declared: IndexMap<String, Span>,
    tensors: IndexMap<String, TensorDef>,
    g_inv: Option<Vec<NodeId>>,
    errors: Vec<Error>,
}

/// The result of lowering a metric file.
pub struct Lowered {
    /// The arena holding every expression.
    pub arena: Arena,
    /// The metric.
    pub metric: Metric,
}

/// Lowers a parsed file. All errors found are returned together.
pub fn lower(file: &MetricFile) -> Result<Lowered, Vec<Error>> {
    let mut lw = Lowerer {
        arena: Arena::new(),
        n: 0,
        coords: vec![],
        params: vec![],
        names: IndexMap::new(),
        declared: IndexMap::new(),
        tensors: IndexMap::new(),
        g_inv: None,
        errors: vec![],
    };
    let mut name: Option<String> = None;
    let mut g: Option<(Vec<Vec<NodeId>>, Option<KerrSchild>, Span)> = None;
    let mut components: IndexMap<(usize, usize), (NodeId, Span)> = IndexMap::new();
    let mut capture = None;
    let mut escape = Vec::new();
    let mut chart: Option<(Chart, &Ident)> = None;
    let mut first_component: Option<Span> = None;
    for st in &file.statements {
        match &st.kind {
            StatementKind::Metric { name: id } => {
                if name.is_some() {
                    lw.errors.push(err(
                        id.span,
                        "a second `metric` statement; a file defines one metric",
                    ));
                }
                name = Some(id.text.clone());
            }
            StatementKind::Coordinates { names } => {
                if !lw.coords.is_empty() {
                    lw.errors.push(err(st.span, "coordinates declared twice"));
                    continue;
                }
                for (i, id) in names.iter().enumerate() {
                    if lw.check_fresh(id) {
                        let s = lw.arena.new_symbol(id.text.clone(), SymKind::Coord(i));
                        lw.coords.push(s);
                        lw.names.insert(id.text.clone(), Name::Sym(s));
                    }
                }
                lw.n = lw.coords.len();
                if lw.n > MAX_COORDINATES {
                    lw.errors.push(err(
                        names[MAX_COORDINATES].span,
                        format!(
                            "at most {MAX_COORDINATES} coordinates are supported, found {}",
                            lw.n
                        ),
                    ));
                    return Err(lw.errors);
                }
            }
            StatementKind::Parameters { names } => {
                for id in names {
                    if lw.check_fresh(id) {
                        let s = lw.arena.new_symbol(id.text.clone(), SymKind::Param);
                        lw.params.push(s);
                        lw.names.insert(id.text.clone(), Name::Sym(s));
                    }
                }
            }
            StatementKind::Function { name: id, args } => {
                let mut deps = vec![];
                for a in args {
                    match lw.coords.iter().position(|&c| lw.arena.symbol(c).name == a.text) {
                        Some(i) => deps.push(i),
                        None => lw.errors.push(err(
                            a.span,
                            format!(
                                "unknown coordinate `{}` in the arguments of `{}`; declared coordinates are {}",
                                a.text,
                                id.text,
                                lw.coord_list()
                            ),
                        )),
                    }
                }
                if lw.check_fresh(id) {
                    let s = lw.arena.new_symbol(
                        id.text.clone(),
                        SymKind::Opaque {
                            base: SymId(lw.arena.symbols().len() as u32),
                            orders: vec![0; deps.len()],
                            deps,
                        },
                    );
                    // `base` must be the symbol itself.
                    if let SymKind::Opaque { deps, orders, .. } = lw.arena.symbol(s).kind.clone() {
                        lw.arena.set_symbol_kind(
                            s,
                            SymKind::Opaque {
                                base: s,
                                deps,
                                orders,
                            },
                        );
                    }
                    lw.names.insert(id.text.clone(), Name::Sym(s));
                }
            }
            StatementKind::Let {
                name: id,
                indices,
                value,
                such_that,
            } => lw.lower_let(id, indices, value, such_that.as_ref()),
            StatementKind::Component {
                tensor,
                components: idx,
                value,
            } => {
                if tensor.text != "g" {
                    lw.errors.push(err(
                        tensor.span,
                        format!(
                            "unknown tensor `{}`; components can be given for the metric `g`",
                            tensor.text
                        ),
                    ));
                    continue;
                }
                if g.is_some() {
                    lw.errors.push(err(
                        st.span,
                        "the metric is already given by an index formula",
                    ));
                    continue;
                }
                first_component.get_or_insert(st.span);
                if idx.len() != 2 {
                    lw.errors.push(err(
                        tensor.span,
                        format!("`g` takes two component indices, found {}", idx.len()),
                    ));
                    continue;
                }
                let (Some(i), Some(j)) = (lw.component_index(&idx[0]), lw.component_index(&idx[1]))
                else {
                    continue;
                };
                let Some(v) = lw.scalar(value) else { continue };
                let key = (i.min(j), i.max(j));
                if let Some((old, _)) = components.get(&key) {
                    if *old != v {
                        lw.errors.push(err(
                            st.span,
                            format!(
                                "component g[{},{}] given twice with different values",
                                lw.arena.coordinate_name(i),
                                lw.arena.coordinate_name(j)
                            ),
                        ));
                    }
                    continue;
                }
                components.insert(key, (v, st.span));
            }
            StatementKind::IndexFormula {
                tensor,
                indices,
                value,
            } => {
                if tensor.text != "g" {
                    lw.errors.push(err(
                        tensor.span,
                        format!("unknown tensor `{}` on the left; define tensors with `let {}_... = ...`", tensor.text, tensor.text),
                    ));
                    continue;
                }
                if g.is_some() || first_component.is_some() {
                    lw.errors.push(err(st.span, "the metric is given twice"));
                    continue;
                }
                if indices.len() != 2
                    || indices.iter().any(|i| i.upper)
                    || indices[0].letter == indices[1].letter
                {
                    lw.errors.push(err(
                        tensor.span,
                        "the metric formula must have two different lower indices, as in `g_ab = ...`",
                    ));
                    continue;
                }
                if let Some(comps) = lw.tensor_components(indices, value) {
                    let n = lw.n;
                    let m: Vec<Vec<NodeId>> =
                        (0..n).map(|i| comps[i * n..(i + 1) * n].to_vec()).collect();
                    let ks = lw.kerr_schild(indices, value);
                    g = Some((m, ks, st.span));
                }
            }
            StatementKind::Capture { lhs, op, rhs } => {
                if let Some(c) = lw.condition(lhs, *op, rhs) {
                    capture = Some(c);
                }
            }
            StatementKind::Escape { lhs, op, rhs } => {
                if let Some(c) = lw.condition(lhs, *op, rhs) {
                    escape.push(c);
                }
            }
            StatementKind::Chart { name: id } => {
                let c = match id.text.as_str() {
                    "cartesian" => Chart::Cartesian,
                    "spherical" => Chart::Spherical,
                    other => {
                        lw.errors.push(err(
                            id.span,
                            format!("unknown chart `{other}`; expected `cartesian` or `spherical`"),
                        ));
                        continue;
                    }
                };
                if chart.is_some() {
                    lw.errors.push(err(
                        id.span,
                        "a second `chart` statement; a metric has one chart",
                    ));
                }
                chart = Some((c, id));
            }
        }
    }
    let end = file.statements.last().map(|s| s.span).unwrap_or_default();
    if name.is_none() {
        lw.errors.push(err(
            Span {
                start: 0,
                end: 0,
                line: 1,
                col: 1,
            },
            "missing `metric NAME` statement",
        ));
    }
    if lw.coords.is_empty() {
        lw.errors.push(err(
            Span {
                start: 0,
                end: 0,
                line: 1,
                col: 1,
            },
            "missing `coordinates` statement",
        ));
    }
    let coord_names: Vec<String> = lw
        .coords
        .iter()
        .map(|&c| lw.arena.symbol(c).name.clone())
        .collect();
    let chart = match chart {
        None => Chart::default_for(&coord_names),
        Some((c, id)) => {
            if !lw.coords.is_empty() && lw.coords.len() != 4 {
                let want = match c {
                    Chart::Cartesian => "t, x, y, z",
                    Chart::Spherical => "t, r, theta, phi",
                };
                lw.errors.push(err(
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
    };
    let n = lw.n;
    let (g, kerr_schild, gspan) = match g {
        Some(x) => x,
        None if !components.is_empty() => {
            let zero = lw.arena.int(0);
            let mut m = vec![vec![zero; n]; n];
            for (&(i, j), &(v, _)) in &components {
                m[i][j] = v;
                m[j][i] = v;
            }
            (m, None, first_component.unwrap_or(end))
        }
        None => {
            if lw.errors.is_empty() {
                lw.errors.push(err(
                    end,
                    "no metric given; write `g_ab = ...` or components `g[t,t] = ...`",
                ));
            }
            return Err(lw.errors);
        }
    };
    if !lw.errors.is_empty() {
        return Err(lw.errors);
    }
    for i in 0..n {
        for j in i + 1..n {
            if g[i][j] != g[j][i] {
                lw.errors.push(err(
                    gspan,
                    format!(
                        "the metric is not symmetric: g[{0},{1}] differs from g[{1},{0}]",
                        lw.arena.coordinate_name(i),
                        lw.arena.coordinate_name(j)
                    ),
                ));
            }
        }
    }
    let det = determinant(&mut lw.arena, &g);
    if lw.arena.is_zero(det) {
        lw.errors.push(err(
            gspan,
            "the metric is degenerate: its determinant is identically zero",
        ));
    }
    if !lw.errors.is_empty() {
        return Err(lw.errors);
    }
    let metric = Metric {
        name: name.unwrap_or_default(),
        coords: lw.coords,
        params: lw.params,
        g,
        kerr_schild,
        capture,
        escape,
        chart,
        declared: lw.declared,
    };
    Ok(Lowered {
        arena: lw.arena,
        metric,
    })
}

impl Lowerer {
    fn coord_list(&self) -> String {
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

    fn check_fresh(&mut self, id: &Ident) -> bool {
        let reserved = [
            "eta", "delta", "g", "d", "sqrt", "sin", "cos", "tan", "exp", "log", "pi",
        ];
        if reserved.contains(&id.text.as_str()) {
            self.errors.push(err(
                id.span,
                format!("`{}` is reserved and cannot be declared", id.text),
            ));
            return false;
        }
        if self.names.contains_key(&id.text) || self.tensors.contains_key(&id.text) {
            self.errors
                .push(err(id.span, format!("`{}` is already declared", id.text)));
            return false;
        }
        self.declared.insert(id.text.clone(), id.span);
        true
    }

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

    fn lower_let(
        &mut self,
        id: &Ident,
        indices: &[Index],
        value: &Expr,
        such_that: Option<&(Expr, Expr)>,
    ) {
        if indices.is_empty() {
            let Some(v) = self.scalar(value) else { return };
            if !self.check_fresh(id) {
                return;
            }
            let s = self.arena.new_symbol(
                id.text.clone(),
                SymKind::Def {
                    value: v,
                    relation: None,
                },
            );
            self.names.insert(id.text.clone(), Name::Sym(s));
            if let Some((lhs, rhs)) = such_that {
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
                        value: v,
                        relation: Some(rel),
                    },
                );
                self.arena.implicit(s);
            }
            return;
        }
        if let Some((lhs, _)) = such_that {
            self.errors.push(err(
                lhs.span(),
                "`such that` applies to scalar definitions only",
            ));
            return;
        }
        if let Some(c) = self.tensor_components(indices, value) {
            if self.check_fresh(id) {
                self.tensors.insert(
                    id.text.clone(),
                    TensorDef {
                        upper: indices.iter().map(|i| i.upper).collect(),
                        comps: c,
                    },
                );
            }
        }
    }

    fn condition(&mut self, lhs: &Expr, op: CmpOp, rhs: &Expr) -> Option<Condition> {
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

    /// A scalar expression (no free indices).
    fn scalar(&mut self, e: &Expr) -> Option<NodeId> {
        let free = self.free(e)?;
        if let Some(i) = free.first() {
            self.errors.push(err(
                i.span,
                format!("free index `{}` in a scalar expression", i.letter),
            ));
            return None;
        }
        self.value(e, &mut IndexMap::new())
    }

    /// Explicit components of an indexed expression whose free indices must be `lhs`.
    fn tensor_components(&mut self, lhs: &[Index], e: &Expr) -> Option<Vec<NodeId>> {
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
            return elements.iter().map(|x| self.scalar(x)).collect();
        }
        let free = self.free(e)?;
        let want: Vec<(char, bool)> = {
            let mut v: Vec<(char, bool)> = lhs.iter().map(|i| (i.letter, i.upper)).collect();
            v.sort();
            v
        };
        let mut got: Vec<(char, bool)> = free.iter().map(|i| (i.letter, i.upper)).collect();
        got.sort();
        if want != got {
            let show = |v: &[(char, bool)]| {
                if v.is_empty() {
                    "none".to_string()
                } else {
                    v.iter()
                        .map(|(c, u)| format!("{}{c}", if *u { '^' } else { '_' }))
                        .collect::<Vec<_>>()
                        .join(" ")
                }
            };
            self.errors.push(err(
                e.span(),
                format!(
                    "free indices {} on the right do not match {} on the left",
                    show(&got),
                    show(&want)
                ),
            ));
            return None;
        }
        let n = self.n;
        let total = match n.checked_pow(lhs.len() as u32) {
            Some(t) if t <= MAX_COMPONENTS => t,
            _ => {
                self.errors.push(err(
                    e.span(),
                    format!("this tensor has more than {MAX_COMPONENTS} components"),
                ));
                return None;
            }
        };
        let mut out = Vec::with_capacity(total);
        for flat in 0..total {
            let mut asg = IndexMap::new();
            let mut rest = flat;
            for i in (0..lhs.len()).rev() {
                asg.insert(lhs[i].letter, rest % n);
                rest /= n;
            }
            out.push(self.value(e, &mut asg)?);
        }
        Some(out)
    }

    /// Free indices of an expression, checking index consistency.
    fn free(&mut self, e: &Expr) -> Option<Vec<Index>> {
        match e {
            Expr::Number(_) | Expr::Name(_) => Some(vec![]),
            Expr::Call { args, .. } => {
                for a in args {
                    let f = self.free(a)?;
                    if let Some(i) = f.first() {
                        self.errors.push(err(
                            i.span,
                            "functions take scalar arguments; this index is free",
                        ));
                        return None;
                    }
                }
                Some(vec![])
            }
            Expr::Vector { span, .. } => {
                self.errors.push(err(
                    *span,
                    "a vector literal can only be the whole value of `let NAME_a = [...]`",
                ));
                None
            }
            Expr::Tensor { indices, .. } => self.contract(vec![indices.clone()]),
            Expr::Neg { arg, .. } => self.free(arg),
            Expr::Pow { base, exp, .. } => {
                for x in [base, exp] {
                    let f = self.free(x)?;
                    if let Some(i) = f.first() {
                        self.errors.push(err(
                            i.span,
                            "a power takes scalar operands; this index is free",
                        ));
                        return None;
                    }
                }
                Some(vec![])
            }
            Expr::Sum { terms, .. } => {
                let mut first: Option<Vec<Index>> = None;
                for (_, t) in terms {
                    let mut f = self.free(t)?;
                    f.sort_by_key(|i| (i.letter, i.upper));
                    match &first {
                        None => first = Some(f),
                        Some(f0) => {
                            let a: Vec<_> = f0.iter().map(|i| (i.letter, i.upper)).collect();
                            let b: Vec<_> = f.iter().map(|i| (i.letter, i.upper)).collect();
                            if a != b {
                                self.errors.push(err(
                                    t.span(),
                                    "the terms of a sum must have the same free indices",
                                ));
                                return None;
                            }
                        }
                    }
                }
                first
            }
            Expr::Product { factors, .. } => {
                let mut groups = Vec::new();
                for (op, f) in factors {
                    let fi = self.free(f)?;
                    if *op == MulOp::Div && !fi.is_empty() {
                        self.errors.push(err(
                            f.span(),
                            "cannot divide by an expression with free indices",
                        ));
                        return None;
                    }
                    groups.push(fi);
                }
                self.contract(groups)
            }
            Expr::Deriv { index, arg, .. } => {
                let fa = self.free(arg)?;
                self.contract(vec![vec![*index], fa])
            }
        }
    }

    /// The free indices left when the index groups of a product are contracted; an index may
    /// appear at most twice, once up and once down.
    fn contract(&mut self, groups: Vec<Vec<Index>>) -> Option<Vec<Index>> {
        let all: Vec<Index> = groups.into_iter().flatten().collect();
        let mut free = Vec::new();
        for (k, i) in all.iter().enumerate() {
            let same: Vec<&Index> = all.iter().filter(|j| j.letter == i.letter).collect();
            match same.len() {
                1 => free.push(*i),
                2 => {
                    if same[0].upper == same[1].upper
                        && k == all.iter().position(|j| j.letter == i.letter).unwrap_or(k)
                    {
                        let pos = if i.upper { "upper" } else { "lower" };
                        self.errors.push(err(
                            same[1].span,
                            format!("index `{}` is contracted between two {pos} indices; a sum needs one upper and one lower", i.letter),
                        ));
                        return None;
                    }
                }
                _ => {
                    self.errors.push(err(
                        same[2].span,
                        format!("index `{}` appears {} times in one product; at most twice (once up, once down)", i.letter, same.len()),
                    ));
                    return None;
                }
            }
        }
        Some(free)
    }

    /// The value of an expression for an assignment of its free indices; summed indices are
    /// looped over here.
    fn value(&mut self, e: &Expr, asg: &mut IndexMap<char, usize>) -> Option<NodeId> {
        match e {
            Expr::Number(num) => match Q::parse_decimal(&num.text) {
                Some(q) => Some(self.arena.num(q)),
                None => {
                    self.errors
                        .push(err(num.span, format!("malformed number `{}`", num.text)));
                    None
                }
            },
            Expr::Name(id) => self.name(id),
            Expr::Call {
                func,
                func_span,
                args,
                span,
            } => {
                let vals: Option<Vec<NodeId>> = args.iter().map(|a| self.value(a, asg)).collect();
                let vals = vals?;
                if let Some(Name::Sym(s)) = self.names.get(func.as_str()).copied() {
                    if matches!(self.arena.symbol(s).kind, SymKind::Opaque { .. }) {
                        return Some(self.arena.sym(s));
                    }
                }
                if vals.len() != 1 {
                    self.errors.push(err(
                        *span,
                        format!("`{func}` takes one argument, found {}", vals.len()),
                    ));
                    return None;
                }
                if func == "sqrt" {
                    return Some(self.arena.sqrt(vals[0]));
                }
                match Func::from_name(func) {
                    Some(f) => Some(self.arena.call(f, vals[0])),
                    None => {
                        self.errors.push(err(
                            *func_span,
                            format!("unknown function `{func}`; expected one of sqrt, sin, cos, tan, exp, log, or a declared `function`"),
                        ));
                        None
                    }
                }
            }
            Expr::Vector { span, .. } => {
                self.errors.push(err(*span, "unexpected vector literal"));
                None
            }
            Expr::Neg { arg, .. } => {
                let v = self.value(arg, asg)?;
                Some(self.arena.neg(v))
            }
            Expr::Pow { base, exp, .. } => {
                let b = self.value(base, asg)?;
                let x = self.value(exp, asg)?;
                match self.arena.as_num(x).cloned() {
                    Some(q) => Some(self.arena.pow(b, q)),
                    None => {
                        self.errors.push(err(
                            exp.span(),
                            "an exponent must be a rational number such as `2` or `(3/2)`",
                        ));
                        None
                    }
                }
            }
            Expr::Sum { terms, .. } => {
                let mut vs = Vec::with_capacity(terms.len());
                for (op, t) in terms {
                    let v = self.value(t, asg)?;
                    vs.push(if *op == AddOp::Sub {
                        self.arena.neg(v)
                    } else {
                        v
                    });
                }
                Some(self.arena.add(&vs))
            }
            Expr::Product { factors, .. } => {
                let groups: Vec<Vec<Index>> = factors
                    .iter()
                    .map(|(_, f)| self.free(f))
                    .collect::<Option<Vec<_>>>()?;
                let dummies = dummy_letters(&groups, asg);
                self.sum_over(&dummies, asg, |lw, asg| {
                    let mut parts = Vec::with_capacity(factors.len());
                    for (op, f) in factors {
                        let v = lw.value(f, asg)?;
                        parts.push((
                            v,
                            if *op == MulOp::Div {
                                Q::from(-1)
                            } else {
                                Q::one()
                            },
                        ));
                    }
                    Some(lw.arena.mul_pow(Q::one(), &parts))
                })
            }
            Expr::Tensor { name, indices, .. } => {
                let groups = vec![indices.clone()];
                let dummies = dummy_letters(&groups, asg);
                let name = name.clone();
                let indices = indices.clone();
                self.sum_over(&dummies, asg, |lw, asg| {
                    lw.tensor_value(&name, &indices, asg)
                })
            }
            Expr::Deriv { index, arg, .. } => {
                let fa = self.free(arg)?;
                let groups = vec![vec![*index], fa];
                let dummies = dummy_letters(&groups, asg);
                let index = *index;
                self.sum_over(&dummies, asg, |lw, asg| {
                    let c = *asg.get(&index.letter)?;
                    let v = lw.value(arg, asg)?;
                    let x = lw.coords[c];
                    Some(lw.arena.diff(v, x))
                })
            }
        }
    }

    fn sum_over(
        &mut self,
        dummies: &[char],
        asg: &mut IndexMap<char, usize>,
        mut f: impl FnMut(&mut Lowerer, &mut IndexMap<char, usize>) -> Option<NodeId>,
    ) -> Option<NodeId> {
        if dummies.is_empty() {
            return f(self, asg);
        }
        let n = self.n;
        let k = dummies.len();
        let total = match n.checked_pow(k as u32) {
            Some(t) if t <= MAX_COMPONENTS => t,
            _ => return None,
        };
        let mut terms = Vec::with_capacity(total);
        for flat in 0..total {
            let mut rest = flat;
            for &d in dummies {
                asg.insert(d, rest % n);
                rest /= n;
            }
            terms.push(f(self, asg)?);
        }
        for d in dummies {
            asg.shift_remove(d);
        }
        Some(self.arena.add(&terms))
    }

    fn name(&mut self, id: &Ident) -> Option<NodeId> {
        if let Some(Name::Sym(s)) = self.names.get(&id.text).copied() {
            return Some(self.arena.sym(s));
        }
        if id.text == "pi" {
            self.errors.push(err(
                id.span,
                "`pi` is not supported in exact expressions yet",
            ));
            return None;
        }
        let mut groups = vec![format!("coordinates are {}", self.coord_list())];
        let list = |pred: &dyn Fn(&SymKind) -> bool| -> Vec<String> {
            self.names
                .iter()
                .filter(|(_, Name::Sym(s))| pred(&self.arena.symbol(*s).kind))
                .map(|(k, _)| k.clone())
                .collect()
        };
        let params = list(&|k| matches!(k, SymKind::Param));
        if !params.is_empty() {
            groups.push(format!("parameters {}", params.join(", ")));
        }
        let defs = list(&|k| matches!(k, SymKind::Def { .. } | SymKind::Opaque { .. }));
        if !defs.is_empty() {
            groups.push(format!("definitions {}", defs.join(", ")));
        }
        self.errors.push(err(
            id.span,
            format!("unknown name `{}`; declared {}", id.text, groups.join("; ")),
        ));
        None
    }

    fn tensor_value(
        &mut self,
        name: &Ident,
        indices: &[Index],
        asg: &IndexMap<char, usize>,
    ) -> Option<NodeId> {
        let vals: Option<Vec<usize>> = indices
            .iter()
            .map(|i| asg.get(&i.letter).copied())
            .collect();
        let vals = vals?;
        let n = self.n;
        match name.text.as_str() {
            "eta" => {
                if indices.len() != 2 || indices[0].upper != indices[1].upper {
                    self.errors.push(err(
                        name.span,
                        "`eta` takes two indices in the same position: `eta_ab` or `eta^ab`",
                    ));
                    return None;
                }
                let v = if vals[0] != vals[1] {
                    0
                } else if vals[0] == 0 {
                    -1
                } else {
                    1
                };
                Some(self.arena.int(v))
            }
            "delta" => {
                if indices.len() != 2 || indices[0].upper == indices[1].upper {
                    self.errors.push(err(
                        name.span,
                        "`delta` takes one upper and one lower index: `delta^a_b`",
                    ));
                    return None;
                }
                Some(self.arena.int(i64::from(vals[0] == vals[1])))
            }
            "g" => {
                self.errors.push(err(
                    name.span,
                    "the metric `g` cannot be used before it is defined",
                ));
                None
            }
            other => {
                let Some(t) = self.tensors.get(other).cloned() else {
                    self.errors
                        .push(err(name.span, format!("unknown tensor `{other}`")));
                    return None;
                };
                if t.upper.len() != indices.len() {
                    self.errors.push(err(
                        name.span,
                        format!(
                            "`{other}` has {} indices, written with {}",
                            t.upper.len(),
                            indices.len()
                        ),
                    ));
                    return None;
                }
                if t.upper.iter().zip(indices).any(|(u, i)| *u != i.upper) {
                    self.errors.push(err(
                        name.span,
                        format!("`{other}` is used with its indices in other positions than it was defined with"),
                    ));
                    return None;
                }
                let mut flat = 0;
                for v in vals {
                    flat = flat * n + v;
                }
                let _ = &self.g_inv;
                t.comps.get(flat).copied()
            }
        }
    }

    /// Recognises `g_ab = F_ab + S l_a l_b` (in either order) with `F` a constant tensor.
    fn kerr_schild(&mut self, lhs: &[Index], e: &Expr) -> Option<KerrSchild> {
        let Expr::Sum { terms, .. } = e else {
            return None;
        };
        if terms.len() != 2 || terms.iter().any(|(op, _)| *op != AddOp::Add) {
            return None;
        }
        let n = self.n;
        for (flat_i, prod_i) in [(0, 1), (1, 0)] {
            let flat_e = &terms[flat_i].1;
            let Expr::Product { factors, .. } = &terms[prod_i].1 else {
                continue;
            };
            // Exactly two factors carrying indices, the same rank-1 tensor with lhs[0], lhs[1].
            let mut vecs = vec![];
            let mut scalars = vec![];
            for (op, f) in factors {
                match f {
                    Expr::Tensor { name, indices, .. }
                        if indices.len() == 1 && *op == MulOp::Mul =>
                    {
                        vecs.push((name.text.clone(), indices[0].letter))
                    }
                    _ => scalars.push((op, f)),
                }
            }
            if vecs.len() != 2 || vecs[0].0 != vecs[1].0 {
                continue;
            }
            let letters = [vecs[0].1, vecs[1].1];
            if !(letters == [lhs[0].letter, lhs[1].letter]
                || letters == [lhs[1].letter, lhs[0].letter])
            {
                continue;
            }
            let flat_c = self.tensor_components(lhs, flat_e)?;
            if flat_c.iter().any(|&c| self.arena.as_num(c).is_none()) {
                continue;
            }
            let mut parts = vec![];
            let mut asg = IndexMap::new();
            for (op, f) in scalars {
                if !self.free(f)?.is_empty() {
                    return None;
                }
                let v = self.value(f, &mut asg)?;
                parts.push((
                    v,
                    if *op == MulOp::Div {
                        Q::from(-1)
                    } else {
                        Q::one()
                    },
                ));
            }
            let scale = self.arena.mul_pow(Q::one(), &parts);
            let l = self.tensors.get(&vecs[0].0)?.comps.clone();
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
            return Some(KerrSchild { flat, scale, l });
        }
        None
    }
}

/// Letters that appear twice across index groups and are not assigned: the summed ones.
fn dummy_letters(groups: &[Vec<Index>], asg: &IndexMap<char, usize>) -> Vec<char> {
    let mut count: IndexMap<char, usize> = IndexMap::new();
    for g in groups {
        for i in g {
            *count.entry(i.letter).or_default() += 1;
        }
    }
    count
        .into_iter()
        .filter(|&(c, k)| k >= 2 && !asg.contains_key(&c))
        .map(|(c, _)| c)
        .collect()
}

/// Parses and lowers a metric file's text.
pub fn load(src: &str) -> Result<Lowered, Vec<ParseError>> {
    let file = crate::parse::parse(src)?;
    lower(&file)
}

/// Formats errors as `file:line:col: error: message`, the source line, and a caret.
pub fn render_errors(errors: &[ParseError], file_name: &str, src: &str) -> String {
    let parts: Vec<String> = errors.iter().map(|e| e.render(file_name, src)).collect();
    parts.join("\n")
}

/// Reads, parses and lowers a metric file; errors come back rendered.
pub fn load_file(path: &std::path::Path) -> Result<Lowered, String> {
    let src = std::fs::read_to_string(path)
        .map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    load(&src).map_err(|errs| render_errors(&errs, &name, &src))
}
