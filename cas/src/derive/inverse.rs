//! The inverse metric, and raising an index with it.
//!
//! A Kerr-Schild metric `g_ab = F_ab + s l_a l_b` whose vector is proved null (by reducing
//! `F^ab l_a l_b` modulo the file's `such that` relations) has `g^ab = F^ab − s l^a l^b`;
//! a rank-one update whose vector is not null is inverted by Sherman-Morrison; any other
//! metric by cofactors within the blocks of its sparsity pattern.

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
        };
    }
    Inverse {
        matrix: block_inverse(arena, &metric.g),
        method: InverseMethod::Blocks,
        rank_one: None,
    }
}
