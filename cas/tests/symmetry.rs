//! Symmetry detection and independent-component bases: the counts a physicist expects, the
//! storage layout of `derive::layout`, random tensors, and the tensor-formula derivations.

use cas::derive::layout::{riemann_independent, riemann_lookup};
use cas::derive::Derivation;
use cas::expr::eval::{eval_all, Env};
use cas::symmetry::{
    analyse, detect, detect_symbolic, symbolic_basis, Basis, DetectOptions, Evidence, Symmetry,
};
use cas::tensor::{expand, Bindings, Components, Context, Formula, HeadSymmetry, TensorExpr};
use cas::{Arena, NodeId, SymId, SymKind};

fn load(name: &str) -> cas::Lowered {
    let path = format!("{}/../kernels/metrics/{name}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(path).unwrap();
    cas::load(&src).unwrap()
}

/// A metric with no symmetry and a non-vanishing Ricci tensor.
const GENERIC: &str = "metric generic
coordinates t x y z
parameters p
g[t,t] = -(2 + x^2 y/7 + p z + t^2/5)
g[t,x] = x y/5 + t z/3
g[t,y] = (y^2 - z)/11
g[t,z] = p x t/13
g[x,x] = 3 + y^2/3 + t x/7
g[x,y] = z x/9 + t/17
g[x,z] = (y + t^2)/19
g[y,y] = 2 + z^2/5 + p x y/3
g[y,z] = t x y/23
g[z,z] = 4 + x^2/7 + t^3/29
";

fn generic() -> cas::Lowered {
    cas::load(GENERIC).unwrap()
}

fn count(arena: &Arena, c: &Components, opts: &DetectOptions) -> (Symmetry, usize) {
    let s = detect(arena, c, opts);
    let b = Basis::new(&c.shape, &s);
    (s, b.len())
}

/// Full components of Γ^a_bc and R_abcd straight from the formulas (no symmetry used).
fn full(arena: &mut Arena, metric: &cas::Metric) -> (Context, Bindings, Components, Components) {
    let mut ctx = Context::spacetime(4);
    let g_inv = cas::derive::inverse::inverse_metric(arena, metric).matrix;
    let mut chart = Bindings::from_metric(arena, &mut ctx, metric, &g_inv).unwrap();
    for f in [cas::derive::CHRISTOFFEL, cas::derive::FIRST_KIND] {
        let f = Formula::parse(f, &ctx).unwrap();
        let h = ctx
            .add_head(
                &f.name,
                f.rhs.slots(),
                HeadSymmetry::none(),
                cas::tensor::HeadKind::Field,
            )
            .unwrap();
        let c = expand(arena, &ctx, &chart, &f.rhs).unwrap();
        chart.set(h, c);
    }
    let gamma = chart.get(ctx.named("Gamma")[0]).unwrap().clone();
    let f = Formula::parse(cas::derive::RIEMANN, &ctx).unwrap();
    let r = expand(arena, &ctx, &chart, &f.rhs).unwrap();
    (ctx, chart, gamma, r)
}

#[test]
fn kerr_schild_christoffel_40_riemann_20_or_21() {
    let cas::Lowered { mut arena, metric } = load("kerr.metric");
    let (_, _, gamma, r) = full(&mut arena, &metric);
    let (s, n) = count(&arena, &gamma, &DetectOptions::default());
    assert_eq!(n, 40);
    assert_eq!(s.symmetric, vec![vec![1, 2]]);
    assert!(s.antisymmetric.is_empty() && s.exchanges.is_empty() && s.cyclic.is_empty());
    let opts = DetectOptions::default();
    let (s, n) = count(&arena, &r, &opts);
    assert_eq!(n, 20);
    assert_eq!(s.antisymmetric, vec![vec![0, 1], vec![2, 3]]);
    assert!(s.symmetric.is_empty());
    assert_eq!(s.exchanges.len(), 1);
    assert_eq!(
        (
            s.exchanges[0].first.clone(),
            s.exchanges[0].second.clone(),
            s.exchanges[0].sign
        ),
        (vec![0, 1], vec![2, 3], 1)
    );
    assert!(s.cyclic.contains(&[1, 2, 3]), "{:?}", s.cyclic);
    let (_, n) = count(
        &arena,
        &r,
        &DetectOptions {
            cyclic: false,
            ..DetectOptions::default()
        },
    );
    assert_eq!(n, 21);
    // The layout of `derive::layout`: same stored keys, same order, same rebuild terms.
    let b = Basis::new(&r.shape, &s);
    let keys: Vec<[usize; 4]> = b
        .independent
        .iter()
        .map(|v| [v[0], v[1], v[2], v[3]])
        .collect();
    let stored = riemann_independent(4, true);
    assert_eq!(keys, stored);
    for f in 0..256 {
        let ix = r.index(f);
        let mut mine = b.rebuild[f].clone();
        let mut theirs = riemann_lookup(&stored, [ix[0], ix[1], ix[2], ix[3]]);
        mine.sort_unstable();
        theirs.sort_unstable();
        assert_eq!(mine, theirs, "{ix:?}");
    }
    // The dependent member of the cyclic identity is a two-term combination.
    assert_eq!(b.lookup(&[0, 3, 1, 2]).len(), 2);
}

#[test]
fn generic_metric_gives_the_textbook_counts() {
    let cas::Lowered { mut arena, metric } = generic();
    let mut d = Derivation::new(&mut arena, &metric).unwrap();
    assert_eq!(d.christoffel().len(), 40);
    assert_eq!(d.riemann().len(), 20);
    assert_eq!(d.ricci(&mut arena).unwrap().len(), 10);
    let w = d.weyl(&mut arena).unwrap().clone();
    assert_eq!(w.len(), 20);
    // Explicit detection on the full tensors, from scratch.
    let (_, _, gamma, r) = full(&mut arena, &metric);
    assert_eq!(count(&arena, &gamma, &DetectOptions::default()).1, 40);
    assert_eq!(count(&arena, &r, &DetectOptions::default()).1, 20);
    let ric = d.ricci(&mut arena).unwrap().components(&mut arena);
    let (s, n) = count(&arena, &ric, &DetectOptions::default());
    assert_eq!((n, s.symmetric.clone()), (10, vec![vec![0, 1]]));
    // Weyl: 20 from its symmetries, 10 once its traces are known to vanish.
    let wc = w.components(&mut arena);
    let g = Components::matrix(&metric.g, [false, false]);
    let gi = d.g_inv.clone();
    let opts = DetectOptions {
        metric: Some((g, gi)),
        ..DetectOptions::default()
    };
    let (s, b) = analyse(&mut arena, &wc, &opts);
    assert_eq!(s.traces, vec![(0, 2), (0, 3), (1, 2), (1, 3)]);
    assert_eq!(b.len(), 10);
    // Riemann of a non-vacuum metric has no vanishing trace.
    let rc = d.riemann().components(&mut arena);
    let (s, b) = analyse(&mut arena, &rc, &opts);
    assert!(s.traces.is_empty());
    assert_eq!(b.len(), 20);
    // The Weyl basis rebuilds every component, weighted ones included.
    let (_, b) = analyse(&mut arena, &wc, &opts);
    let indep: Vec<NodeId> = b.independent.iter().map(|t| wc.get(t)).collect();
    let mut env = Env::new();
    for (s, v) in metric.coords.iter().zip([0.2, 0.9, -0.4, 1.1]) {
        env.set(*s, v);
    }
    env.set(metric.params[0], 0.7);
    let weights: Vec<NodeId> = b
        .weighted
        .iter()
        .flat_map(|(_, ts)| ts.iter().map(|t| t.0))
        .collect();
    let mut roots = wc.data.clone();
    roots.extend(&indep);
    roots.extend(&weights);
    let v = eval_all(&arena, &env, &roots);
    let (all, rest) = v.split_at(256);
    let (ind, wv) = rest.split_at(indep.len());
    let wmap: std::collections::HashMap<NodeId, f64> =
        weights.iter().copied().zip(wv.iter().copied()).collect();
    let rebuilt = b.rebuild_f64(ind, |w| wmap[&w]);
    let scale = all.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for f in 0..256 {
        assert!(
            (rebuilt[f] - all[f]).abs() <= 1e-9 * scale,
            "{:?}: {} vs {}",
            wc.index(f),
            rebuilt[f],
            all[f]
        );
    }
}

fn random_tensor(arena: &mut Arena, shape: &[usize], seed: u64) -> (Vec<SymId>, Components) {
    // Random polynomials in two coordinates: every component different.
    let x = arena.new_symbol("x", SymKind::Coord(0));
    let y = arena.new_symbol("y", SymKind::Coord(1));
    let (xn, yn) = (arena.sym(x), arena.sym(y));
    let mut state = seed;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % 19) as i64 - 9
    };
    let c = Components::from_fn(shape.to_vec(), vec![false; shape.len()], |_| {
        let terms: Vec<NodeId> = (0..4)
            .map(|k| {
                let c = arena.int(next());
                let px = arena.powi(xn, k);
                let py = arena.powi(yn, 3 - k);
                arena.mul(&[c, px, py])
            })
            .collect();
        arena.add(&terms)
    });
    (vec![x, y], c)
}

