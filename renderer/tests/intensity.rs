//! The intensity effect: thin ray bundles from the geodesic deviation equation.
//!
//! - Flat space: a static camera's pixels are not magnified (mu = 1); a moving camera's are
//!   magnified by the aberration of solid angles, mu = 1 / g^2 (g the Doppler factor).
//! - A point source far behind a Schwarzschild hole seen from 10^4 M: the flux of each of its
//!   two images, summed over the pixels of the picture, is the weak-field (point-lens)
//!   magnification times the source's flux.
//! - Kerr, near the hole: the bundle's footprint on the sky equals finite differences of the
//!   sky directions of neighbouring rays traced on their own.
//! - Kerr, at the default tolerance 1e-8: the footprints are within a few times the tolerance
//!   of finite differences of rays traced at 1e-12 (the Jacobi fields are error-controlled).
//! - Counted calls of a real kernel: without the effect the Riemann kernel is never called;
//!   redshift adds no call of any kernel method.

use rayon::prelude::*;
use renderer::bundle::{magnification, trace_pixel, trace_pixel_with, Footprint};
use renderer::camera::image_direction;
use renderer::effects::footprint_average;
use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use renderer::trace::{trace, PhotonNorm, TraceSettings};
use renderer::{
    pixel_span, render, render_scene, Camera, Chart, Fate, RenderOptions, Scene, Sky, Spacetime,
};
use std::sync::atomic::{AtomicU64, Ordering};

use kernels::kerr::{Kerr, KerrParams};
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};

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
    a.map(|c| c / n)
}

