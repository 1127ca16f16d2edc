//! Nanoseconds per Hamiltonian right-hand side for one hole and for the sum of two, each kind
//! of hole with its own generated kernel (`cargo bench -p kernels --bench holes`): what a
//! second hole costs ([`kernels::superposition`]), and what motion costs a hole; one ray per
//! call, and four per call (`NAME/x4-per-ray`, the time per ray), as the renderer traces them.
//! Two holes at rest are timed both ways: as the sum of two kernels (`two`) and with the pair
//! kernel whose metric file writes the sum (`pair`, what the renderer uses for them).
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use kernels::kerr::{Kerr, KerrParams};
use kernels::kerr_orbit::{KerrOrbit, KerrOrbitParams};
use kernels::kerr_pair::{KerrPair, KerrPairParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::schwarzschild_orbit::{SchwarzschildOrbit, SchwarzschildOrbitParams};
use kernels::schwarzschild_pair::{SchwarzschildPair, SchwarzschildPairParams};
use kernels::shifted::Shifted;
use kernels::superposition::Superposition;
use kernels::{KerrSchildTerm, Spacetime};

/// 64 points 3 to 23 from the origin, at times 0 to 60, cycling so nothing is constant.
fn points() -> Vec<[f64; 4]> {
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
            [
                60.0 * u(),
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]
        })
        .collect()
}

fn bench_rhs(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    st: &dyn Spacetime,
) {
    let pts = points();
    let p = [-1.0, 0.3, -0.7, 0.2];
    let mut i = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(st.hamiltonian_rhs(black_box(&pts[i]), black_box(&p)))
        })
    });
    // Four rays per call (`hamiltonian_rhs_x4`), reported per ray.
    g.bench_function(format!("{name}/x4-per-ray"), |b| {
        b.iter_custom(|iters| {
            let start = std::time::Instant::now();
            for n in 0..iters.div_ceil(4) {
                let j = (n as usize * 4) & 63;
                let x = [pts[j], pts[j + 1], pts[j + 2], pts[j + 3]];
                black_box(st.hamiltonian_rhs_x4(black_box(&x), black_box(&[p; 4])));
            }
            start.elapsed()
        })
    });
}

fn orbit_kerr(phase: f64) -> KerrOrbit {
    KerrOrbit {
        params: KerrOrbitParams {
            M: 0.5,
            a: 0.25,
            nx: 0.0,
            ny: 0.0,
            nz: 1.0,
            cx: 0.0,
            cy: 0.0,
            cz: 0.0,
            rho: 5.0,
            omega: 1e-3f64.sqrt(),
            phase,
            ux: 1.0,
            uy: 0.0,
            uz: 0.0,
            wx: 0.0,
            wy: 1.0,
            wz: 0.0,
        },
    }
}

fn orbit_schwarzschild(phase: f64) -> SchwarzschildOrbit {
    SchwarzschildOrbit {
        params: SchwarzschildOrbitParams {
            M: 0.5,
            cx: 0.0,
            cy: 0.0,
            cz: 0.0,
            rho: 5.0,
            omega: 1e-3f64.sqrt(),
            phase,
            ux: 1.0,
            uy: 0.0,
            uz: 0.0,
            wx: 0.0,
            wy: 1.0,
            wz: 0.0,
        },
    }
}

/// `s` moved 50 away along +z.
fn far<S>(s: S) -> Shifted<S> {
    Shifted {
        inner: s,
        offset: [0.0, 0.0, 50.0],
    }
}

fn pair<'a>(a: impl KerrSchildTerm + 'a, b: impl KerrSchildTerm + 'a) -> Superposition<'a> {
    Superposition::new(vec![Box::new(a), Box::new(b)])
}

fn holes(c: &mut Criterion) {
    let mut g = c.benchmark_group("hamiltonian_rhs");
    let kerr = Kerr {
        params: KerrParams { M: 1.0, a: 0.5 },
    };
    let schw = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };

    bench_rhs(&mut g, "kerr/one", &kerr);
    bench_rhs(
        &mut g,
        "kerr/one-as-sum",
        &Superposition::new(vec![Box::new(kerr)]),
    );
    bench_rhs(&mut g, "kerr/two", &pair(kerr, far(kerr)));
    let kerr_pair = KerrPair {
        params: KerrPairParams {
            M1: 1.0,
            a1: 0.5,
            px1: 0.0,
            py1: 0.0,
            pz1: 0.0,
            M2: 1.0,
            a2: 0.5,
            px2: 0.0,
            py2: 0.0,
            pz2: 50.0,
        },
    };
    bench_rhs(&mut g, "kerr/pair", &kerr_pair);
    bench_rhs(&mut g, "schwarzschild_ks/one", &schw);
    bench_rhs(&mut g, "schwarzschild_ks/two", &pair(schw, far(schw)));
    let schwarzschild_pair = SchwarzschildPair {
        params: SchwarzschildPairParams {
            M1: 1.0,
            px1: 0.0,
            py1: 0.0,
            pz1: 0.0,
            M2: 1.0,
            px2: 0.0,
            py2: 0.0,
            pz2: 50.0,
        },
    };
    bench_rhs(&mut g, "schwarzschild_ks/pair", &schwarzschild_pair);
    bench_rhs(&mut g, "kerr_orbit/one", &orbit_kerr(0.0));
    bench_rhs(
        &mut g,
        "kerr_orbit/two",
        &pair(orbit_kerr(0.0), orbit_kerr(std::f64::consts::PI)),
    );
    bench_rhs(&mut g, "schwarzschild_orbit/one", &orbit_schwarzschild(0.0));
    bench_rhs(
        &mut g,
        "schwarzschild_orbit/two",
        &pair(
            orbit_schwarzschild(0.0),
            orbit_schwarzschild(std::f64::consts::PI),
        ),
    );
    g.finish();
}

criterion_group!(benches, holes);
criterion_main!(benches);
