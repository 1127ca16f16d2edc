//! Rendering in a spherical chart, and metrics with their own escape regions and skies.
//!
//! Schwarzschild in Schwarzschild coordinates (`kernels::schwarzschild`, spherical) and in
//! Kerr-Schild Cartesian coordinates (`kernels::schwarzschild_ks`) share `r`, `θ`, `φ`; only
//! `t` differs, by a function of `r`, so `∂_t`, the static camera and `p_t` are the same in
//! both, and so is every ray's path in space. The same scene must give the same fates, sky
//! directions and redshifts in the two charts.

use kernels::schwarzschild::{Schwarzschild, SchwarzschildParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::{Chart, Spacetime};
use renderer::geometry::{cartesian_vector, spherical_point, spherical_vector};
use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use renderer::trace::{trace, TraceSettings};
use renderer::{
    pixel_direction, render, render_skies, Camera, Fate, RenderOptions, Scene, SceneError, Sky,
};

const SPHERICAL: Schwarzschild = Schwarzschild {
    params: SchwarzschildParams { M: 1.0 },
};
const CARTESIAN: SchwarzschildKs = SchwarzschildKs {
    params: SchwarzschildKsParams { M: 1.0 },
};

/// A camera off every axis, looking at the hole. The rays seen near the column of the hole
/// lie in orbital planes through (or near) the z axis, and pass near it; the test compares
/// the others (see [`inclination`]).
fn scene(hole: [f64; 3]) -> Scene {
    let mut scene = Scene {
        image: ImageSettings {
            width: 32,
            height: 16,
            projection: Projection::Pinhole,
            fov_deg: 70.0,
        },
        camera: CameraSettings {
            position: [20.0 + hole[0], 5.0 + hole[1], 8.0 + hole[2]],
            look_at: hole,
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(1.0, 0.0, hole)],
        ..Scene::default()
    };
    scene.integrator.tolerance = 1e-10;
    scene.effects.redshift = true;
    scene
}

/// The inclination to the equator of the orbital plane of the ray that leaves the camera at
/// `x` (relative to the hole) along `v`: the ray never comes closer to the z axis than
/// `pi/2 - inclination`.
fn inclination(x: &[f64; 3], v: &[f64; 3]) -> f64 {
    let normal = [
        x[1] * v[2] - x[2] * v[1],
        x[2] * v[0] - x[0] * v[2],
        x[0] * v[1] - x[1] * v[0],
    ];
    let i = angle(&normal, &[0.0, 0.0, 1.0]);
    i.min(std::f64::consts::PI - i)
}

fn angle(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    (cross.iter().map(|c| c * c).sum::<f64>().sqrt()).atan2(dot)
}

#[test]
fn the_chart_maps_are_inverse() {
    for q in [[20.0, 5.0, 8.0], [-3.0, 0.5, -7.0], [0.1, -2.0, 0.01]] {
        let s = spherical_point(&q);
        let back = cartesian_vector(&s, &[1.0, 0.0, 0.0]).map(|c| c * s[0]);
        for i in 0..3 {
            assert!(
                (back[i] - q[i]).abs() < 1e-14 * s[0],
                "{q:?} -> {s:?} -> {back:?}"
            );
        }
        for v in [[1.0, 0.0, 0.0], [0.3, -2.0, 0.7]] {
            let w = cartesian_vector(&s, &spherical_vector(&s, &v));
            for i in 0..3 {
                assert!((w[i] - v[i]).abs() < 1e-14, "{v:?} at {q:?}: {w:?}");
            }
        }
    }
}

#[test]
fn the_spherical_camera_is_the_cartesian_one() {
    let s = scene([0.0; 3]);
    let cs = Camera::new(&SPHERICAL, &s.camera).unwrap();
    let cc = Camera::new(&CARTESIAN, &s.camera).unwrap();
    assert_eq!(SPHERICAL.chart(), Chart::Spherical);
    let at = [cs.x[1], cs.x[2], cs.x[3]];
    for n in [[1.0, 0.0, 0.0], [0.8, 0.6, 0.0], [0.6, -0.48, 0.64]] {
        let (ks, kc) = (cs.ray(&n), cc.ray(&n));
        // The same event, the same spatial direction, the same energy p_t.
        let vs = cartesian_vector(&at, &[ks[1], ks[2], ks[3]]);
        for i in 0..3 {
            assert!((vs[i] - kc[i + 1]).abs() < 1e-12, "{n:?}: {vs:?} vs {kc:?}");
        }
        let (ps, pc) = (cs.covariant(&ks), cc.covariant(&kc));
        assert!((ps[0] - pc[0]).abs() < 1e-12, "p_t {} vs {}", ps[0], pc[0]);
    }
}

#[test]
fn schwarzschild_in_both_charts_gives_the_same_picture() {
    for hole in [[0.0; 3], [3.0, -1.0, 2.0]] {
        let sc = scene(hole);
        let opts = RenderOptions::default();
        let s = render(&SPHERICAL, &sc, &Sky::Procedural, &opts).unwrap();
        let c = render(&CARTESIAN, &sc, &Sky::Procedural, &opts).unwrap();
        let cam = Camera::new(&CARTESIAN, &scene([0.0; 3]).camera).unwrap();
        let (mut compared, mut captured, mut worst, mut worst_near_axis) = (0, 0, 0f64, 0f64);
        for j in 0..sc.image.height {
            for i in 0..sc.image.width {
                let k = cam.ray(&pixel_direction(&sc.image, i, j));
                let (a, b) = (s.ray(i, j), c.ray(i, j));
                let off_axis = inclination(&[cam.x[1], cam.x[2], cam.x[3]], &[k[1], k[2], k[3]])
                    < 60f64.to_radians();
                assert_eq!(a.fate, b.fate, "pixel ({i}, {j})");
                if !off_axis {
                    if let (Some(u), Some(v)) = (a.direction, b.direction) {
                        worst_near_axis = worst_near_axis.max(angle(&u, &v));
                    }
                    continue;
                }
                compared += 1;
                if a.fate == Fate::Captured {
                    captured += 1;
                }
                if a.fate != Fate::Escaped {
                    continue;
                }
                assert_eq!((a.sky, b.sky), (Some(0), Some(0)));
                let d = angle(&a.direction.unwrap(), &b.direction.unwrap());
                worst = worst.max(d);
                // Measured: 3.0e-9 rad at tolerance 1e-8; a chart or camera error is far larger.
                assert!(d < 1e-8, "pixel ({i}, {j}): directions {d:e} rad apart");
                assert!((a.redshift - b.redshift).abs() < 1e-9, "pixel ({i}, {j})");
            }
        }
        eprintln!(
            "hole at {hole:?}: {compared} rays compared ({captured} captured), largest direction \
             difference {worst:e} rad; {worst_near_axis:e} rad for those near the axis"
        );
        assert!(compared > 300 && captured > 10, "{compared} {captured}");
        // Here the rays near the axis agree as well (none comes within rounding of it).
        // Measured: 8.7e-9 rad.
        assert!(worst_near_axis < 2e-8, "{worst_near_axis:e}");
        assert_eq!(s.summary.undecided + s.summary.nan, 0, "{:?}", s.summary);
    }
}

#[test]
fn spherical_chart_mistakes_are_scene_errors() {
    let mut sc = scene([0.0; 3]);
    let opts = RenderOptions::default();
    sc.camera.position = [0.0, 0.0, 20.0];
    sc.camera.up = [1.0, 0.0, 0.0];
    let e = render(&SPHERICAL, &sc, &Sky::Procedural, &opts).unwrap_err();
    assert!(
        matches!(&e, SceneError::Invalid { field, .. } if field == "camera.position"),
        "{e}"
    );
    assert!(e.to_string().contains("axis"), "{e}");
    // The Cartesian chart has no axis.
    assert!(render(&CARTESIAN, &sc, &Sky::Procedural, &opts).is_ok());
    let mut sc = scene([0.0; 3]);
    sc.effects.intensity = true;
    let e = render(&SPHERICAL, &sc, &Sky::Procedural, &opts).unwrap_err();
    assert!(
        matches!(&e, SceneError::Unsupported { field, .. } if field == "effects.intensity"),
        "{e}"
    );
    let e = render_skies(&CARTESIAN, &scene([0.0; 3]), &[], &opts).unwrap_err();
    assert!(e.to_string().contains("skies"), "{e}");
}

/// Schwarzschild (Kerr-Schild) with two escape regions: above the plane `z = 30` (sky 0) and
/// below `z = -30` (sky 1). The escape sphere, further out, is sky 0 too.
struct Slab;

impl Spacetime for Slab {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        CARTESIAN.metric(x)
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        CARTESIAN.inverse_metric(x)
    }
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        CARTESIAN.metric_derivatives(x)
    }
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        CARTESIAN.christoffel(x)
    }
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        CARTESIAN.geodesic_acceleration(x, k)
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        CARTESIAN.hamiltonian_rhs(x, p)
    }
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        CARTESIAN.geodesic_deviation(x, k, j)
    }
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        CARTESIAN.is_captured(x)
    }
    fn escaped(&self, x: &[f64; 4]) -> Option<usize> {
        if x[3] > 30.0 {
            Some(0)
        } else if x[3] < -30.0 {
            Some(1)
        } else {
            None
        }
    }
}

