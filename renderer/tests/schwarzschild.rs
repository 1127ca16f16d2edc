//! Schwarzschild (spin 0: the generated `kernels::schwarzschild_ks`): the shadow's angular size and the gravitational
//! blueshift seen by a static camera.

use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use renderer::{render_scene, Fate, RenderOptions, Scene, Sky};

const R_CAM: f64 = 20.0;
const FOV_DEG: f64 = 40.0;
const W: u32 = 201;

/// The central row (a `W x 1` pinhole image is exactly the central row of a `W x W` one).
fn central_row(mass: f64, up: [f64; 3], fov_deg: f64) -> renderer::RenderOutput {
    let mut scene = Scene {
        image: ImageSettings {
            width: W,
            height: 1,
            projection: Projection::Pinhole,
            fov_deg,
        },
        camera: CameraSettings {
            position: [R_CAM * 0.6, 0.0, R_CAM * 0.8],
            up,
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(mass, 0.0, [0.0; 3])],
        ..Scene::default()
    };
    scene.effects.redshift = true;
    render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap()
}

#[test]
fn shadow_radius_within_one_pixel() {
    let m = 1.0;
    let alpha = (3.0 * 3f64.sqrt() * m * (1.0 - 2.0 * m / R_CAM).sqrt() / R_CAM).asin();
    // Pixel i spans [i, i + 1] with its centre at image-plane x = ((i + 0.5) / W * 2 - 1) tan(fov/2);
    // the shadow's edges in that pixel coordinate:
    let x_edge = alpha.tan() / (0.5 * FOV_DEG.to_radians()).tan();
    let (left, right) = (
        (1.0 - x_edge) / 2.0 * W as f64,
        (1.0 + x_edge) / 2.0 * W as f64,
    );
    assert!(right - left > 100.0, "the shadow should span many pixels");
    for up in [[0.0, 0.0, 1.0], [0.3, 1.0, 0.2]] {
        let out = central_row(m, up, FOV_DEG);
        let fates: Vec<Fate> = (0..W).map(|i| out.ray(i, 0).fate).collect();
        assert!(
            !fates.contains(&Fate::Undecided) && !fates.contains(&Fate::Nan),
            "{:?}",
            out.summary
        );
        let first = fates.iter().position(|&f| f == Fate::Captured).unwrap();
        let last = fates.iter().rposition(|&f| f == Fate::Captured).unwrap();
        assert!(
            fates[first..=last].iter().all(|&f| f == Fate::Captured),
            "the shadow is one interval"
        );
        // Measured edges: the boundaries between the escaped and captured pixels.
        let (m_left, m_right) = (first as f64, (last + 1) as f64);
        assert!(
            (m_left - left).abs() <= 1.0,
            "left edge at {m_left}, predicted {left:.2}"
        );
        assert!(
            (m_right - right).abs() <= 1.0,
            "right edge at {m_right}, predicted {right:.2}"
        );
        // The edge pixels are the expensive ones (near the photon sphere) but none runs away.
        assert!(out.summary.steps_max < 5000, "{:?}", out.summary);
    }
}

#[test]
fn static_camera_sees_gravitational_blueshift() {
    for mass in [1.0, 2.5] {
        let out = central_row(mass, [0.0, 0.0, 1.0], 90.0);
        // Light falling from infinity to a static observer at r: g = 1 / sqrt(1 - 2M/r).
        let want = 1.0 / (1.0 - 2.0 * mass / R_CAM).sqrt();
        let mut n = 0;
        for i in 0..W {
            let ray = out.ray(i, 0);
            if ray.fate == Fate::Escaped {
                n += 1;
                assert!(
                    (ray.redshift - want).abs() < 1e-10,
                    "pixel {i}: g = {}, want {want}",
                    ray.redshift
                );
            } else {
                assert!(ray.redshift.is_nan());
            }
        }
        assert!(n > 20);
    }
}

#[test]
fn heavier_holes_cast_bigger_shadows() {
    // Same camera distance, M = 2: sin(alpha) = 3 sqrt(3) M sqrt(1 - 2M/r) / r.
    let out = central_row(2.0, [0.0, 0.0, 1.0], 90.0);
    let alpha = (3.0 * 3f64.sqrt() * 2.0 * (1.0 - 4.0 / R_CAM).sqrt() / R_CAM).asin();
    let x_edge = alpha.tan() / 45f64.to_radians().tan();
    let width = (0..W)
        .filter(|&i| out.ray(i, 0).fate == Fate::Captured)
        .count() as f64;
    assert!(
        (width - x_edge * W as f64).abs() <= 2.0,
        "shadow {width} px wide, predicted {}",
        x_edge * W as f64
    );
}

/// A spin-0 scene is rendered with the generated Schwarzschild kernel (no Kerr terms paid for):
/// `render_scene` gives exactly what `render` with `SchwarzschildKs` gives, and the Kerr kernel
/// with `a = 0`, which computes the same metric along another expression tree, agrees to
/// rounding.
#[test]
fn spin_zero_uses_the_schwarzschild_kernel() {
    use kernels::kerr::{Kerr, KerrParams};
    use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
    let mut scene = Scene {
        image: ImageSettings {
            width: 24,
            height: 16,
            projection: Projection::Pinhole,
            fov_deg: 50.0,
        },
        camera: CameraSettings {
            position: [R_CAM * 0.6, 0.0, R_CAM * 0.8],
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(1.5, 0.0, [0.0; 3])],
        ..Scene::default()
    };
    scene.integrator.tolerance = 1e-9;
    let a = render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    let schw = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.5 },
    };
    let b = renderer::render(&schw, &scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    let kerr = Kerr {
        params: KerrParams { M: 1.5, a: 0.0 },
    };
    let c = renderer::render(&kerr, &scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    assert!(a.summary.captured > 0 && a.summary.escaped > 0);
    for ((ra, rb), rc) in a.rays.iter().zip(&b.rays).zip(&c.rays) {
        assert_eq!(
            (ra.fate, ra.steps, ra.theta.to_bits(), ra.phi.to_bits()),
            (rb.fate, rb.steps, rb.theta.to_bits(), rb.phi.to_bits())
        );
        assert_eq!(ra.fate, rc.fate);
        if ra.fate == Fate::Escaped {
            assert!((ra.theta - rc.theta).abs() < 1e-7 && (ra.phi - rc.phi).abs() < 1e-7);
        }
    }
}
