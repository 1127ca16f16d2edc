//! Time to derive the Christoffel symbols and the Riemann tensor from a metric file
//! (parse, lower, Γ, R), release build.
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

criterion_group!(benches, derive);
criterion_main!(benches);
