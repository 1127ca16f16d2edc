//! Formulas (`metricgen show`) and the quantities `eval` adds for them: printed expressions
//! read back as the same expressions; the Einstein tensor of Reissner-Nordström is its
//! Maxwell stress; the Weyl tensor is trace-free, and equals Riemann in vacuum.
use cas::optimize::show::{show, ShowOptions, ShowQuantity};
use std::process::Command;

fn metric_file(stem: &str) -> String {
    format!(
        "{}/../kernels/metrics/{stem}.metric",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The value node of the definition `name` of a loaded file.
fn definition(arena: &cas::Arena, name: &str) -> cas::NodeId {
    let s = arena.symbol_by_name(name).expect(name);
    match arena.symbol(s).kind {
        cas::SymKind::Def { value, .. } => value,
        ref other => panic!("{name}: {other:?}"),
    }
}

/// `id` of `from` rebuilt node by node in `to` (symbols matched by name), so that it can be
/// compared with a node of `to` by identity.
fn transplant(from: &cas::Arena, id: cas::NodeId, to: &mut cas::Arena) -> cas::NodeId {
    match from.node(id).clone() {
        cas::Node::Num(q) => to.num(q),
        cas::Node::Sym(s) => {
            let name = &from.symbol(s).name;
            to.sym(to.symbol_by_name(name).expect(name))
        }
        cas::Node::Add(c, terms) => {
            let mut t: Vec<cas::NodeId> = terms.iter().map(|&x| transplant(from, x, to)).collect();
            t.push(to.num(c));
            to.add(&t)
        }
        cas::Node::Mul(c, factors) => {
            let f: Vec<(cas::NodeId, cas::Q)> = factors
                .iter()
                .map(|(b, e)| (transplant(from, *b, to), e.clone()))
                .collect();
            to.mul_pow(c, &f)
        }
        cas::Node::Call(f, x) => {
            let x = transplant(from, x, to);
            to.call(f, x)
        }
    }
}

#[test]
fn printed_formulas_read_back_as_the_same_expressions() {
    // Kerr-Schild Kerr with its definitions expanded runs to megabytes: only as printed.
    let both = &[false, true][..];
    let cases = [
        ("schwarzschild", ShowQuantity::Christoffel, both),
        ("kerr_bl", ShowQuantity::Christoffel, both),
        ("kerr_bl", ShowQuantity::RiemannDown, both),
        ("kerr", ShowQuantity::Christoffel, &[false][..]),
        ("reissner_nordstrom", ShowQuantity::Einstein, both),
        ("reissner_nordstrom", ShowQuantity::Weyl, both),
        ("kerr_newman", ShowQuantity::RicciScalar, &[false][..]),
    ];
    let mut checked = 0;
    for (stem, q, expands) in cases {
        for &expand in expands {
            let opts = ShowOptions {
                latex: false,
                expand,
            };
            let src = std::fs::read_to_string(metric_file(stem)).unwrap();
            let mut l = cas::load(&src).unwrap();
            let shown = show(&mut l.arena, &l.metric, q, opts).unwrap();
            assert!(!shown.components.is_empty(), "{stem} {q:?}");
            // Each printed right-hand side as a definition of the same file, read by the
            // metric parser; the printed node rebuilt in that arena is the same node exactly
            // when the two are the same expression (hash-consing).
            let mut with = src.clone();
            for (i, c) in shown.components.iter().enumerate() {
                let (_, rhs) = c.line.split_once(" = ").unwrap();
                with.push_str(&format!("\nlet showcheck{i} = {rhs}\n"));
            }
            let mut l2 = cas::load(&with).unwrap_or_else(|e| panic!("{stem}: {e:?}\n{with}"));
            for (i, c) in shown.components.iter().enumerate() {
                let read = definition(&l2.arena, &format!("showcheck{i}"));
                let printed = transplant(&l.arena, c.node, &mut l2.arena);
                assert_eq!(
                    read,
                    printed,
                    "{stem} {q:?} expand={expand}: `{}` reads back as `{}`",
                    c.line,
                    l2.arena.to_text(read)
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn latex_is_printed_for_every_quantity() {
    let src = std::fs::read_to_string(metric_file("reissner_nordstrom")).unwrap();
    for q in ShowQuantity::ALL {
        let mut l = cas::load(&src).unwrap();
        let opts = ShowOptions {
            latex: true,
            expand: false,
        };
        let shown = show(&mut l.arena, &l.metric, q, opts).unwrap();
        for c in &shown.components {
            assert!(
                !c.line.contains('*') && !c.line.contains("sqrt("),
                "{}",
                c.line
            );
            assert_eq!(
                c.line.matches('{').count(),
                c.line.matches('}').count(),
                "{}",
                c.line
            );
        }
    }
    let mut l = cas::load(&src).unwrap();
    let opts = ShowOptions {
        latex: true,
        expand: false,
    };
    let g = show(&mut l.arena, &l.metric, ShowQuantity::Christoffel, opts).unwrap();
    assert!(
        g.text.contains("\\Gamma^{\\theta}{}_{\\phi \\phi} = -\\sin\\left(\\theta\\right) \\cos\\left(\\theta\\right)"),
        "{}",
        g.text
    );
}

#[test]
fn reissner_nordstrom_einstein_tensor_is_q2_over_r2_on_the_sphere() {
    // G_θθ = Q²/r² and G_φφ = Q² sin²θ / r² exactly (Reissner-Nordström, G = 1, Gaussian units).
    let src = std::fs::read_to_string(metric_file("reissner_nordstrom")).unwrap();
    let with = format!("{src}\nlet want2 = Q^2 / r^2\nlet want3 = Q^2 sin(theta)^2 / r^2\n");
    let mut l = cas::load(&with).unwrap();
    let shown = show(
        &mut l.arena,
        &l.metric,
        ShowQuantity::Einstein,
        ShowOptions::default(),
    )
    .unwrap();
    for (k, want) in [(2, "want2"), (3, "want3")] {
        let c = shown
            .components
            .iter()
            .find(|c| c.indices == [k, k])
            .unwrap();
        assert_eq!(c.node, definition(&l.arena, want), "{}", c.line);
    }
}

/// Schwarzschild-de Sitter (Kottler), whose Ricci scalar `4 L` is not zero.
const KOTTLER: &str = "metric kottler\ncoordinates t r theta phi\nparameters M L\n\
    let f = 1 - 2 M / r - L r^2 / 3\ng[t,t] = -f\ng[r,r] = 1 / f\ng[theta,theta] = r^2\n\
    g[phi,phi] = r^2 sin(theta)^2\n";

fn eval(stem: &str, at: &str, set: &[&str], quantity: &str) -> serde_json::Value {
    let file = if stem == "kottler" {
        let path = std::env::temp_dir().join(format!("kottler-{}.metric", std::process::id()));
        std::fs::write(&path, KOTTLER).unwrap();
        path.to_string_lossy().into_owned()
    } else {
        metric_file(stem)
    };
    let mut args = vec!["eval".to_owned(), file, "--at".into(), at.into()];
    for s in set {
        args.push("--set".into());
        args.push((*s).into());
    }
    args.push("--quantity".into());
    args.push(quantity.into());
    let out = Command::new(env!("CARGO_BIN_EXE_metricgen"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["quantity"], quantity);
    v["value"].clone()
}

fn m4(v: &serde_json::Value) -> [[f64; 4]; 4] {
    std::array::from_fn(|a| std::array::from_fn(|b| v[a][b].as_f64().unwrap()))
}

fn t4(v: &serde_json::Value) -> Vec<f64> {
    let mut out = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    out.push(v[a][b][c][d].as_f64().unwrap());
                }
            }
        }
    }
    out
}

#[test]
fn reissner_nordstrom_einstein_tensor_is_its_maxwell_stress() {
    // G_ab = 8π T_ab with T_ab = (F_ac F_b^c − ¼ g_ab F_cd F^cd)/4π and the Coulomb field
    // F_tr = −F_rt = Q/r², assembled here from the metric alone.
    let (m, q) = (1.0, 0.7);
    let set = ["M=1", "Q=0.7"];
    for (r, th) in [(3.0, 1.1), (5.5, 0.4), (12.0, 2.0)] {
        let at = format!("0,{r},{th},0.3");
        let g = m4(&eval("reissner_nordstrom", &at, &set, "metric"));
        let gi = m4(&eval("reissner_nordstrom", &at, &set, "inverse-metric"));
        let ein = m4(&eval("reissner_nordstrom", &at, &set, "einstein"));
        let mut f = [[0.0; 4]; 4];
        f[0][1] = q / (r * r);
        f[1][0] = -f[0][1];
        let mut f2 = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        f2 += f[a][b] * f[c][d] * gi[a][c] * gi[b][d];
                    }
                }
            }
        }
        let scale = q * q / r.powi(4);
        for a in 0..4 {
            for b in 0..4 {
                let mut ff = 0.0;
                for c in 0..4 {
                    for d in 0..4 {
                        ff += f[a][c] * f[b][d] * gi[c][d];
                    }
                }
                let want = 2.0 * (ff - 0.25 * g[a][b] * f2);
                assert!(
                    (ein[a][b] - want).abs() <= 1e-12 * scale * g[a][b].abs().max(1.0),
                    "r {r}: G[{a}][{b}] {} vs {want}",
                    ein[a][b]
                );
            }
        }
        // And not zero: the field is there.
        assert!(ein[2][2].abs() > 0.1 * scale * r * r, "{ein:?}");
        let _ = m;
    }
}

