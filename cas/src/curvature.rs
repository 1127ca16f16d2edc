//! From a metric alone: the inverse metric, Christoffel symbols, Riemann and Ricci tensors and
//! the Kretschmann scalar, exactly, as nodes of the metric's arena.
//!
//! Only independent components are built: `Γ^a_bc` for `b <= c`; `R_abcd` for `a < b`,
//! `c < d`, `(a,b) <= (c,d)`, less the one component that the cyclic identity fixes in four
//! dimensions; `R_bd` for `b <= d`. Derivatives of the metric are computed once (memoised
//! in the arena) and shared by Γ and R.

use crate::expr::{Arena, NodeId, SymId};
use crate::rational::Q;

/// A metric in a chart: the components `g_ab` as expressions over the arena's coordinates.
#[derive(Clone, Debug)]
pub struct Metric {
    /// Name (module name of the generated code).
    pub name: String,
    /// Coordinate symbols, in chart order.
    pub coords: Vec<SymId>,
    /// Parameter symbols, in declaration order.
    pub params: Vec<SymId>,
    /// `g[a][b] = g_ab`, symmetric.
    pub g: Vec<Vec<NodeId>>,
    /// The Kerr-Schild structure `g_ab = flat_ab + c l_a l_b`, when the metric was written so.
    pub kerr_schild: Option<KerrSchild>,
    /// When a ray counts as captured: `lhs < rhs` (or the other comparisons).
    pub capture: Option<Condition>,
    /// When a ray counts as escaped, one condition per `escape` statement in source order
    /// (the renderer's sky `i` for the `i`-th).
    pub escape: Vec<Condition>,
    /// How the coordinates map to the renderer's Cartesian scene.
    pub chart: Chart,
}

/// How a metric's coordinates map to the renderer's Cartesian scene (`kernels::Chart` in the
/// generated code). The time is always the first coordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Chart {
    /// `(t, x, y, z)`.
    #[default]
    Cartesian,
    /// `(t, r, θ, φ)`, `θ` the polar angle from +z.
    Spherical,
}

impl Chart {
    /// The chart's name in a metric file's `chart` statement.
    pub fn name(self) -> &'static str {
        match self {
            Chart::Cartesian => "cartesian",
            Chart::Spherical => "spherical",
        }
    }

    /// The chart a metric file without a `chart` statement is in, from its coordinate names:
    /// [`Chart::Spherical`] for four coordinates whose last two are `theta` and `phi` (`t r
    /// theta phi`, `t l theta phi`, `v r theta phi`: any names for the time and the radius),
    /// [`Chart::Cartesian`] otherwise (`t x y z` and everything else).
    pub fn default_for<S: AsRef<str>>(coordinates: &[S]) -> Chart {
        match coordinates {
            [_, _, theta, phi] if theta.as_ref() == "theta" && phi.as_ref() == "phi" => {
                Chart::Spherical
            }
            _ => Chart::Cartesian,
        }
    }
}

/// A rank-one update of a constant metric: `g_ab = flat_ab + scale · l_a l_b`.
#[derive(Clone, Debug)]
pub struct KerrSchild {
    /// The constant background metric (η for Kerr-Schild).
    pub flat: Vec<Vec<NodeId>>,
    /// The scalar factor (`2H`).
    pub scale: NodeId,
    /// The covector `l_a`.
    pub l: Vec<NodeId>,
}

/// A comparison `lhs op rhs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Condition {
    /// Left side.
    pub lhs: NodeId,
    /// The comparison.
    pub op: Cmp,
    /// Right side.
    pub rhs: NodeId,
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl Cmp {
    /// Applies the comparison.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }
}

/// How the inverse metric was obtained (reported by `metricgen stats`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InverseMethod {
    /// `g^ab = flat^ab - scale l^a l^b`: the Kerr-Schild vector was proved null.
    KerrSchildNull,
    /// Sherman-Morrison for a rank-one update whose vector is not null.
    ShermanMorrison,
    /// Cofactors within the blocks of the metric's sparsity pattern.
    Blocks,
}

