//! The expansion against `metricgen`'s output, and the errors' locations.

use super::try_metric;
use cas::emit::{emit_module, EmitOptions};
use proc_macro2::{TokenStream, TokenTree};
use quote::quote;

/// What `metricgen FILE` prints, before prettyplease: `emit_module` for the file.
fn metricgen(path: &str) -> TokenStream {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(dir.join(path)).unwrap();
    let cas::Lowered { mut arena, metric } = cas::load(&src).unwrap();
    let ks = cas::kernels(&mut arena, &metric).unwrap();
    let opts = EmitOptions {
        source_name: path.rsplit('/').next().unwrap().into(),
        ..Default::default()
    };
    emit_module(&arena, &metric, &ks, &opts).unwrap().0
}

/// The body of `mod NAME { ... }` in an expansion.
fn module_body(tokens: &TokenStream, name: &str) -> TokenStream {
    let tts: Vec<TokenTree> = tokens.clone().into_iter().collect();
    for w in tts.windows(3) {
        if let (TokenTree::Ident(m), TokenTree::Ident(n), TokenTree::Group(g)) =
            (&w[0], &w[1], &w[2])
        {
            if m == "mod" && n == name {
                return g.stream();
            }
        }
    }
    panic!("no `mod {name}` in the expansion:\n{tokens}");
}

fn messages(attr: TokenStream, item: TokenStream) -> Vec<String> {
    match try_metric(attr, item) {
        Ok(t) => panic!("expected errors, got an expansion:\n{t}"),
        Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
    }
}

#[test]
fn kerr_file_expands_to_what_metricgen_writes() {
    let out = try_metric(
        quote!(file = "../kernels/metrics/kerr.metric"),
        quote!(
            pub struct Kerr;
        ),
    )
    .unwrap();
    assert_eq!(
        module_body(&out, "kerr").to_string(),
        metricgen("../kernels/metrics/kerr.metric").to_string()
    );
    let text = out.to_string();
    assert!(text.contains("pub use kerr :: Kerr ;"), "{text}");
    assert!(
        text.contains("include_bytes !"),
        "the file is tracked: {text}"
    );
}

#[test]
fn inline_form_expands_like_the_file() {
    let out = try_metric(
        quote!(
            coordinates = "t r theta phi",
            parameters = "M",
            g = "g[t,t] = -(1 - 2 M / r)
                 g[r,r] = 1 / (1 - 2 M / r)
                 g[theta,theta] = r^2; g[phi,phi] = r^2 sin(theta)^2",
            capture = "r < 2 M",
        ),
        quote!(
            pub(crate) struct Schwarzschild;
        ),
    )
    .unwrap();
    assert_eq!(
        module_body(&out, "schwarzschild").to_string(),
        metricgen("../kernels/metrics/schwarzschild.metric").to_string()
    );
    assert!(out
        .to_string()
        .contains("pub (crate) use schwarzschild :: Schwarzschild ;"));
}

#[test]
fn chart_and_escape_keys_expand_like_their_statements() {
    // `escape` repeats (one condition per sky, in order); `chart` is one statement.
    let out = try_metric(
        quote!(
            coordinates = "t l theta phi",
            chart = "spherical",
            parameters = "b0",
            g = "g[t,t] = -1; g[l,l] = 1; g[theta,theta] = b0^2 + l^2
                 g[phi,phi] = (b0^2 + l^2) sin(theta)^2",
            escape = "l > 400 b0",
            escape = "l < -400 b0",
        ),
        quote!(
            struct Throat;
        ),
    )
    .unwrap();
    let src = "metric throat\ncoordinates t l theta phi\nchart spherical\nparameters b0\n\
               g[t,t] = -1\ng[l,l] = 1\ng[theta,theta] = b0^2 + l^2\n\
               g[phi,phi] = (b0^2 + l^2) sin(theta)^2\nescape l > 400 b0\nescape l < -400 b0\n";
    let cas::Lowered { mut arena, metric } = cas::load(src).unwrap();
    assert_eq!(metric.escape.len(), 2);
    let ks = cas::kernels(&mut arena, &metric).unwrap();
    let opts = EmitOptions {
        source_name: "#[metric] on `Throat`".into(),
        ..Default::default()
    };
    let want = emit_module(&arena, &metric, &ks, &opts).unwrap().0;
    let body = module_body(&out, "throat").to_string();
    assert_eq!(body, want.to_string());
    assert!(body.contains("Chart :: Spherical"), "{body}");
    assert!(body.contains("fn escaped"), "{body}");
    // A chart that does not fit the coordinates is located in its literal.
    let m = messages(
        quote!(
            coordinates = "t r",
            chart = "spherical",
            g = "g[t,t] = -1; g[r,r] = 1"
        ),
        quote!(
            struct Line;
        ),
    );
    assert_eq!(m.len(), 1, "{m:?}");
    assert!(
        m[0].starts_with("in `chart` at 1:1: `chart spherical` needs 4 coordinates"),
        "{}",
        m[0]
    );
}

