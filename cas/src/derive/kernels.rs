//! The numeric kernels of a metric: which functions are generated, their inputs, their
//! independent components as arena nodes, and how the full outputs are rebuilt from them.
//!
//! Every function is a set of roots in the metric's arena, as derived. The optimiser (a layer
//! above) chooses equal, cheaper roots and compiles each function into one straight-line
//! program, which `metricgen eval` runs and the emitter writes as Rust.

use super::error::DeriveError;
use super::layout::{riemann_independent, riemann_lookup};
use super::{Derivation, Stored};
use crate::expr::rational::Q;
use crate::expr::{Arena, NodeId, SymId, SymKind};
use crate::model::{Cmp, Condition, Metric};
use crate::symmetry::Basis;

/// How a function's independent values fill its return value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A nested array with these dimensions, filled position by position (row-major).
    Array(Vec<usize>),
    /// A pair of arrays of this length: `([f64; n], [f64; n])`.
    Pair(usize),
    /// A comparison of the two values (the capture predicate).
    Bool(Cmp),
    /// The index of the first of these comparisons that holds, each of two consecutive
    /// values (the escape conditions): `Option<usize>`.
    FirstOf(Vec<Cmp>),
}

/// Where one output position's value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fill {
    /// Zero by symmetry or identically.
    Zero,
    /// Independent value `i`.
    Value(usize),
    /// Minus independent value `i`.
    Neg(usize),
}

/// One generated function.
#[derive(Clone, Debug)]
pub struct KernelFn {
    /// Function name in the generated module.
    pub name: &'static str,
    /// Doc comment: the formula and the index convention.
    pub doc: String,
    /// Extra vector arguments after `x` and the parameters, e.g. `k` for the geodesic.
    pub extra: Vec<&'static str>,
    /// The return value's shape.
    pub shape: Shape,
    /// For every output position (row-major), where its value comes from.
    pub fill: Vec<Fill>,
    /// The independent values, as arena nodes (only nonzero ones are computed).
    pub roots: Vec<NodeId>,
    /// The same values as derived, before the simplifications that chose `roots`
    /// (empty if none applied): what the raw, no-CSE variant computes.
    pub derived: Vec<NodeId>,
    /// Whether a four-lane variant `NAME_x4` is emitted too (four independent points at once;
    /// see `kernels::lanes`).
    pub lanes: bool,
}

impl KernelFn {
    /// The values as derived, before any simplification: the raw variant's expressions.
    pub fn derived_roots(&self) -> &[NodeId] {
        if self.derived.is_empty() {
            &self.roots
        } else {
            &self.derived
        }
    }

    /// Replaces the roots by equal, simpler ones, remembering the derived ones.
    pub fn simplify_to(&mut self, roots: Vec<NodeId>) {
        if self.derived.is_empty() {
            self.derived = std::mem::replace(&mut self.roots, roots);
        } else {
            self.roots = roots;
        }
    }

    /// Number of independent components computed (nonzero roots).
    pub fn components(&self, arena: &Arena) -> usize {
        match self.shape {
            Shape::Bool(_) => 1,
            Shape::FirstOf(ref ops) => ops.len(),
            _ => self.roots.iter().filter(|&&r| !arena.is_zero(r)).count(),
        }
    }
}

/// All kernels of a metric, with the symbols of their extra inputs.
#[derive(Clone, Debug)]
pub struct Kernels {
    /// The functions, in emission order.
    pub functions: Vec<KernelFn>,
    /// Extra input symbols by name (`k` → 4 symbols), in the order the functions take them.
    pub extra_symbols: Vec<(&'static str, Vec<SymId>)>,
    /// The derivation the functions were built from.
    pub derivation: Derivation,
    /// The independent `R_abcd` returned by `riemann` and how every component is rebuilt.
    pub riemann_basis: Basis,
}

impl Kernels {
    /// The input symbols of a function, in program input order: coordinates, parameters,
    /// then its extra vectors.
    pub fn inputs(&self, metric: &Metric, f: &KernelFn) -> Vec<SymId> {
        let mut v: Vec<SymId> = metric.coords.clone();
        v.extend(&metric.params);
        for e in &f.extra {
            if let Some((_, syms)) = self.extra_symbols.iter().find(|(n, _)| n == e) {
                v.extend(syms);
            }
        }
        v
    }

