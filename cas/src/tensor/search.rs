//! The canonical search for one monomial: contraction of `δ` and `g^ab g_bc`, then the
//! lexicographically least way of writing its tensor factors over factor orders, the heads'
//! symmetry images and namings of the summed indices.
//!
//! Invariant: the search keeps every partial candidate that ties for the least encoding so
//! far (at most [`MAX_BEAM`] of them), so two monomials equal up to commutation, declared
//! monoterm symmetry and renaming get the same result; when tying candidates end with opposite
//! signs the monomial equals minus itself and vanishes.

use super::canon::{Base, CSlot, Label, Mono};
use super::context::{Context, HeadId, HeadKind, KindId};
use crate::expr::rational::Q;
use rustc_hash::{FxHashMap, FxHashSet};

/// Most candidate states kept per step of the canonical search.
pub const MAX_BEAM: usize = 512;

/// Removes `δ^a_b` contracted with another index, traces `δ^a_a`, and `g^ab g_bc`.
pub(crate) fn contract_identities(m: &mut Mono, ctx: &Context) {
    loop {
        let mut changed = false;
        // g^ab g_bc -> δ^a_c.
        'pairs: for p in 0..m.factors.len() {
            let Base::Atom {
                head: hp,
                slots: sp,
                derivs: dp,
            } = &m.factors[p].0
            else {
                continue;
            };
            if ctx.head(*hp).kind != HeadKind::InverseMetric || !dp.is_empty() || sp.len() != 2 {
                continue;
            }
            for q in 0..m.factors.len() {
                let Base::Atom {
                    head: hq,
                    slots: sq,
                    derivs: dq,
                } = &m.factors[q].0
                else {
                    continue;
                };
                if q == p
                    || ctx.head(*hq).kind != HeadKind::Metric
                    || !dq.is_empty()
                    || sq.len() != 2
                {
                    continue;
                }
                if sp[0].kind != sq[0].kind {
                    continue;
                }
                let shared: Vec<(usize, usize)> = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .filter(|&(i, j)| {
                        matches!(sp[i].label, Label::Dummy(_)) && sp[i].label == sq[j].label
                    })
                    .collect();
                if shared.is_empty() {
                    continue;
                }
                let kind = sp[0].kind;
                let (a, b) = (p.max(q), p.min(q));
                if shared.len() >= 2 {
                    let dim = ctx.kind(kind).dim as i64;
                    m.coeff = &m.coeff * &Q::from(dim);
                    m.factors.remove(a);
                    m.factors.remove(b);
                } else {
                    let (i, j) = shared[0];
                    let up = sp[1 - i];
                    let lo = sq[1 - j];
                    let delta = ctx.delta(kind);
                    m.factors.remove(a);
                    m.factors.remove(b);
                    m.factors.push((
                        Base::Atom {
                            head: delta,
                            slots: vec![up, lo],
                            derivs: vec![],
                        },
                        Q::one(),
                    ));
                }
                changed = true;
                break 'pairs;
            }
        }
        // δ contractions.
        for p in 0..m.factors.len() {
            let Base::Atom {
                head,
                slots,
                derivs,
            } = &m.factors[p].0
            else {
                continue;
            };
            let kind = ctx.head(*head).kind;
            if kind != HeadKind::Delta || !derivs.is_empty() || slots.len() != 2 {
                continue;
            }
            let (s0, s1) = (slots[0], slots[1]);
            if s0.label == s1.label {
                let dim = ctx.kind(s0.kind).dim as i64;
                m.coeff = &m.coeff * &Q::from(dim);
                m.factors.remove(p);
                changed = true;
                break;
            }
            let mut done = false;
            for (mine, other) in [(s0, s1), (s1, s0)] {
                if !matches!(mine.label, Label::Dummy(_)) {
                    continue;
                }
                // The other occurrence of `mine`'s label, outside the delta.
                let target = mine.label;
                let mut found = false;
                for (q, (b, _)) in m.factors.iter_mut().enumerate() {
                    if q == p {
                        continue;
                    }
                    for s in b.labels_mut() {
                        if s.label == target {
                            s.label = other.label;
                            found = true;
                            break;
                        }
                    }
                    if found {
                        break;
                    }
                }
                if found {
                    m.factors.remove(p);
                    done = true;
                    break;
                }
            }
            if done {
                changed = true;
                break;
            }
        }
        if !changed {
            break;
        }
    }
}

