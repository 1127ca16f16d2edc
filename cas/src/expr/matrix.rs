//! Matrices of expressions: determinants and inverses by cofactors.
//!
//! Used to check that a metric is not degenerate, to invert the constant background of a
//! Kerr-Schild metric and to invert metrics given by components. A symmetric matrix is
//! inverted block by block (the connected components of its sparsity pattern), so a
//! block-diagonal metric costs only its blocks' cofactors.

use crate::expr::{Arena, NodeId};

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
            if let Some(d) = crate::expr::poly::simplify_quotient(arena, det) {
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
