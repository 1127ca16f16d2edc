use criterion::{black_box, criterion_group, criterion_main, Criterion};
#[allow(dead_code)]
#[path = "/tmp/kerr_old.rs"]
mod kerr_old;
use kernels::kerr;

fn points() -> Vec<[f64; 4]> {
    let mut s: u64 = 0x2545F4914F6CDD1D;
    let mut u = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s >> 11) as f64 / (1u64 << 53) as f64 };
    (0..64).map(|_| { let (r, th, ph) = (3.0 + 20.0 * u(), 0.3 + 2.5 * u(), 6.0 * u()); [0.0, r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()] }).collect()
}

fn bench(c: &mut Criterion) {
    let pts = points();
    let k = [1.0, 0.3, -0.2, 0.1];
    let p = kerr::KerrParams { M: 1.0, a: 0.9 };
    let po = kerr_old::KerrParams { M: 1.0, a: 0.9 };
    for round in 0..8 {
        let mut i = 0;
        c.bench_function(&format!("new/{round}"), |b| b.iter(|| { i = (i + 1) & 63; black_box(kerr::hamiltonian_rhs(black_box(&pts[i]), &p, &k)) }));
        let mut i = 0;
        c.bench_function(&format!("old/{round}"), |b| b.iter(|| { i = (i + 1) & 63; black_box(kerr_old::hamiltonian_rhs(black_box(&pts[i]), &po, &k)) }));
    }
}
criterion_group!(benches, bench);
criterion_main!(benches);
