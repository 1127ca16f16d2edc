//! Rational simplification and the placement of numeric factors: they keep values exactly
//! and shorten what they are meant to shorten.
use cas::expr::rational::Q;
use cas::expr::{Arena, Func, SymKind};
use cas::optimize::cse::{compile, CseOptions};
use cas::optimize::program::{Inst, Program, Reg};
use cas::optimize::simplify::RationalSimplifier;

#[test]
fn common_factors_cancel_with_the_pythagorean_identity() {
    // (x² sin²θ + x² cos²θ − 1) / (x − 1) = x + 1.
    let mut a = Arena::new();
    let x = a.new_symbol("x", SymKind::Coord(0));
    let th = a.new_symbol("theta", SymKind::Coord(1));
    let (xn, tn) = (a.sym(x), a.sym(th));
    let s = a.call(Func::Sin, tn);
    let c = a.call(Func::Cos, tn);
    let x2 = a.powi(xn, 2);
    let s2 = a.powi(s, 2);
    let c2 = a.powi(c, 2);
    let t1 = a.mul(&[x2, s2]);
    let t2 = a.mul(&[x2, c2]);
    let minus_one = a.int(-1);
    let num = a.add(&[t1, t2, minus_one]);
    let den = a.add(&[xn, minus_one]);
    let e = a.div(num, den);
    let one = a.int(1);
    let want = a.add(&[xn, one]);
    for eliminate_cos in [true, false] {
        let mut simp = RationalSimplifier::new(&a, eliminate_cos);
        let got = simp.simplify(&mut a, e).expect("rational");
        assert_eq!(got, want, "{}", a.display(got));
    }
}

#[test]
fn definitions_come_back_as_factors() {
    // With `let D = x² + m`, the quotient (x³ + m x) / D² is x / D.
    let mut a = Arena::new();
    let x = a.new_symbol("x", SymKind::Coord(0));
    let m = a.new_symbol("m", SymKind::Param);
    let (xn, mn) = (a.sym(x), a.sym(m));
    let x2 = a.powi(xn, 2);
    let value = a.add(&[x2, mn]);
    let d = a.new_symbol(
        "D",
        SymKind::Def {
            value,
            relation: None,
        },
    );
    let dn = a.sym(d);
    let x3 = a.powi(xn, 3);
    let mx = a.mul(&[mn, xn]);
    let num = a.add(&[x3, mx]);
    let d2 = a.powi(dn, 2);
    let e = a.div(num, d2);
    let mut simp = RationalSimplifier::new(&a, true);
    let got = simp.simplify(&mut a, e).expect("rational");
    let want = a.div(xn, dn);
    assert_eq!(got, want, "{}", a.display(got));
}

/// `½ · (r · (2 − 4 y))` as the lowering writes it: two multiplications by constants where
/// one is enough (`r (1 − 2y)`).
fn scaled_program() -> Program {
    let k = |q: Q| Inst::Const(q);
    let insts = vec![
        Inst::Input(0),            // r0 = r
        Inst::Input(1),            // r1 = y
        k(Q::from(4)),             // r2
        Inst::Mul(Reg(1), Reg(2)), // r3 = 4 y
        k(Q::from(2)),             // r4
        Inst::Sub(Reg(4), Reg(3)), // r5 = 2 − 4y
        Inst::Mul(Reg(0), Reg(5)), // r6 = r (2 − 4y)
        k(Q::new(1, 2)),           // r7
        Inst::Mul(Reg(6), Reg(7)), // r8 = ½ r (2 − 4y)
    ];
    let n = insts.len();
    Program {
        insts,
        outputs: vec![Reg(8)],
        prelude: vec![false; n],
    }
}

#[test]
fn numeric_factors_move_to_where_they_are_free() {
    let p = scaled_program();
    let mut q = p.clone();
    q.fold_scales();
    let (before, after) = (p.counts().0, q.counts().0);
    assert_eq!(before.mul, 3);
    assert_eq!(after.mul, 2, "{q}");
    assert_eq!(after.total(), 3, "{q}");
    for (r, y) in [(3.0, 0.25), (-1.5, 7.0), (1e-3, -2.0)] {
        let (a, b) = (p.eval(&[r, y]), q.eval(&[r, y]));
        for (u, v) in a.iter().zip(&b) {
            assert!((u - v).abs() <= 1e-15 * u.abs().max(1.0), "{u} vs {v}");
        }
    }
}

#[test]
fn folding_never_lengthens_a_shipped_kernel() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../kernels/metrics");
    for name in ["kerr.metric", "kerr_bl.metric", "reissner_nordstrom.metric"] {
        let mut l = cas::load_file(&std::path::Path::new(dir).join(name)).unwrap();
        let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
        for f in &ks.functions {
            let inputs = ks.inputs(&l.metric, f);
            let p = compile(&l.arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
            let mut q = p.clone();
            q.fold_scales();
            assert!(
                q.counts().0.total() <= p.counts().0.total(),
                "{name} {}",
                f.name
            );
        }
    }
}

/// The kernels' roots, rewritten modulo the Kerr-Schild `r² = s/2 + w` and `w² = s²/4 + a² z²`
/// and simplified, still equal the metric as written and the Christoffel symbols as the
/// curvature module derives them.
#[test]
fn reduced_kernels_equal_the_unreduced_expressions() {
    use cas::derive::kernels::Fill;
    use cas::expr::eval::{Env, Evaluator};
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../kernels/metrics");
    for name in ["kerr.metric", "kerr_bl.metric"] {
        let mut l = cas::load_file(&std::path::Path::new(dir).join(name)).unwrap();
        let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
        let derived_gamma = ks.derivation.christoffel().components(&mut l.arena).data;
        let bl = name == "kerr_bl.metric";
        for (k, point) in [
            [0.0, 3.1, -2.2, 1.7],
            [0.5, -4.0, 0.3, 0.9],
            [0.0, 1.2, 5.5, -3.3],
        ]
        .iter()
        .enumerate()
        {
            let x: Vec<f64> = if bl {
                vec![0.0, 3.0 + k as f64, 0.4 + 0.9 * k as f64, 1.0]
            } else {
                point.to_vec()
            };
            let mut env = Env::new();
            for (s, v) in l.metric.coords.iter().zip(&x) {
                env.set(*s, *v);
            }
            for (s, v) in l.metric.params.iter().zip([1.0, 0.9]) {
                env.set(*s, v);
            }
            let mut ev = Evaluator::new(&l.arena, env);
            ev.refine_steps = 0;
            let value = |ev: &mut Evaluator, f: &str| -> Vec<f64> {
                let f = ks.get(f).unwrap();
                let vals: Vec<f64> = f.roots.iter().map(|&r| ev.eval(r)).collect();
                f.fill
                    .iter()
                    .map(|fl| match fl {
                        Fill::Zero => 0.0,
                        Fill::Value(i) => vals[*i],
                        Fill::Neg(i) => -vals[*i],
                    })
                    .collect()
            };
            let metric = value(&mut ev, "metric");
            let gamma = value(&mut ev, "christoffel");
            let want_g: Vec<f64> = l.metric.g.iter().flatten().map(|&e| ev.eval(e)).collect();
            let want_gamma: Vec<f64> = derived_gamma.iter().map(|&e| ev.eval(e)).collect();
            for (got, want, what) in [
                (&metric, &want_g, "metric"),
                (&gamma, &want_gamma, "christoffel"),
            ] {
                let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (i, (a, b)) in got.iter().zip(want.iter()).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale,
                        "{name} {what}[{i}]: {a} vs {b}"
                    );
                }
            }
        }
    }
}
