//! The abstract-index layer: parsing, index checks with located errors, canonical forms,
//! symbolic derivatives, index kinds, and expansion into explicit components.

use cas::expr::eval::{eval_all, Env};
use cas::tensor::TensorError;
use cas::tensor::{
    expand, expand_at, Bindings, Components, Context, Formula, HeadKind, HeadSymmetry, Role, Slot,
    TensorExpr,
};
use cas::{Arena, SymKind};

fn ctx() -> Context {
    let mut ctx = Context::spacetime(4);
    ctx.declare("T^abc", HeadSymmetry::none()).unwrap();
    ctx.declare("U^a_bc", HeadSymmetry::none()).unwrap();
    ctx.declare("S_ab", HeadSymmetry::symmetric(2, &[0, 1]))
        .unwrap();
    ctx.declare("A^ab", HeadSymmetry::antisymmetric(2, &[0, 1]))
        .unwrap();
    ctx.declare("V^a", HeadSymmetry::none()).unwrap();
    ctx.scalar("f", false).unwrap();
    ctx.scalar("M", true).unwrap();
    ctx
}

fn parse(src: &str, ctx: &Context) -> TensorExpr {
    TensorExpr::parse(src, ctx).unwrap_or_else(|e| panic!("{src}: {e}"))
}

fn simplified(src: &str, ctx: &Context) -> String {
    let e = parse(src, ctx);
    e.simplify(ctx).unwrap().display(ctx).to_string()
}

fn error(src: &str, ctx: &Context) -> TensorError {
    match TensorExpr::parse(src, ctx) {
        Ok(e) => panic!("{src} was accepted: {}", e.display(ctx)),
        Err(e) => e,
    }
}

fn letters(e: &TensorExpr) -> String {
    e.free().iter().map(|i| i.letter).collect()
}

#[test]
fn free_indices_and_rank_from_einstein_summation() {
    let c = ctx();
    assert_eq!(
        letters(&parse(
            "T^a_bc + T^a_cb",
            &Context::spacetime(4).tap_declare("T^a_bc")
        )),
        "abc"
    );
    assert_eq!(letters(&parse("g_ab x^b", &c)), "a");
    let gamma = parse("1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)", &c);
    assert_eq!(letters(&gamma), "abc");
    assert_eq!(gamma.rank(), 3);
    assert_eq!(parse("S_ab A^ab", &c).rank(), 0);
    assert_eq!(letters(&parse("d_a V^a", &c)), "");
    // Summed letters are local to their product.
    assert_eq!(parse("(x^a g_ab x^b) (V^a g_ab V^b) f", &c).rank(), 0);
}

trait TapDeclare {
    fn tap_declare(self, pattern: &str) -> Self;
}

impl TapDeclare for Context {
    fn tap_declare(mut self, pattern: &str) -> Self {
        self.declare(pattern, HeadSymmetry::none()).unwrap();
        self
    }
}

