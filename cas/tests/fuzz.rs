//! Thousands of mutated metric files through the parser *and* the lowering: never a panic,
//! always either a metric or located errors inside the source.
use proptest::prelude::*;

const KERR: &str = include_str!("../../kernels/metrics/kerr.metric");
const BL: &str = include_str!("../../kernels/metrics/kerr_bl.metric");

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

fn check(src: &str) {
    match cas::load(src) {
        Ok(_) => {}
        Err(errs) => {
            assert!(!errs.is_empty());
            for e in &errs {
                assert!(e.span.start <= src.len() && e.span.end <= src.len());
                let shown = e.render("f.metric", src);
                assert!(shown.contains('^'));
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn mutated_kerr_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(KERR, &ops));
    }

    #[test]
    fn mutated_boyer_lindquist_never_panics(ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6)) {
        check(&mutate(BL, &ops));
    }
}
