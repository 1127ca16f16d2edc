//! The speed benchmark of the issue: a 1024 x 1024 pinhole image (60 degree field of view) of a
//! Kerr hole with spin 0.99 seen from (100, 0, 8), tolerance 1e-8, on all cores; then where the
//! time goes: the bare right-hand side (scalar, and the four-lane kernel) and the lockstep lanes.
//!
//! `cargo bench -p renderer --bench render` (environment: `RENDER_BENCH_SIZE=256` for a
//! smaller image, `RENDER_BENCH_REPEAT=9` for nine renders instead of five,
//! `RENDER_BENCH_THREADS=2` to pin the thread count, `RENDER_BENCH_OUT=x.png` to keep the
//! picture). Prints a Markdown table: the render's median time over the repeats with the
//! fastest and slowest beside it, and the kernels' nanoseconds as medians of five timed loops
//! with their spread.
//!
//! Under `cargo test` (no `--bench` argument) it runs once on a 32 x 32 image with short
//! loops, to check that it builds and runs; its figures then mean nothing.

use kernels::kerr::{Kerr, KerrParams};
use kernels::Spacetime;
use renderer::trace::{trace_lanes, trace_many, TraceSettings, Traced};
use renderer::{pixel_direction, render, Camera, Fate, RenderOptions, Scene, Sky};
use std::hint::black_box;
use std::time::Instant;

/// User + system CPU seconds of this process so far (Linux `/proc`; `None` elsewhere).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux.
}

/// Seconds this thread has run on a CPU (Linux `/proc`; the wall clock elsewhere). Other
/// processes on the machine do not inflate it, as they do the wall clock.
fn thread_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map(|ns| ns * 1e-9)
        .unwrap_or_else(|| {
            static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
            START.get_or_init(Instant::now).elapsed().as_secs_f64()
        })
}

/// The benchmark scene at `n` x `n` (the accuracy study's picture, at tolerance 1e-8).
fn scene(n: u32) -> Scene {
    renderer::study::picture_scene(n, 1e-8)
}

/// Whether this is a benchmark run (`cargo bench` passes `--bench`), not a quick test run.
fn benchmarking() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// Calls per timed kernel loop.
fn loop_calls() -> usize {
    if benchmarking() {
        4_000_000
    } else {
        40_960
    }
}

/// The median of `f()` over five runs, with the smallest and largest.
fn median_of_five(mut f: impl FnMut() -> f64) -> Spread {
    Spread::of((0..5).map(|_| f()).collect())
}

/// A median with the smallest and largest value beside it.
struct Spread {
    median: f64,
    min: f64,
    max: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Spread {
        v.sort_by(f64::total_cmp);
        Spread {
            median: v[v.len() / 2],
            min: v[0],
            max: v[v.len() - 1],
        }
    }
}

impl std::fmt::Display for Spread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.1} ({:.1}-{:.1})", self.median, self.min, self.max)
    }
}

/// Nanoseconds per `hamiltonian_rhs` call: each call's input depending on the previous output
/// (latency, as inside one Dormand-Prince step), and independent calls (throughput).
fn rhs_ns(st: &Kerr) -> (f64, f64) {
    let n = loop_calls();
    let mut x = [0.0, 30.0, 5.0, 8.0];
    let mut p = [1.0, 0.5, -0.3, 0.2];
    let t = thread_seconds();
    for _ in 0..n {
        let (dx, dp) = st.hamiltonian_rhs(&x, &p);
        for i in 0..4 {
            x[i] += 1e-9 * dx[i];
            p[i] += 1e-12 * dp[i];
        }
    }
    let latency = (thread_seconds() - t) / n as f64 * 1e9;
    black_box((x, p));
    // 1024 different states, every component varying (nothing can be hoisted out of the loop).
    let states: Vec<([f64; 4], [f64; 4])> = (0..1024)
        .map(|i| {
            let s = i as f64 * 0.01;
            (
                [s, 3.0 + 7.0 * s, 5.0 - 2.0 * s, 8.0 - 3.0 * s],
                [1.0, 0.5 + 0.1 * s, -0.3 + 0.05 * s, 0.2 - 0.1 * s],
            )
        })
        .collect();
    let t = thread_seconds();
    let mut acc = 0.0;
    for _ in 0..n / 1024 {
        for (x, p) in &states {
            let (dx, dp) = st.hamiltonian_rhs(black_box(x), black_box(p));
            acc += dx[1] + dp[2] + dx[0] + dp[1] + dx[2] + dx[3] + dp[3];
        }
    }
    let throughput = (thread_seconds() - t) / (n / 1024 * 1024) as f64 * 1e9;
    black_box(acc);
    (latency, throughput)
}