#[test]
fn flat_space_magnification_is_the_aberration_of_solid_angles() {
    for (speed, projection) in [
        (0.0, Projection::Pinhole),
        (0.6, Projection::Pinhole),
        (0.9, Projection::Equirectangular),
    ] {
        let mut scene = Scene {
            image: ImageSettings {
                width: 40,
                height: 20,
                projection,
                fov_deg: 100.0,
            },
            camera: CameraSettings {
                position: [3.0, -1.0, 2.0],
                look_at: [10.0, 2.0, 1.0],
                velocity: [0.3 * speed, 0.0, 0.9539392014169456 * speed],
                ..CameraSettings::default()
            },
            ..Scene::default()
        };
        scene.effects.redshift = true;
        scene.effects.intensity = true;
        let out = render_scene(&scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
        assert_eq!(
            out.summary.riemann_evaluations, 0,
            "flat space is not integrated"
        );
        for r in &out.rays {
            let want = 1.0 / (r.redshift * r.redshift);
            assert!(
                (r.magnification - want).abs() < 1e-7 * want,
                "v = {speed}: mu = {} but 1/g^2 = {want}",
                r.magnification
            );
        }
    }
}

const D: f64 = 1e4;

/// The weak-field point lens with the source at infinity: `theta_E^2 = 4 M / D`, images at
/// `theta = (u ± sqrt(u^2 + 4)) / 2 theta_E` with magnifications
/// `(u^2 + 2) / (2 u sqrt(u^2 + 4)) ± 1/2` (u = beta / theta_E).
fn point_lens(u: f64, theta_e: f64) -> [(f64, f64); 2] {
    let s = (u * u + 4.0).sqrt();
    let mu = (u * u + 2.0) / (2.0 * u * s);
    [(0.5 * (u + s), mu + 0.5), (0.5 * (u - s), mu - 0.5)].map(|(theta, mu)| (theta * theta_e, mu))
}

#[test]
fn point_source_flux_matches_the_weak_field_lens() {
    let m = 1.0;
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: m },
    };
    let theta_e = (4.0 * m / D).sqrt();
    // The source: a small disc on the sky at angle beta from the direction behind the hole.
    let u = 0.5;
    let beta = u * theta_e;
    let rho = 0.04 * theta_e;
    let source = unit([-beta.cos(), 0.0, beta.sin()]);
    let cos_rho = rho.cos();
    let disc = |d: &[f64; 3]| {
        let inside = dot(&unit(*d), &source) >= cos_rho;
        [inside as u8 as f64; 3]
    };
    let source_flux = 2.0 * std::f64::consts::PI * (1.0 - cos_rho);

    // 0.1 mrad pixels.
    let half = 2.5 * theta_e;
    let pixel = 1e-4;
    let n = (2.0 * half / pixel).round() as u32;
    let image = ImageSettings {
        width: n,
        height: n,
        projection: Projection::Pinhole,
        fov_deg: (2.0 * half).to_degrees(),
    };
    let settings_cam = CameraSettings {
        position: [D, 0.0, 0.0],
        ..CameraSettings::default()
    };
    let camera = Camera::new(&st, &settings_cam).unwrap();
    let settings = TraceSettings::new(1e-10, 100_000, 10.0 * D, [0.0; 3], m);
    let t = half.tan();
    // Row of image-plane height tan(theta) (row 0 at the top).
    let row_of = |theta: f64| ((1.0 - theta.tan() / t) / 2.0 * n as f64) as i64;
    let col_of = |a: f64| ((1.0 + a.tan() / t) / 2.0 * n as f64) as i64;

    for (theta, mu) in point_lens(u, theta_e) {
        // The image is stretched tangentially by theta / beta and radially by d theta / d beta.
        let tangential = rho * (theta / beta).abs();
        let radial = rho / (1.0 + (theta_e / theta).powi(2));
        let (r0, r1) = (row_of(theta + 2.0 * radial), row_of(theta - 2.0 * radial));
        let (c0, c1) = (col_of(-2.0 * tangential), col_of(2.0 * tangential));
        let pixels: Vec<(u32, u32)> = (r0..=r1)
            .flat_map(|j| (c0..=c1).map(move |i| (i as u32, j as u32)))
            .collect();
        let fluxes: Vec<(f64, bool)> = pixels
            .par_iter()
            .map(|&(i, j)| {
                let (dir, sides) = pixel_span(&image, i, j);
                let b = trace_pixel(&st, &camera, &dir, &sides, &settings);
                assert_eq!(b.traced.fate, Fate::Escaped);
                let fp = b.footprint.unwrap();
                // Mean brightness over the footprint times the pixel's solid angle.
                let omega = dot(&dir, &cross(&sides[0], &sides[1])).abs();
                let edge = i as i64 == c0 || i as i64 == c1 || j as i64 == r0 || j as i64 == r1;
                (footprint_average(disc, &fp)[0] * omega, edge)
            })
            .collect();
        let flux: f64 = fluxes.iter().map(|f| f.0).sum();
        let on_edge: f64 = fluxes.iter().filter(|f| f.1).map(|f| f.0).sum();
        assert!(
            on_edge == 0.0,
            "the image at {theta} reaches the patch's edge"
        );
        let measured = flux / source_flux;
        // Beyond the weak field: the deflection's next order is ~ (15 pi / 16) M / b ~ 1% of it
        // here (b = 150 to 250 M), the finite source and the pixels ~0.5%.
        assert!(
            (measured - mu.abs()).abs() < 0.01 * mu.abs(),
            "image at theta = {theta:.3e}: flux ratio {measured} vs point lens {}",
            mu.abs()
        );
    }
}