/// Everything derived from a metric, as arena nodes.
#[derive(Clone, Debug)]
pub struct Curvature {
    /// Dimension.
    pub n: usize,
    /// `g^ab`.
    pub g_inv: Vec<Vec<NodeId>>,
    /// The rank-one structure of `g^ab`, when the metric is Kerr-Schild with a null vector.
    pub rank_one: Option<RankOneInverse>,
    /// How `g^ab` was found.
    pub inverse_method: InverseMethod,
    /// `dg[c][a][b] = ∂_c g_ab`.
    pub dg: Vec<Vec<Vec<NodeId>>>,
    /// `gamma_first[d][b][c] = Γ_dbc = ½(∂_b g_dc + ∂_c g_db − ∂_d g_bc)`.
    pub gamma_first: Vec<Vec<Vec<NodeId>>>,
    /// `gamma[a][b][c] = Γ^a_bc`, filled for every `b, c` (the same node for `c, b`).
    pub gamma: Vec<Vec<Vec<NodeId>>>,
    /// Independent `R_abcd` components with their indices.
    pub riemann_low: Vec<([usize; 4], NodeId)>,
}

/// Index pairs `(a, b)` with `a < b`, in lexicographic order.
pub fn pairs(n: usize) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            v.push((a, b));
        }
    }
    v
}

/// The independent components of a tensor with Riemann's symmetries in `n` dimensions:
/// `(a<b, c<d, (ab) <= (cd))` less, for every `a<b<c<d`, the component `R_adbc` fixed by the
/// cyclic identity `R_abcd + R_acdb + R_adbc = 0`.
pub fn riemann_independent(n: usize, cyclic: bool) -> Vec<[usize; 4]> {
    let ps = pairs(n);
    let mut out = Vec::new();
    for (i, &(a, b)) in ps.iter().enumerate() {
        for &(c, d) in &ps[i..] {
            if cyclic && is_cyclic_dependent([a, b, c, d]) {
                continue;
            }
            out.push([a, b, c, d]);
        }
    }
    out
}

/// Whether a stored key `[a,b,c,d]` (a<b, c<d, (ab)<=(cd)) is the pairing `(wz, xy)` of four
/// distinct indices `w<x<y<z`; the other two pairings `(wx, yz)` and `(wy, xz)` are kept and
/// the cyclic identity `R_wxyz + R_wyzx + R_wzxy = 0` rebuilds this one.
fn is_cyclic_dependent(ix: [usize; 4]) -> bool {
    let [a, b, c, d] = ix;
    a < c && c < d && d < b
}

/// Expresses any `R_abcd` through the independent ones: `(sign, index of stored component)`
/// terms, or an empty list for a component that vanishes by antisymmetry.
pub fn riemann_lookup(stored: &[[usize; 4]], ix: [usize; 4]) -> Vec<(i64, usize)> {
    let [a, b, c, d] = ix;
    if a == b || c == d {
        return vec![];
    }
    let mut sign = 1;
    let (a, b) = if a < b {
        (a, b)
    } else {
        sign = -sign;
        (b, a)
    };
    let (c, d) = if c < d {
        (c, d)
    } else {
        sign = -sign;
        (d, c)
    };
    let (p, q) = if (a, b) <= (c, d) {
        ((a, b), (c, d))
    } else {
        ((c, d), (a, b))
    };
    let key = [p.0, p.1, q.0, q.1];
    if let Some(i) = stored.iter().position(|s| *s == key) {
        return vec![(sign, i)];
    }
    // Dependent member R_{wz,xy} = -R_{wx,yz}... from R_wxyz + R_wyzx + R_wzxy = 0:
    // R_{wz,xy} = -R_{wx,yz} - R_{wy,zx} = -R_{wx,yz} + R_{wy,xz}.
    let [w, z, x, y] = key;
    let first = riemann_lookup(stored, [w, x, y, z]);
    let second = riemann_lookup(stored, [w, y, x, z]);
    let mut out: Vec<(i64, usize)> = first.into_iter().map(|(s, i)| (-s * sign, i)).collect();
    out.extend(second.into_iter().map(|(s, i)| (s * sign, i)));
    out
}