/// Four points and their momenta, one per lane: the input of `hamiltonian_rhs_x4`.
type FourStates = ([[f64; 4]; 4], [[f64; 4]; 4]);

/// Nanoseconds per point of independent `hamiltonian_rhs_x4` calls (four points a call).
#[inline(always)]
fn rhs_x4_loop(st: &Kerr, states: &[FourStates], rounds: usize) -> f64 {
    let t = thread_seconds();
    let mut acc = 0.0;
    for _ in 0..rounds {
        for (x, p) in states {
            let v = st.hamiltonian_rhs_x4(black_box(x), black_box(p));
            for (dx, dp) in v {
                acc += dx[1] + dp[2] + dx[0] + dp[1] + dx[2] + dx[3] + dp[3];
            }
        }
    }
    black_box(acc);
    (thread_seconds() - t) / (rounds * states.len() * 4) as f64 * 1e9
}

/// [`rhs_x4_loop`] built for AVX2.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rhs_x4_loop_avx2(st: &Kerr, states: &[FourStates], rounds: usize) -> f64 {
    rhs_x4_loop(st, states, rounds)
}

/// Nanoseconds per point of the four-lane kernel, baseline build and AVX2 build (where the
/// processor has it), on the states of [`rhs_ns`].
fn rhs_x4_ns(st: &Kerr) -> (f64, Option<f64>) {
    let states: Vec<FourStates> = (0..256)
        .map(|i| {
            let lane = |l: usize| {
                let s = (4 * i + l) as f64 * 0.01;
                (
                    [s, 3.0 + 7.0 * s, 5.0 - 2.0 * s, 8.0 - 3.0 * s],
                    [1.0, 0.5 + 0.1 * s, -0.3 + 0.05 * s, 0.2 - 0.1 * s],
                )
            };
            (
                std::array::from_fn(|l| lane(l).0),
                std::array::from_fn(|l| lane(l).1),
            )
        })
        .collect();
    let rounds = loop_calls() / 1024;
    let base = rhs_x4_loop(st, &states, rounds);
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the processor has AVX2, checked just above.
        return (base, Some(unsafe { rhs_x4_loop_avx2(st, &states, rounds) }));
    }
    (base, None)
}

/// Whether `trace_many` runs its AVX2 build here.
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// [`trace_lanes`] with `L` lanes, results in order.
fn lanes<const L: usize>(
    st: &Kerr,
    rays: &[([f64; 4], [f64; 4])],
    settings: &TraceSettings,
) -> Vec<Traced> {
    let mut out: Vec<Option<Traced>> = vec![None; rays.len()];
    trace_lanes::<Kerr, L>(st, rays, settings, |i, t| out[i] = Some(t));
    out.into_iter().map(|t| t.expect("decided")).collect()
}

