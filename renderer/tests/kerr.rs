//! Kerr rays (the generated `kernels::kerr`, spin 0.9): conserved quantities, the null constraint, escape-sphere
//! crossings, stable fates across tolerances, and the NaN / undecided fates.

use kernels::kerr::{Kerr, KerrParams};
use kernels::minkowski::Minkowski;
use renderer::geometry::{hamiltonian, Shifted};
use renderer::scene::{BlackHole, CameraSettings, ImageSettings, Projection};
use renderer::trace::{trace, TraceSettings};
use renderer::{pixel_direction, render, Camera, Fate, RenderOptions, Scene, Sky, Spacetime};

const KERR: Kerr = Kerr {
    params: KerrParams { M: 1.0, a: 0.9 },
};

fn settings(tolerance: f64, escape_radius: f64) -> TraceSettings {
    TraceSettings::new(tolerance, 100_000, escape_radius, [0.0; 3], 1.0)
}

/// Photons from a camera at (25, 0, 6) aimed over a fan of directions around the hole.
fn fan(kerr: &Kerr) -> Vec<([f64; 4], [f64; 4])> {
    let cam = Camera::new(
        kerr,
        &CameraSettings {
            position: [25.0, 0.0, 6.0],
            ..CameraSettings::default()
        },
    )
    .unwrap();
    let mut out = Vec::new();
    for k in 0..24 {
        let a = k as f64 / 24.0 * std::f64::consts::TAU;
        for s in [0.08, 0.2, 0.35, 0.6, 1.2] {
            let n = [1.0, s * a.cos(), s * a.sin()];
            let len = (1.0 + s * s).sqrt();
            let k = cam.ray(&n.map(|c| c / len));
            out.push((cam.x, cam.covariant(&k)));
        }
    }
    out
}

#[test]
fn conserved_quantities_along_kerr_rays() {
    let kerr = KERR;
    let tol = 1e-8;
    let (mut escaped, mut captured) = (0, 0);
    for (x0, p0) in fan(&kerr) {
        assert!(
            hamiltonian(&kerr, &x0, &p0).abs() < 1e-14,
            "the initial momentum is null"
        );
        let t = trace(&kerr, x0, p0, &settings(tol, 1000.0));
        assert!(
            t.max_constraint < 1e3 * tol,
            "null constraint {} (fate {:?})",
            t.max_constraint,
            t.fate
        );
        match t.fate {
            Fate::Escaped => {
                escaped += 1;
                let c = t.crossing.unwrap();
                // E = -p_t of the arriving photon = +p_t of the backward-traced one; conserved
                // because the metric does not depend on t.
                let e0 = p0[0];
                assert!(e0 > 0.0);
                assert!((c.p[0] - e0).abs() <= 1e-14 * e0);
                // L_z = x p_y - y p_x: the metric is axisymmetric about z.
                let lz0 = x0[1] * p0[2] - x0[2] * p0[1];
                let lz = c.x[1] * c.p[2] - c.x[2] * c.p[1];
                assert!(
                    (lz - lz0).abs() < 1e3 * tol * (e0 + lz0.abs()),
                    "L_z {lz0} -> {lz}"
                );
                // H at the crossing, directly from the metric.
                assert!(hamiltonian(&kerr, &c.x, &c.p).abs() < 1e3 * tol * e0 * e0);
                let r = (c.x[1].powi(2) + c.x[2].powi(2) + c.x[3].powi(2)).sqrt();
                assert!((r - 1000.0).abs() < 1e-9 * 1000.0, "crossing at r = {r}");
            }
            Fate::Captured => captured += 1,
            f => panic!("unexpected fate {f:?}"),
        }
    }
    assert!(
        escaped > 20 && captured > 10,
        "the fan should hit and miss: {escaped} escaped, {captured} captured"
    );
}

/// In flat space the ray is a straight line, so the escape crossing is known exactly. The
/// integrator takes long steps (growing by up to 10x), so the crossing falls well inside a step.
#[test]
fn escape_crossing_matches_straight_line() {
    for (x0, dir, centre) in [
        ([0.0, 1.0, 2.0, -3.0], [0.3, -0.8, 0.52f64], [0.0, 0.0, 0.0]),
        ([5.0, -7.0, 0.5, 1.0], [-1.0, 0.1, 0.0], [2.0, 1.0, -1.0]),
    ] {
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let d = dir.map(|c| c / n);
        // Backward-traced photon: p_a = eta_ab k^b with k = (-1, d).
        let p0 = [1.0, d[0], d[1], d[2]];
        let radius = 137.0;
        let s = TraceSettings {
            centre,
            ..settings(1e-8, radius)
        };
        let t = trace(&Minkowski::default(), x0, p0, &s);
        assert_eq!(t.fate, Fate::Escaped);
        let c = t.crossing.unwrap();
        // Exact: |x0 + s d - centre| = R.
        let q = [x0[1] - centre[0], x0[2] - centre[1], x0[3] - centre[2]];
        let b = q[0] * d[0] + q[1] * d[1] + q[2] * d[2];
        let cc = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - radius * radius;
        let lam = -b + (b * b - cc).sqrt();
        for i in 0..3 {
            assert!(
                (c.x[i + 1] - (x0[i + 1] + lam * d[i])).abs() < 1e-9 * radius,
                "crossing {:?}",
                c.x
            );
            assert!((c.direction()[i] - d[i]).abs() < 1e-12);
        }
        assert!((c.x[0] - (x0[0] - lam)).abs() < 1e-9 * radius);
        assert!(t.steps < 20, "flat rays need few steps, took {}", t.steps);
    }
}

