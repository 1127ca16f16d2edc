//! Nanoseconds per call of the generated kernels, CSE'd against the raw expression trees,
//! at the same seeded points: `cargo bench -p kernels --features raw --bench kernels`.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use kernels::{kerr, kerr_bl, raw};

/// 64 points in the strong field, outside the horizon, cycling so nothing is constant.
fn points(cartesian: bool) -> Vec<[f64; 4]> {
    let mut s: u64 = 0x2545F4914F6CDD1D;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..64)
        .map(|_| {
            let (r, th, ph) = (3.0 + 20.0 * u(), 0.3 + 2.5 * u(), 6.0 * u());
            if cartesian {
                [
                    0.0,
                    r * th.sin() * ph.cos(),
                    r * th.sin() * ph.sin(),
                    r * th.cos(),
                ]
            } else {
                [0.0, r, th, ph]
            }
        })
        .collect()
}

macro_rules! bench_pair {
    ($group:expr, $name:literal, $pts:expr, |$x:ident| $cse:expr, $raw:expr) => {{
        let pts = &$pts;
        let mut i = 0;
        $group.bench_function(concat!($name, "/cse"), |b| {
            b.iter(|| {
                i = (i + 1) & 63;
                let $x = black_box(&pts[i]);
                black_box($cse)
            })
        });
        if let Some(f) = $raw {
            let mut i = 0;
            $group.bench_function(concat!($name, "/raw"), |b| {
                b.iter(|| {
                    i = (i + 1) & 63;
                    let $x = black_box(&pts[i]);
                    black_box(f($x))
                })
            });
        }
    }};
}

fn kerr_schild(c: &mut Criterion) {
    let p = kerr::KerrParams { M: 1.0, a: 0.9 };
    let k = [1.0, 0.3, -0.2, 0.1];
    let pts = points(true);
    let mut g = c.benchmark_group("kerr");
    bench_pair!(
        g,
        "christoffel",
        pts,
        |x| kerr::christoffel(x, &p),
        Some(|x: &[f64; 4]| raw::kerr::christoffel(x, &p))
    );
    bench_pair!(
        g,
        "geodesic_acceleration",
        pts,
        |x| kerr::geodesic_acceleration(x, &p, &k),
        Some(|x: &[f64; 4]| raw::kerr::geodesic_acceleration(x, &p, &k))
    );
    bench_pair!(
        g,
        "hamiltonian_rhs",
        pts,
        |x| kerr::hamiltonian_rhs(x, &p, &k),
        Some(|x: &[f64; 4]| raw::kerr::hamiltonian_rhs(x, &p, &k))
    );
    bench_pair!(
        g,
        "riemann",
        pts,
        |x| kerr::riemann(x, &p),
        None::<fn(&[f64; 4]) -> [f64; 20]>
    );
    g.finish();
}

fn boyer_lindquist(c: &mut Criterion) {
    let p = kerr_bl::KerrBlParams { M: 1.0, a: 0.9 };
    let k = [1.0, 0.3, -0.02, 0.01];
    let pts = points(false);
    let mut g = c.benchmark_group("kerr_bl");
    bench_pair!(
        g,
        "christoffel",
        pts,
        |x| kerr_bl::christoffel(x, &p),
        Some(|x: &[f64; 4]| raw::kerr_bl::christoffel(x, &p))
    );
    bench_pair!(
        g,
        "geodesic_acceleration",
        pts,
        |x| kerr_bl::geodesic_acceleration(x, &p, &k),
        Some(|x: &[f64; 4]| raw::kerr_bl::geodesic_acceleration(x, &p, &k))
    );
    bench_pair!(
        g,
        "hamiltonian_rhs",
        pts,
        |x| kerr_bl::hamiltonian_rhs(x, &p, &k),
        Some(|x: &[f64; 4]| raw::kerr_bl::hamiltonian_rhs(x, &p, &k))
    );
    bench_pair!(
        g,
        "riemann",
        pts,
        |x| kerr_bl::riemann(x, &p),
        Some(|x: &[f64; 4]| raw::kerr_bl::riemann(x, &p))
    );
    g.finish();
}

criterion_group!(benches, kerr_schild, boyer_lindquist);
criterion_main!(benches);