#[test]
fn footprints_match_neighbouring_rays() {
    let kerr = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    let image = ImageSettings {
        width: 64,
        height: 64,
        projection: Projection::Pinhole,
        fov_deg: 60.0,
    };
    let cam = CameraSettings {
        position: [30.0, 0.0, 6.0],
        ..CameraSettings::default()
    };
    let camera = Camera::new(&kerr, &cam).unwrap();
    let tol = 1e-11;
    let settings = TraceSettings::new(tol, 100_000, 1000.0, [0.0; 3], 1.0);
    let sky_at = |c: f64, r: f64| {
        let n = image_direction(&image, c, r);
        let k = camera.ray(&n);
        let t = trace(&kerr, camera.x, camera.covariant(&k), &settings);
        t.crossing.map(|x| x.direction())
    };
    let mut checked = 0;
    for (i, j) in [
        (10, 10),
        (20, 32),
        (32, 20),
        (40, 50),
        (55, 33),
        (5, 60),
        (26, 32),
    ] {
        let (n, sides) = pixel_span(&image, i, j);
        let b = trace_pixel(&kerr, &camera, &n, &sides, &settings);
        let Some(fp) = b.footprint else {
            assert_ne!(b.traced.fate, Fate::Escaped);
            continue;
        };
        let (c, r) = (i as f64 + 0.5, j as f64 + 0.5);
        // Fourth-order central differences over a hundredth of a pixel.
        let h = 0.01;
        let fd = |at: &dyn Fn(f64) -> [f64; 3]| {
            let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
            [0, 1, 2].map(|k| (8.0 * (p1[k] - m1[k]) - (p2[k] - m2[k])) / (12.0 * h))
        };
        let along_row = fd(&|d| sky_at(c + d, r).unwrap());
        let along_col = fd(&|d| sky_at(c, r + d).unwrap());
        let centre = sky_at(c, r).unwrap();
        for (a, b) in fp.centre.iter().zip(centre) {
            assert!((a - b).abs() < 1e-9);
        }
        for (side, want) in fp.sides.iter().zip([along_row, along_col]) {
            let scale = dot(&want, &want).sqrt();
            let err = [0, 1, 2].map(|k| side[k] - want[k]);
            assert!(
                dot(&err, &err).sqrt() < 1e-4 * scale,
                "pixel ({i}, {j}): footprint side {side:?} vs neighbours {want:?}"
            );
        }
        let mu = magnification(&n, &sides, &fp);
        assert!(mu.is_finite() && mu != 0.0);
        checked += 1;
    }
    assert!(checked >= 5, "most sample pixels should escape");
}

/// The Kerr test camera of the footprint tests: 64 x 64 pixels over 60 degrees from
/// `(30, 0, 6)`, about a hole of spin 0.9.
fn kerr_test_camera() -> (Kerr, ImageSettings, Camera) {
    let kerr = Kerr {
        params: KerrParams { M: 1.0, a: 0.9 },
    };
    let image = ImageSettings {
        width: 64,
        height: 64,
        projection: Projection::Pinhole,
        fov_deg: 60.0,
    };
    let cam = CameraSettings {
        position: [30.0, 0.0, 6.0],
        ..CameraSettings::default()
    };
    let camera = Camera::new(&kerr, &cam).unwrap();
    (kerr, image, camera)
}

/// The largest relative error of a footprint's two sides against `want`.
fn side_error(fp: &Footprint, want: &[[f64; 3]; 2]) -> f64 {
    (0..2)
        .map(|s| {
            let e = [0, 1, 2].map(|k| fp.sides[s][k] - want[s][k]);
            (dot(&e, &e) / dot(&want[s], &want[s])).sqrt()
        })
        .fold(0.0, f64::max)
}