/// The crossing is found on the dense output, so it does not depend on where the steps fall:
/// tolerances 1e-7 and 1e-11 agree on the sky direction to about the looser tolerance.
#[test]
fn escape_direction_is_smooth_in_tolerance() {
    let kerr = KERR;
    let mut checked = 0;
    for (x0, p0) in fan(&kerr).into_iter().step_by(3) {
        let a = trace(&kerr, x0, p0, &settings(1e-7, 500.0));
        let b = trace(&kerr, x0, p0, &settings(1e-11, 500.0));
        if let (Some(ca), Some(cb)) = (a.crossing, b.crossing) {
            checked += 1;
            let (da, db) = (ca.direction(), cb.direction());
            let err = (0..3).map(|i| (da[i] - db[i]).abs()).fold(0.0, f64::max);
            assert!(err < 1e-4, "directions differ by {err}");
            let pos = (1..4)
                .map(|i| (ca.x[i] - cb.x[i]).abs())
                .fold(0.0, f64::max);
            assert!(pos < 1e-4 * 500.0, "crossings differ by {pos}");
        }
    }
    assert!(checked > 10);
}

fn small_kerr_scene(tolerance: f64, n: u32) -> Scene {
    let mut scene = Scene {
        image: ImageSettings {
            width: n,
            height: n,
            projection: Projection::Pinhole,
            fov_deg: 45.0,
        },
        camera: CameraSettings {
            position: [20.0, 0.0, 3.0],
            ..CameraSettings::default()
        },
        black_holes: vec![BlackHole::at_rest(1.0, 0.9, [0.0; 3])],
        ..Scene::default()
    };
    scene.integrator.tolerance = tolerance;
    scene
}

#[test]
fn fates_are_stable_across_tolerances() {
    let n = 28;
    let kerr = KERR;
    let loose = render(
        &kerr,
        &small_kerr_scene(1e-6, n),
        &Sky::Procedural,
        &RenderOptions::default(),
    )
    .unwrap();
    let tight = render(
        &kerr,
        &small_kerr_scene(1e-10, n),
        &Sky::Procedural,
        &RenderOptions::default(),
    )
    .unwrap();
    let fate = |o: &renderer::RenderOutput, i: i64, j: i64| {
        (i >= 0 && j >= 0 && i < n as i64 && j < n as i64).then(|| o.ray(i as u32, j as u32).fate)
    };
    let near_edge = |i: i64, j: i64| {
        let mine = fate(&tight, i, j);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| fate(&tight, i + di, j + dj).is_some_and(|f| Some(f) != mine))
        })
    };
    let (mut same, mut edge) = (0, 0);
    for j in 0..n as i64 {
        for i in 0..n as i64 {
            let (a, b) = (fate(&loose, i, j).unwrap(), fate(&tight, i, j).unwrap());
            assert!(b == Fate::Escaped || b == Fate::Captured, "{b:?}");
            if near_edge(i, j) {
                edge += 1;
            } else {
                assert_eq!(
                    a, b,
                    "pixel ({i}, {j}) away from the shadow edge changed fate"
                );
                same += 1;
            }
        }
    }
    assert!(
        tight.summary.captured > 30 && same > edge,
        "captured {}, edge {edge}",
        tight.summary.captured
    );
    assert!(tight.summary.steps_mean > loose.summary.steps_mean);
}

/// A spacetime that is flat but turns to NaN beyond radius 8: every ray goes NaN.
struct Poisoned;
impl Spacetime for Poisoned {
    fn metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        Minkowski::default().metric(x)
    }
    fn inverse_metric(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        Minkowski::default().inverse_metric(x)
    }
    fn metric_derivatives(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        Minkowski::default().metric_derivatives(x)
    }
    fn christoffel(&self, x: &[f64; 4]) -> [[[f64; 4]; 4]; 4] {
        Minkowski::default().christoffel(x)
    }
    fn geodesic_acceleration(&self, x: &[f64; 4], k: &[f64; 4]) -> [f64; 4] {
        Minkowski::default().geodesic_acceleration(x, k)
    }
    fn geodesic_deviation(&self, x: &[f64; 4], k: &[f64; 4], j: &[f64; 4]) -> [f64; 4] {
        Minkowski::default().geodesic_deviation(x, k, j)
    }
    fn hamiltonian_rhs(&self, x: &[f64; 4], p: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let (dx, mut dp) = Minkowski::default().hamiltonian_rhs(x, p);
        if x[1] * x[1] + x[2] * x[2] + x[3] * x[3] > 64.0 {
            dp[1] = f64::NAN;
        }
        (dx, dp)
    }
    fn is_captured(&self, _x: &[f64; 4]) -> bool {
        false
    }
}

