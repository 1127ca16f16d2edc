//! Flat space with a moving camera: the sky seen through the boosted tetrad obeys the
//! relativistic aberration and Doppler formulas exactly, pixel by pixel.

use renderer::scene::{CameraSettings, ImageSettings, Projection};
use renderer::{pixel_direction, render_scene, Fate, RenderOptions, Scene, Sky};

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(&a, &a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Checks every pixel of a flat-space render with the camera moving at `speed` along `dir`.
fn check(projection: Projection, (w, h): (u32, u32), speed: f64, dir: [f64; 3]) {
    let vhat = unit(dir);
    let camera = CameraSettings {
        position: [3.0, -1.0, 2.0],
        look_at: [10.0, 2.0, 1.0],
        up: [0.2, 0.1, 1.0],
        velocity: vhat.map(|c| c * speed),
        ..CameraSettings::default()
    };
    // The camera's axes at rest, by Euclidean Gram-Schmidt (flat space, static frame).
    let f = unit([7.0, 3.0, -1.0]);
    let r = unit(cross(&f, &camera.up));
    let u = cross(&r, &f);
    let mut scene = Scene {
        image: ImageSettings {
            width: w,
            height: h,
            projection,
            fov_deg: 100.0,
        },
        camera,
        ..Scene::default()
    };
    scene.effects.redshift = true;
    let out = render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    assert_eq!(out.summary.escaped, (w * h) as u64);
    assert_eq!(out.summary.steps_max, 0, "flat space needs no integration");
    // The velocity's direction in the camera frame: the boost maps the rest axes and the
    // velocity together, so its components along the boosted axes are those along the rest axes.
    let v_cam = [dot(&vhat, &f), dot(&vhat, &r), dot(&vhat, &u)];
    let gamma = 1.0 / (1.0 - speed * speed).sqrt();
    let mut worst = 0.0f64;
    for j in 0..h {
        for i in 0..w {
            let ray = out.ray(i, j);
            assert_eq!(ray.fate, Fate::Escaped);
            let (th, ph) = (ray.theta, ray.phi);
            let sky = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
            let n = pixel_direction(&scene.image, i, j);
            let cos_cam = dot(&n, &v_cam);
            let cos_sky = dot(&sky, &vhat);
            let predicted = (cos_sky + speed) / (1.0 + speed * cos_sky);
            worst = worst.max((cos_cam - predicted).abs());
            assert!(
                (cos_cam - predicted).abs() < 1e-9,
                "pixel ({i}, {j}) v = {speed}: cos th' = {cos_cam}, aberration of cos th = {cos_sky} gives {predicted}"
            );
            // Aberration keeps the plane of the velocity and the (rest-frame) viewing direction.
            let n_world = [0, 1, 2].map(|k| n[0] * f[k] + n[1] * r[k] + n[2] * u[k]);
            let normal = cross(&vhat, &n_world);
            if dot(&normal, &normal) > 1e-6 {
                assert!(
                    dot(&unit(normal), &sky).abs() < 1e-9,
                    "pixel ({i}, {j}) left the plane of motion"
                );
            }
            // Doppler: g = nu_camera / nu_sky = gamma (1 + v cos th) = 1 / (gamma (1 - v cos th')).
            let g = ray.redshift;
            assert!(
                (g - gamma * (1.0 + speed * cos_sky)).abs() < 1e-9 * g,
                "pixel ({i}, {j}): g = {g}"
            );
            assert!((g - 1.0 / (gamma * (1.0 - speed * cos_cam))).abs() < 1e-9 * g);
        }
    }
    assert!(worst < 1e-9);
}

#[test]
fn equirectangular_along_forward() {
    for v in [0.5, 0.9] {
        check(Projection::Equirectangular, (48, 24), v, [7.0, 3.0, -1.0]);
    }
}

#[test]
fn equirectangular_along_another_axis() {
    for v in [0.5, 0.9] {
        check(Projection::Equirectangular, (48, 24), v, [0.0, 0.3, 1.0]);
    }
}

#[test]
fn pinhole_along_forward_and_sideways() {
    for v in [0.5, 0.9] {
        check(Projection::Pinhole, (24, 16), v, [7.0, 3.0, -1.0]);
        check(Projection::Pinhole, (24, 16), v, [-1.0, 2.0, 0.5]);
    }
}

#[test]
fn at_rest_the_sky_is_the_viewing_direction() {
    let scene = Scene {
        image: ImageSettings {
            width: 16,
            height: 8,
            projection: Projection::Equirectangular,
            fov_deg: 90.0,
        },
        camera: CameraSettings {
            position: [0.0; 3],
            look_at: [1.0, 0.0, 0.0],
            ..CameraSettings::default()
        },
        ..Scene::default()
    };
    let out = render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    // Forward +x, right -y, up +z: column i looks at azimuth (i + 0.5)/16 * 360 - 180 about up,
    // toward right (-y) for positive azimuth, so phi = -azimuth; row j at polar angle from +z.
    for j in 0..8 {
        for i in 0..16 {
            let ray = out.ray(i, j);
            let az = ((i as f64 + 0.5) / 16.0 * 2.0 - 1.0) * std::f64::consts::PI;
            let pol = (j as f64 + 0.5) / 8.0 * std::f64::consts::PI;
            assert!((ray.theta - pol).abs() < 1e-12, "row {j}");
            let dphi = (ray.phi + az).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(
                !(1e-12..=2.0 * std::f64::consts::PI - 1e-12).contains(&dphi),
                "column {i}: phi {}",
                ray.phi
            );
            assert!(
                ray.redshift.is_nan(),
                "redshift is only computed when asked for"
            );
        }
    }
}