const TAG_FREE: u64 = 0;
const TAG_SLOT: u64 = 1;
const TAG_DUMMY: u64 = 2;

fn slot_token(s: &CSlot, dummy: u64) -> u64 {
    let (tag, v) = match s.label {
        Label::Free(c) => (TAG_FREE, c as u64),
        Label::Slot(k) => (TAG_SLOT, k as u64),
        Label::Dummy(_) => (TAG_DUMMY, dummy),
    };
    ((s.kind.0 as u64) << 40) | ((s.upper as u64) << 39) | (tag << 32) | v
}

/// One way of writing a tensor factor: its slots (then derivative slots) after a symmetry.
struct Image {
    sign: i8,
    slots: Vec<CSlot>,
    /// Local dummy number per slot, or `u32::MAX`.
    dummies: Vec<u32>,
}

struct Factor {
    head: HeadId,
    nslots: usize,
    images: Vec<Image>,
    key: (u32, usize, Vec<u64>),
}

fn permutations_preserving(kinds: &[KindId]) -> Vec<Vec<usize>> {
    let n = kinds.len();
    let mut out = Vec::new();
    let mut cur: Vec<usize> = Vec::with_capacity(n);
    let mut used = vec![false; n];
    fn rec(
        k: usize,
        kinds: &[KindId],
        cur: &mut Vec<usize>,
        used: &mut [bool],
        out: &mut Vec<Vec<usize>>,
    ) {
        if k == kinds.len() {
            out.push(cur.clone());
            return;
        }
        for j in 0..kinds.len() {
            if !used[j] && kinds[j] == kinds[k] {
                used[j] = true;
                cur.push(j);
                rec(k + 1, kinds, cur, used, out);
                cur.pop();
                used[j] = false;
            }
        }
    }
    if n <= 5 {
        rec(0, kinds, &mut cur, &mut used, &mut out);
    } else {
        out.push((0..n).collect());
    }
    out
}

#[derive(Clone)]
struct State {
    used: u64,
    map: Vec<u32>,
    next: u32,
    sign: i8,
    picks: Vec<(usize, usize)>,
}

