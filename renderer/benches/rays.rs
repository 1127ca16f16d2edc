//! Rays per second: a 32 x 32 pinhole view of a spin-0.9 hole (the stand-in kernel), and the
//! bare right-hand side the integrator calls six times a step.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use renderer::standin::KerrStandin;
use renderer::{render, RenderOptions, Scene, Sky, Spacetime};

fn kerr_scene() -> Scene {
    Scene {
        image: ImageSettings { width: 32, height: 32, projection: Projection::Pinhole, fov_deg: 60.0 },
        camera: CameraSettings { position: [29.8, 0.0, 3.1], ..CameraSettings::default() },
        black_holes: vec![BlackHole { mass: 1.0, spin: 0.9, position: [0.0; 3] }],
        ..Scene::default()
    }
}

fn rays(c: &mut Criterion) {
    let scene = kerr_scene();
    let kerr = KerrStandin::new(1.0, 0.9);
    let mut g = c.benchmark_group("render");
    g.throughput(Throughput::Elements(32 * 32));
    g.sample_size(10);
    g.bench_function("kerr_0.9_32x32", |b| {
        b.iter(|| render(&kerr, black_box(&scene), &Sky::Procedural, &RenderOptions::default()).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("hamiltonian_rhs");
    g.throughput(Throughput::Elements(1));
    let (x, p) = ([0.0, 7.0, -3.0, 2.5], [1.0, 0.3, -0.7, 0.45]);
    g.bench_function("standin_kerr", |b| b.iter(|| kerr.hamiltonian_rhs(black_box(&x), black_box(&p))));
    g.finish();
}

criterion_group!(benches, rays);
criterion_main!(benches);