impl Curvature {
    /// Derives everything from `metric`.
    pub fn derive(arena: &mut Arena, metric: &Metric) -> Curvature {
        let n = metric.coords.len();
        let (g_inv, inverse_method) = inverse_metric(arena, metric);
        let g = &metric.g;
        let mut dg = vec![vec![vec![arena.int(0); n]; n]; n];
        for c in 0..n {
            for a in 0..n {
                for b in a..n {
                    let d = arena.diff(g[a][b], metric.coords[c]);
                    dg[c][a][b] = d;
                    dg[c][b][a] = d;
                }
            }
        }
        let half = Q::new(1, 2);
        let mut gamma_first = vec![vec![vec![arena.int(0); n]; n]; n];
        for d in 0..n {
            for b in 0..n {
                for c in b..n {
                    let m = arena.neg(dg[d][b][c]);
                    let s = arena.add(&[dg[b][d][c], dg[c][d][b], m]);
                    let v = arena.scale(half.clone(), s);
                    gamma_first[d][b][c] = v;
                    gamma_first[d][c][b] = v;
                }
            }
        }
        let rank_one = metric
            .kerr_schild
            .as_ref()
            .map(|ks| RankOneInverse::new(arena, ks))
            .filter(|ro| ro.null);
        let mut gamma = vec![vec![vec![arena.int(0); n]; n]; n];
        for b in 0..n {
            for c in b..n {
                let low: Vec<NodeId> = (0..n).map(|d| gamma_first[d][b][c]).collect();
                let up = raise_with(arena, &g_inv, rank_one.as_ref(), &low);
                for a in 0..n {
                    gamma[a][b][c] = up[a];
                    gamma[a][c][b] = up[a];
                }
            }
        }
        let mut curv = Curvature {
            n,
            g_inv,
            rank_one,
            inverse_method,
            dg,
            gamma_first,
            gamma,
            riemann_low: Vec::new(),
        };
        curv.riemann_low = riemann_independent(n, n == 4)
            .into_iter()
            .map(|ix| (ix, curv.riemann_component(arena, metric, ix)))
            .collect();
        curv
    }

    /// `R_abcd = ½(∂_b∂_c g_ad + ∂_a∂_d g_bc − ∂_a∂_c g_bd − ∂_b∂_d g_ac)
    ///          + Γ_ebc Γ^e_ad − Γ_ebd Γ^e_ac`.
    fn riemann_component(&self, arena: &mut Arena, metric: &Metric, ix: [usize; 4]) -> NodeId {
        let [a, b, c, d] = ix;
        let x = &metric.coords;
        let dd = |arena: &mut Arena, i: usize, j: usize, p: usize, q: usize| {
            arena.diff(self.dg[i][p][q], x[j])
        };
        let t1 = dd(arena, c, b, a, d);
        let t2 = dd(arena, d, a, b, c);
        let t3 = dd(arena, c, a, b, d);
        let t4 = dd(arena, d, b, a, c);
        let m3 = arena.neg(t3);
        let m4 = arena.neg(t4);
        let second = arena.add(&[t1, t2, m3, m4]);
        let mut terms = vec![arena.scale(Q::new(1, 2), second)];
        for e in 0..self.n {
            let p = arena.mul(&[self.gamma_first[e][b][c], self.gamma[e][a][d]]);
            let q = arena.mul(&[self.gamma_first[e][b][d], self.gamma[e][a][c]]);
            let q = arena.neg(q);
            terms.push(p);
            terms.push(q);
        }
        arena.add(&terms)
    }

    /// Raises an index with this metric's inverse (see [`raise_with`]).
    pub fn raise(&self, arena: &mut Arena, low: &[NodeId]) -> Vec<NodeId> {
        raise_with(arena, &self.g_inv, self.rank_one.as_ref(), low)
    }

