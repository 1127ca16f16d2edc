//! One ray's path (`renderer::path`, `render trace`): a Schwarzschild ray turns at the exact
//! periapsis of its impact parameter, ends on the escape sphere in the direction a render
//! gives it, and reads back from its CSV and `.npy` forms.
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use renderer::path::{final_direction, null_path, COLUMNS};
use renderer::scene::CameraSettings;
use renderer::trace::{trace, TraceSettings};
use renderer::{Camera, Fate};

/// The periapsis of a Schwarzschild null geodesic of impact parameter `b > 3√3 M`: the largest
/// root of `r³ − b² r + 2 M b² = 0` (where `1/b² = (1 − 2M/r)/r²`), by Newton from `b`.
fn periapsis(b: f64, m: f64) -> f64 {
    let mut r = b;
    for _ in 0..100 {
        let f = r * r * r - b * b * r + 2.0 * m * b * b;
        let df = 3.0 * r * r - b * b;
        r -= f / df;
    }
    r
}

#[test]
fn a_schwarzschild_ray_turns_at_its_exact_periapsis_and_ends_on_the_escape_sphere() {
    let m = 1.0;
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: m },
    };
    let r0 = 50.0;
    let settings = CameraSettings {
        position: [r0, 0.0, 0.0],
        ..CameraSettings::default()
    };
    let camera = Camera::new(&st, &settings).unwrap();
    let radius = 1000.0;
    let ts = TraceSettings::new(1e-10, 100_000, radius, [0.0; 3], 2.0 * m);
    for alpha_deg in [8.0f64, 12.0, 25.0] {
        // A static observer at r0 sees a ray at angle α from the hole: b = r0 sin α / √(1 − 2M/r0).
        let alpha = alpha_deg.to_radians();
        let b = r0 * alpha.sin() / (1.0 - 2.0 * m / r0).sqrt();
        let n = [alpha.cos(), alpha.sin(), 0.0];
        let k = camera.ray(&n);
        let p = camera.covariant(&k);
        let path = null_path(&st, camera.x, p, &ts, 200);
        assert_eq!(path.traced.fate, Fate::Escaped, "α {alpha_deg}");
        let r = |row: &[f64; 9]| (row[2] * row[2] + row[3] * row[3] + row[4] * row[4]).sqrt();
        let r_min = path.rows.iter().map(r).fold(f64::INFINITY, f64::min);
        let want = periapsis(b, m);
        assert!(
            (r_min / want - 1.0).abs() < 1e-7,
            "α {alpha_deg}°: periapsis {r_min} vs exact {want}"
        );
        // λ increases; the path starts at the camera and ends on the sphere, heading where the
        // render's ray heads.
        assert!(path.rows.windows(2).all(|w| w[1][0] > w[0][0]));
        assert_eq!(&path.rows[0][1..5], &camera.x[..]);
        let end = path.rows.last().unwrap();
        assert!(
            (r(end) - radius).abs() < 1e-9 * radius,
            "ends at {}",
            r(end)
        );
        let rendered = trace(&st, camera.x, p, &ts);
        let d = rendered.crossing.unwrap().direction();
        let e = final_direction(&path, &st).unwrap();
        let diff = (0..3).map(|i| (d[i] - e[i]).powi(2)).sum::<f64>().sqrt();
        assert!(
            diff < 1e-12,
            "α {alpha_deg}°: directions differ by {diff:e}"
        );
        assert_eq!(path.traced.steps, rendered.steps);
    }
}

#[test]
fn csv_and_npy_read_back() {
    let st = SchwarzschildKs {
        params: SchwarzschildKsParams { M: 1.0 },
    };
    let camera = Camera::new(
        &st,
        &CameraSettings {
            position: [30.0, 0.0, 4.0],
            ..CameraSettings::default()
        },
    )
    .unwrap();
    let ts = TraceSettings::new(1e-8, 100_000, 1000.0, [0.0; 3], 2.0);
    let p = camera.covariant(&camera.ray(&[0.99, 0.1, 0.05]));
    let path = null_path(&st, camera.x, p, &ts, 8);
    let csv = path.csv();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), COLUMNS.join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), path.rows.len());
    assert_eq!(rows.len(), 1 + 8 * path.traced.steps as usize);
    for (a, b) in rows.iter().zip(&path.rows) {
        assert_eq!(a.as_slice(), b.as_slice());
    }
    let (shape, data) = renderer::npy::decode(&path.npy()).unwrap();
    assert_eq!(shape, [path.rows.len(), 9]);
    assert_eq!(
        data,
        path.rows.iter().flatten().copied().collect::<Vec<_>>()
    );
}