/// The canonical order, images and dummy names of a monomial's tensor factors, and the sign
/// picked up; `None` when the monomial equals minus itself.
pub(crate) fn search(tensors: Vec<Base>, ctx: &Context) -> Option<(i8, Vec<Base>)> {
    if tensors.is_empty() {
        return Some((1, vec![]));
    }
    // Local dummy numbers.
    let mut local: FxHashMap<u32, u32> = FxHashMap::default();
    for b in &tensors {
        for s in b.labels() {
            if let Label::Dummy(d) = s.label {
                let n = local.len() as u32;
                local.entry(d).or_insert(n);
            }
        }
    }
    let nd = local.len();
    let mut factors: Vec<Factor> = Vec::with_capacity(tensors.len());
    for b in &tensors {
        let Base::Atom {
            head,
            slots,
            derivs,
        } = b
        else {
            continue;
        };
        let h = ctx.head(*head);
        // Derivative slots sorted by kind; permuted within a kind.
        let mut derivs = derivs.clone();
        derivs.sort_by_key(|s| s.kind);
        let dkinds: Vec<KindId> = derivs.iter().map(|s| s.kind).collect();
        let dperms = permutations_preserving(&dkinds);
        let group = if h.group.elements.first().map(|e| e.perm.len()) == Some(slots.len()) {
            h.group.elements.clone()
        } else {
            vec![super::perm::SignedPerm::identity(slots.len())]
        };
        let mut images: Vec<Image> = Vec::new();
        let mut seen: FxHashSet<(i8, Vec<CSlot>)> = FxHashSet::default();
        for g in &group {
            let mut s: Vec<CSlot> = g.apply(slots);
            let base_len = s.len();
            for dp in &dperms {
                s.truncate(base_len);
                s.extend(dp.iter().map(|&k| derivs[k]));
                if seen.insert((g.sign, s.clone())) {
                    let dummies = s
                        .iter()
                        .map(|x| match x.label {
                            Label::Dummy(d) => local[&d],
                            _ => u32::MAX,
                        })
                        .collect();
                    images.push(Image {
                        sign: g.sign,
                        slots: s.clone(),
                        dummies,
                    });
                }
            }
        }
        let mut key: Vec<u64> = slots
            .iter()
            .chain(derivs.iter())
            .map(|s| slot_token(s, 0xFFFF_FFFF))
            .collect();
        key.sort_unstable();
        factors.push(Factor {
            head: *head,
            nslots: slots.len(),
            images,
            key: (head.0, derivs.len(), key),
        });
    }
    let mut order: Vec<usize> = (0..factors.len()).collect();
    order.sort_by(|&a, &b| factors[a].key.cmp(&factors[b].key));
    // Class of each position: the factors sharing its key.
    let mut classes: Vec<Vec<usize>> = Vec::new();
    for &f in &order {
        match classes.last_mut() {
            Some(c) if factors[c[0]].key == factors[f].key => c.push(f),
            _ => classes.push(vec![f]),
        }
    }
    let mut positions: Vec<usize> = Vec::new();
    for (ci, c) in classes.iter().enumerate() {
        positions.extend((0..c.len()).map(|_| ci));
    }
    let big = factors.len() > 64;
    let mut states = vec![State {
        used: 0,
        map: vec![u32::MAX; nd],
        next: 0,
        sign: 1,
        picks: Vec::new(),
    }];
    let mut chunk: Vec<u64> = Vec::new();
    for (pos, &ci) in positions.iter().enumerate() {
        let mut best: Option<Vec<u64>> = None;
        let mut next_states: Vec<State> = Vec::new();
        let mut seen: FxHashSet<(u64, Vec<u32>, i8)> = FxHashSet::default();
        for st in &states {
            for &f in &classes[ci] {
                let bit = if big { 0 } else { 1u64 << f };
                if big {
                    if st.picks.iter().any(|p| p.0 == f) {
                        continue;
                    }
                } else if st.used & bit != 0 {
                    continue;
                }
                for (ii, im) in factors[f].images.iter().enumerate() {
                    let mut map = st.map.clone();
                    let mut next = st.next;
                    chunk.clear();
                    for (s, &d) in im.slots.iter().zip(&im.dummies) {
                        let v = if d == u32::MAX {
                            0
                        } else {
                            if map[d as usize] == u32::MAX {
                                map[d as usize] = next;
                                next += 1;
                            }
                            map[d as usize] as u64
                        };
                        chunk.push(slot_token(s, v));
                    }
                    let ord = match &best {
                        None => std::cmp::Ordering::Less,
                        Some(b) => chunk.as_slice().cmp(b.as_slice()),
                    };
                    if ord == std::cmp::Ordering::Greater {
                        continue;
                    }
                    if ord == std::cmp::Ordering::Less {
                        best = Some(chunk.clone());
                        next_states.clear();
                        seen.clear();
                    }
                    let sign = st.sign * im.sign;
                    let used = st.used | bit;
                    if !seen.insert((used, map.clone(), sign)) {
                        continue;
                    }
                    if next_states.len() >= MAX_BEAM {
                        continue;
                    }
                    let mut picks = st.picks.clone();
                    picks.push((f, ii));
                    next_states.push(State {
                        used,
                        map,
                        next,
                        sign,
                        picks,
                    });
                }
            }
        }
        let _ = pos;
        states = next_states;
    }
    let first = states.first()?;
    if states.iter().any(|s| s.sign != first.sign) {
        return None;
    }
    let out = first
        .picks
        .iter()
        .map(|&(f, ii)| {
            let fac = &factors[f];
            let im = &fac.images[ii];
            let relabel = |s: &CSlot, d: u32| CSlot {
                label: if d == u32::MAX {
                    s.label
                } else {
                    Label::Dummy(first.map[d as usize])
                },
                ..*s
            };
            let all: Vec<CSlot> = im
                .slots
                .iter()
                .zip(&im.dummies)
                .map(|(s, &d)| relabel(s, d))
                .collect();
            Base::Atom {
                head: fac.head,
                slots: all[..fac.nslots].to_vec(),
                derivs: all[fac.nslots..].to_vec(),
            }
        })
        .collect();
    Some((first.sign, out))
}
