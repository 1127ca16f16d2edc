//! Time to derive from a metric file, release build, along the path the kernels use
//! (`cargo bench -p cas --bench derive`):
//!
//! - `derive_gamma_riemann`: parse, lower, and the one derivation's Γ and Riemann tensor
//!   (`Derivation::new`, which `cas::kernels` also starts with);
//! - `kernels`: parse, lower, and every kernel function as `metricgen` compiles it
//!   (`cas::kernels`: the derivation, the kernels' expressions and the choice of their
//!   compiled forms), without the compilation into programs.
use cas::derive::Derivation;
use criterion::{criterion_group, criterion_main, Criterion};

fn source(name: &str) -> String {
    let p = format!(
        "{}/../kernels/metrics/{name}.metric",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(p).expect("metric file")
}

fn derive(c: &mut Criterion) {
    let mut group = c.benchmark_group("derive_gamma_riemann");
    for name in ["kerr", "kerr_bl", "schwarzschild", "kerr_newman"] {
        let src = source(name);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut l = cas::load(&src).expect("metric");
                let d = Derivation::new(&mut l.arena, &l.metric).expect("derivation");
                (d.riemann().len(), l.arena.len())
            })
        });
    }
    group.finish();
}

fn kernels(c: &mut Criterion) {
    let mut group = c.benchmark_group("kernels");
    group.sample_size(10);
    for name in ["kerr", "kerr_bl", "schwarzschild", "kerr_newman"] {
        let src = source(name);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut l = cas::load(&src).expect("metric");
                let ks = cas::kernels(&mut l.arena, &l.metric).expect("kernels");
                (ks.functions.len(), l.arena.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, derive, kernels);
criterion_main!(benches);