/// What it proves: at the default tolerance 1e-8 the footprint's sides (the Jacobi fields at
/// the sky) are accurate to a few times the tolerance, because the adaptive step controls the
/// fields too ([`renderer::bundle::BundleNorm`]).
///
/// The reference is independent of the deviation equation: fourth-order central differences
/// of the sky directions of neighbouring rays traced alone at 1e-12 (the Jacobi field is the
/// derivative of the ray map), good to ~1.5e-8 (the bundle at 1e-12 agrees with them that
/// well). The sample pixels are on the middle row, off the shadow's critical curve (there the
/// photon's own error dominates, 1e-7 to 1e-5 relative whatever the norm, and
/// `footprints_match_neighbouring_rays` covers it at 1e-11).
///
/// Measured (relative error of the sides): with the fields error-controlled 3e-9 to 1.7e-8 on
/// these pixels; with the photon alone controlled ([`PhotonNorm`], the fields riding along
/// unchecked) 7e-8 to 5e-7 (the fields take ~25% fewer steps). The bound 4e-8 passes the
/// first and fails the second, and the test checks that it does: a wrong answer of that size
/// (let alone a sign error in the deviation term) breaks it.
#[test]
fn footprints_at_the_default_tolerance_match_neighbouring_rays() {
    let (kerr, image, camera) = kerr_test_camera();
    let default = Scene::default().integrator.tolerance;
    assert_eq!(default, 1e-8);
    let settings = TraceSettings::new(default, 100_000, 1000.0, [0.0; 3], 1.0);
    let fine = TraceSettings::new(1e-12, 100_000, 1000.0, [0.0; 3], 1.0);
    let sky_at = |c: f64, r: f64| {
        let n = image_direction(&image, c, r);
        let t = trace(&kerr, camera.x, camera.covariant(&camera.ray(&n)), &fine);
        t.crossing.unwrap().direction()
    };
    let photon_only = PhotonNorm::new(default, [0.0; 3], 1.0);
    let bound = 4e-8;
    let (mut worst, mut worst_photon_only) = (0.0f64, 0.0f64);
    let j = 32;
    for i in [0, 2, 4, 6, 8, 59, 61, 63] {
        let (n, sides) = pixel_span(&image, i, j);
        let (c, r) = (i as f64 + 0.5, j as f64 + 0.5);
        let h = 0.01;
        let fd = |at: &dyn Fn(f64) -> [f64; 3]| {
            let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
            [0, 1, 2].map(|k| (8.0 * (p1[k] - m1[k]) - (p2[k] - m2[k])) / (12.0 * h))
        };
        let want = [fd(&|d| sky_at(c + d, r)), fd(&|d| sky_at(c, r + d))];
        let footprint = |s: &TraceSettings| trace_pixel(&kerr, &camera, &n, &sides, s).footprint;
        let reference = side_error(&footprint(&fine).unwrap(), &want);
        assert!(
            reference < bound,
            "pixel ({i}, {j}): the bundle at 1e-12 is off the neighbours by {reference:.1e}"
        );
        let err = side_error(&footprint(&settings).unwrap(), &want);
        assert!(
            err < bound,
            "pixel ({i}, {j}): footprint at 1e-8 off the neighbours by {err:.1e}"
        );
        worst = worst.max(err);
        let unchecked = trace_pixel_with(&kerr, &camera, &n, &sides, &settings, &photon_only);
        worst_photon_only = worst_photon_only.max(side_error(&unchecked.footprint.unwrap(), &want));
    }
    assert!(
        worst_photon_only > bound,
        "the bound {bound:.0e} no longer tells error-controlled fields ({worst:.1e}) from \
         unchecked ones ({worst_photon_only:.1e})"
    );
}

/// The trait's methods, for [`Counting`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Method {
    Metric,
    InverseMetric,
    MetricDerivatives,
    Christoffel,
    GeodesicAcceleration,
    HamiltonianRhs,
    HamiltonianRhsX4,
    GeodesicDeviation,
    IsCaptured,
    Escaped,
    Chart,
}

const METHODS: usize = 11;

/// A spacetime that forwards every [`Spacetime`] method to `inner` and counts the calls of
/// each (atomics: the renderer traces rows in parallel).
struct Counting<S> {
    inner: S,
    calls: [AtomicU64; METHODS],
}

impl<S> Counting<S> {
    fn new(inner: S) -> Self {
        Counting {
            inner,
            calls: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }

    #[inline]
    fn count(&self, m: Method) {
        self.calls[m as usize].fetch_add(1, Ordering::Relaxed);
    }

    fn calls(&self, m: Method) -> u64 {
        self.calls[m as usize].load(Ordering::Relaxed)
    }

    fn all(&self) -> [u64; METHODS] {
        std::array::from_fn(|i| self.calls[i].load(Ordering::Relaxed))
    }
}

impl<S: Spacetime> Spacetime for Counting<S> {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.count(Method::Metric);
        self.inner.metric(x)
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        self.count(Method::InverseMetric);
        self.inner.inverse_metric(x)
    }
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.count(Method::MetricDerivatives);
        self.inner.metric_derivatives(x)
    }
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        self.count(Method::Christoffel);
        self.inner.christoffel(x)
    }
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        self.count(Method::GeodesicAcceleration);
        self.inner.geodesic_acceleration(x, k)
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        self.count(Method::HamiltonianRhs);
        self.inner.hamiltonian_rhs(x, p)
    }
    fn hamiltonian_rhs_x4(
        &self,
        x: &[[f64; 4]; 4],
        p: &[[f64; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        self.count(Method::HamiltonianRhsX4);
        self.inner.hamiltonian_rhs_x4(x, p)
    }
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        self.count(Method::GeodesicDeviation);
        self.inner.geodesic_deviation(x, k, j)
    }
    fn is_captured(&self, x: &[f64; 4]) -> bool {
        self.count(Method::IsCaptured);
        self.inner.is_captured(x)
    }
    fn escaped(&self, x: &[f64; 4]) -> Option<usize> {
        self.count(Method::Escaped);
        self.inner.escaped(x)
    }
    fn chart(&self) -> Chart {
        self.count(Method::Chart);
        self.inner.chart()
    }
}