fn main() {
    let n: u32 = std::env::var("RENDER_BENCH_SIZE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if benchmarking() { 1024 } else { 32 });
    if let Some(t) = std::env::var("RENDER_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .expect("thread pool");
    }
    let threads = rayon::current_num_threads();
    let st = Kerr {
        params: KerrParams { M: 1.0, a: 0.99 },
    };
    let sc = scene(n);

    // The render, timed by the wall clock and by the CPU time the process used, over
    // `RENDER_BENCH_REPEAT` runs (five by default; one under `cargo test`).
    let repeat: usize = std::env::var("RENDER_BENCH_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if benchmarking() { 5 } else { 1 })
        .max(1);
    let mut walls = Vec::with_capacity(repeat);
    let mut cpus = Vec::with_capacity(repeat);
    let mut last = None;
    for _ in 0..repeat {
        let cpu0 = cpu_seconds();
        let t0 = Instant::now();
        let out =
            render(&st, &sc, &Sky::Procedural, &RenderOptions::default()).expect("valid scene");
        walls.push(t0.elapsed().as_secs_f64());
        if let Some(c) = cpu_seconds().zip(cpu0).map(|(a, b)| a - b) {
            cpus.push(c);
        }
        last = Some(out);
    }
    let out = last.expect("at least one run");
    let wall_spread = Spread::of(walls);
    let wall = wall_spread.median;
    let cpu = (cpus.len() == repeat).then(|| Spread::of(cpus).median);
    if let Ok(path) = std::env::var("RENDER_BENCH_OUT") {
        out.image.save(&path).expect("write the picture");
    }
    let s = &out.summary;
    let pixels = s.rays as f64;
    let rhs_per_ray = s.rhs_evaluations as f64 / pixels;
    let mut lat = Vec::new();
    let mut thr = Vec::new();
    for _ in 0..5 {
        let (l, t) = rhs_ns(&st);
        lat.push(l);
        thr.push(t);
    }
    let (lat, thr) = (Spread::of(lat), Spread::of(thr));
    // CPU time per rhs evaluation inside the render (integrator overhead included).
    let cpu_for_ns = cpu.unwrap_or(wall * threads as f64);
    let render_ns = cpu_for_ns / s.rhs_evaluations as f64 * 1e9;

    println!("| quantity | value |");
    println!("| --- | --- |");
    println!("| image | {n} x {n}, Kerr spin 0.99, camera (100, 0, 8), fov 60, tolerance 1e-8 |");
    println!("| threads | {threads} |");
    println!(
        "| wall time, median of {repeat} (fastest-slowest) | {wall:.3} s ({:.3}-{:.3}) |",
        wall_spread.min, wall_spread.max
    );
    println!("| pixels per second | {:.0} |", pixels / wall);
    println!(
        "| pixels per CPU-second (wall x {threads} threads) | {:.0} |",
        pixels / (wall * threads as f64)
    );
    if let Some(c) = cpu {
        println!(
            "| pixels per CPU-second (median process CPU time {c:.2} s) | {:.0} |",
            pixels / c
        );
    }
    println!(
        "| escaped / captured (frozen) / undecided / nan | {} / {} ({}) / {} / {} |",
        s.escaped, s.captured, s.captured_frozen, s.undecided, s.nan
    );
    println!(
        "| mean steps per ray: all / escaped / captured | {:.1} / {:.1} / {:.1} (max {}) |",
        s.steps_mean, s.steps_mean_escaped, s.steps_mean_captured, s.steps_max
    );
    println!("| rhs evaluations per ray | {rhs_per_ray:.1} |");
    println!("| CPU ns per rhs evaluation in the render (integrator included) | {render_ns:.1} |");
    println!("| CPU ns per bare `hamiltonian_rhs`, median (spread) of 5: dependent / independent calls | {lat} / {thr} |");
    let x4 = median_of_five(|| rhs_x4_ns(&st).0);
    let x4_avx2 = avx2().then(|| median_of_five(|| rhs_x4_ns(&st).1.unwrap_or(f64::NAN)));
    println!(
        "| CPU ns per point, bare `hamiltonian_rhs_x4` (independent calls), median (spread) of 5: baseline / AVX2 | {x4} / {} |",
        x4_avx2.map_or("-".to_string(), |v| v.to_string())
    );
    println!(
        "| largest dx^0/dλ growth on an escaped ray | {:.2} |",
        s.rate_max_escaped
    );

    // Lockstep lanes on one thread: the central 64 rows' worth of rays, traced L at a time.
    let cam = Camera::new(&st, &sc.camera).expect("camera");
    let settings = TraceSettings::new(1e-8, 100_000, sc.escape_radius(), [0.0; 3], 1.0);
    let rows = 64.min(n);
    let rays: Vec<([f64; 4], [f64; 4])> = (n / 2 - rows / 2..n / 2 + rows / 2)
        .flat_map(|j| {
            (0..n)
                .step_by((n / 256).max(1) as usize)
                .map(move |i| (i, j))
        })
        .map(|(i, j)| {
            (
                cam.x,
                cam.covariant(&cam.ray(&pixel_direction(&sc.image, i, j))),
            )
        })
        .collect();
    let time = |f: &dyn Fn() -> Vec<Traced>| {
        let t = thread_seconds();
        let r = f();
        let dt = thread_seconds() - t;
        let evals: u64 = r.iter().map(|t| t.rhs_evaluations).sum();
        assert!(r
            .iter()
            .all(|t| t.fate == Fate::Escaped || t.fate == Fate::Captured));
        dt / evals as f64 * 1e9
    };
    let l1 = time(&|| lanes::<1>(&st, &rays, &settings));
    let l2 = time(&|| lanes::<2>(&st, &rays, &settings));
    let l4 = time(&|| lanes::<4>(&st, &rays, &settings));
    let l8 = time(&|| lanes::<8>(&st, &rays, &settings));
    println!("| CPU ns per rhs evaluation, one thread, 1 / 2 / 4 / 8 lanes ({} rays) | {l1:.1} / {l2:.1} / {l4:.1} / {l8:.1} |", rays.len());
    // What the renderer runs: four lanes, built for AVX2 where the processor has it.
    let many = time(&|| trace_many(&st, &rays, &settings));
    println!(
        "| CPU ns per rhs evaluation, one thread, `trace_many` (4 lanes, {}) | {many:.1} |",
        if avx2() { "AVX2" } else { "baseline" }
    );
}