#[test]
fn inconsistent_expressions_give_located_errors() {
    let c = ctx();
    let e = error("T^abc + T^abd", &c);
    assert_eq!((e.span().line, e.span().col), (1, 9));
    assert!(e.message().contains("same free indices"), "{}", e.message());
    let e = error("S_ab V^a V^a", &c);
    assert_eq!(e.span().col, 12);
    assert!(e.message().contains("appears 3 times"), "{}", e.message());
    let e = error("S_ab S_ab", &c);
    assert_eq!(e.span().col, 8);
    assert!(e.message().contains("two lower indices"), "{}", e.message());
    let e = error("T^aac", &c);
    assert!(e.message().contains("two upper indices"), "{}", e.message());
    let e = error("Q_ab + S_ab", &c);
    assert_eq!(e.span().col, 1);
    assert!(
        e.message().starts_with("unknown tensor `Q`"),
        "{}",
        e.message()
    );
    let e = error("Q^ab", &c);
    assert!(
        e.message().starts_with("unknown tensor `Q`"),
        "{}",
        e.message()
    );
    let e = error("S^ab", &c);
    assert!(
        e.message().contains("declared as `S_ab`"),
        "{}",
        e.message()
    );
    let e = error("S_a", &c);
    assert!(e.message().contains("with 1 indices"), "{}", e.message());
    let e = error("f / V^a", &c);
    assert!(e.message().contains("cannot divide"), "{}", e.message());
    let e = error("sin(V^a)", &c);
    assert!(e.message().contains("scalar argument"), "{}", e.message());
    let e = error("V^a^2", &c);
    assert_eq!(e.span().col, 3);
    assert!(e.message().contains("scalar base"), "{}", e.message());
    let e = error("d^a f", &c);
    assert!(e.message().contains("lower index"), "{}", e.message());
    let e = error("zz + f", &c);
    assert!(e.message().contains("unknown name `zz`"), "{}", e.message());
    let e = error("f +", &c);
    assert_eq!(e.span().col, 4, "{}", e.message());
    let e = error("f # comment", &c);
    assert_eq!(e.span().col, 3);
    // A formula's sides must agree.
    let e = Formula::parse("X_ab = S_ac", &c).unwrap_err();
    assert_eq!(e.span().col, 8);
    assert!(e.message().contains("do not match"), "{}", e.message());
    // The caret rendering of the metric parser applies unchanged.
    let src = "T^abc + T^abd";
    let shown = error(src, &c).render("expr", src);
    assert!(shown.starts_with("expr:1:9: error:"), "{shown}");
}

#[test]
fn random_text_never_panics() {
    let c = ctx();
    let pieces = [
        "T",
        "^",
        "_",
        "a",
        "b",
        "c",
        "d",
        "d_a",
        "S_ab",
        "A^ab",
        "g^ab",
        "g_ab",
        "x^a",
        "+",
        "-",
        "*",
        "/",
        "(",
        ")",
        "2",
        "1/2",
        "sin(",
        "sqrt(",
        " ",
        "V^a",
        "f",
        "^2",
        "delta^a_b",
        "eta_ab",
        "[",
        "]",
        ",",
        "=",
        "U^a_bc",
        "M",
    ];
    let mut state = 0x1234_5678_u64;
    for _ in 0..3000 {
        let mut s = String::new();
        let len = (state % 9) as usize + 1;
        for _ in 0..len {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            s.push_str(pieces[(state % pieces.len() as u64) as usize]);
        }
        if let Ok(e) = TensorExpr::parse(&s, &c) {
            let canon = e.canonical(&c).unwrap();
            let _ = canon.display(&c, e.free()).to_string();
        }
    }
}

#[test]
fn sums_are_reordered_and_relabelled_forms_compare_equal() {
    let c = ctx();
    let a = parse("T^abc + T^acb", &c);
    let b = parse("T^acb + T^abc", &c);
    assert_eq!(a.canonical(&c).unwrap(), b.canonical(&c).unwrap());
    let r = parse("T^xzy + T^xyz", &c);
    assert!(a.same_as(&r, &c).unwrap());
    let other = parse("T^abc + T^bac", &c);
    assert!(!a.same_as(&other, &c).unwrap());
    // Summed indices renamed.
    let p = parse("U^a_bc V^c", &c);
    let q = parse("U^a_bd V^d", &c);
    assert_eq!(p.canonical(&c).unwrap(), q.canonical(&c).unwrap());
    let p = parse("S_ab V^a V^b", &c);
    let q = parse("V^d S_cd V^c", &c);
    assert_eq!(p.canonical(&c).unwrap(), q.canonical(&c).unwrap());
}

