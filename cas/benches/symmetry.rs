//! Symmetry detection on the full Kerr-Schild Riemann tensor (all 256 components of `R_abcd`
//! expanded from the formula, no symmetry used), and the tensor-formula derivation of Γ and
//! Riemann for `kerr.metric`.

use cas::derive::{Derivation, CHRISTOFFEL, FIRST_KIND, RIEMANN};
use cas::symmetry::{detect, Basis, DetectOptions};
use cas::tensor::{expand, Bindings, Components, Context, Formula, HeadKind, HeadSymmetry};
use cas::Arena;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

fn kerr() -> cas::Lowered {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../kernels/metrics/kerr.metric"
    );
    cas::load(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn full_riemann(arena: &mut Arena, metric: &cas::Metric) -> Components {
    let mut ctx = Context::spacetime(4);
    let g_inv = cas::derive::inverse::inverse_metric(arena, metric).matrix;
    let mut chart = Bindings::from_metric(arena, &mut ctx, metric, &g_inv).unwrap();
    for f in [CHRISTOFFEL, FIRST_KIND] {
        let f = Formula::parse(f, &ctx).unwrap();
        let h = ctx
            .add_head(
                &f.name,
                f.rhs.slots(),
                HeadSymmetry::none(),
                HeadKind::Field,
            )
            .unwrap();
        let c = expand(arena, &ctx, &chart, &f.rhs).unwrap();
        chart.set(h, c);
    }
    let f = Formula::parse(RIEMANN, &ctx).unwrap();
    expand(arena, &ctx, &chart, &f.rhs).unwrap()
}

fn bench(c: &mut Criterion) {
    let cas::Lowered { mut arena, metric } = kerr();
    let r = full_riemann(&mut arena, &metric);
    let opts = DetectOptions::default();
    let s = detect(&arena, &r, &opts);
    assert_eq!(Basis::new(&r.shape, &s).len(), 20);
    let mut g = c.benchmark_group("symmetry");
    g.bench_function("detect_kerr_schild_riemann", |b| {
        b.iter(|| {
            let s = detect(&arena, &r, &opts);
            Basis::new(&r.shape, &s)
        })
    });
    let fresh = kerr();
    g.bench_function("derive_kerr_gamma_riemann", |b| {
        b.iter_batched(
            || fresh.arena.clone(),
            |mut a| Derivation::new(&mut a, &fresh.metric).unwrap(),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
