//! What the run-time compilation costs, against the compiled `kernels::kerr`:
//!
//! - start-up: `kerr.metric` to a `JitSpacetime` (load, derive, optimise, Cranelift), target
//!   under 200 ms;
//! - nanoseconds per `hamiltonian_rhs`: the JIT's scalar function, its four-ray variant (two
//!   calls of the `F64X2` program) and four scalar calls, beside the compiled kernel's scalar
//!   and four-lane functions;
//! - a render of the built-in Kerr scene (spin 0.9 from 30 M) with the built-in kernel and
//!   with `kerr.metric` compiled at run time, alternately, printed as medians of the process's
//!   CPU time side by side (target: the JIT at most 1.5 times the built-in).
//!
//! `cargo bench -p metric-jit --bench jit` (`JIT_BENCH_SIZE=128` for the render's size, default
//! 192; `JIT_BENCH_REPEAT=7` renders of each, default 5). Under `cargo test` (no `--bench`) every
//! benchmark runs once and the render is 16 x 16: a check that it runs, not a measurement.

use criterion::{black_box, Criterion};
use kernels::kerr::{Kerr, KerrParams};
use kernels::Spacetime;
use metric_jit::JitSpacetime;
use renderer::runtime_metric::MetricSettings;
use renderer::{render_scene, RenderOptions, Scene, Sky};
use std::time::Instant;

fn benchmarking() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn params() -> Vec<(String, f64)> {
    vec![("M".to_owned(), 1.0), ("a".to_owned(), 0.9)]
}

fn kerr_jit() -> JitSpacetime {
    JitSpacetime::from_source(
        "kerr.metric",
        metric_jit::shipped("kerr").expect("shipped"),
        &params(),
    )
    .expect("kerr.metric compiles")
}

