//! Unit tests of the parser: statements and expressions of the example metrics, the shapes of
//! the trees, every error message with its location, and a fuzzer that mutates a valid file.

use super::ast::{CmpOp, ComponentIndex, Expr, Index, MulOp, StatementKind};
use super::*;

const KERR: &str = "\
metric kerr                      # name of the generated module / struct
coordinates t x y z
parameters M a
let R2 = x^2 + y^2 + z^2
let r = sqrt((R2 - a^2)/2 + sqrt(((R2 - a^2)/2)^2 + a^2 z^2))
    such that r^4 - (R2 - a^2) r^2 - a^2 z^2 = 0     # differentiate r implicitly through this
let H = M r^3 / (r^4 + a^2 z^2)
let l_a = [1, (r x + a y)/(r^2 + a^2), (r y - a x)/(r^2 + a^2), z/r]
g_ab = eta_ab + 2 H l_a l_b
capture r < M + sqrt(M^2 - a^2)  # optional: when a ray counts as captured
";

const KERR_BL: &str = "\
metric kerr_bl
coordinates t r theta phi
parameters M a
let Sigma = r^2 + a^2 cos(theta)^2
let Delta = r^2 - 2 M r + a^2
g[t,t] = -(1 - 2 M r / Sigma)
g[t,phi] = -2 M a r sin(theta)^2 / Sigma
g[r,r] = Sigma / Delta
g[theta,theta] = Sigma
g[phi,phi] = (r^2 + a^2 + 2 M a^2 r sin(theta)^2 / Sigma) sin(theta)^2
";

fn ok(src: &str) -> Vec<Statement> {
    match parse(src) {
        Ok(file) => file.statements,
        Err(errors) => panic!(
            "{}",
            errors
                .iter()
                .map(|e| e.render("t.metric", src))
                .collect::<Vec<_>>()
                .join("\n")
        ),
    }
}

/// The value of the single `let` (or index formula) in `src`, printed.
fn show(src: &str) -> String {
    match &ok(src).last().expect("a statement").kind {
        StatementKind::Let { value, .. } | StatementKind::IndexFormula { value, .. } => {
            value.to_string()
        }
        other => panic!("not a definition: {other:?}"),
    }
}

fn errors(src: &str) -> Vec<ParseError> {
    match parse(src) {
        Ok(file) => panic!("expected an error, parsed {file:?}"),
        Err(errors) => errors,
    }
}

/// The first error as `line:col: message`.
fn error(src: &str) -> String {
    let e = &errors(src)[0];
    format!("{}:{}: {e}", e.span().line, e.span().col)
}

fn letters(indices: &[Index]) -> String {
    indices
        .iter()
        .map(|i| format!("{}{}", if i.upper { '^' } else { '_' }, i.letter))
        .collect()
}