#[test]
fn contractions_that_vanish_by_symmetry_simplify_to_zero() {
    let c = ctx();
    assert_eq!(simplified("S_ab A^ab", &c), "0");
    assert!(parse("S_ab A^ab", &c).canonical(&c).unwrap().is_zero());
    assert_eq!(simplified("A^ab S_ba + A^ba S_ab", &c), "0");
    assert_eq!(simplified("A^ab + A^ba", &c), "0");
    let cv = Context::spacetime(4).tap_declare("V_a^c").with_a();
    let p = parse("A^ab V_a^c", &cv).canonical(&cv).unwrap();
    assert!(!p.is_zero());
    assert_eq!(p, parse("-A^ba V_a^c", &cv).canonical(&cv).unwrap());
    assert_eq!(simplified("S_ab - S_ba", &c), "0");
    assert_eq!(simplified("g_ab A^ab", &c), "0");
    assert_eq!(simplified("delta^a_a", &c), "4");
    assert_eq!(
        simplified(
            "g^ab g_bc S^c_d",
            &Context::spacetime(4).tap_declare("S^c_d")
        ),
        "S^a_d"
    );
    assert_eq!(simplified("g^ab g_ab", &c), "4");
    assert_eq!(simplified("f f / f^2", &c), "1");
}

trait WithA {
    fn with_a(self) -> Self;
}

impl WithA for Context {
    fn with_a(mut self) -> Self {
        self.declare("A^ab", HeadSymmetry::antisymmetric(2, &[0, 1]))
            .unwrap();
        self
    }
}

#[test]
fn symbolic_derivatives_follow_the_product_rule() {
    let c = ctx();
    assert_eq!(simplified("d_b x^a", &c), "delta^a_b");
    assert_eq!(simplified("d_a x^a", &c), "4");
    // x_a = g_ab x^b as a function of x.
    assert_eq!(simplified("d_c (g_ab x^b)", &c), "g_ac + d_c g_ab x^b");
    // Tensors with no explicit form keep symbolic derivatives; derivatives commute.
    assert_eq!(simplified("d_c d_b V^b - d_b d_c V^b", &c), "0");
    assert_eq!(
        simplified("d_c (S_ab V^b)", &c),
        "S_ab d_c V^b + d_c S_ab V^b"
    );
    assert_eq!(simplified("d_a M", &c), "0");
    assert_eq!(
        simplified("d_a eta_bc + d_a eta_cb", &Context::spacetime(4)),
        "0"
    );
    assert_eq!(simplified("d_a (f^2)", &c), "2 f d_a f");
    assert_eq!(simplified("d_a sin(f)", &c), "cos(f) d_a f");
    let e = parse("S_ab", &c);
    let i = parse("V^c", &c).free()[0];
    let lower = cas::tensor::Idx { upper: false, ..i };
    let d = e.deriv(lower, &c).unwrap();
    assert_eq!(letters(&d), "abc");
    assert_eq!(d.simplify(&c).unwrap().display(&c).to_string(), "d_c S_ab");
}

#[test]
fn simplified_forms_parse_back_to_the_same_tensor() {
    let c = ctx();
    for src in [
        "1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)",
        "d_c (g_ab x^b) - 3 S_ac",
        "U^a_bc V^c + U^a_cb V^c f^(1/2)",
        "sqrt(S_ab V^a V^b) V^c - 2/3 V^c",
    ] {
        let e = parse(src, &c);
        let s = e.simplify(&c).unwrap();
        let text = s.display(&c).to_string();
        let back = parse(&text, &c).with_free_order(e.free()).unwrap();
        assert!(e.same_as(&back, &c).unwrap(), "{src} -> {text}");
    }
}