#[test]
fn a_differently_named_struct_is_the_generated_one_renamed() {
    let out = try_metric(
        quote!(
            name = "flat",
            coordinates = "t x",
            g = "g_ab = eta_ab",
            escape = "x^2 > 100"
        ),
        quote!(
            struct Plane;
        ),
    )
    .unwrap();
    let text = out.to_string();
    assert!(text.contains("use flat :: Flat as Plane ;"), "{text}");
}

#[test]
fn file_errors_carry_file_line_column_and_all_come_at_once() {
    let m = messages(
        quote!(file = "tests/metrics/two-errors.metric"),
        quote!(
            struct Broken;
        ),
    );
    assert_eq!(m.len(), 2, "{m:#?}");
    assert!(
        m[0].starts_with("tests/metrics/two-errors.metric:5:22: unknown name `rr`"),
        "{}",
        m[0]
    );
    assert!(
        m[0].ends_with("g[t,t] = -(1 - 2 M / rr)\n                     ^^"),
        "{}",
        m[0]
    );
    assert!(
        m[1].starts_with("tests/metrics/two-errors.metric:6:21: unknown name `Q`"),
        "{}",
        m[1]
    );
}

#[test]
fn inline_errors_point_into_their_literal() {
    let m = messages(
        quote!(coordinates = "t r", let = "f = 2 r", let = "h = r\n  k = 3 q", g = "g[t,t] = -1\n g[r,r] = 1 / rr"),
        quote!(
            struct Two;
        ),
    );
    assert_eq!(m.len(), 2, "{m:#?}");
    assert!(
        m[0].starts_with("in `let` at 2:9: unknown name `q`"),
        "{}",
        m[0]
    );
    assert!(m[0].ends_with("  k = 3 q\n        ^"), "{}", m[0]);
    assert!(
        m[1].starts_with("in `g` at 2:15: unknown name `rr`"),
        "{}",
        m[1]
    );
    // Positions inside messages are moved too.
    let m = messages(
        quote!(coordinates = "t r", let = "a = 1\n f = (1 - 2/r", g = "g_ab = eta_ab"),
        quote!(
            struct P;
        ),
    );
    assert!(
        m[0].starts_with("in `let` at 2:14: expected `)` to close `(` opened at 2:6,"),
        "{}",
        m[0]
    );
}

#[test]
fn attribute_and_metric_mistakes_are_reported_together() {
    let m = messages(
        quote!(
            coordinates = "t r",
            colour = "red",
            parameters = M,
            g = "g[t,t] = -1; g[r,r] = 1/s"
        ),
        quote!(
            struct Many;
        ),
    );
    assert_eq!(m.len(), 3, "{m:#?}");
    assert!(m[0].contains("must be a string literal"), "{}", m[0]);
    assert!(m[1].starts_with("unknown key `colour`"), "{}", m[1]);
    assert!(m[2].contains("unknown name `s`"), "{}", m[2]);
}

#[test]
fn attribute_level_mistakes() {
    let m = messages(
        quote!(),
        quote!(
            struct Empty;
        ),
    );
    assert!(m[0].starts_with("expected `file = "), "{m:?}");
    let m = messages(
        quote!(coordinates = "t r"),
        quote!(
            struct NoG;
        ),
    );
    assert!(m[0].starts_with("missing `g = \"...\"`"), "{m:?}");
    let m = messages(
        quote!(file = "a.metric", coordinates = "t", file = "b.metric"),
        quote!(
            struct S;
        ),
    );
    assert_eq!(m.len(), 3, "{m:?}");
    assert!(m[0].starts_with("`file` is given twice"), "{m:?}");
    assert!(
        m[1].starts_with("`coordinates` cannot be combined with `file`"),
        "{m:?}"
    );
    assert!(
        m[2].starts_with("cannot read `a.metric` (relative to CARGO_MANIFEST_DIR)"),
        "{m:?}"
    );
    let m = messages(
        quote!(coordinates = "t", g = "g[t,t] = -1"),
        quote!(
            #[derive(Debug)]
            struct S(u8);
        ),
    );
    assert_eq!(m.len(), 2, "{m:?}");
}

#[test]
fn snake_case_round_trips_camel_case() {
    for (camel, snake) in [
        ("Kerr", "kerr"),
        ("KerrBl", "kerr_bl"),
        ("Wormhole", "wormhole"),
        ("Rn2", "rn2"),
    ] {
        assert_eq!(super::snake_case(camel), snake);
        assert_eq!(cas::emit::camel_case(snake), camel);
    }
}