#[test]
fn kerr_example() {
    let s = ok(KERR);
    assert_eq!(s.len(), 9);
    let StatementKind::Metric { name } = &s[0].kind else {
        panic!()
    };
    assert_eq!(
        (name.text.as_str(), name.span.line, name.span.col),
        ("kerr", 1, 8)
    );
    let StatementKind::Coordinates { names } = &s[1].kind else {
        panic!()
    };
    assert_eq!(
        names.iter().map(|n| n.text.as_str()).collect::<Vec<_>>(),
        ["t", "x", "y", "z"]
    );
    let StatementKind::Parameters { names } = &s[2].kind else {
        panic!()
    };
    assert_eq!(names.len(), 2);

    let StatementKind::Let {
        name,
        indices,
        value,
        such_that: Some((lhs, rhs)),
    } = &s[4].kind
    else {
        panic!("{:?}", s[4])
    };
    assert_eq!(name.text, "r");
    assert!(indices.is_empty());
    assert_eq!(
        value.to_string(),
        "sqrt((((R2 - (a ^ 2)) / 2) + sqrt(((((R2 - (a ^ 2)) / 2) ^ 2) + ((a ^ 2) * (z ^ 2))))))"
    );
    assert_eq!(
        lhs.to_string(),
        "((r ^ 4) - ((R2 - (a ^ 2)) * (r ^ 2)) - ((a ^ 2) * (z ^ 2)))"
    );
    assert_eq!(rhs.to_string(), "0");
    assert_eq!((lhs.span().line, lhs.span().col), (6, 15));
    assert_eq!(s[4].span.line, 5);
    assert!(
        s[4].span.end > rhs.span().start,
        "the statement span covers the continuation"
    );

    assert_eq!(
        show(&KERR[..KERR.find("let l_a").unwrap()]),
        "(M * (r ^ 3) / ((r ^ 4) + ((a ^ 2) * (z ^ 2))))"
    );

    let StatementKind::Let {
        name,
        indices,
        value: Expr::Vector { elements, .. },
        such_that: None,
    } = &s[6].kind
    else {
        panic!("{:?}", s[6])
    };
    assert_eq!((name.text.as_str(), letters(indices).as_str()), ("l", "_a"));
    assert_eq!(elements.len(), 4);
    assert_eq!(elements[3].to_string(), "(z / r)");

    let StatementKind::IndexFormula {
        tensor,
        indices,
        value,
    } = &s[7].kind
    else {
        panic!()
    };
    assert_eq!(
        (tensor.text.as_str(), letters(indices).as_str()),
        ("g", "_a_b")
    );
    assert_eq!((indices[1].span.line, indices[1].span.col), (9, 4));
    assert_eq!(value.to_string(), "(eta_ab + (2 * H * l_a * l_b))");
    let Expr::Sum { terms, .. } = value else {
        panic!()
    };
    let Expr::Tensor {
        name,
        indices,
        span,
    } = &terms[0].1
    else {
        panic!()
    };
    assert_eq!(
        (
            name.text.as_str(),
            letters(indices).as_str(),
            span.col,
            span.end - span.start
        ),
        ("eta", "_a_b", 8, 6)
    );
    let Expr::Product { factors, .. } = &terms[1].1 else {
        panic!()
    };
    assert!(matches!(&factors[3].1, Expr::Tensor { name, .. } if name.text == "l"));

    let StatementKind::Capture { lhs, op, rhs } = &s[8].kind else {
        panic!()
    };
    assert_eq!((lhs.to_string().as_str(), *op), ("r", CmpOp::Lt));
    assert_eq!(rhs.to_string(), "(M + sqrt(((M ^ 2) - (a ^ 2))))");
}

#[test]
fn boyer_lindquist_example() {
    let s = ok(KERR_BL);
    assert_eq!(s.len(), 10);
    let StatementKind::Component {
        tensor,
        components,
        value,
    } = &s[6].kind
    else {
        panic!()
    };
    assert_eq!(tensor.text, "g");
    assert!(
        matches!(&components[..], [ComponentIndex::Coordinate(a), ComponentIndex::Coordinate(b)]
        if a.text == "t" && b.text == "phi" && b.span.col == 5)
    );
    assert_eq!(
        value.to_string(),
        "((-2) * M * a * r * (sin(theta) ^ 2) / Sigma)"
    );
    let StatementKind::Component { value, .. } = &s[5].kind else {
        panic!()
    };
    assert_eq!(value.to_string(), "(-(1 - (2 * M * r / Sigma)))");
    assert_eq!(
        show(&KERR_BL[..KERR_BL.find("let Delta").unwrap()]),
        "((r ^ 2) + ((a ^ 2) * (cos(theta) ^ 2)))"
    );
    let StatementKind::Component { value, .. } = &s[9].kind else {
        panic!()
    };
    assert_eq!(
        value.to_string(),
        "(((r ^ 2) + (a ^ 2) + (2 * M * (a ^ 2) * r * (sin(theta) ^ 2) / Sigma)) * (sin(theta) ^ 2))"
    );
}