#[test]
fn nan_and_undecided_rays_are_marked() {
    let mut scene = small_kerr_scene(1e-8, 4);
    scene.camera.position = [5.0, 0.0, 0.0];
    let out = render(
        &Poisoned,
        &scene,
        &Sky::Procedural,
        &RenderOptions::default(),
    )
    .unwrap();
    assert_eq!(out.summary.nan, 16, "{:?}", out.summary);
    assert!(out.image.pixels().all(|p| p.0 == renderer::NAN_COLOUR));
    assert!(out
        .rays
        .iter()
        .all(|r| r.fate.code() == 3 && r.theta.is_nan()));

    let kerr = KERR;
    let mut scene = small_kerr_scene(1e-8, 4);
    scene.integrator.max_steps = 3;
    let out = render(&kerr, &scene, &Sky::Procedural, &RenderOptions::default()).unwrap();
    assert_eq!(out.summary.undecided, 16);
    assert_eq!(out.summary.steps_max, 3);
    assert!(out
        .image
        .pixels()
        .all(|p| p.0 == renderer::UNDECIDED_COLOUR));
}

#[test]
fn hole_position_translates_the_picture() {
    // Moving hole and camera together changes no sky direction (the sky is at infinity).
    let kerr = KERR;
    let base = small_kerr_scene(1e-8, 6);
    let mut moved = base.clone();
    let shift = [3.0, -40.0, 7.0];
    moved.black_holes[0].position = Some(shift);
    for (k, s) in shift.iter().enumerate() {
        moved.camera.position[k] += s;
        moved.camera.look_at[k] += s;
    }
    let a = render(&kerr, &base, &Sky::Procedural, &RenderOptions::default()).unwrap();
    let b = render(&kerr, &moved, &Sky::Procedural, &RenderOptions::default()).unwrap();
    for (ra, rb) in a.rays.iter().zip(&b.rays) {
        assert_eq!(ra.fate, rb.fate);
        if ra.fate == Fate::Escaped {
            // The error scale tol (1 + |y_i|) depends on the coordinates' size, so the steps
            // differ and the directions agree to about the tolerance, not to rounding.
            assert!((ra.theta - rb.theta).abs() < 1e-6 && (ra.phi - rb.phi).abs() < 1e-6);
        }
    }
    // Shifted is what render uses internally.
    let s = Shifted {
        inner: &kerr,
        offset: shift,
    };
    assert_eq!(
        s.metric(&[0.0, 13.0, -40.0, 7.0]),
        kerr.metric(&[0.0, 10.0, 0.0, 0.0])
    );
    let _ = pixel_direction(&base.image, 0, 0);
}

/// Lanes share nothing, and the four-lane kernel and the AVX2 build of the loop compute the same
/// numbers: tracing rays four at a time (`trace_many`: the four-lane kernel, AVX2 where
/// available; `trace_lanes` with 4 and 8 lanes: the four-lane kernel, baseline build; 2 lanes:
/// the scalar kernel) gives bit for bit what tracing them one by one with the scalar kernel and
/// the baseline build gives. The fan's 120 rays of unequal lengths leave lanes idle towards the
/// end, so the four-lane kernel also runs with idle lanes fed copies.
#[test]
fn lanes_and_instruction_sets_agree_bitwise() {
    use renderer::trace::{trace_lanes, trace_many, Traced};
    let rays = fan(&KERR);
    let s = settings(1e-8, 1000.0);
    let mut one = vec![None; rays.len()];
    trace_lanes::<_, 1>(&KERR, &rays, &s, |i, t| one[i] = Some(t));
    type Sink<'a> = &'a mut dyn FnMut(usize, Traced);
    let lanes = |run: &dyn Fn(Sink)| {
        let mut out = vec![None; rays.len()];
        run(&mut |i, t| out[i] = Some(t));
        out.into_iter().map(Option::unwrap).collect::<Vec<_>>()
    };
    let runs = [
        trace_many(&KERR, &rays, &s),
        lanes(&|sink| trace_lanes::<_, 2>(&KERR, &rays, &s, sink)),
        lanes(&|sink| trace_lanes::<_, 4>(&KERR, &rays, &s, sink)),
        lanes(&|sink| trace_lanes::<_, 8>(&KERR, &rays, &s, sink)),
    ];
    for (a, b) in runs.iter().flatten().zip(one.iter().cycle()) {
        let b = b.unwrap();
        assert_eq!(
            (a.fate, a.steps, a.rhs_evaluations),
            (b.fate, b.steps, b.rhs_evaluations)
        );
        assert_eq!(a.max_constraint.to_bits(), b.max_constraint.to_bits());
        if let (Some(ca), Some(cb)) = (a.crossing, b.crossing) {
            for i in 0..4 {
                assert_eq!(ca.x[i].to_bits(), cb.x[i].to_bits());
                assert_eq!(ca.velocity[i].to_bits(), cb.velocity[i].to_bits());
            }
        }
    }
}