#[test]
fn random_tensors_get_no_symmetry_and_hand_symmetrised_ones_get_theirs() {
    let mut arena = Arena::new();
    let (_, t) = random_tensor(&mut arena, &[3, 3, 3], 7);
    let (s, n) = count(&arena, &t, &DetectOptions::default());
    assert!(s.is_none(), "{s:?}");
    assert_eq!(n, 27);
    // Symmetrised in slots 0 and 1 by hand.
    let sym = Components::from_fn(vec![3, 3, 3], vec![false; 3], |ix| {
        let a = t.get(ix);
        let b = t.get(&[ix[1], ix[0], ix[2]]);
        arena.add(&[a, b])
    });
    let (s, n) = count(&arena, &sym, &DetectOptions::default());
    assert_eq!(s.symmetric, vec![vec![0, 1]]);
    assert!(s.antisymmetric.is_empty() && s.exchanges.is_empty() && s.cyclic.is_empty());
    assert_eq!(n, 18);
    // Antisymmetrised over all three slots: one component.
    let perms: [([usize; 3], i64); 6] = [
        ([0, 1, 2], 1),
        ([1, 0, 2], -1),
        ([0, 2, 1], -1),
        ([2, 1, 0], -1),
        ([1, 2, 0], 1),
        ([2, 0, 1], 1),
    ];
    let anti = Components::from_fn(vec![3, 3, 3], vec![false; 3], |ix| {
        let terms: Vec<NodeId> = perms
            .iter()
            .map(|(p, s)| {
                let v = t.get(&[ix[p[0]], ix[p[1]], ix[p[2]]]);
                arena.scale(cas::Q::from(*s), v)
            })
            .collect();
        arena.add(&terms)
    });
    let (s, n) = count(&arena, &anti, &DetectOptions::default());
    assert_eq!(s.antisymmetric, vec![vec![0, 1, 2]]);
    assert_eq!(n, 1);
    // Node identity (canonical sums cancel) or exact rational evaluation proves it.
    assert!(
        matches!(s.evidence, Evidence::Exact | Evidence::Proved),
        "{:?}",
        s.evidence
    );
    // Pair-symmetric rank 4: T_abcd + T_cdab.
    let (_, q) = random_tensor(&mut arena, &[2, 2, 2, 2], 11);
    let pair = Components::from_fn(vec![2; 4], vec![false; 4], |ix| {
        let a = q.get(ix);
        let b = q.get(&[ix[2], ix[3], ix[0], ix[1]]);
        arena.add(&[a, b])
    });
    let (s, n) = count(&arena, &pair, &DetectOptions::default());
    assert!(
        s.symmetric.is_empty() && s.antisymmetric.is_empty(),
        "{s:?}"
    );
    assert_eq!(s.exchanges.len(), 1);
    assert_eq!(n, 10);
}

