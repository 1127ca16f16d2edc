//! Thousands of mutated metric files through the whole pipeline: parsing, lowering and, for
//! every file that loads, derivation of every kernel and emission of the module, whose tokens
//! must parse as a Rust file. Never a panic: always either a module or located errors inside
//! the source.
use proptest::prelude::*;

const KERR: &str = include_str!("../../kernels/metrics/kerr.metric");
const BL: &str = include_str!("../../kernels/metrics/kerr_bl.metric");
const SCHWARZSCHILD: &str = include_str!("../../kernels/metrics/schwarzschild.metric");
const REISSNER_NORDSTROM: &str = include_str!("../../kernels/metrics/reissner_nordstrom.metric");

fn mutate(src: &str, ops: &[(u8, usize, usize)]) -> String {
    let mut chars: Vec<char> = src.chars().collect();
    let alphabet: Vec<char> = "abrxyzMHl_^*/+-()[],=<#\n 0123456789.eta".chars().collect();
    for &(op, i, j) in ops {
        if chars.is_empty() {
            break;
        }
        let i = i % chars.len();
        let j = j % chars.len();
        match op % 5 {
            0 => {
                chars.remove(i);
            }
            1 => chars.insert(i, alphabet[j % alphabet.len()]),
            2 => chars.swap(i, j),
            3 => {
                let (lo, hi) = (i.min(j), i.max(j).min(i.min(j) + 12));
                let piece: Vec<char> = chars[lo..hi].to_vec();
                for (k, c) in piece.into_iter().enumerate() {
                    chars.insert(hi + k, c);
                }
            }
            _ => {
                let (lo, hi) = (i.min(j), i.max(j).min(i.min(j) + 8));
                chars.drain(lo..hi);
            }
        }
    }
    chars.into_iter().collect()
}

/// A loaded file's kernels derived and emitted; the tokens parse as a Rust file.
fn derive_and_emit(lowered: cas::Lowered) {
    let cas::Lowered { mut arena, metric } = lowered;
    let kernels = match cas::kernels(&mut arena, &metric) {
        Ok(k) => k,
        // A located error is a fine outcome; a panic is not.
        Err(_) => return,
    };
    let opts = cas::emit::EmitOptions::default();
    if let Ok((tokens, _)) = cas::emit::emit_module(&arena, &metric, &kernels, &opts) {
        let text = tokens.to_string();
        if let Err(e) = syn::parse_file(&text) {
            panic!("emitted tokens are not a Rust file: {e}\n{text}");
        }
    }
}

fn check(src: &str) {
    match cas::load(src) {
        Ok(lowered) => derive_and_emit(lowered),
        Err(errs) => {
            assert!(!errs.is_empty());
            for e in &errs {
                assert!(e.span().start <= src.len() && e.span().end <= src.len());
                let shown = e.render("f.metric", src);
                assert!(shown.contains('^'));
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn mutated_kerr_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(KERR, &ops));
    }

    #[test]
    fn mutated_boyer_lindquist_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(BL, &ops));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]
    #[test]
    fn mutated_schwarzschild_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(SCHWARZSCHILD, &ops));
    }

    #[test]
    fn mutated_reissner_nordstrom_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(REISSNER_NORDSTROM, &ops));
    }
}

/// Names that clash with Rust or with the generated code's own names load, and their
/// kernels emit as Rust.
#[test]
fn clashing_names_load_and_emit() {
    let cases = [
        "metric m\ncoordinates t self y z\ng[t,t] = -1\ng[self,self] = 1\ng[y,y] = 1\ng[z,z] = 1\n",
        "metric m\ncoordinates t crate y z\ng[t,t] = -1\ng[crate,crate] = 1\ng[y,y] = 1\ng[z,z] = 1\n",
        "metric m\ncoordinates t x y z\nparameters k0 x2 p params tmp1\ng[t,t] = -1 + k0 x2 p params tmp1 / (1 + x^2)\ng[x,x] = 1\ng[y,y] = 1\ng[z,z] = 1\n",
    ];
    for src in cases {
        let lowered = cas::load(src).unwrap_or_else(|e| panic!("{src}: {e:?}"));
        let cas::Lowered { mut arena, metric } = lowered;
        let kernels = cas::kernels(&mut arena, &metric).expect("derivable");
        let opts = cas::emit::EmitOptions::default();
        let (tokens, _) = cas::emit::emit_module(&arena, &metric, &kernels, &opts).expect("emits");
        syn::parse_file(&tokens.to_string()).expect("the emitted tokens are Rust");
    }
}

/// A division by an expression that is exactly zero, however it is written, is an error at
/// the divisor, never a kernel computing `1.0 / 0.0`.
#[test]
fn division_by_exact_zero_is_an_error_at_the_divisor() {
    let cases = [
        ("g[t,t] = -1/0", 3, 13),
        ("g[t,t] = -(x-x)^-1", 3, 12),
        ("let q = 1/(2-2)\ng[t,t] = -1 + q x", 3, 12),
        ("g[t,t] = -exp(0^-1 x)", 3, 15),
        ("g[t,t] = -1 + x^2/(y - y)", 3, 20),
        (
            "let l_a = [1, 0, 0, 0]\ng_ab = eta_ab + (1/(x - x)) l_a l_b",
            4,
            21,
        ),
    ];
    for (body, line, col) in cases {
        let src =
            format!("metric m\ncoordinates t x y z\n{body}\ng[x,x] = 1\ng[y,y] = 1\ng[z,z] = 1\n");
        let src = if body.contains("g_ab") {
            format!("metric m\ncoordinates t x y z\n{body}\n")
        } else {
            src
        };
        let errors = match cas::load(&src) {
            Ok(_) => panic!("`{body}` loaded"),
            Err(errors) => errors,
        };
        let e = &errors[0];
        assert!(
            matches!(e, cas::lower::LowerError::ZeroDivision { .. }),
            "`{body}`: {e:?}"
        );
        assert_eq!((e.span().line, e.span().col), (line, col), "`{body}`");
        // A definition whose value is refused is still a name: its uses add no errors.
        assert_eq!(errors.len(), 1, "`{body}`: {errors:?}");
    }
}