#[test]
fn kottler_einstein_tensor_is_the_cosmological_constant() {
    // Schwarzschild-de Sitter solves G_ab + Λ g_ab = 0.
    let set = ["M=1", "L=0.01"];
    for at in ["0,3,1.1,0.3", "0,7,0.4,2"] {
        let g = m4(&eval("kottler", at, &set, "metric"));
        let ein = m4(&eval("kottler", at, &set, "einstein"));
        for a in 0..4 {
            for b in 0..4 {
                let want = -0.01 * g[a][b];
                assert!(
                    (ein[a][b] - want).abs() <= 1e-14 * g[a][b].abs().max(1.0),
                    "{at}: G[{a}][{b}] {} vs {want}",
                    ein[a][b]
                );
            }
        }
    }
}

#[test]
fn weyl_is_trace_free_and_riemann_in_vacuum() {
    // Vacuum (Kerr, both charts): C_abcd = R_abcd. Reissner-Nordström (R_ab ≠ 0) and
    // Kottler (R = 4 L ≠ 0) are not vacuum: there the two differ, and C is still trace-free,
    // g^ac C_abcd = 0.
    for (stem, at, set, vacuum) in [
        ("kerr", "0,3,4,5", &["M=1", "a=0.9"][..], true),
        ("kerr_bl", "0,4,1.1,0.3", &["M=1", "a=0.9"][..], true),
        (
            "reissner_nordstrom",
            "0,3,1.1,0.3",
            &["M=1", "Q=0.7"][..],
            false,
        ),
        ("kottler", "0,3,1.1,0.3", &["M=1", "L=0.01"][..], false),
    ] {
        if stem == "kottler" {
            let s = eval(stem, at, set, "ricci-scalar").as_f64().unwrap();
            assert!((s - 0.04).abs() < 1e-13, "R = {s}");
        }
        let w = t4(&eval(stem, at, set, "weyl"));
        let r = t4(&eval(stem, at, set, "riemann-down"));
        let gi = m4(&eval(stem, at, set, "inverse-metric"));
        let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = w
            .iter()
            .zip(&r)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if vacuum {
            assert!(
                diff <= 1e-10 * scale,
                "{stem}: |C - R| {diff:e} of {scale:e}"
            );
        } else {
            assert!(diff > 1e-2 * scale, "{stem}: |C - R| {diff:e} of {scale:e}");
        }
        let ix = |a: usize, b: usize, c: usize, d: usize| ((a * 4 + b) * 4 + c) * 4 + d;
        for b in 0..4 {
            for d in 0..4 {
                let trace: f64 = (0..4)
                    .flat_map(|a| (0..4).map(move |c| (a, c)))
                    .map(|(a, c)| gi[a][c] * w[ix(a, b, c, d)])
                    .sum();
                assert!(
                    trace.abs() <= 1e-10 * scale,
                    "{stem}: g^ac C_a{b}c{d} = {trace:e}"
                );
            }
        }
    }
}