#[test]
fn index_kinds_have_their_own_alphabets_and_derivatives() {
    let mut c = Context::new();
    let st = c
        .add_kind(
            "spacetime",
            4,
            "abcdefgh",
            Role::Spacetime,
            Some(vec![0, 1, 2, 3]),
        )
        .unwrap();
    let sp = c
        .add_kind("spatial", 3, "ijkl", Role::Spatial, Some(vec![1, 2, 3]))
        .unwrap();
    let sn = c.add_kind("spinor", 2, "AB", Role::Spinor, None).unwrap();
    assert!(c.add_kind("again", 2, "a", Role::Other, None).is_err());
    c.declare("T_ai", HeadSymmetry::none()).unwrap();
    c.declare("P_A", HeadSymmetry::none()).unwrap();
    c.add_head(
        "X",
        vec![Slot {
            kind: sp,
            upper: true,
        }],
        HeadSymmetry::none(),
        HeadKind::Coordinates,
    )
    .unwrap();
    assert_eq!(c.kind_of('i'), Some(sp));
    assert_eq!(c.kind_of('a'), Some(st));
    assert_eq!(c.kind_of('A'), Some(sn));
    let e = error("T_ia", &c);
    assert_eq!(e.span().col, 3);
    assert!(e.message().contains("spatial index"), "{}", e.message());
    let e = error("d_A P_B", &c);
    assert!(e.message().contains("spinor index"), "{}", e.message());
    let e = error("T_aj delta^j_a", &c);
    assert!(e.message().contains("slot 1 of `delta`"), "{}", e.message());
    // δ and η per kind; contraction only within a kind.
    assert_eq!(simplified("T_aj delta^j_i", &c), "T_ai");
    assert_eq!(simplified("delta^i_i + delta^a_a + delta^A_A", &c), "9");
    assert_eq!(simplified("d_j X^i", &c), "delta^i_j");
    // Explicit: spatial derivatives differentiate by coordinates 1..3.
    let mut arena = Arena::new();
    let coords: Vec<_> = ["t", "x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, n)| arena.new_symbol(*n, SymKind::Coord(i)))
        .collect();
    let chart = Bindings::new(coords.clone());
    let dx = expand(&mut arena, &c, &chart, &parse("d_j X^i", &c)).unwrap();
    assert_eq!(dx.shape, vec![3, 3]);
    let (one, zero) = (arena.int(1), arena.int(0));
    for j in 0..3 {
        for i in 0..3 {
            assert_eq!(dx.get(&[j, i]), if i == j { one } else { zero });
        }
    }
    let eta = expand(&mut arena, &c, &chart, &parse("eta_ij", &c)).unwrap();
    assert_eq!(eta.get(&[0, 0]), one);
    let eta = expand(&mut arena, &c, &chart, &parse("eta_ab", &c)).unwrap();
    assert_eq!(
        arena.as_num(eta.get(&[0, 0])).map(|q| q.to_f64()),
        Some(-1.0)
    );
}

fn kerr() -> cas::Lowered {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../kernels/metrics/kerr.metric"
    ))
    .unwrap();
    cas::load(&src).unwrap()
}

