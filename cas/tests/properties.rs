//! Property tests: canonical construction preserves value, and derivatives match finite
//! differences, on random expressions.

use cas::expr::eval::{Env, Evaluator};
use cas::{Arena, Func, NodeId, SymKind, Q};
use proptest::prelude::*;

/// A random expression tree, built without canonicalisation so it can be evaluated directly.
#[derive(Clone, Debug)]
enum Tree {
    X,
    Y,
    Int(i64),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Div(Box<Tree>, Box<Tree>),
    Pow(Box<Tree>, i64, i64),
    Call(Func, Box<Tree>),
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![Just(Tree::X), Just(Tree::Y), (-3i64..4).prop_map(Tree::Int)];
    leaf.prop_recursive(5, 40, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Div(Box::new(a), Box::new(b))),
            (
                inner.clone(),
                -3i64..4,
                prop_oneof![Just(1i64), Just(2), Just(3)]
            )
                .prop_map(|(a, p, q)| Tree::Pow(Box::new(a), p, q)),
            (
                inner,
                prop_oneof![
                    Just(Func::Sin),
                    Just(Func::Cos),
                    Just(Func::Exp),
                    Just(Func::Log),
                    Just(Func::Tan)
                ]
            )
                .prop_map(|(a, f)| Tree::Call(f, Box::new(a))),
        ]
    })
}

/// Direct evaluation; any non-finite intermediate makes the whole value NaN, so that cases
/// like `exp(-1/0)` (finite by accident) are skipped rather than compared.
fn eval_tree(t: &Tree, x: f64, y: f64) -> f64 {
    let v = eval_node(t, x, y);
    if v.is_finite() {
        v
    } else {
        f64::NAN
    }
}

fn eval_node(t: &Tree, x: f64, y: f64) -> f64 {
    match t {
        Tree::X => x,
        Tree::Y => y,
        Tree::Int(n) => *n as f64,
        Tree::Add(a, b) => eval_tree(a, x, y) + eval_tree(b, x, y),
        Tree::Sub(a, b) => eval_tree(a, x, y) - eval_tree(b, x, y),
        Tree::Mul(a, b) => eval_tree(a, x, y) * eval_tree(b, x, y),
        Tree::Div(a, b) => eval_tree(a, x, y) / eval_tree(b, x, y),
        Tree::Pow(a, p, q) => {
            let v = eval_tree(a, x, y);
            if *q == 1 {
                v.powi(*p as i32)
            } else {
                v.powf(*p as f64 / *q as f64)
            }
        }
        Tree::Call(f, a) => f.apply(eval_tree(a, x, y)),
    }
}

fn build(t: &Tree, a: &mut Arena, x: NodeId, y: NodeId) -> NodeId {
    match t {
        Tree::X => x,
        Tree::Y => y,
        Tree::Int(n) => a.int(*n),
        Tree::Add(p, q) => {
            let (p, q) = (build(p, a, x, y), build(q, a, x, y));
            a.add(&[p, q])
        }
        Tree::Sub(p, q) => {
            let (p, q) = (build(p, a, x, y), build(q, a, x, y));
            a.sub(p, q)
        }
        Tree::Mul(p, q) => {
            let (p, q) = (build(p, a, x, y), build(q, a, x, y));
            a.mul(&[p, q])
        }
        Tree::Div(p, q) => {
            let (p, q) = (build(p, a, x, y), build(q, a, x, y));
            a.div(p, q)
        }
        Tree::Pow(p, n, d) => {
            let p = build(p, a, x, y);
            a.pow(p, Q::new(*n, *d))
        }
        Tree::Call(f, p) => {
            let p = build(p, a, x, y);
            a.call(*f, p)
        }
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, max_global_rejects: 100_000, ..ProptestConfig::default() })]

    /// The canonical node has the value of the tree it was built from.
    #[test]
    fn canonical_form_preserves_value(t in tree(), x in 0.3f64..2.0, y in 0.3f64..2.0) {
        let direct = eval_tree(&t, x, y);
        prop_assume!(direct.is_finite() && direct.abs() < 1e8);
        let mut a = Arena::new();
        let xs = a.new_symbol("x", SymKind::Coord(0));
        let ys = a.new_symbol("y", SymKind::Coord(1));
        let (xn, yn) = (a.sym(xs), a.sym(ys));
        let id = build(&t, &mut a, xn, yn);
        let mut env = Env::new();
        env.set(xs, x).set(ys, y);
        let v = Evaluator::new(&a, env).eval(id);
        prop_assert!(close(v, direct, 1e-9), "{} = {v}, tree gives {direct}", a.display(id));
    }

    /// The symbolic derivative matches a 6th-order central difference, wherever the
    /// difference can be trusted.
    #[test]
    fn derivative_matches_finite_difference(t in tree(), x in 0.3f64..2.0, y in 0.3f64..2.0) {
        let h = 1e-3;
        let f = |x: f64| eval_tree(&t, x, y);
        let samples: Vec<f64> = [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0].iter().map(|k| f(x + k * h)).collect();
        prop_assume!(samples.iter().all(|v| v.is_finite() && v.abs() < 1e6));
        let fd = (-samples[0] + 9.0 * samples[1] - 45.0 * samples[2] + 45.0 * samples[4] - 9.0 * samples[5] + samples[6]) / (60.0 * h);
        // Rounding in the difference quotients is about ε |f| / h.
        let noise = 1e-12 * samples.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // Skip points where the function varies too fast for the stencil to be trusted: there
        // the 4th-order difference disagrees with the 6th-order one.
        let fd4 = (samples[1] - 8.0 * samples[2] + 8.0 * samples[4] - samples[5]) / (12.0 * h);
        prop_assume!((fd - fd4).abs() <= 1e-8 * (1.0 + fd.abs()) + noise);
        let mut a = Arena::new();
        let xs = a.new_symbol("x", SymKind::Coord(0));
        let ys = a.new_symbol("y", SymKind::Coord(1));
        let (xn, yn) = (a.sym(xs), a.sym(ys));
        let id = build(&t, &mut a, xn, yn);
        let d = a.diff(id, xs);
        let mut env = Env::new();
        env.set(xs, x).set(ys, y);
        let v = Evaluator::new(&a, env).eval(d);
        prop_assert!(
            (v - fd).abs() <= 1e-6 * (1.0 + fd.abs()) + noise,
            "d/dx {} = {} gives {v}, finite difference {fd}", a.display(id), a.display(d)
        );
    }
}