    /// [`Kernels::inputs`] followed by the opaque symbols the function's roots (simplified or
    /// as derived) use: the inputs of its program when the opaque functions' values are
    /// supplied (by numeric forms in the emitted code).
    pub fn inputs_with_opaque(&self, arena: &Arena, metric: &Metric, f: &KernelFn) -> Vec<SymId> {
        let mut v = self.inputs(metric, f);
        let mut roots = f.roots.clone();
        roots.extend(&f.derived);
        v.extend(opaque_symbols(arena, &roots));
        v
    }

    /// A function by name.
    pub fn get(&self, name: &str) -> Option<&KernelFn> {
        self.functions.iter().find(|f| f.name == name)
    }
}

/// Fresh symbols for the components of an extra vector (`k0`, `k1`, ...): never the metric's
/// own symbols, whatever the metric names them.
fn vector_symbols(arena: &mut Arena, name: &str, n: usize) -> Vec<SymId> {
    (0..n)
        .map(|i| arena.new_symbol(format!("{name}{i}"), SymKind::Temp))
        .collect()
}

/// The opaque symbols (functions without explicit form and their derivatives) that `roots`
/// use, definitions followed, in symbol order.
pub fn opaque_symbols(arena: &Arena, roots: &[NodeId]) -> Vec<SymId> {
    let mut out: Vec<SymId> = arena
        .reachable(roots)
        .into_iter()
        .filter_map(|id| arena.as_sym(id))
        .filter(|&s| matches!(arena.symbol(s).kind, SymKind::Opaque { .. }))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// Symmetric-matrix roots (`a <= b`) and their fill.
fn symmetric2(m: &[Vec<NodeId>]) -> (Vec<NodeId>, Vec<Fill>) {
    let n = m.len();
    let mut roots = Vec::new();
    let mut idx = vec![vec![0usize; n]; n];
    for a in 0..n {
        for b in a..n {
            idx[a][b] = roots.len();
            idx[b][a] = roots.len();
            roots.push(m[a][b]);
        }
    }
    let mut fill = Vec::new();
    for a in 0..n {
        for b in 0..n {
            fill.push(Fill::Value(idx[a][b]));
        }
    }
    (roots, fill)
}

/// Derives every kernel function of `metric`, each with its roots as derived.
/// [`crate::optimize::kernels`] then chooses the forms that are compiled.
///
/// The builders run in emission order, and their order is part of the output: arena nodes
/// are numbered as they are created, and that numbering orders the emitted operands.
pub fn assemble(arena: &mut Arena, metric: &Metric) -> Result<Kernels, DeriveError> {
    assemble_unplaced(arena, metric).map_err(|e| e.at(metric.g_span))
}

fn assemble_unplaced(arena: &mut Arena, metric: &Metric) -> Result<Kernels, DeriveError> {
    let n = metric.coords.len();
    let derivation = Derivation::new(arena, metric)?;
    let k = vector_symbols(arena, "k", n);
    let j = vector_symbols(arena, "j", n);
    let p = vector_symbols(arena, "p", n);
    let kn: Vec<NodeId> = k.iter().map(|&s| arena.sym(s)).collect();
    let jn: Vec<NodeId> = j.iter().map(|&s| arena.sym(s)).collect();
    let pn: Vec<NodeId> = p.iter().map(|&s| arena.sym(s)).collect();
    let mut functions = metric_functions(metric, &derivation);
    functions.push(christoffel_function(arena, &derivation, n));
    functions.push(geodesic_acceleration_function(arena, &derivation, &kn));
    functions.push(hamiltonian_function(arena, metric, &derivation, &p, &pn));
    let (riemann, riemann_basis) = riemann_function(arena, &derivation, n);
    functions.push(riemann);
    functions.push(geodesic_deviation_function(arena, &derivation, &kn, &jn));
    functions.extend(condition_functions(metric));
    // Last, so that every function above is numbered (and emitted) as it was without it.
    if let Some(f) = kerr_schild_term_function(arena, metric) {
        functions.push(f);
    }
    let kernels = Kernels {
        functions,
        extra_symbols: vec![("k", k), ("j", j), ("p", p)],
        derivation,
        riemann_basis,
    };
    Ok(kernels)
}

/// `metric`, `inverse_metric` and `metric_derivatives`: `g_ab`, `g^ab` (symmetric, `a <= b`
/// computed) and `∂_c g_ab` (`a <= b` computed).
fn metric_functions(metric: &Metric, derivation: &Derivation) -> Vec<KernelFn> {
    let n = metric.coords.len();
    let mut functions = Vec::new();
    let (roots, fill) = symmetric2(&metric.g);
    functions.push(KernelFn {
        name: "metric",
        doc: "The metric `g_ab`: `g[a][b]`.".into(),
        extra: vec![],
        shape: Shape::Array(vec![n, n]),
        fill,
        roots,
        lanes: false,
        derived: Vec::new(),
    });
    let (roots, fill) = symmetric2(&derivation.inverse.matrix);
    functions.push(KernelFn {
        name: "inverse_metric",
        doc: format!(
            "The inverse metric `g^ab`: `g_inv[a][b]` ({:?}).",
            derivation.inverse_method()
        ),
        extra: vec![],
        shape: Shape::Array(vec![n, n]),
        fill,
        roots,
        lanes: false,
        derived: Vec::new(),
    });

    // ∂_c g_ab: independent in a <= b.
    let (roots, fill) = symmetric_last_two(&derivation.dg);
    functions.push(KernelFn {
        name: "metric_derivatives",
        doc: "Coordinate derivatives of the metric: `dg[c][a][b] = ∂_c g_ab`.".into(),
        extra: vec![],
        shape: Shape::Array(vec![n, n, n]),
        fill,
        roots,
        lanes: false,
        derived: Vec::new(),
    });
    functions
}

/// `christoffel`: `Γ^a_bc` in its detected basis, or with `b <= c` computed.
fn christoffel_function(arena: &mut Arena, derivation: &Derivation, n: usize) -> KernelFn {
    // Γ^a_bc and R_abcd come from their tensor formulas, stored in the independent-component
    // basis that symmetry detection found (Γ symmetric in b c; Riemann's antisymmetries, pair
    // exchange and cyclic identity); every other component is rebuilt from that basis.
    let (roots, fill) = match from_basis(derivation.christoffel()) {
        Some(rf) => rf,
        None => {
            let full = derivation.christoffel().components(arena);
            let gamma: Vec<Vec<Vec<NodeId>>> = (0..n)
                .map(|a| {
                    (0..n)
                        .map(|b| (0..n).map(|c| full.get(&[a, b, c])).collect())
                        .collect()
                })
                .collect();
            symmetric_last_two(&gamma)
        }
    };
    KernelFn {
        name: "christoffel",
        doc: "Christoffel symbols of the second kind, `gamma[a][b][c] = Γ^a_bc = ½ g^ad (∂_b g_dc + ∂_c g_db − ∂_d g_bc)`; \
              only `b <= c` is computed, the rest is copied."
            .into(),
        extra: vec![],
        shape: Shape::Array(vec![n, n, n]),
        fill,
        roots,
        lanes: false,
        derived: Vec::new(),
    }
}

/// `geodesic_acceleration`: `−Γ^a_bc k^b k^c` contracted in the kernel.
fn geodesic_acceleration_function(
    arena: &mut Arena,
    derivation: &Derivation,
    kn: &[NodeId],
) -> KernelFn {
    let n = kn.len();
    // Geodesic acceleration −Γ^a_bc k^b k^c = −g^ad (k^b ∂_b g_dc k^c − ½ ∂_d g_bc k^b k^c).
    let mut lowered = Vec::new();
    for d in 0..n {
        let mut terms = Vec::new();
        for b in 0..n {
            for c in 0..n {
                let t1 = arena.mul(&[derivation.dg[b][d][c], kn[b], kn[c]]);
                let t2 = arena.mul(&[derivation.dg[d][b][c], kn[b], kn[c]]);
                let t2 = arena.scale(Q::new(-1, 2), t2);
                terms.push(t1);
                terms.push(t2);
            }
        }
        lowered.push(arena.add(&terms));
    }
    let roots: Vec<NodeId> = derivation
        .raise(arena, &lowered)
        .into_iter()
        .map(|v| arena.neg(v))
        .collect();
    KernelFn {
        name: "geodesic_acceleration",
        doc: "The geodesic equation's acceleration `d²x^a/dλ² = −Γ^a_bc k^b k^c` for the tangent `k^a = dx^a/dλ`, \
              contracted inside the kernel as `−g^ad (k^b ∂_b g_dc k^c − ½ ∂_d g_bc k^b k^c)`."
            .into(),
        extra: vec!["k"],
        shape: Shape::Array(vec![n]),
        fill: (0..n).map(Fill::Value).collect(),
        roots,
        lanes: false,
        derived: Vec::new(),
    }
}

/// `hamiltonian_rhs`: Hamilton's equations `(∂H/∂p_a, −∂H/∂x^a)` of the null geodesic
/// Hamiltonian ([`hamiltonian`]).
fn hamiltonian_function(
    arena: &mut Arena,
    metric: &Metric,
    derivation: &Derivation,
    p: &[SymId],
    pn: &[NodeId],
) -> KernelFn {
    let n = p.len();
    let roots = match &derivation.inverse.rank_two {
        Some(rt) => rank_two_rhs(arena, metric, rt, pn),
        None => {
            let ham = hamiltonian(arena, derivation, pn);
            let mut roots = Vec::new();
            for &ps in p {
                roots.push(arena.diff(ham, ps));
            }
            for &c in &metric.coords {
                let d = arena.diff(ham, c);
                roots.push(arena.neg(d));
            }
            roots
        }
    };
    KernelFn {
        name: "hamiltonian_rhs",
        doc: "Hamilton's equations for null geodesics with `H = ½ g^ab p_a p_b` in the covariant momentum `p_a`: \
              returns `(dx^a/dλ, dp_a/dλ) = (g^ab p_b, −½ ∂_a g^bc p_b p_c)`."
            .into(),
        extra: vec!["p"],
        shape: Shape::Pair(n),
        fill: (0..2 * n).map(Fill::Value).collect(),
        roots,
        // The renderer's right-hand side: traced four rays at a time.
        lanes: true,
        derived: Vec::new(),
    }
}

/// Hamilton's equations for a sum of two Kerr-Schild terms over a constant `F`, without
/// differentiating the inverse: `k^a = g^ab p_b = F^ab p_b − Σ_i y_i u_i^a`
/// ([`RankTwoInverse::coefficients`]) and, since `∂g^-1 = −g^-1 ∂g g^-1`,
/// `−½ ∂_c g^ab p_a p_b = ½ k^a k^b ∂_c g_ab = Σ_i (½ ∂_c s_i λ_i² + s_i λ_i k^a ∂_c l_ia)`
/// with `λ_i = l_i · k = w_i − Σ_j G_ij y_j`. Each term's derivatives are those of its own
/// scale and covector, so the cost is about twice one term's.
fn rank_two_rhs(
    arena: &mut Arena,
    metric: &Metric,
    rt: &crate::derive::RankTwoInverse,
    pn: &[NodeId],
) -> Vec<NodeId> {
    let n = pn.len();
    let (w, y) = rt.coefficients(arena, pn);
    let k: Vec<NodeId> = (0..n)
        .map(|a| {
            let mut t: Vec<NodeId> = (0..n)
                .map(|b| arena.mul(&[rt.flat_inv[a][b], pn[b]]))
                .collect();
            for i in 0..2 {
                let r = arena.mul(&[y[i], rt.up[i][a]]);
                t.push(arena.neg(r));
            }
            arena.add(&t)
        })
        .collect();
    let lambda: [NodeId; 2] = std::array::from_fn(|i| {
        let mut t = vec![w[i]];
        for j in 0..2 {
            let r = arena.mul(&[rt.gram[i][j], y[j]]);
            t.push(arena.neg(r));
        }
        arena.add(&t)
    });
    let half = Q::new(1, 2);
    let mut roots = k.clone();
    for &c in &metric.coords {
        let mut force = Vec::new();
        for i in 0..2 {
            let ds = arena.diff(rt.scale[i], c);
            let l2 = arena.powi(lambda[i], 2);
            let a = arena.mul(&[ds, l2]);
            force.push(arena.scale(half.clone(), a));
            let dl: Vec<NodeId> = (0..n)
                .map(|a| {
                    let d = arena.diff(rt.low[i][a], c);
                    arena.mul(&[d, k[a]])
                })
                .collect();
            let dl = arena.add(&dl);
            force.push(arena.mul(&[rt.scale[i], lambda[i], dl]));
        }
        roots.push(arena.add(&force));
    }
    roots
}

/// The Hamiltonian `H = ½ g^ab p_a p_b` in the momenta `pn`, with the rank-one structure of
/// the inverse metric kept when there is one: `H = ½ p·F^-1·p − ½ factor (u·p)²`.
fn hamiltonian(arena: &mut Arena, derivation: &Derivation, pn: &[NodeId]) -> NodeId {
    let n = pn.len();
    match derivation.inverse.rank_one.clone() {
        Some(ro) => {
            let mut flat_terms = Vec::new();
            for a in 0..n {
                for b in 0..n {
                    flat_terms.push(arena.mul(&[ro.flat_inv[a][b], pn[a], pn[b]]));
                }
            }
            let flat = arena.add(&flat_terms);
            let up_terms: Vec<NodeId> = (0..n).map(|a| arena.mul(&[ro.up[a], pn[a]])).collect();
            let up = arena.add(&up_terms);
            let up2 = arena.powi(up, 2);
            let rank = arena.mul(&[ro.factor, up2]);
            let diff = arena.sub(flat, rank);
            arena.scale(Q::new(1, 2), diff)
        }
        None => {
            let mut terms = Vec::new();
            for a in 0..n {
                for b in 0..n {
                    terms.push(arena.mul(&[derivation.inverse.matrix[a][b], pn[a], pn[b]]));
                }
            }
            let s = arena.add(&terms);
            arena.scale(Q::new(1, 2), s)
        }
    }
}

/// `riemann`: the independent `R_abcd`, and the basis that rebuilds every component.
fn riemann_function(arena: &mut Arena, derivation: &Derivation, n: usize) -> (KernelFn, Basis) {
    let (roots, riemann_basis) = riemann_roots(arena, derivation.riemann(), n);
    let count = roots.len();
    let function = KernelFn {
        name: "riemann",
        doc: format!(
            "The {count} independent components of the Riemann tensor `R_abcd` (all indices down), in the order of `RIEMANN_INDICES`; \
             `R^a_bcd = ∂_c Γ^a_db − ∂_d Γ^a_cb + Γ^a_ce Γ^e_db − Γ^a_de Γ^e_cb` lowered with `g`. \
             The others follow from `R_abcd = −R_bacd = −R_abdc = R_cdab` and, in four dimensions, `R_a[bcd] = 0`."
        ),
        extra: vec![],
        shape: Shape::Array(vec![count]),
        fill: (0..count).map(Fill::Value).collect(),
        roots,
        lanes: false,
        derived: Vec::new(),
    };
    (function, riemann_basis)
}

/// `geodesic_deviation`: `−R^a_bcd k^b J^c k^d` contracted in the kernel.
fn geodesic_deviation_function(
    arena: &mut Arena,
    derivation: &Derivation,
    kn: &[NodeId],
    jn: &[NodeId],
) -> KernelFn {
    let n = kn.len();
    // Geodesic deviation −R^a_bcd k^b J^c k^d = −g^ae R_ebcd k^b J^c k^d.
    let riemann_full = derivation.riemann().components(arena);
    let low = |e: usize, b: usize, c: usize, d: usize| riemann_full.get(&[e, b, c, d]);
    let mut lowered = Vec::new();
    for e in 0..n {
        let mut terms = Vec::new();
        for b in 0..n {
            for c in 0..n {
                for d in 0..n {
                    if !arena.is_zero(low(e, b, c, d)) {
                        terms.push(arena.mul(&[low(e, b, c, d), kn[b], jn[c], kn[d]]));
                    }
                }
            }
        }
        lowered.push(arena.add(&terms));
    }
    let roots: Vec<NodeId> = derivation
        .raise(arena, &lowered)
        .into_iter()
        .map(|v| arena.neg(v))
        .collect();
    KernelFn {
        name: "geodesic_deviation",
        doc: "The geodesic deviation equation's right-hand side `D²J^a/dλ² = −R^a_bcd k^b J^c k^d` for the tangent `k` \
              and the deviation vector `J`, contracted inside the kernel."
            .into(),
        extra: vec!["k", "j"],
        shape: Shape::Array(vec![n]),
        fill: (0..n).map(Fill::Value).collect(),
        roots,
        lanes: false,
        derived: Vec::new(),
    }
}

/// `kerr_schild_term`, for a metric written `g_ab = eta_ab + s l_a l_b` in four coordinates:
/// the scale and covector with their first derivatives, `term[0] = [s, l_0, l_1, l_2, l_3]`
/// and `term[1 + c] = ∂_c term[0]`. Metrics of this form add: the sum of several holes'
/// terms is `η + Σ_i s_i l_i l_i`, and this is all that sum needs of each (`kernels::superposition`).
fn kerr_schild_term_function(arena: &mut Arena, metric: &Metric) -> Option<KernelFn> {
    let ks = metric.kerr_schild.as_ref()?;
    let n = metric.coords.len();
    if n != 4 {
        return None;
    }
    let eta = |arena: &mut Arena, a: usize, b: usize| match (a == b, a) {
        (false, _) => arena.int(0),
        (true, 0) => arena.int(-1),
        (true, _) => arena.int(1),
    };
    for a in 0..n {
        for b in 0..n {
            if ks.flat[a][b] != eta(arena, a, b) {
                return None;
            }
        }
    }
    let row: Vec<NodeId> = std::iter::once(ks.scale)
        .chain(ks.l.iter().copied())
        .collect();
    let mut roots = row.clone();
    for &c in &metric.coords {
        for &v in &row {
            roots.push(arena.diff(v, c));
        }
    }
    Some(KernelFn {
        name: "kerr_schild_term",
        doc:
            "The Kerr-Schild form `g_ab = η_ab + s l_a l_b` of the metric with first derivatives: \
              `term[0] = [s, l_0, l_1, l_2, l_3]`, `term[1 + c] = ∂_c term[0]`."
                .into(),
        extra: vec![],
        shape: Shape::Array(vec![n + 1, n + 1]),
        fill: (0..roots.len()).map(Fill::Value).collect(),
        roots,
        // Four lanes: the renderer traces four rays at a time through sums of terms.
        lanes: true,
        derived: Vec::new(),
    })
}

/// `is_captured` and `escaped`, for the metric file's `capture` and `escape` conditions
/// (each only if the file has them).
fn condition_functions(metric: &Metric) -> Vec<KernelFn> {
    let mut functions = Vec::new();
    if let Some(Condition { lhs, op, rhs }) = metric.capture {
        functions.push(KernelFn {
            name: "is_captured",
            doc: "Whether a ray at `x` counts as captured (the metric file's `capture` condition)."
                .into(),
            extra: vec![],
            shape: Shape::Bool(op),
            fill: vec![],
            roots: vec![lhs, rhs],
            lanes: false,
            derived: Vec::new(),
        });
    }
    if !metric.escape.is_empty() {
        functions.push(KernelFn {
            name: "escaped",
            doc: "Whether a ray at `x` has escaped, and into which sky: the index of the first of the metric file's \
                  `escape` conditions that holds at `x` (`None` if none does)."
                .into(),
            extra: vec![],
            shape: Shape::FirstOf(metric.escape.iter().map(|c| c.op).collect()),
            fill: vec![],
            roots: metric.escape.iter().flat_map(|c| [c.lhs, c.rhs]).collect(),
            lanes: false,
            derived: Vec::new(),
        });
    }
    functions
}

/// The independent `R_abcd` and how every component is rebuilt: the detected basis when
/// each component is zero or ± one stored value, otherwise the layout of
/// [`riemann_independent`] over the same derived components.
fn riemann_roots(arena: &mut Arena, riemann: &Stored, n: usize) -> (Vec<NodeId>, Basis) {
    if riemann.basis.weighted.is_empty() {
        return (riemann.values.clone(), riemann.basis.clone());
    }
    let full = riemann.components(arena);
    let stored = riemann_independent(n, n == 4);
    let rebuild = (0..n.pow(4))
        .map(|flat| {
            let ix = full.index(flat);
            riemann_lookup(&stored, [ix[0], ix[1], ix[2], ix[3]])
        })
        .collect();
    let basis = Basis {
        shape: vec![n; 4],
        independent: stored.iter().map(|ix| ix.to_vec()).collect(),
        rebuild,
        weighted: vec![],
    };
    let values = stored.iter().map(|ix| full.get(ix)).collect();
    (values, basis)
}

fn symmetric_last_two(t: &[Vec<Vec<NodeId>>]) -> (Vec<NodeId>, Vec<Fill>) {
    let n = t.len();
    let mut roots = Vec::new();
    let mut index = vec![vec![vec![0usize; n]; n]; n];
    for a in 0..n {
        for b in 0..n {
            for c in b..n {
                index[a][b][c] = roots.len();
                index[a][c][b] = roots.len();
                roots.push(t[a][b][c]);
            }
        }
    }
    let fill = index
        .iter()
        .flatten()
        .flatten()
        .map(|&i| Fill::Value(i))
        .collect();
    (roots, fill)
}

/// Roots and fill of a stored tensor whose components are each zero or ± one independent
/// value (`None` if a component needs a longer combination).
fn from_basis(st: &Stored) -> Option<(Vec<NodeId>, Vec<Fill>)> {
    if !st.basis.weighted.is_empty() {
        return None;
    }
    let fill = st
        .basis
        .rebuild
        .iter()
        .map(|terms| match terms.as_slice() {
            [] => Some(Fill::Zero),
            [(1, i)] => Some(Fill::Value(*i)),
            [(-1, i)] => Some(Fill::Neg(*i)),
            _ => None,
        })
        .collect::<Option<Vec<Fill>>>()?;
    Some((st.values.clone(), fill))
}
