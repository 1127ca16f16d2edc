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
        let paired = contract_metric_pair(m, ctx);
        let traced = contract_delta(m, ctx);
        if !paired && !traced {
            break;
        }
    }
}

/// The two slots of `base` if it is an underived two-slot tensor whose head is of `kind`.
fn plain_two_slot<'b>(base: &'b Base, ctx: &Context, kind: HeadKind) -> Option<&'b [CSlot]> {
    let Base::Atom {
        head,
        slots,
        derivs,
    } = base
    else {
        return None;
    };
    if ctx.head(*head).kind != kind || !derivs.is_empty() || slots.len() != 2 {
        return None;
    }
    Some(slots)
}

/// Contracts the first `g^ab g_bc` of `m` into `δ^a_c` (or `g^ab g_ab` into the dimension);
/// whether there was one.
fn contract_metric_pair(m: &mut Mono, ctx: &Context) -> bool {
    for p in 0..m.factors.len() {
        let Some(sp) = plain_two_slot(&m.factors[p].0, ctx, HeadKind::InverseMetric) else {
            continue;
        };
        for q in 0..m.factors.len() {
            if q == p {
                continue;
            }
            let Some(sq) = plain_two_slot(&m.factors[q].0, ctx, HeadKind::Metric) else {
                continue;
            };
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
            // The indices left over (none when both are summed).
            let open = match shared.as_slice() {
                [(i, j)] => Some((sp[1 - i], sq[1 - j])),
                _ => None,
            };
            let (a, b) = (p.max(q), p.min(q));
            m.factors.remove(a);
            m.factors.remove(b);
            match open {
                None => {
                    let dim = ctx.kind(kind).dim as i64;
                    m.coeff = &m.coeff * &Q::from(dim);
                }
                Some((up, lo)) => m.factors.push((
                    Base::Atom {
                        head: ctx.delta(kind),
                        slots: vec![up, lo],
                        derivs: vec![],
                    },
                    Q::one(),
                )),
            }
            return true;
        }
    }
    false
}

/// Removes the first `δ` of `m` that is traced (`δ^a_a`, the dimension) or contracted with
/// another factor's index (which takes the `δ`'s other label); whether there was one.
fn contract_delta(m: &mut Mono, ctx: &Context) -> bool {
    for p in 0..m.factors.len() {
        let Some(slots) = plain_two_slot(&m.factors[p].0, ctx, HeadKind::Delta) else {
            continue;
        };
        let (s0, s1) = (slots[0], slots[1]);
        if s0.label == s1.label {
            let dim = ctx.kind(s0.kind).dim as i64;
            m.coeff = &m.coeff * &Q::from(dim);
            m.factors.remove(p);
            return true;
        }
        for (mine, other) in [(s0, s1), (s1, s0)] {
            if !matches!(mine.label, Label::Dummy(_)) {
                continue;
            }
            if relabel_elsewhere(m, p, mine.label, other.label) {
                m.factors.remove(p);
                return true;
            }
        }
    }
    false
}

/// Renames the first occurrence of `from` outside factor `skip` to `to`; whether there was
/// one.
fn relabel_elsewhere(m: &mut Mono, skip: usize, from: Label, to: Label) -> bool {
    for (q, (b, _)) in m.factors.iter_mut().enumerate() {
        if q == skip {
            continue;
        }
        for s in b.labels_mut() {
            if s.label == from {
                s.label = to;
                return true;
            }
        }
    }
    false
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

/// A partial candidate of the search: the factors placed so far and the names given to
/// their summed indices.
#[derive(Clone)]
struct State {
    /// Bit mask of the factors placed (when there are at most 64).
    used: u64,
    /// Canonical name per local dummy number, or `u32::MAX`.
    map: Vec<u32>,
    /// The next canonical dummy name.
    next: u32,
    sign: i8,
    /// Factor and image index per position so far.
    picks: Vec<(usize, usize)>,
}

/// The canonical order, images and dummy names of a monomial's tensor factors, and the sign
/// picked up; `None` when the monomial equals minus itself.
pub(crate) fn search(tensors: Vec<Base>, ctx: &Context) -> Option<(i8, Vec<Base>)> {
    if tensors.is_empty() {
        return Some((1, vec![]));
    }
    let local = local_dummy_numbers(&tensors);
    let factors: Vec<Factor> = tensors
        .iter()
        .filter_map(|b| factor_images(b, ctx, &local))
        .collect();
    let (classes, positions) = classes_by_key(&factors);
    let big = factors.len() > 64;
    let mut states = vec![State {
        used: 0,
        map: vec![u32::MAX; local.len()],
        next: 0,
        sign: 1,
        picks: Vec::new(),
    }];
    let mut chunk: Vec<u64> = Vec::new();
    for &ci in &positions {
        states = least_extensions(&states, &classes[ci], &factors, big, &mut chunk);
    }
    let first = states.first()?;
    if states.iter().any(|s| s.sign != first.sign) {
        return None;
    }
    Some((first.sign, written_out(first, &factors)))
}

/// A number per summed index of `tensors`, in order of first occurrence.
fn local_dummy_numbers(tensors: &[Base]) -> FxHashMap<u32, u32> {
    let mut local: FxHashMap<u32, u32> = FxHashMap::default();
    for b in tensors {
        for s in b.labels() {
            if let Label::Dummy(d) = s.label {
                let n = local.len() as u32;
                local.entry(d).or_insert(n);
            }
        }
    }
    local
}

/// The distinct ways of writing tensor factor `b` (its head's symmetry images times the
/// orders of its derivative slots within a kind), and its sort key; `None` if `b` is not a
/// tensor factor.
fn factor_images(b: &Base, ctx: &Context, local: &FxHashMap<u32, u32>) -> Option<Factor> {
    let Base::Atom {
        head,
        slots,
        derivs,
    } = b
    else {
        return None;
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
    Some(Factor {
        head: *head,
        nslots: slots.len(),
        images,
        key: (head.0, derivs.len(), key),
    })
}

/// The factors grouped into classes of equal key, in key order, and the class of each
/// position of the canonical order.
fn classes_by_key(factors: &[Factor]) -> (Vec<Vec<usize>>, Vec<usize>) {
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
    (classes, positions)
}

/// One step of the search: every extension of `states` by an unplaced factor of `class` in
/// one of its images, keeping those (at most [`MAX_BEAM`], distinct) whose encoding of the
/// new factor is least. `chunk` is scratch space.
fn least_extensions(
    states: &[State],
    class: &[usize],
    factors: &[Factor],
    big: bool,
    chunk: &mut Vec<u64>,
) -> Vec<State> {
    let mut best: Option<Vec<u64>> = None;
    let mut next_states: Vec<State> = Vec::new();
    let mut seen: FxHashSet<(u64, Vec<u32>, i8)> = FxHashSet::default();
    for st in states {
        for &f in class {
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
    next_states
}

/// The tensor factors in the order, images and dummy names that `state` picked.
fn written_out(state: &State, factors: &[Factor]) -> Vec<Base> {
    state
        .picks
        .iter()
        .map(|&(f, ii)| {
            let fac = &factors[f];
            let im = &fac.images[ii];
            let relabel = |s: &CSlot, d: u32| CSlot {
                label: if d == u32::MAX {
                    s.label
                } else {
                    Label::Dummy(state.map[d as usize])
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
        .collect()
}