#[test]
fn index_groups_and_derivatives() {
    let christoffel = "let Gamma^a_bc = 1/2 g^ad (d_b g_dc + d_c g_db - d_d g_bc)";
    let s = ok(christoffel);
    let StatementKind::Let {
        name,
        indices,
        value,
        ..
    } = &s[0].kind
    else {
        panic!()
    };
    assert_eq!(
        (name.text.as_str(), letters(indices).as_str()),
        ("Gamma", "^a_b_c")
    );
    assert_eq!(
        value.to_string(),
        "(1 / 2 * g^ad * ((d_b g_dc) + (d_c g_db) - (d_d g_bc)))"
    );
    let Expr::Product { factors, .. } = value else {
        panic!()
    };
    assert_eq!(
        factors.iter().map(|f| f.0).collect::<Vec<_>>(),
        [MulOp::Mul, MulOp::Div, MulOp::Mul, MulOp::Mul]
    );
    let Expr::Tensor { indices, .. } = &factors[2].1 else {
        panic!()
    };
    assert_eq!(letters(indices), "^a^d");
    assert_eq!(indices[1].span.col, christoffel.find("ad").unwrap() + 2);
    let Expr::Sum { terms, .. } = &factors[3].1 else {
        panic!()
    };
    let Expr::Deriv { index, arg, .. } = &terms[0].1 else {
        panic!()
    };
    assert_eq!((index.letter, index.upper), ('b', false));
    assert!(matches!(&**arg, Expr::Tensor { name, .. } if name.text == "g"));

    let src = "let T^a_bc = delta^a_b l_c\nlet S^a_bc = T^a_bc + T^a_cb\nR^a_bcd = T^a_bc^d - d_c (H l_a)\n";
    let s = ok(src);
    let StatementKind::Let { value, .. } = &s[0].kind else {
        panic!()
    };
    assert_eq!(value.to_string(), "(delta^a_b * l_c)");
    let StatementKind::Let { value, .. } = &s[1].kind else {
        panic!()
    };
    assert_eq!(value.to_string(), "(T^a_bc + T^a_cb)");
    let StatementKind::IndexFormula {
        tensor,
        indices,
        value,
    } = &s[2].kind
    else {
        panic!()
    };
    assert_eq!(
        (tensor.text.as_str(), letters(indices).as_str()),
        ("R", "^a_b_c_d")
    );
    assert_eq!(value.to_string(), "(T^a_bc^d - (d_c (H * l_a)))");
    // Chained derivatives, and `d_b X^2` differentiates the power.
    assert_eq!(
        show("let q_ab = d_a d_b f x^2"),
        "((d_a (d_b f)) * (x ^ 2))"
    );
    assert_eq!(show("let q_a = d_a x^2"), "(d_a (x ^ 2))");
    assert_eq!(show("let q_a = d_a(x)"), "(d_a x)");
    assert_eq!(show("let q_a = l_a^2"), "(l_a ^ 2)");
}

#[test]
fn precedence() {
    assert_eq!(show("let v = r^(3/2)"), "(r ^ (3 / 2))");
    assert_eq!(show("let v = a^2 z^2"), "((a ^ 2) * (z ^ 2))");
    let s = ok("let v = a^2 z^2");
    let StatementKind::Let {
        value: Expr::Product { factors, .. },
        ..
    } = &s[0].kind
    else {
        panic!()
    };
    assert!(factors
        .iter()
        .all(|(op, f)| *op == MulOp::Mul && matches!(f, Expr::Pow { .. })));
    assert_eq!(show("let v = -x^2"), "(-(x ^ 2))");
    assert_eq!(show("let v = x^-1"), "(x ^ (-1))");
    assert_eq!(show("let v = x^y^z"), "(x ^ (y ^ z))");
    assert_eq!(show("let v = a / b c"), "(a / b * c)");
    assert_eq!(show("let v = 2 * -x y"), "(2 * (-x) * y)");
    assert_eq!(show("let v = a -b"), "(a - b)");
    assert_eq!(show("let v = a - -b"), "(a - (-b))");
    assert_eq!(show("let v = M (r + 1)"), "(M * (r + 1))");
    assert_eq!(show("let v = f(r, x) g(y)"), "(f(r, x) * g(y))");
    assert_eq!(show("let v = sqrt (x)"), "(sqrt * x)");
    assert_eq!(show("let v = 1e-3 + 0.5 + 2E+4"), "(1e-3 + 0.5 + 2E+4)");
    assert_eq!(show("let v = (a)(b)2"), "(a * b * 2)");
}