    /// The independent `R_abcd` indices, in storage order.
    pub fn riemann_indices(&self) -> Vec<[usize; 4]> {
        self.riemann_low.iter().map(|p| p.0).collect()
    }

    /// `R_abcd` for any indices, rebuilt from the independent components.
    pub fn riemann_low_full(&self, arena: &mut Arena) -> Vec<Vec<Vec<Vec<NodeId>>>> {
        let n = self.n;
        let stored = self.riemann_indices();
        let zero = arena.int(0);
        let mut r = vec![vec![vec![vec![zero; n]; n]; n]; n];
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    for d in 0..n {
                        let terms: Vec<NodeId> = riemann_lookup(&stored, [a, b, c, d])
                            .into_iter()
                            .map(|(s, i)| arena.scale(Q::from(s), self.riemann_low[i].1))
                            .collect();
                        r[a][b][c][d] = arena.add(&terms);
                    }
                }
            }
        }
        r
    }

    /// `R^a_bcd = g^ae R_ebcd` for any indices.
    pub fn riemann_up(&self, arena: &mut Arena) -> Vec<Vec<Vec<Vec<NodeId>>>> {
        let low = self.riemann_low_full(arena);
        let n = self.n;
        let zero = arena.int(0);
        let mut r = vec![vec![vec![vec![zero; n]; n]; n]; n];
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    for d in c + 1..n {
                        let terms: Vec<NodeId> = (0..n)
                            .map(|e| arena.mul(&[self.g_inv[a][e], low[e][b][c][d]]))
                            .collect();
                        let v = arena.add(&terms);
                        r[a][b][c][d] = v;
                        r[a][b][d][c] = arena.neg(v);
                    }
                }
            }
        }
        r
    }

    /// `R_bd = g^ac R_abcd`, for all `b, d` (symmetric; built for `b <= d`).
    pub fn ricci(&self, arena: &mut Arena) -> Vec<Vec<NodeId>> {
        let low = self.riemann_low_full(arena);
        let n = self.n;
        let zero = arena.int(0);
        let mut ric = vec![vec![zero; n]; n];
        for b in 0..n {
            for d in b..n {
                let mut terms = Vec::new();
                for a in 0..n {
                    for c in 0..n {
                        if !arena.is_zero(self.g_inv[a][c]) {
                            terms.push(arena.mul(&[self.g_inv[a][c], low[a][b][c][d]]));
                        }
                    }
                }
                let v = arena.add(&terms);
                ric[b][d] = v;
                ric[d][b] = v;
            }
        }
        ric
    }

    /// The Ricci scalar `R = g^bd R_bd`.
    pub fn ricci_scalar(&self, arena: &mut Arena) -> NodeId {
        let ric = self.ricci(arena);
        let mut terms = Vec::new();
        for b in 0..self.n {
            for d in 0..self.n {
                terms.push(arena.mul(&[self.g_inv[b][d], ric[b][d]]));
            }
        }
        arena.add(&terms)
    }

    /// `K = R_abcd R^abcd = 4 tr(R G R G)` over bivector pairs, where
    /// `G^{ab,ef} = g^ae g^bf − g^af g^be`.
    pub fn kretschmann(&self, arena: &mut Arena) -> NodeId {
        let n = self.n;
        let ps = pairs(n);
        let low = self.riemann_low_full(arena);
        let m = ps.len();
        let mut gb = vec![vec![arena.int(0); m]; m];
        for (i, &(a, b)) in ps.iter().enumerate() {
            for (j, &(e, f)) in ps.iter().enumerate() {
                let p = arena.mul(&[self.g_inv[a][e], self.g_inv[b][f]]);
                let q = arena.mul(&[self.g_inv[a][f], self.g_inv[b][e]]);
                gb[i][j] = arena.sub(p, q);
            }
        }
        let rb: Vec<Vec<NodeId>> = ps
            .iter()
            .map(|&(a, b)| ps.iter().map(|&(c, d)| low[a][b][c][d]).collect())
            .collect();
        // M = R G.
        let mut mm = vec![vec![arena.int(0); m]; m];
        for i in 0..m {
            for j in 0..m {
                let terms: Vec<NodeId> = (0..m).map(|k| arena.mul(&[rb[i][k], gb[k][j]])).collect();
                mm[i][j] = arena.add(&terms);
            }
        }
        let mut terms = Vec::new();
        for i in 0..m {
            for j in 0..m {
                terms.push(arena.mul(&[mm[i][j], mm[j][i]]));
            }
        }
        let tr = arena.add(&terms);
        arena.scale(Q::from(4), tr)
    }
}