/// User + system CPU seconds of this process so far (Linux `/proc`; the wall clock elsewhere).
fn cpu_seconds() -> f64 {
    let read = || -> Option<f64> {
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        let rest = &stat[stat.rfind(')')? + 2..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
    };
    read().unwrap_or_else(|| {
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed().as_secs_f64()
    })
}

fn startup(c: &mut Criterion) {
    let mut g = c.benchmark_group("startup");
    g.sample_size(10);
    g.bench_function("kerr.metric load+derive+optimise+jit", |b| {
        b.iter(|| black_box(kerr_jit()))
    });
    g.finish();
    let t = kerr_jit().startup_times();
    println!(
        "start-up stages of kerr.metric: load {:.1} ms, derive {:.1} ms, optimise and compile \
         {:.1} ms (a thread per function: optimisation {:.1} ms and Cranelift {:.1} ms of CPU \
         in all), total {:.1} ms",
        t.load.as_secs_f64() * 1e3,
        t.derive.as_secs_f64() * 1e3,
        t.compile.as_secs_f64() * 1e3,
        t.optimise.as_secs_f64() * 1e3,
        t.jit.as_secs_f64() * 1e3,
        t.total().as_secs_f64() * 1e3
    );
}

/// 64 points between 4 and 30 M with momenta.
fn points() -> Vec<([f64; 4], [f64; 4])> {
    (0..64)
        .map(|i| {
            let s = i as f64;
            let r = 4.0 + 26.0 * ((s * 0.618).fract());
            let th = 0.3 + 2.5 * ((s * 0.377).fract());
            let ph = 6.28 * ((s * 0.853).fract());
            (
                [
                    0.0,
                    r * th.sin() * ph.cos(),
                    r * th.sin() * ph.sin(),
                    r * th.cos(),
                ],
                [-1.0, 0.3 * ph.cos(), 0.2, -0.4 * th.cos()],
            )
        })
        .collect()
}

fn rhs(c: &mut Criterion) {
    let jit = kerr_jit();
    let kerr = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    let pts = points();
    let quads: Vec<([[f64; 4]; 4], [[f64; 4]; 4])> = pts
        .chunks(4)
        .map(|q| {
            (
                std::array::from_fn(|l| q[l].0),
                std::array::from_fn(|l| q[l].1),
            )
        })
        .collect();
    let mut g = c.benchmark_group("hamiltonian_rhs (64 points)");
    g.bench_function("jit scalar", |b| {
        b.iter(|| {
            for (x, p) in &pts {
                black_box(jit.hamiltonian_rhs(black_box(x), black_box(p)));
            }
        })
    });
    g.bench_function("compiled kernels::kerr scalar", |b| {
        b.iter(|| {
            for (x, p) in &pts {
                black_box(kerr.hamiltonian_rhs(black_box(x), black_box(p)));
            }
        })
    });
    g.bench_function("jit x4 (two F64X2 calls)", |b| {
        b.iter(|| {
            for (x, p) in &quads {
                black_box(jit.hamiltonian_rhs_x4(black_box(x), black_box(p)));
            }
        })
    });
    g.bench_function("jit x4 as four scalar calls", |b| {
        b.iter(|| {
            for (x, p) in &quads {
                let r: [([f64; 4], [f64; 4]); 4] = std::array::from_fn(|l| {
                    jit.hamiltonian_rhs(black_box(&x[l]), black_box(&p[l]))
                });
                black_box(r);
            }
        })
    });
    g.bench_function("compiled kernels::kerr x4", |b| {
        b.iter(|| {
            for (x, p) in &quads {
                black_box(kerr.hamiltonian_rhs_x4(black_box(x), black_box(p)));
            }
        })
    });
    g.finish();
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The built-in Kerr scene with the built-in kernel and with `kerr.metric` at run time.
fn render_comparison() {
    let (n, repeat) = if benchmarking() {
        let env = |k: &str, d: u32| {
            std::env::var(k)
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(d)
        };
        (env("JIT_BENCH_SIZE", 192), env("JIT_BENCH_REPEAT", 5))
    } else {
        (16, 1)
    };
    let mut builtin = Scene::builtin();
    builtin.image.width = n;
    builtin.image.height = n;
    let mut jit = builtin.clone();
    jit.black_holes.clear();
    jit.metric = Some(MetricSettings {
        file: "kerr".into(),
        parameters: params().into_iter().collect(),
    });
    let (mut cpu_b, mut cpu_j, mut wall_b, mut wall_j) = (vec![], vec![], vec![], vec![]);
    let (mut trace_b, mut trace_j) = (vec![], vec![]);
    let opts = RenderOptions::default();
    for _ in 0..repeat {
        for (scene, cpu, wall, trace) in [
            (&builtin, &mut cpu_b, &mut wall_b, &mut trace_b),
            (&jit, &mut cpu_j, &mut wall_j, &mut trace_j),
        ] {
            let (c0, w0) = (cpu_seconds(), Instant::now());
            let out = render_scene(scene, &Sky::Procedural, &opts).expect("renders");
            cpu.push(cpu_seconds() - c0);
            wall.push(w0.elapsed().as_secs_f64());
            trace.push(out.summary.seconds);
            black_box(out);
        }
    }
    let (cb, cj) = (median(&mut cpu_b), median(&mut cpu_j));
    let (wb, wj) = (median(&mut wall_b), median(&mut wall_j));
    let (tb, tj) = (median(&mut trace_b), median(&mut trace_j));
    println!(
        "render {n}x{n} built-in Kerr scene, median of {repeat} (CPU and wall: the whole \
         render_scene call, the JIT's start-up included; trace: the tracing alone, wall):\n\
         | kernel | CPU s | wall s | trace s |\n| --- | --- | --- | --- |\n\
         | built-in kernels::kerr | {cb:.3} | {wb:.3} | {tb:.3} |\n\
         | jit:kerr | {cj:.3} | {wj:.3} | {tj:.3} |\n\
         | ratio jit / built-in | {:.2} | {:.2} | {:.2} |",
        cj / cb.max(1e-9),
        wj / wb.max(1e-9),
        tj / tb.max(1e-9)
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    startup(&mut c);
    rhs(&mut c);
    c.final_summary();
    render_comparison();
}