#[test]
fn names_with_underscores() {
    // `r` is no tensor, so `r_s` is a scalar, on both sides.
    let s = ok("let r_s = 2 M\nlet v = r_s x_a\nlet u_a = [1, 0]\nlet w = u_b\n");
    let StatementKind::Let { name, indices, .. } = &s[0].kind else {
        panic!()
    };
    assert_eq!((name.text.as_str(), indices.len()), ("r_s", 0));
    assert_eq!(show("let v = r_s x_a"), "(r_s * x_a)");
    let StatementKind::Let { name, indices, .. } = &s[2].kind else {
        panic!()
    };
    assert_eq!((name.text.as_str(), letters(indices).as_str()), ("u", "_a"));
    let StatementKind::Let { value, .. } = &s[3].kind else {
        panic!()
    };
    assert!(matches!(value, Expr::Tensor { name, .. } if name.text == "u"));
    // Not letters after `_`, or nothing before it: plain names.
    assert_eq!(show("let v = g_1 _ab"), "(g_1 * _ab)");
    // `^` after a non-tensor is a power, even with a name.
    assert_eq!(show("let v = x^a_b"), "(x ^ a_b)");
    // Top-level index formulas always split.
    let s = ok("h_ab = 0\nlet k = h_ab");
    let StatementKind::Let { value, .. } = &s[1].kind else {
        panic!()
    };
    assert!(matches!(value, Expr::Tensor { .. }));
}

#[test]
fn statements_and_layout() {
    let src = "metric m\r\n\tcoordinates\tt r  # c\r\nparameters\r\nfunction f(r, t)\r\nfunction c()\r\n\
               escape r >= 100\r\ncapture r <= 2 M\r\nlet x = 1 such that x = 1\r\n\r\n# only a comment\r\n\
               chart  spherical # why\r\nescape r < -100\r\n";
    let s = ok(src);
    assert_eq!(s.len(), 10);
    assert!(
        matches!(&s[8].kind, StatementKind::Chart { name } if name.text == "spherical" && name.span.col == 8)
    );
    assert!(matches!(
        &s[9].kind,
        StatementKind::Escape { op: CmpOp::Lt, .. }
    ));
    assert!(
        matches!(&s[1].kind, StatementKind::Coordinates { names } if names.len() == 2 && names[0].span.col == 14)
    );
    assert!(matches!(&s[2].kind, StatementKind::Parameters { names } if names.is_empty()));
    assert!(
        matches!(&s[3].kind, StatementKind::Function { name, args } if name.text == "f" && args.len() == 2)
    );
    assert!(matches!(&s[4].kind, StatementKind::Function { args, .. } if args.is_empty()));
    assert!(matches!(
        &s[5].kind,
        StatementKind::Escape { op: CmpOp::Ge, .. }
    ));
    assert!(matches!(
        &s[6].kind,
        StatementKind::Capture { op: CmpOp::Le, .. }
    ));
    assert!(matches!(
        &s[7].kind,
        StatementKind::Let {
            such_that: Some(_),
            ..
        }
    ));
    assert_eq!((s[7].span.line, s[7].span.col), (8, 1));
    assert_eq!(
        &src[s[7].span.start..s[7].span.end],
        "let x = 1 such that x = 1"
    );
    // A continuation line may follow blank and comment lines.
    let s = ok("let x = 1\n\n# why\n  such that x = 1\nlet y = 2");
    assert!(matches!(
        &s[0].kind,
        StatementKind::Let {
            such_that: Some(_),
            ..
        }
    ));
    assert_eq!(s.len(), 2);
    // Integer components.
    let s = ok("g[0, 1] = 1");
    assert!(
        matches!(&s[0].kind, StatementKind::Component { components, .. }
        if matches!(&components[1], ComponentIndex::Integer(n) if n.text == "1"))
    );
    assert!(parse("").is_ok_and(|f| f.statements.is_empty()));
}