#[test]
fn escape_regions_pick_the_sky_and_are_located_in_the_step() {
    let mut sc = scene([0.0; 3]);
    sc.image = ImageSettings {
        width: 16,
        height: 16,
        projection: Projection::Equirectangular,
        fov_deg: 90.0,
    };
    sc.integrator.escape_radius = Some(200.0);
    sc.effects.redshift = false;
    let skies = [
        Sky::Function(|_| [200, 100, 100]),
        Sky::Function(|_| [100, 200, 100]),
    ];
    let out = render_skies(&Slab, &sc, &skies, &RenderOptions::default()).unwrap();
    let s = &out.summary;
    assert_eq!(s.escaped_by_sky.iter().sum::<u64>(), s.escaped, "{s:?}");
    assert!(s.escaped_by_sky.iter().all(|&n| n > 20), "{s:?}");
    let cam = Camera::new(&Slab, &sc.camera).unwrap();
    let settings = TraceSettings::new(1e-10, 100_000, 200.0, [0.0; 3], 1.0);
    let (mut up, mut down, mut sphere) = (0, 0, 0);
    for j in 0..16 {
        for i in 0..16 {
            let r = out.ray(i, j);
            let colour = out.image.get_pixel(i, j).0;
            let k = cam.ray(&pixel_direction(&sc.image, i, j));
            let t = trace(&Slab, cam.x, cam.covariant(&k), &settings);
            assert_eq!(t.fate, r.fate);
            let Some(c) = t.crossing else { continue };
            assert_eq!(Some(c.sky), r.sky);
            assert_eq!(
                colour,
                if c.sky == 0 {
                    [200, 100, 100]
                } else {
                    [100, 200, 100]
                }
            );
            // Where it escaped: on a plane (to rounding of the step fraction), or on the sphere
            // between them (the earlier in the step wins).
            let rho = (c.x[1] * c.x[1] + c.x[2] * c.x[2] + c.x[3] * c.x[3]).sqrt();
            if (rho - 200.0).abs() < 1e-6 && c.x[3].abs() <= 30.0 {
                sphere += 1;
            } else if c.sky == 0 {
                up += 1;
                assert!((c.x[3] - 30.0).abs() < 1e-9 && c.x[3] > 30.0, "{:?}", c.x);
            } else {
                down += 1;
                assert!((c.x[3] + 30.0).abs() < 1e-9 && c.x[3] < -30.0, "{:?}", c.x);
            }
            // The sky direction is the coordinate velocity's there.
            let v = [c.velocity[1], c.velocity[2], c.velocity[3]];
            assert!(angle(&v, &c.direction()) < 1e-15);
        }
    }
    assert!(up > 10 && down > 10 && sphere > 10, "{up} {down} {sphere}");
    // A sky that was not given is drawn in the NaN colour.
    let one = render_skies(&Slab, &sc, &skies[..1], &RenderOptions::default()).unwrap();
    let lost = (0..256)
        .filter(|&p| one.image.get_pixel(p % 16, p / 16).0 == renderer::NAN_COLOUR)
        .count() as u64;
    assert_eq!(lost, s.escaped_by_sky[1]);
    // The camera must not start in an escape region.
    sc.camera.position = [20.0, 5.0, 31.0];
    let e = render_skies(&Slab, &sc, &skies, &RenderOptions::default()).unwrap_err();
    assert!(e.to_string().contains("escape region"), "{e}");
}