fn load(name: &str) -> cas::Lowered {
    let path = format!("{}/../kernels/metrics/{name}", env!("CARGO_MANIFEST_DIR"));
    cas::load(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `Γ^a_bc` as a hand-written loop builds it: `Γ_dbc = ½(∂_b g_dc + ∂_c g_db − ∂_d g_bc)`,
/// raised with `g^ad` row by row, or, with a null Kerr-Schild inverse `F^ab − f u^a u^b`, as
/// `F^ad Γ_dbc − u^a (f (u·Γ_bc))`.
fn gamma_nodes(
    arena: &mut cas::Arena,
    metric: &cas::Metric,
    rank_one: Option<&cas::derive::RankOneInverse>,
) -> Vec<cas::NodeId> {
    let n = metric.coords.len();
    let g_inv = cas::derive::inverse::inverse_metric(arena, metric).matrix;
    let dg = |arena: &mut cas::Arena, c: usize, a: usize, b: usize| {
        arena.diff(metric.g[a][b], metric.coords[c])
    };
    let mut out = vec![arena.int(0); n * n * n];
    for b in 0..n {
        for c in 0..n {
            let low: Vec<cas::NodeId> = (0..n)
                .map(|d| {
                    let m = dg(arena, d, b, c);
                    let m = arena.neg(m);
                    let p = dg(arena, b, d, c);
                    let q = dg(arena, c, d, b);
                    let s = arena.add(&[p, q, m]);
                    arena.scale(cas::Q::new(1, 2), s)
                })
                .collect();
            let up: Vec<cas::NodeId> = match rank_one {
                Some(ro) => {
                    let dot: Vec<_> = (0..n).map(|d| arena.mul(&[ro.up[d], low[d]])).collect();
                    let dot = arena.add(&dot);
                    let fd = arena.mul(&[ro.factor, dot]);
                    (0..n)
                        .map(|a| {
                            let mut t: Vec<_> = (0..n)
                                .map(|d| arena.mul(&[ro.flat_inv[a][d], low[d]]))
                                .collect();
                            let r = arena.mul(&[ro.up[a], fd]);
                            t.push(arena.neg(r));
                            arena.add(&t)
                        })
                        .collect()
                }
                None => (0..n)
                    .map(|a| {
                        let t: Vec<_> = (0..n).map(|d| arena.mul(&[g_inv[a][d], low[d]])).collect();
                        arena.add(&t)
                    })
                    .collect(),
            };
            for a in 0..n {
                out[(a * n + b) * n + c] = up[a];
            }
        }
    }
    out
}

#[test]
fn components_are_the_nodes_of_the_hand_written_loops() {
    // Boyer-Lindquist: Γ^a_bc = ½ g^ad (...) as a hand-written loop builds it.
    let cas::Lowered { mut arena, metric } = load("kerr_bl.metric");
    let mut c = Context::spacetime(4);
    let g_inv = cas::derive::inverse::inverse_metric(&mut arena, &metric).matrix;
    let chart = Bindings::from_metric(&mut arena, &mut c, &metric, &g_inv).unwrap();
    let f = Formula::parse(cas::derive::CHRISTOFFEL, &c).unwrap();
    let gamma = expand(&mut arena, &c, &chart, &f.rhs).unwrap();
    assert_eq!(gamma.data, gamma_nodes(&mut arena, &metric, None));
    // expand_at builds the same nodes as the full expansion.
    let some = expand_at(
        &mut arena,
        &c,
        &chart,
        &f.rhs,
        &[vec![1, 2, 3], vec![0, 0, 0]],
    )
    .unwrap();
    assert_eq!(some, vec![gamma.get(&[1, 2, 3]), gamma.get(&[0, 0, 0])]);
    assert!(expand_at(&mut arena, &c, &chart, &f.rhs, &[vec![1, 2]]).is_err());
    assert!(expand_at(&mut arena, &c, &chart, &f.rhs, &[vec![1, 2, 4]]).is_err());

    // Kerr-Schild with a null vector: raising with the rank-one inverse, written as a formula
    // whose parentheses fix the contraction order, gives the hand-written loop's nodes too.
    let cas::Lowered { mut arena, metric } = kerr();
    let mut c = Context::spacetime(4);
    let g_inv = cas::derive::inverse::inverse_metric(&mut arena, &metric).matrix;
    let mut chart = Bindings::from_metric(&mut arena, &mut c, &metric, &g_inv).unwrap();
    let ks = metric.kerr_schild.as_ref().unwrap();
    let ro = cas::derive::RankOneInverse::new(&mut arena, ks);
    let up = Slot {
        kind: cas::tensor::KindId(0),
        upper: true,
    };
    let finv = c
        .add_head(
            "KSFinv",
            vec![up, up],
            HeadSymmetry::none(),
            HeadKind::Constant,
        )
        .unwrap();
    let u = c
        .add_head("KSu", vec![up], HeadSymmetry::none(), HeadKind::Field)
        .unwrap();
    let fh = c
        .add_head("KSf", vec![], HeadSymmetry::none(), HeadKind::Field)
        .unwrap();
    chart.set(finv, Components::matrix(&ro.flat_inv, [true, true]));
    chart.set(u, Components::new(vec![4], vec![true], ro.up.clone()));
    chart.set(fh, Components::scalar(ro.factor));
    let cf = Formula::parse(cas::derive::FIRST_KIND, &c).unwrap();
    let ch = c
        .add_head("C", cf.rhs.slots(), HeadSymmetry::none(), HeadKind::Field)
        .unwrap();
    let cc = expand(&mut arena, &c, &chart, &cf.rhs).unwrap();
    chart.set(ch, cc);
    let f = Formula::parse(cas::derive::CHRISTOFFEL_RANK_ONE, &c).unwrap();
    let gamma = expand(&mut arena, &c, &chart, &f.rhs).unwrap();
    assert_eq!(gamma.data, gamma_nodes(&mut arena, &metric, Some(&ro)));
    // d_b x^a is the identity; g_ab g^bc too, numerically.
    let id = expand(&mut arena, &c, &chart, &parse("g_ab g^bc", &c)).unwrap();
    let mut env = Env::new();
    for (s, v) in metric.coords.iter().zip([0.3, 2.0, -1.5, 0.7]) {
        env.set(*s, v);
    }
    env.set(metric.params[0], 1.0).set(metric.params[1], 0.6);
    let v = eval_all(&arena, &env, &id.data);
    for a in 0..4 {
        for b in 0..4 {
            let want = if a == b { 1.0 } else { 0.0 };
            assert!(
                (v[a * 4 + b] - want).abs() < 1e-12,
                "{a}{b}: {}",
                v[a * 4 + b]
            );
        }
    }
    // Missing components are a located error, not a panic.
    c.declare("Q_ab", HeadSymmetry::none()).unwrap();
    let q = parse("g^ab Q_bc", &c);
    let e = expand(&mut arena, &c, &chart, &q).unwrap_err();
    assert_eq!(e.span().col, 6);
    assert!(e.message().contains("no components"), "{}", e.message());
}

#[test]
fn explicit_derivatives_match_symbolic_ones() {
    // d_c (g_ab x^b) expanded, against the symbolic result g_ac + x^b d_c g_ab expanded.
    let cas::Lowered { mut arena, metric } = kerr();
    let mut c = Context::spacetime(4);
    let g_inv = cas::derive::inverse::inverse_metric(&mut arena, &metric).matrix;
    let chart = Bindings::from_metric(&mut arena, &mut c, &metric, &g_inv).unwrap();
    let e = parse("d_c (g_ab x^b)", &c);
    let s = e.simplify(&c).unwrap();
    let a = expand(&mut arena, &c, &chart, &e).unwrap();
    let b = expand(&mut arena, &c, &chart, &s).unwrap();
    let mut env = Env::new();
    for (sy, v) in metric.coords.iter().zip([0.1, 1.3, 0.4, -0.9]) {
        env.set(*sy, v);
    }
    env.set(metric.params[0], 1.0).set(metric.params[1], 0.5);
    let va = eval_all(&arena, &env, &a.data);
    let vb = eval_all(&arena, &env, &b.data);
    for (x, y) in va.iter().zip(&vb) {
        assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{x} vs {y}");
    }
    let t = Components::scalar(arena.int(2));
    assert_eq!(t.rank(), 0);
}

/// Renames index letters (those after `^` or `_`) by `map`.
fn rename(s: &str, map: &dyn Fn(char) -> char) -> String {
    let mut out = String::new();
    let mut in_group = false;
    for ch in s.chars() {
        if ch == '^' || ch == '_' {
            in_group = true;
            out.push(ch);
        } else if in_group && ch.is_ascii_alphabetic() {
            out.push(map(ch));
        } else {
            in_group = false;
            out.push(ch);
        }
    }
    out
}

#[test]
fn canonical_form_ignores_factor_order_and_index_names() {
    let mut c = Context::spacetime(4);
    c.declare("R_abcd", HeadSymmetry::riemann()).unwrap();
    c.declare("Q^abcd", HeadSymmetry::riemann()).unwrap();
    c.declare("S_ab", HeadSymmetry::symmetric(2, &[0, 1]))
        .unwrap();
    c.declare("A^ab", HeadSymmetry::antisymmetric(2, &[0, 1]))
        .unwrap();
    c.declare("U^a_bc", HeadSymmetry::none()).unwrap();
    c.declare("V^a", HeadSymmetry::none()).unwrap();
    c.declare("W_a", HeadSymmetry::none()).unwrap();
    let cases: &[&[&str]] = &[
        &["R_abcd", "Q^abcd"],
        &["R_abcd", "Q^acbd"],
        &["S_ab", "A^bc", "S_cd", "A^da"],
        &["S_ab", "V^b", "S_cd", "V^c", "V^a", "V^d"],
        &["U^a_bc", "U^b_fd", "U^c_ea", "V^d", "V^e", "V^f"],
        &["R_abcd", "V^a", "A^bd", "U^c_ef", "A^ef"],
        &["d_a W_b", "d_c W_d", "A^ac", "Q^bdef", "d_e W_f"],
        &["g^ab", "d_a d_c W_b", "V^c"],
        &["U^a_bc", "V^b", "V^c", "W_a", "x^e", "W_e"],
    ];
    let mut state = 0x9e37_79b9_u64;
    let mut rand = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    for factors in cases {
        let base = parse(&factors.join(" "), &c).canonical(&c).unwrap();
        assert!(!base.is_zero(), "{factors:?}");
        for _ in 0..40 {
            let mut f: Vec<&str> = factors.to_vec();
            for k in (1..f.len()).rev() {
                f.swap(k, rand(k + 1));
            }
            // A random bijection of the letters a..h onto a..w.
            let mut pool: Vec<char> = ('a'..='w').collect();
            let mut image = Vec::new();
            for _ in 0..8 {
                image.push(pool.remove(rand(pool.len())));
            }
            let map = |ch: char| {
                if ('a'..='h').contains(&ch) {
                    image[ch as usize - 'a' as usize]
                } else {
                    ch
                }
            };
            let text = rename(&f.join(" "), &map);
            let e = parse(&text, &c);
            assert_eq!(e.canonical(&c).unwrap(), base, "{text}");
        }
    }
    // Vanishing by symmetry is found inside longer products too: R_abcd V^a V^c is symmetric
    // in b, d.
    assert!(parse("R_abcd V^a V^c A^bd", &c)
        .canonical(&c)
        .unwrap()
        .is_zero());
    // Slot symmetries carry their signs.
    let flipped = parse("R_bacd Q^abcd", &c).canonical(&c).unwrap();
    let minus = parse("-R_abcd Q^abcd", &c).canonical(&c).unwrap();
    assert_eq!(flipped, minus);
    assert_eq!(
        parse("R_cdab Q^abcd", &c).canonical(&c).unwrap(),
        parse("R_abcd Q^abcd", &c).canonical(&c).unwrap()
    );
    let mut cr = Context::spacetime(4).with_riemann();
    cr.declare("S^ab", HeadSymmetry::symmetric(2, &[0, 1]))
        .unwrap();
    assert_eq!(simplified("R_abcd S^ab", &cr), "0");
    assert!(!parse("R_abcd S^ac", &cr).canonical(&cr).unwrap().is_zero());
}

trait WithRiemann {
    fn with_riemann(self) -> Self;
}

impl WithRiemann for Context {
    fn with_riemann(mut self) -> Self {
        self.declare("R_abcd", HeadSymmetry::riemann()).unwrap();
        self
    }
}