#[test]
fn located_errors() {
    let cases: &[(&str, &str)] = &[
        ("metric m\nlet x = (1 + 2\n", "2:15: expected `)` to close `(` opened at 2:9, found end of line"),
        ("let x = (1 + 2  # why\n", "1:17: expected `)` to close `(` opened at 1:9, found end of line"),
        ("let H = 2M r", "1:9: a number must be separated from the name after it by a space or an operator: write `2 M`"),
        ("metric m\ncoordinate t x\n", "2:1: unknown statement `coordinate`; expected one of metric, coordinates, parameters, function, let, capture, escape, chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`"),
        ("coordinates t, x", "1:14: expected a coordinate name (names are separated by spaces), found `,`"),
        ("coordinates # none", "1:13: expected at least one coordinate name after `coordinates`, found end of file"),
        ("let = 3", "1:5: expected a name after `let`, found `=`"),
        ("let x 3", "1:7: expected `=` after `let x`, found `3`"),
        ("capture r M", "1:12: expected a comparison `<`, `<=`, `>` or `>=`, found end of file"),
        ("chart", "1:6: expected the chart after `chart`: `cartesian` or `spherical`, found end of file"),
        ("chart spherical r", "1:17: expected end of line after the chart, found `r`"),
        ("chart (x)", "1:7: expected the chart after `chart`: `cartesian` or `spherical`, found `(`"),
        ("g[t,1.5] = 1", "1:5: expected a coordinate name or an integer, found `1.5`"),
        ("g[t,t = 1", "1:7: expected `,` or `]` to close `[` opened at 1:2, found `=`"),
        ("let x = 1 +\n", "1:12: expected an expression after `+`, found end of line"),
        ("let x = a @ b", "1:11: unexpected character `@`; expected a name, a number or an operator"),
        ("let x = θ", "1:9: unexpected character `θ`; names use ASCII letters, digits and `_`"),
        ("let x = a\0", "1:10: unexpected character U+0000; expected a name, a number or an operator"),
        ("let x = .5", "1:9: a decimal number must start with a digit: write `0.5`"),
        ("let x = 1.", "1:9: expected a digit after the decimal point in `1.`"),
        ("let y = sqrt(x y", "1:17: expected `,` or `)` to close `(` opened at 1:13, found end of file"),
        ("let x = 1 )", "1:11: found `)` without a matching `(`; expected end of line"),
        ("x = 1", "1:1: `x = ...` defines nothing: write `let x = ...` for a definition, or give indices (`x_ab = ...`) or components (`x[t,t] = ...`)"),
        ("let v_a = d_ab x", "1:11: the derivative `d_ab` must have exactly one index, found 2"),
        ("let v_a = d_a + 1", "1:15: expected the expression that `d_a` differentiates, found `+`"),
        ("let x = g^a1", "1:11: expected index letters after `^`, found `a1`; indices are single letters, like `^ab` or `^a_b`"),
        ("let x = r^", "1:11: expected an exponent after `^`, found end of file"),
        ("let x = l[1]", "1:9: found `l[` in an expression; components like `l[t,t]` can only be assigned, and a vector after a name needs a space: `l [...]`"),
        ("let x = 1\nsuch that x = 1", "2:1: `such that` must continue a `let` statement: put it on the `let` line or on an indented line right after it"),
        ("let x = 1 such that x = 1\n  such that x = 2", "2:3: this `let` already has a `such that` condition"),
        ("capture r < 2 such that r = 1", "1:15: found `such that` outside a `let` statement; only `let` takes a `such that` condition"),
        ("function f x", "1:12: expected `(` after the function name `f`, found `x`"),
        ("metric a b", "1:10: expected end of line after the metric name, found `b`"),
        ("= 1", "1:1: expected a statement (metric, coordinates, parameters, function, let, capture, escape, chart, or an assignment like `g[t,t] = ...` or `g_ab = ...`), found `=`"),
        ("let x = []", "1:10: expected an expression after `[`, found `]`"),
        ("let x = 1\r\nlet y = (\r\n", "2:10: expected an expression after `(`, found end of line"),
        ("let x = \t🦀 + 1", "1:10: unexpected character `🦀`; expected a name, a number or an operator"),
    ];
    for (src, expected) in cases {
        assert_eq!(&error(src), expected, "source: {src:?}");
    }
    let src = "metric kerr\nparameters M a\nlet H = M r^3 / (r^4 + a^2 z^2\n";
    assert_eq!(
        errors(src)[0].render("kerr.metric", src),
        "kerr.metric:3:31: error: expected `)` to close `(` opened at 3:17, found end of line\n\
         let H = M r^3 / (r^4 + a^2 z^2\n                              ^"
    );
    let src = "let x = 12M";
    assert_eq!(
        errors(src)[0].render("a.metric", src),
        "a.metric:1:9: error: a number must be separated from the name after it by a space or an operator: write `12 M`\n\
         let x = 12M\n        ^^^"
    );
    let src = "let x =\ta 🦀 b";
    assert_eq!(
        errors(src)[0].render("a.metric", src).lines().last(),
        Some("       \t  ^")
    );
}

