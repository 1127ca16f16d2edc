//! The inverse metric, and raising an index with it.
//!
//! A Kerr-Schild metric `g_ab = F_ab + s l_a l_b` whose vector is proved null (by reducing
//! `F^ab l_a l_b` modulo the file's `such that` relations) has `g^ab = F^ab − s l^a l^b`;
//! a rank-one update whose vector is not null is inverted by Sherman-Morrison; a sum of two
//! such terms `F + s_1 l_1 l_1 + s_2 l_2 l_2` by the rank-two Woodbury identity in closed form;
//! any other metric by cofactors within the blocks of its sparsity pattern.

use crate::expr::matrix::block_inverse;
use crate::expr::{Arena, NodeId};
use crate::model::{KerrSchild, Metric};

/// How the inverse metric was obtained (reported by `metricgen stats`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InverseMethod {
    /// `g^ab = flat^ab - scale l^a l^b`: the Kerr-Schild vector was proved null.
    KerrSchildNull,
    /// Sherman-Morrison for a rank-one update whose vector is not null.
    ShermanMorrison,
    /// Woodbury for two Kerr-Schild terms: `g^ab = F^ab − Σ_ij M_ij u_i^a u_j^b`.
    RankTwo,
    /// Cofactors within the blocks of the metric's sparsity pattern.
    Blocks,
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
        let null = arena.is_zero(norm) || crate::expr::poly::proves_zero(arena, norm) == Some(true);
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

/// The inverse metric of a [`Metric`].
#[derive(Clone, Debug)]
pub struct Inverse {
    /// `g^ab`.
    pub matrix: Vec<Vec<NodeId>>,
    /// How it was found.
    pub method: InverseMethod,
    /// The rank-one pieces `g^ab = F^ab − f u^a u^b`, for a metric written in Kerr-Schild
    /// form (null vector or not).
    pub rank_one: Option<RankOneInverse>,
    /// The rank-two pieces, for a metric written as the sum of two Kerr-Schild terms.
    pub rank_two: Option<RankTwoInverse>,
}

/// The inverse of a rank-two update `g = F + s_1 l_1 l_1 + s_2 l_2 l_2` (Woodbury):
/// with `u_i = F^-1 l_i` and `G_ij = l_i · u_j`,
/// `g^-1 = F^-1 − Σ_ij M_ij u_i u_j`, `M = (I + S G)^-1 S` with `S = diag(s_i)`, i.e.
/// `M = [[s_1 (1 + s_2 G_22), −s_1 s_2 G_12], [−s_1 s_2 G_12, s_2 (1 + s_1 G_11)]] / D` and
/// `D = (1 + s_1 G_11)(1 + s_2 G_22) − s_1 s_2 G_12²`. A covector proved null has `G_ii = 0`.
#[derive(Clone, Debug)]
pub struct RankTwoInverse {
    /// `F^-1`, constant.
    pub flat_inv: Vec<Vec<NodeId>>,
    /// The scales `s_i`.
    pub scale: [NodeId; 2],
    /// The covectors `l_i`.
    pub low: [Vec<NodeId>; 2],
    /// `u_i^a = F^ab l_ib`.
    pub up: [Vec<NodeId>; 2],
    /// `G_ij = l_i · u_j` (symmetric; zero on the diagonal for a covector proved null).
    pub gram: [[NodeId; 2]; 2],
    /// `M_ij` (symmetric).
    pub m: [[NodeId; 2]; 2],
}

