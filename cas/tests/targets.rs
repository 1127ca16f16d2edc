//! The operation counts the generated kernels are held to (prelude excluded, counted as
//! `metricgen stats` counts them), so that a change to the optimiser cannot quietly give back
//! what it had won. For comparison, SymPy's `cse` needs 698 operations for the Kerr-Schild
//! Christoffels, 193 for its Hamiltonian right-hand side, 9,531 for its Riemann components,
//! and 146 for the Boyer-Lindquist Christoffels.
use cas::optimize::cse::{compile, CseOptions};

fn counts(metric: &str) -> Vec<(&'static str, u64)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../kernels/metrics")
        .join(metric);
    let mut l = cas::load_file(&path).unwrap();
    let ks = cas::derive::kernels::kernels(&mut l.arena, &l.metric).unwrap();
    ks.functions
        .iter()
        .map(|f| {
            let inputs = ks.inputs(&l.metric, f);
            let p = compile(&l.arena, &f.roots, &inputs, &CseOptions::default()).unwrap();
            (f.name, p.counts().0.total())
        })
        .collect()
}

fn check(metric: &str, limits: &[(&str, u64)]) {
    let got = counts(metric);
    for (name, limit) in limits {
        let (_, n) = got
            .iter()
            .find(|(f, _)| f == name)
            .unwrap_or_else(|| panic!("{metric} has no {name}"));
        assert!(
            n <= limit,
            "{metric} {name}: {n} operations, more than {limit}"
        );
    }
}

#[test]
fn kerr_schild_kerr_meets_its_operation_counts() {
    check(
        "kerr.metric",
        &[
            ("christoffel", 600),
            ("geodesic_acceleration", 600),
            ("hamiltonian_rhs", 150),
            ("riemann", 3000),
        ],
    );
}

#[test]
fn boyer_lindquist_kerr_meets_its_operation_counts() {
    check("kerr_bl.metric", &[("christoffel", 110), ("riemann", 700)]);
}