#[test]
fn several_errors_are_collected() {
    let src = "metric m\nlet x = (1\n    such that x = (\nlet y = 2\nfoo bar\nlet z = 3 3 )\n";
    let found: Vec<_> = errors(src)
        .iter()
        .map(|e| (e.span().line, e.span().col))
        .collect();
    assert_eq!(found, [(2, 11), (5, 1), (6, 13)]);
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    for src in [
        format!("let x = {}1{}", "(".repeat(100_000), ")".repeat(100_000)),
        format!("let x = {}1", "-".repeat(100_000)),
        format!("let x = 2{}", "^2".repeat(100_000)),
        format!("let x = {}1", "d_a ".repeat(100_000)),
        format!("let x = {}1", "sqrt(".repeat(100_000)),
        format!("let x = {}1", "[".repeat(100_000)),
        format!("let x = 2{}", "^-x".repeat(100_000)),
        format!("let x = {}1", "f(x, ".repeat(100_000)),
        format!("let x = {}1", "a + (".repeat(100_000)),
        format!("let x = {}1", "sqrt(1 + [2, -(3 * d_a x^(".repeat(20_000)),
    ] {
        let e = error(&src);
        assert!(e.contains("expression nested too deeply"), "{e}");
    }
    // Just under the limit is fine; long flat chains are fine.
    let depth = MAX_DEPTH - 2;
    ok(&format!(
        "let x = {}1{}",
        "(".repeat(depth),
        ")".repeat(depth)
    ));
    ok(&format!("let x = 1{}", " + x y".repeat(100_000)));
    ok(&format!("let x = {}1", "a * -".repeat(100_000)));
}

mod fuzz {
    use super::KERR;
    use crate::parse::parse;
    use proptest::prelude::*;
    use proptest::sample::Index as Pos;

