//! Compiled programs (CSE'd and raw) compute what the expressions say: every kernel of every
//! shipped metric against the arena's own evaluator at seeded points.
use cas::expr::eval::{Env, Evaluator};
use cas::optimize::cse::{compile, CseOptions};

fn seeded(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15).wrapping_add(1);
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

/// Every kernel of a loaded metric, compiled with and without CSE, against the arena's
/// evaluator at five seeded points outside the horizon.
fn check_programs(mut l: cas::Lowered) {
    let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
    let spherical = l.arena.symbol(l.metric.coords[1]).name == "r";
    for f in &ks.functions {
        let inputs = ks.inputs(&l.metric, f);
        for enable_cse in [true, false] {
            let p = compile(
                &l.arena,
                &f.roots,
                &inputs,
                &CseOptions {
                    enable_cse,
                    refine_implicit: 0,
                },
            )
            .unwrap();
            for seed in 0..5 {
                let u = seeded(seed, inputs.len());
                let mut vals: Vec<f64> = u.iter().map(|x| 2.0 * x - 1.0).collect();
                // A point well outside the horizon: r (or x) in [3, 8], parameters small.
                vals[0] = 0.0;
                if spherical {
                    vals[1] = 3.0 + 5.0 * u[1];
                    vals[2] = 0.3 + 2.5 * u[2];
                } else {
                    for v in &mut vals[1..4] {
                        *v *= 6.0;
                    }
                    vals[3] += 4.0;
                }
                for (k, _) in l.metric.params.iter().enumerate() {
                    vals[4 + k] = 0.2 + 0.5 * u[4 + k];
                }
                let mut env = Env::new();
                for (s, v) in inputs.iter().zip(&vals) {
                    env.set(*s, *v);
                }
                let mut ev = Evaluator::new(&l.arena, env);
                ev.refine_steps = 0;
                let want: Vec<f64> = f.roots.iter().map(|&r| ev.eval(r)).collect();
                let got = p.eval(&vals);
                let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
                for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale || (a.is_nan() && b.is_nan()),
                        "{} {} (cse {enable_cse}) output {i}: program {a} vs expression {b}",
                        l.metric.name,
                        f.name
                    );
                }
            }
        }
    }
}

#[test]
fn programs_match_expressions() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../kernels/metrics");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    for path in names {
        check_programs(cas::load_file(&path).unwrap());
    }
}

/// Metrics whose programs once stopped the constant placement: a Kerr-Schild `H` that is a
/// single product of negative powers (the zero constants of the Christoffel symbols then
/// meet scaled registers).
#[test]
fn programs_match_expressions_on_unusual_metrics() {
    let kerr = include_str!("../../kernels/metrics/kerr.metric");
    let mutated = kerr.replace(
        "let H = M r^3 / (r^4 + a^2 z^2)",
        "let H = M r^3 / (r^4  a^2 z^2)",
    );
    assert_ne!(mutated, kerr);
    check_programs(cas::load(&mutated).unwrap());
}

/// In a four-lane kernel the values that differ between lanes are exactly those computed from
/// a varying input: `x + a * a` varies with `x`, `a * a` and the constant do not.
#[test]
fn lane_values_are_those_computed_from_varying_inputs() {
    use cas::optimize::program::{Inst, Program, Reg};
    let p = Program {
        insts: vec![
            Inst::Input(0),
            Inst::Input(1),
            Inst::Const(cas::Q::from(2)),
            Inst::Mul(Reg(1), Reg(1)),
            Inst::Mul(Reg(2), Reg(3)),
            Inst::Add(Reg(0), Reg(4)),
            Inst::Sqrt(Reg(5)),
        ],
        outputs: vec![Reg(4), Reg(6)],
        prelude: vec![false; 7],
    };
    assert_eq!(
        p.depends_on(&[true, false]),
        [true, false, false, false, false, true, true]
    );
    assert_eq!(p.depends_on(&[false, false]), [false; 7]);
}
