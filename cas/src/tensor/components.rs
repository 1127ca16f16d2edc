//! Explicit component storage: [`Components`], the row-major arrays of arena nodes a tensor's
//! components are kept in, and [`Bindings`], what formulas are expanded with in a chart (its
//! coordinates and the components given to heads).

use super::context::{Context, HeadId, HeadKind, KindId, Slot};
use super::error::{components, TensorError};
use crate::expr::{Arena, NodeId, SymId, SymKind};
use crate::model::Metric;
use crate::source::Span;
use rustc_hash::FxHashMap;

/// The components of a tensor in a bindings: row-major over `shape`, one node each.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Components {
    /// Number of values per slot.
    pub shape: Vec<usize>,
    /// Position per slot.
    pub upper: Vec<bool>,
    /// Components, row-major (the last slot varies fastest).
    pub data: Vec<NodeId>,
}

impl Components {
    /// Components from their parts (`data.len()` must be the product of `shape`).
    pub fn new(shape: Vec<usize>, upper: Vec<bool>, data: Vec<NodeId>) -> Components {
        debug_assert_eq!(
            data.len(),
            shape.iter().product::<usize>(),
            "components do not fill the shape"
        );
        debug_assert_eq!(shape.len(), upper.len(), "one position per slot");
        Components { shape, upper, data }
    }

    /// A scalar.
    pub fn scalar(id: NodeId) -> Components {
        Components::new(vec![], vec![], vec![id])
    }

    /// Components computed per index tuple.
    pub fn from_fn(
        shape: Vec<usize>,
        upper: Vec<bool>,
        mut f: impl FnMut(&[usize]) -> NodeId,
    ) -> Components {
        let n: usize = shape.iter().product();
        let mut data = Vec::with_capacity(n);
        let mut ix = vec![0; shape.len()];
        for flat in 0..n {
            unflatten(&shape, flat, &mut ix);
            data.push(f(&ix));
        }
        Components::new(shape, upper, data)
    }

    /// A matrix `m[i][j]`.
    pub fn matrix(m: &[Vec<NodeId>], upper: [bool; 2]) -> Components {
        let n = m.len();
        Components::from_fn(
            vec![n, m.first().map_or(0, |r| r.len())],
            upper.to_vec(),
            |ix| m[ix[0]][ix[1]],
        )
    }

    /// Number of slots.
    pub fn rank(&self) -> usize {
        self.shape.len()
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether there is no component (a zero-size shape).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row-major position of an index tuple.
    pub fn flat(&self, ix: &[usize]) -> usize {
        flatten(&self.shape, ix)
    }

    /// The index tuple at a row-major position.
    pub fn index(&self, flat: usize) -> Vec<usize> {
        let mut ix = vec![0; self.shape.len()];
        unflatten(&self.shape, flat, &mut ix);
        ix
    }

    /// One component.
    pub fn get(&self, ix: &[usize]) -> NodeId {
        self.data[self.flat(ix)]
    }
}

/// Row-major position of `ix` in `shape`.
pub fn flatten(shape: &[usize], ix: &[usize]) -> usize {
    let mut f = 0;
    for (d, i) in shape.iter().zip(ix) {
        f = f * d + i;
    }
    f
}

/// The tuple at row-major position `flat`, written into `ix`.
pub fn unflatten(shape: &[usize], mut flat: usize, ix: &mut [usize]) {
    for k in (0..shape.len()).rev() {
        let d = shape[k].max(1);
        ix[k] = flat % d;
        flat /= d;
    }
}

/// What formulas are expanded with: the coordinates, and explicit components for heads.
#[derive(Clone, Debug, Default)]
pub struct Bindings {
    /// Coordinate symbols in chart order.
    pub coords: Vec<SymId>,
    values: FxHashMap<HeadId, Components>,
}

impl Bindings {
    /// Bindings with these coordinates and no components.
    pub fn new(coords: Vec<SymId>) -> Bindings {
        Bindings {
            coords,
            ..Bindings::default()
        }
    }

    /// Gives a head its components.
    pub fn set(&mut self, head: HeadId, c: Components) {
        self.values.insert(head, c);
    }

    /// A head's components, if given.
    pub fn get(&self, head: HeadId) -> Option<&Components> {
        self.values.get(&head)
    }

    /// The bindings of a metric: `g_ab`, `g^ab` (given: `g_inv`), and scalar heads for
    /// the coordinates, parameters (constant) and named definitions (`H`, `r`) declared in
    /// `ctx` where not yet declared. `ctx` must have a spacetime kind of the metric's
    /// dimension as its first kind (see [`Context::spacetime`]).
    pub fn from_metric(
        arena: &mut Arena,
        ctx: &mut Context,
        metric: &Metric,
        g_inv: &[Vec<NodeId>],
    ) -> Result<Bindings, TensorError> {
        let n = metric.coords.len();
        let Some(kind) = ctx.kinds().first().map(|_| KindId(0)) else {
            return Err(components(
                Span::default(),
                "the context declares no index kind",
            ));
        };
        if ctx.kind(kind).dim != n {
            return Err(components(
                Span::default(),
                format!(
                    "the index kind `{}` has dimension {}, the metric {n}",
                    ctx.kind(kind).name,
                    ctx.kind(kind).dim
                ),
            ));
        }
        let mut bindings = Bindings::new(metric.coords.clone());
        let lo = Slot { kind, upper: false };
        let up = Slot { kind, upper: true };
        let g = ctx
            .find_kind(HeadKind::Metric, &[lo, lo])
            .ok_or_else(|| components(Span::default(), "the context declares no metric `g_ab`"))?;
        bindings.set(g, Components::matrix(&metric.g, [false, false]));
        if let Some(gi) = ctx.find_kind(HeadKind::InverseMetric, &[up, up]) {
            bindings.set(gi, Components::matrix(g_inv, [true, true]));
        }
        let syms: Vec<(String, bool, NodeId)> = arena
            .symbols()
            .iter()
            .filter_map(|s| match s.kind {
                SymKind::Coord(_) => Some((s.name.clone(), false, s.node)),
                SymKind::Param => Some((s.name.clone(), true, s.node)),
                SymKind::Def { .. } | SymKind::Opaque { .. } => {
                    Some((s.name.clone(), false, s.node))
                }
                SymKind::Temp => None,
            })
            .collect();
        for (name, constant, node) in syms {
            let valid = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && name.chars().all(|c| c.is_ascii_alphanumeric());
            if !valid || name == "d" || ctx.find(&name, &[]).is_some() {
                continue;
            }
            if let Ok(h) = ctx.scalar(&name, constant) {
                bindings.set(h, Components::scalar(node));
            }
        }
        Ok(bindings)
    }
}