/// What it proves, by observation rather than by the renderer's own bookkeeping: a generated
/// Kerr kernel (spin 0.7), wrapped in [`Counting`] and rendered through the public
/// [`render`] (12 x 12 pixels) with each combination of `[effects] redshift` and `intensity`,
///
/// - without intensity, `geodesic_deviation` (the Riemann kernel) and `christoffel` are
///   called zero times, while the photons are traced (`hamiltonian_rhs_x4` is called);
/// - with intensity, `geodesic_deviation` is called, twice per `christoffel` call (one per
///   Jacobi field per right-hand side), and exactly as often as the summary's
///   `riemann_evaluations` claims;
/// - redshift does no work in the spacetime: every method's count is the same with and
///   without it (the trait has no redshift method; `g` comes from the momentum the trace has
///   anyway), with and without intensity;
/// - the central rays follow the same fates with and without the fields riding along.
#[test]
fn kernel_calls_observed_per_effect() {
    let mut scene = Scene::builtin();
    scene.image.width = 12;
    scene.image.height = 12;
    scene.black_holes = vec![BlackHole::at_rest(1.0, 0.7, [0.0; 3])];
    let observe = |redshift: bool, intensity: bool| {
        let mut scene = scene.clone();
        scene.effects.redshift = redshift;
        scene.effects.intensity = intensity;
        let st = Counting::new(Kerr {
            params: KerrParams { M: 1.0, a: 0.7 },
        });
        let out = render(&st, &scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
        (st, out)
    };
    use Method::*;
    let (plain, plain_out) = observe(false, false);
    assert_eq!(
        plain.calls(GeodesicDeviation),
        0,
        "Riemann without intensity"
    );
    assert_eq!(plain.calls(Christoffel), 0, "Christoffel without intensity");
    assert!(plain.calls(HamiltonianRhsX4) > 0);
    assert!(plain_out.summary.escaped > 0 && plain_out.summary.captured > 0);
    assert!(plain_out.rays.iter().all(|r| r.magnification.is_nan()));

    let (red, _) = observe(true, false);
    assert_eq!(
        red.all(),
        plain.all(),
        "redshift called the spacetime: {:?}",
        red.all()
    );

    let (bundle, out) = observe(false, true);
    assert_eq!(out.summary.effects, vec!["intensity"]);
    let riemann = bundle.calls(GeodesicDeviation);
    assert!(riemann > 0);
    assert_eq!(riemann, 2 * bundle.calls(Christoffel));
    assert_eq!(riemann, out.summary.riemann_evaluations);
    let (both, _) = observe(true, true);
    assert_eq!(
        both.all(),
        bundle.all(),
        "redshift called the spacetime: {:?}",
        both.all()
    );

    for (a, b) in plain_out.rays.iter().zip(&out.rays) {
        assert_eq!(a.fate, b.fate);
        if a.fate == Fate::Escaped {
            let (da, db) = (a.direction.unwrap(), b.direction.unwrap());
            assert!((0..3).all(|k| (da[k] - db[k]).abs() < 1e-6));
            assert!(b.magnification.is_finite());
        }
    }
}