/// Raises an index: `T^a = g^ab T_b`. With a rank-one inverse `g^ab = F^ab − f u^a u^b` this is
/// `F^ab T_b − f u^a (u·T)`, so the scalar `u·T` is formed once instead of contracting a dense
/// `g^ab` row by row.
pub fn raise_with(
    arena: &mut Arena,
    g_inv: &[Vec<NodeId>],
    rank_one: Option<&RankOneInverse>,
    low: &[NodeId],
) -> Vec<NodeId> {
    let n = low.len();
    match rank_one {
        Some(ro) => {
            let dot: Vec<NodeId> = (0..n).map(|b| arena.mul(&[ro.up[b], low[b]])).collect();
            let dot = arena.add(&dot);
            let fd = arena.mul(&[ro.factor, dot]);
            (0..n)
                .map(|a| {
                    let mut t: Vec<NodeId> = (0..n)
                        .map(|b| arena.mul(&[ro.flat_inv[a][b], low[b]]))
                        .collect();
                    let r = arena.mul(&[ro.up[a], fd]);
                    t.push(arena.neg(r));
                    arena.add(&t)
                })
                .collect()
        }
        None => (0..n)
            .map(|a| {
                let t: Vec<NodeId> = (0..n).map(|b| arena.mul(&[g_inv[a][b], low[b]])).collect();
                arena.add(&t)
            })
            .collect(),
    }
}

/// The inverse of a rank-one update `g = F + s l l`: `g^-1 = F^-1 - factor u u` with
/// `u = F^-1 l` and `factor = s` when `l` is null (proved), else `s / (1 + s l·u)`.
#[derive(Clone, Debug)]
pub struct RankOneInverse {
    /// `F^-1`, constant.
    pub flat_inv: Vec<Vec<NodeId>>,
    /// `u^a = F^ab l_b`.
    pub up: Vec<NodeId>,
    /// The factor in front of `u^a u^b`.
    pub factor: NodeId,
    /// Whether `l` was proved null, so that `factor` is the plain scale.
    pub null: bool,
}

impl RankOneInverse {
    /// Derives the inverse pieces of a Kerr-Schild structure.
    pub fn new(arena: &mut Arena, ks: &KerrSchild) -> RankOneInverse {
        let n = ks.l.len();
        let flat_inv = block_inverse(arena, &ks.flat);
        let up: Vec<NodeId> = (0..n)
            .map(|a| {
                let t: Vec<NodeId> = (0..n)
                    .map(|b| arena.mul(&[flat_inv[a][b], ks.l[b]]))
                    .collect();
                arena.add(&t)
            })
            .collect();
        let t: Vec<NodeId> = (0..n).map(|a| arena.mul(&[up[a], ks.l[a]])).collect();
        let norm = arena.add(&t);
        let null = arena.is_zero(norm) || crate::poly::proves_zero(arena, norm) == Some(true);
        let factor = if null {
            ks.scale
        } else {
            let sn = arena.mul(&[ks.scale, norm]);
            let one = arena.int(1);
            let den = arena.add(&[one, sn]);
            arena.div(ks.scale, den)
        };
        RankOneInverse {
            flat_inv,
            up,
            factor,
            null,
        }
    }
}