impl RankTwoInverse {
    /// Derives the inverse pieces of two Kerr-Schild terms with the same constant part.
    pub fn new(arena: &mut Arena, terms: [&KerrSchild; 2]) -> RankTwoInverse {
        let n = terms[0].l.len();
        let flat_inv = block_inverse(arena, &terms[0].flat);
        let raise = |arena: &mut Arena, l: &[NodeId]| -> Vec<NodeId> {
            (0..n)
                .map(|a| {
                    let t: Vec<NodeId> =
                        (0..n).map(|b| arena.mul(&[flat_inv[a][b], l[b]])).collect();
                    arena.add(&t)
                })
                .collect()
        };
        let up = [raise(arena, &terms[0].l), raise(arena, &terms[1].l)];
        let mut gram = [[arena.int(0); 2]; 2];
        for i in 0..2 {
            for j in i..2 {
                let t: Vec<NodeId> = (0..n)
                    .map(|a| arena.mul(&[terms[i].l[a], up[j][a]]))
                    .collect();
                let mut d = arena.add(&t);
                if crate::expr::poly::proves_zero(arena, d) == Some(true) {
                    d = arena.int(0);
                }
                gram[i][j] = d;
                gram[j][i] = d;
            }
        }
        let [s1, s2] = [terms[0].scale, terms[1].scale];
        let one = arena.int(1);
        let s1g11 = arena.mul(&[s1, gram[0][0]]);
        let s2g22 = arena.mul(&[s2, gram[1][1]]);
        let a11 = arena.add(&[one, s1g11]);
        let a22 = arena.add(&[one, s2g22]);
        let g12sq = arena.powi(gram[0][1], 2);
        let cross = arena.mul(&[s1, s2, g12sq]);
        let diag = arena.mul(&[a11, a22]);
        let det = arena.sub(diag, cross);
        let inv_det = arena.div(one, det);
        let m11 = arena.mul(&[s1, a22, inv_det]);
        let m22 = arena.mul(&[s2, a11, inv_det]);
        let m12 = arena.mul(&[s1, s2, gram[0][1], inv_det]);
        let m12 = arena.neg(m12);
        RankTwoInverse {
            flat_inv,
            scale: [s1, s2],
            low: [terms[0].l.clone(), terms[1].l.clone()],
            up,
            gram,
            m: [[m11, m12], [m12, m22]],
        }
    }

    /// `y_i = Σ_j M_ij (u_j · p)`, so that `g^ab p_b = F^ab p_b − Σ_i y_i u_i^a`; also returns
    /// `w_i = u_i · p`.
    pub fn coefficients(&self, arena: &mut Arena, p: &[NodeId]) -> ([NodeId; 2], [NodeId; 2]) {
        let n = p.len();
        let w: [NodeId; 2] = std::array::from_fn(|i| {
            let t: Vec<NodeId> = (0..n).map(|a| arena.mul(&[self.up[i][a], p[a]])).collect();
            arena.add(&t)
        });
        let y: [NodeId; 2] = std::array::from_fn(|i| {
            let a = arena.mul(&[self.m[i][0], w[0]]);
            let b = arena.mul(&[self.m[i][1], w[1]]);
            arena.add(&[a, b])
        });
        (w, y)
    }
}

impl Inverse {
    /// The rank-one pieces when the Kerr-Schild vector was proved null, so that
    /// `f` is the plain scale: the form in which indices are raised.
    pub fn null_rank_one(&self) -> Option<&RankOneInverse> {
        self.rank_one.as_ref().filter(|ro| ro.null)
    }
}

/// The inverse metric: the Kerr-Schild shortcut when the vector is proved null, otherwise
/// Sherman-Morrison for a rank-one update or cofactors within blocks.
pub fn inverse_metric(arena: &mut Arena, metric: &Metric) -> Inverse {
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
        return Inverse {
            matrix: inv,
            method,
            rank_one: Some(ro),
            rank_two: None,
        };
    }
    if let [k1, k2] = metric.kerr_schild_sum.as_slice() {
        let rt = RankTwoInverse::new(arena, [k1, k2]);
        let mut inv = vec![vec![arena.int(0); n]; n];
        for a in 0..n {
            for b in a..n {
                let mut t = vec![rt.flat_inv[a][b]];
                for i in 0..2 {
                    for j in 0..2 {
                        let p = arena.mul(&[rt.m[i][j], rt.up[i][a], rt.up[j][b]]);
                        t.push(arena.neg(p));
                    }
                }
                let v = arena.add(&t);
                inv[a][b] = v;
                inv[b][a] = v;
            }
        }
        return Inverse {
            matrix: inv,
            method: InverseMethod::RankTwo,
            rank_one: None,
            rank_two: Some(rt),
        };
    }
    Inverse {
        matrix: block_inverse(arena, &metric.g),
        method: InverseMethod::Blocks,
        rank_one: None,
        rank_two: None,
    }
}
