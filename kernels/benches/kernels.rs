//! Nanoseconds per call of the generated kernels, CSE'd against the raw expression trees,
//! at the same seeded points, both called the same way: the point, the parameters and the
//! momentum pass through `black_box` on every call, so neither side can fold them.
//!
//! - `cargo bench -p kernels --features raw --bench kernels`: the raw trees as the compiler
//!   sees them (groups `kerr/raw-as-compiled`, ...): LLVM's value numbering may rediscover
//!   the sharing of identical subtrees by itself.
//! - `cargo bench -p kernels --features opaque-leaves --bench kernels`: every variable of the
//!   raw trees read through a volatile load (groups `kerr/raw-opaque-leaves`, ...), so each
//!   tree is evaluated as written.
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

/// How the raw variants read their variables in this build (part of every group's name).
const RAW_MODE: &str = if cfg!(feature = "opaque-leaves") {
    "raw-opaque-leaves"
} else {
    "raw-as-compiled"
};

/// Benchmarks `cse` and `raw` (when given) at the same points, with every input behind
/// `black_box`.
macro_rules! bench_pair {
    ($group:expr, $name:literal, $pts:expr, $p:expr, $k:expr, |$x:ident, $pp:ident, $kk:ident| $cse:expr, $raw:expr) => {{
        let pts = &$pts;
        let (p, k) = (&$p, &$k);
        let mut i = 0;
        $group.bench_function(concat!($name, "/cse"), |b| {
            b.iter(|| {
                i = (i + 1) & 63;
                let ($x, $pp, $kk) = (black_box(&pts[i]), black_box(p), black_box(k));
                let _ = $kk;
                black_box($cse)
            })
        });
        if let Some(f) = $raw {
            let mut i = 0;
            $group.bench_function(concat!($name, "/raw"), |b| {
                b.iter(|| {
                    i = (i + 1) & 63;
                    let ($x, $pp, $kk) = (black_box(&pts[i]), black_box(p), black_box(k));
                    black_box(f($x, $pp, $kk))
                })
            });
        }
    }};
}

fn kerr_schild(c: &mut Criterion) {
    let p = kerr::KerrParams { M: 1.0, a: 0.9 };
    let k = [1.0, 0.3, -0.2, 0.1];
    let pts = points(true);
    let mut g = c.benchmark_group(format!("kerr/{RAW_MODE}"));
    bench_pair!(
        g,
        "christoffel",
        pts,
        p,
        k,
        |x, p, k| kerr::christoffel(x, p),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr::christoffel(x, p)
        })
    );
    bench_pair!(
        g,
        "geodesic_acceleration",
        pts,
        p,
        k,
        |x, p, k| kerr::geodesic_acceleration(x, p, k),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr::geodesic_acceleration(x, p, k)
        })
    );
    bench_pair!(
        g,
        "hamiltonian_rhs",
        pts,
        p,
        k,
        |x, p, k| kerr::hamiltonian_rhs(x, p, k),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr::hamiltonian_rhs(x, p, k)
        })
    );
    bench_pair!(
        g,
        "riemann",
        pts,
        p,
        k,
        |x, p, k| kerr::riemann(x, p),
        None::<fn(&[f64; 4], &kerr::KerrParams, &[f64; 4]) -> [f64; 20]>
    );
    g.finish();
}

fn boyer_lindquist(c: &mut Criterion) {
    let p = kerr_bl::KerrBlParams { M: 1.0, a: 0.9 };
    let k = [1.0, 0.3, -0.02, 0.01];
    let pts = points(false);
    let mut g = c.benchmark_group(format!("kerr_bl/{RAW_MODE}"));
    bench_pair!(
        g,
        "christoffel",
        pts,
        p,
        k,
        |x, p, k| kerr_bl::christoffel(x, p),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr_bl::christoffel(x, p)
        })
    );
    bench_pair!(
        g,
        "geodesic_acceleration",
        pts,
        p,
        k,
        |x, p, k| kerr_bl::geodesic_acceleration(x, p, k),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr_bl::geodesic_acceleration(x, p, k)
        })
    );
    bench_pair!(
        g,
        "hamiltonian_rhs",
        pts,
        p,
        k,
        |x, p, k| kerr_bl::hamiltonian_rhs(x, p, k),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr_bl::hamiltonian_rhs(x, p, k)
        })
    );
    bench_pair!(
        g,
        "riemann",
        pts,
        p,
        k,
        |x, p, k| kerr_bl::riemann(x, p),
        Some(|x: &[f64; 4], p: &_, k: &[f64; 4]| {
            let _ = k;
            raw::kerr_bl::riemann(x, p)
        })
    );
    g.finish();
}

criterion_group!(benches, kerr_schild, boyer_lindquist);
criterion_main!(benches);