#[test]
fn antisymmetric_field_strength_has_six_components() {
    let mut arena = Arena::new();
    let coords: Vec<SymId> = ["t", "x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, n)| arena.new_symbol(*n, SymKind::Coord(i)))
        .collect();
    let mut ctx = Context::spacetime(4);
    let a_head = ctx.declare("A_a", HeadSymmetry::none()).unwrap();
    let mut chart = Bindings::new(coords.clone());
    // A_a with opaque component functions of all coordinates.
    let comps: Vec<NodeId> = (0..4)
        .map(|i| {
            let s = arena.new_symbol(
                format!("A{i}"),
                SymKind::Opaque {
                    base: SymId::clone(&coords[0]),
                    deps: vec![0, 1, 2, 3],
                    orders: vec![0; 4],
                },
            );
            arena.set_symbol_kind(
                s,
                SymKind::Opaque {
                    base: s,
                    deps: vec![0, 1, 2, 3],
                    orders: vec![0; 4],
                },
            );
            arena.sym(s)
        })
        .collect();
    chart.set(a_head, Components::new(vec![4], vec![false], comps));
    let f = TensorExpr::parse("d_a A_b - d_b A_a", &ctx).unwrap();
    let fc = expand(&mut arena, &ctx, &chart, &f).unwrap();
    let (s, n) = count(&arena, &fc, &DetectOptions::default());
    assert_eq!(s.antisymmetric, vec![vec![0, 1]]);
    assert_eq!(n, 6);
    assert_eq!(s.evidence, Evidence::Proved);
    // Symbolically too.
    let s = detect_symbolic(&f, &ctx, &[], true).unwrap();
    assert_eq!(s.antisymmetric, vec![vec![0, 1]]);
    assert_eq!(symbolic_basis(&f, &ctx, &s).len(), 6);
}

#[test]
fn symbolic_detection_on_index_expressions() {
    let mut ctx = Context::spacetime(4);
    ctx.declare("T^abc", HeadSymmetry::none()).unwrap();
    let e = TensorExpr::parse("T^abc + T^acb", &ctx).unwrap();
    let s = detect_symbolic(&e, &ctx, &[], true).unwrap();
    assert_eq!(s.symmetric, vec![vec![1, 2]]);
    assert!(s.antisymmetric.is_empty() && s.exchanges.is_empty() && s.cyclic.is_empty());
    let e = TensorExpr::parse("T^abc", &ctx).unwrap();
    assert!(detect_symbolic(&e, &ctx, &[], true).unwrap().is_none());
    // Declared symmetries propagate through formulas: Γ^a_bc from a symmetric g.
    let g = Formula::parse(cas::derive::CHRISTOFFEL, &ctx).unwrap();
    let s = detect_symbolic(&g.rhs, &ctx, &[], true).unwrap();
    assert_eq!(s.symmetric, vec![vec![1, 2]]);
    assert_eq!(symbolic_basis(&g.rhs, &ctx, &s).len(), 40);
    // Riemann from C and Γ = g^-1 C: every symmetry and the cyclic identity.
    let c = Formula::parse(cas::derive::FIRST_KIND, &ctx).unwrap();
    let ch = ctx.declare("C_abc", HeadSymmetry::none()).unwrap();
    let sc = detect_symbolic(&c.rhs, &ctx, &[], true).unwrap();
    ctx.set_symmetry(ch, sc.to_head_symmetry()).unwrap();
    let gh = ctx
        .declare("Gamma^a_bc", HeadSymmetry::symmetric(3, &[1, 2]))
        .unwrap();
    ctx.define(
        gh,
        Formula::parse(cas::derive::CHRISTOFFEL_FROM_FIRST, &ctx)
            .unwrap()
            .rhs,
    )
    .unwrap();
    let r = Formula::parse(cas::derive::RIEMANN, &ctx).unwrap();
    let s = detect_symbolic(&r.rhs, &ctx, &[gh], true).unwrap();
    assert_eq!(s.antisymmetric, vec![vec![0, 1], vec![2, 3]]);
    assert_eq!(s.exchanges.len(), 1);
    assert!(s.cyclic.contains(&[1, 2, 3]));
    assert_eq!(symbolic_basis(&r.rhs, &ctx, &s).len(), 20);
    let s = detect_symbolic(&r.rhs, &ctx, &[gh], false).unwrap();
    assert_eq!(symbolic_basis(&r.rhs, &ctx, &s).len(), 21);
    // Without looking inside Γ only the antisymmetry in c, d is provable.
    let s = detect_symbolic(&r.rhs, &ctx, &[], true).unwrap();
    assert_eq!(s.antisymmetric, vec![vec![2, 3]]);
}

fn point(metric: &cas::Metric, coords: [f64; 4], params: &[f64]) -> Env {
    let mut env = Env::new();
    for (s, v) in metric.coords.iter().zip(coords) {
        env.set(*s, v);
    }
    for (s, v) in metric.params.iter().zip(params) {
        env.set(*s, *v);
    }
    env
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-10 * scale.max(1e-300)
}

#[test]
fn riemann_up_matches_the_design_formula_through_gamma_derivatives() {
    // R^a_bcd = d_c Gamma^a_db - d_d Gamma^a_cb + Gamma^a_ce Gamma^e_db - Gamma^a_de Gamma^e_cb.
    let cas::Lowered { mut arena, metric } = load("kerr_bl.metric");
    let mut d = Derivation::new(&mut arena, &metric).unwrap();
    let rup = d.riemann_up(&mut arena).unwrap().components(&mut arena);
    let f = TensorExpr::parse(
        "d_c Gamma^a_db - d_d Gamma^a_cb + Gamma^a_ce Gamma^e_db - Gamma^a_de Gamma^e_cb",
        &d.ctx,
    )
    .unwrap();
    let order = d.riemann_up(&mut arena).unwrap().formula.indices.clone();
    let f = f.with_free_order(&order).unwrap();
    let design = expand(&mut arena, &d.ctx, &d.bindings, &f).unwrap();
    let env = point(&metric, [0.0, 5.0, 0.8, 0.2], &[1.0, 0.7]);
    let a = eval_all(&arena, &env, &rup.data);
    let b = eval_all(&arena, &env, &design.data);
    let s = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..256 {
        assert!(
            close(a[i], b[i], s),
            "{:?}: {} vs {}",
            rup.index(i),
            a[i],
            b[i]
        );
    }
}

#[test]
fn vacuum_and_flat_space_vanish() {
    let cas::Lowered { mut arena, metric } = load("kerr.metric");
    let mut d = Derivation::new(&mut arena, &metric).unwrap();
    // Kerr is a vacuum solution: the Ricci tensor is recognised as zero.
    assert!(d.ricci(&mut arena).unwrap().is_empty());
    let cas::Lowered { mut arena, metric } = load("minkowski.metric");
    let d = Derivation::new(&mut arena, &metric).unwrap();
    assert!(d.christoffel().is_empty());
    assert!(d.riemann().is_empty());
    assert!(d.riemann().symmetry.zero);
}

#[test]
fn eval_quantities_come_with_every_component() {
    let cas::Lowered { mut arena, metric } = load("schwarzschild.metric");
    let mut d = Derivation::new(&mut arena, &metric).unwrap();
    let env = point(&metric, [0.0, 7.0, 1.0, 0.5], &[1.0]);
    let gamma = d.quantity(&mut arena, "christoffel").unwrap().unwrap();
    let rup = d.quantity(&mut arena, "riemann").unwrap().unwrap();
    let k = d.quantity(&mut arena, "kretschmann").unwrap().unwrap();
    assert_eq!(
        (gamma.shape.clone(), rup.shape.clone(), k.shape.clone()),
        (vec![4; 3], vec![4; 4], vec![])
    );
    assert!(d.quantity(&mut arena, "torsion").unwrap().is_none());
    // Schwarzschild at r = 7, θ = 1, M = 1: Γ^t_tr = Γ^t_rt = M / (r (r − 2M)),
    // Γ^r_θθ = −(r − 2M), Γ^θ_rθ = 1/r, Γ^φ_θφ = cot θ; every other listed one zero.
    let a = eval_all(&arena, &env, &gamma.data);
    let at = |i: usize, j: usize, k: usize| a[(i * 4 + j) * 4 + k];
    let r = 7.0f64;
    for (got, want) in [
        (at(0, 0, 1), 1.0 / (r * (r - 2.0))),
        (at(0, 1, 0), 1.0 / (r * (r - 2.0))),
        (at(1, 2, 2), -(r - 2.0)),
        (at(2, 1, 2), 1.0 / r),
        (at(3, 2, 3), 1.0f64.cos() / 1.0f64.sin()),
        (at(0, 0, 0), 0.0),
        (at(1, 0, 2), 0.0),
    ] {
        assert!(close(got, want, 1.0), "{got} vs {want}");
    }
    // Schwarzschild: K = 48 M^2 / r^6.
    let kv = eval_all(&arena, &env, &k.data)[0];
    assert!(close(kv, 48.0 / 7f64.powi(6), 1e-3), "{kv}");
}