    const PIECES: &[&str] = &[
        "x",
        "M",
        "r",
        "a",
        "z",
        "l_a",
        "g_ab",
        "eta_ab",
        "delta^a_b",
        "d_b",
        "T",
        "^a_bc",
        "g",
        "d",
        "_",
        "2",
        "0.5",
        "1e-3",
        "12",
        "+",
        "-",
        "*",
        "/",
        "^",
        "(",
        ")",
        "[",
        "]",
        ",",
        "=",
        "#",
        "<",
        ">",
        "<=",
        ">=",
        " ",
        " ",
        " ",
        "\n",
        "\n",
        "\t",
        "\r\n",
        "such that",
        "    such that ",
        "let ",
        "metric ",
        "coordinates ",
        "parameters ",
        "function ",
        "capture ",
        "escape ",
        "chart ",
        "spherical",
        "sqrt(",
        "sin(",
        "g[",
        "2M",
        "é",
        "🦀",
        "\0",
        ".",
        "\r",
    ];

    fn piece() -> impl Strategy<Value = String> {
        prop_oneof![
            9 => prop::sample::select(PIECES).prop_map(str::to_string),
            1 => any::<char>().prop_map(|c| c.to_string()),
        ]
    }

    #[derive(Clone, Debug)]
    enum Edit {
        Delete(Pos, usize),
        Insert(Pos, String),
        Duplicate(Pos, usize),
        Swap(Pos, Pos),
    }

    fn edit() -> impl Strategy<Value = Edit> {
        prop_oneof![
            (any::<Pos>(), 1..6usize).prop_map(|(p, n)| Edit::Delete(p, n)),
            (any::<Pos>(), piece()).prop_map(|(p, s)| Edit::Insert(p, s)),
            (any::<Pos>(), 1..12usize).prop_map(|(p, n)| Edit::Duplicate(p, n)),
            (any::<Pos>(), any::<Pos>()).prop_map(|(p, q)| Edit::Swap(p, q)),
        ]
    }

    fn mutate(src: &str, edits: &[Edit]) -> String {
        let mut chars: Vec<char> = src.chars().collect();
        for e in edits {
            let len = chars.len().max(1);
            match e {
                Edit::Delete(p, n) => {
                    let at = p.index(len).min(chars.len());
                    let end = (at + n).min(chars.len());
                    chars.drain(at..end);
                }
                Edit::Insert(p, s) => {
                    let at = p.index(len + 1).min(chars.len());
                    chars.splice(at..at, s.chars());
                }
                Edit::Duplicate(p, n) => {
                    let at = p.index(len).min(chars.len());
                    let end = (at + n).min(chars.len());
                    let copy: Vec<char> = chars[at..end].to_vec();
                    chars.splice(at..at, copy);
                }
                Edit::Swap(p, q) => {
                    if !chars.is_empty() {
                        let n = chars.len();
                        chars.swap(p.index(n), q.index(n));
                    }
                }
            }
        }
        chars.into_iter().collect()
    }

    /// Parsing returns; every error lies in the source, has the right line and column, and
    /// renders.
    fn check(src: &str) -> Result<(), TestCaseError> {
        let spans: Vec<_> = match parse(src) {
            Ok(file) => file.statements.iter().map(|s| s.span).collect(),
            Err(errors) => {
                prop_assert!(!errors.is_empty());
                for e in &errors {
                    let r = e.render("f.metric", src);
                    prop_assert!(
                        r.starts_with("f.metric:") && r.contains(&e.message()) && r.ends_with('^'),
                        "{}",
                        r
                    );
                    prop_assert!(!e.message().is_empty());
                }
                errors.iter().map(|e| e.span()).collect()
            }
        };
        for s in spans {
            prop_assert!(s.start <= s.end && s.end <= src.len(), "{:?}", s);
            prop_assert!(
                src.is_char_boundary(s.start) && src.is_char_boundary(s.end),
                "{:?}",
                s
            );
            let before = &src[..s.start];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            prop_assert_eq!((s.line, s.col), (line, col));
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2500, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn random_text_never_panics(pieces in prop::collection::vec(piece(), 0..80)) {
            check(&pieces.concat())?;
        }

        #[test]
        fn mutated_kerr_never_panics(edits in prop::collection::vec(edit(), 1..8)) {
            check(&mutate(KERR, &edits))?;
        }
    }
}