/// The inverse metric: the Kerr-Schild shortcut when the vector is proved null, otherwise
/// Sherman-Morrison for a rank-one update or cofactors within blocks.
pub fn inverse_metric(arena: &mut Arena, metric: &Metric) -> (Vec<Vec<NodeId>>, InverseMethod) {
    let n = metric.coords.len();
    if let Some(ks) = &metric.kerr_schild {
        let ro = RankOneInverse::new(arena, ks);
        let mut inv = vec![vec![arena.int(0); n]; n];
        for a in 0..n {
            for b in a..n {
                let p = arena.mul(&[ro.factor, ro.up[a], ro.up[b]]);
                let v = arena.sub(ro.flat_inv[a][b], p);
                inv[a][b] = v;
                inv[b][a] = v;
            }
        }
        let method = if ro.null {
            InverseMethod::KerrSchildNull
        } else {
            InverseMethod::ShermanMorrison
        };
        return (inv, method);
    }
    (block_inverse(arena, &metric.g), InverseMethod::Blocks)
}

/// Inverts a symmetric matrix of expressions block by block: the connected components of its
/// sparsity graph are inverted separately by cofactors.
pub fn block_inverse(arena: &mut Arena, m: &[Vec<NodeId>]) -> Vec<Vec<NodeId>> {
    let n = m.len();
    let mut block = vec![usize::MAX; n];
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if block[start] != usize::MAX {
            continue;
        }
        let id = blocks.len();
        let mut members = vec![start];
        block[start] = id;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for j in 0..n {
                if block[j] == usize::MAX && (!arena.is_zero(m[i][j]) || !arena.is_zero(m[j][i])) {
                    block[j] = id;
                    members.push(j);
                }
            }
            k += 1;
        }
        members.sort_unstable();
        blocks.push(members);
    }
    let zero = arena.int(0);
    let mut inv = vec![vec![zero; n]; n];
    for members in &blocks {
        let sub: Vec<Vec<NodeId>> = members
            .iter()
            .map(|&i| members.iter().map(|&j| m[i][j]).collect())
            .collect();
        let mut det = determinant(arena, &sub);
        if members.len() > 1 {
            // Prefer the exactly reduced determinant when it is smaller (BL Kerr: −Δ sin²θ).
            if let Some(d) = crate::poly::simplify_quotient(arena, det) {
                if arena.reachable(&[d]).len() < arena.reachable(&[det]).len() {
                    det = d;
                }
            }
        }
        let inv_det = arena.powi(det, -1);
        let k = members.len();
        for (bi, &i) in members.iter().enumerate() {
            for (bj, &j) in members.iter().enumerate() {
                // (A^-1)_ij = C_ji / det.
                let v = if k == 1 {
                    inv_det
                } else {
                    let minor = minor_matrix(&sub, bj, bi);
                    let c = determinant(arena, &minor);
                    let c = if (bi + bj) % 2 == 1 { arena.neg(c) } else { c };
                    arena.mul(&[c, inv_det])
                };
                inv[i][j] = v;
            }
        }
    }
    inv
}

fn minor_matrix(m: &[Vec<NodeId>], row: usize, col: usize) -> Vec<Vec<NodeId>> {
    m.iter()
        .enumerate()
        .filter(|(i, _)| *i != row)
        .map(|(_, r)| {
            r.iter()
                .enumerate()
                .filter(|(j, _)| *j != col)
                .map(|(_, &v)| v)
                .collect()
        })
        .collect()
}

/// The determinant by cofactor expansion along the first row (skipping zeros).
pub fn determinant(arena: &mut Arena, m: &[Vec<NodeId>]) -> NodeId {
    match m.len() {
        0 => arena.int(1),
        1 => m[0][0],
        _ => {
            let mut terms = Vec::new();
            for j in 0..m.len() {
                if arena.is_zero(m[0][j]) {
                    continue;
                }
                let minor = minor_matrix(m, 0, j);
                let d = determinant(arena, &minor);
                let t = arena.mul(&[m[0][j], d]);
                terms.push(if j % 2 == 1 { arena.neg(t) } else { t });
            }
            arena.add(&terms)
        }
    }
}
