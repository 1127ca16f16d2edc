//! Several and moving holes against independent truth: holes at one place add up to one hole;
//! a uniformly moving hole casts the exact Schwarzschild shadow of its rest frame; rays that
//! fall toward two holes stop at the horizon of their sum, not at either hole's own.
use kernels::schwarzschild_ks::{SchwarzschildKs, SchwarzschildKsParams};
use kernels::Spacetime;
use renderer::holes::{superposition, HoleKernel, PairKernel};
use renderer::scene::BlackHole;
use renderer::trace::{trace, TraceSettings};
use renderer::{pixel_direction, render_scene, Camera, Fate, RenderOptions, Scene, Sky};

fn scene(toml: &str) -> Scene {
    Scene::from_toml(toml).unwrap()
}

const IMAGE: &str = "[image]\nwidth = 48\nheight = 36\nfov_deg = 50.0\n";

#[test]
fn holes_at_one_place_with_one_spin_parameter_render_as_one_hole() {
    // a = spin M = 0.3 for both: spins 0.75 and 0.5 of masses 0.4 and 0.6; the sum is Kerr with
    // M = 1, a = 0.3 (spin 0.3), as the Kerr-Schild terms add.
    let camera = "[camera]\nposition = [0.0, -25.0, 6.0]\n";
    let two = scene(&format!(
        "{IMAGE}{camera}[[black_hole]]\nmass = 0.4\nspin = 0.75\nposition = [1.0, 2.0, 0.0]\n\
         [[black_hole]]\nmass = 0.6\nspin = 0.5\nposition = [1.0, 2.0, 0.0]\n"
    ));
    let one = scene(&format!(
        "{IMAGE}{camera}[[black_hole]]\nmass = 1.0\nspin = 0.3\nposition = [1.0, 2.0, 0.0]\n"
    ));
    let opts = RenderOptions::default();
    // Plain, and with the intensity effect (the pair kernel has the Riemann tensor too).
    for intensity in [false, true] {
        let (mut two, mut one) = (two.clone(), one.clone());
        two.effects.intensity = intensity;
        one.effects.intensity = intensity;
        same_render(&two, &one, &opts);
    }
}

fn same_render(two: &Scene, one: &Scene, opts: &RenderOptions) {
    let a = render_scene(two, &Sky::Procedural, opts).unwrap();
    let b = render_scene(one, &Sky::Procedural, opts).unwrap();
    assert_eq!(a.summary.kernels, ["kerr_pair"]);
    assert_eq!(b.summary.kernels, ["kerr"]);
    assert!(b.summary.captured > 100 && b.summary.escaped > 100);
    assert_eq!(a.summary.nan, 0);
    assert_eq!(
        a.summary.riemann_evaluations > 0,
        two.effects.intensity,
        "{:?}",
        a.summary
    );
    let (mut fates_differ, mut worst) = (0, 0.0f64);
    for (ra, rb) in a.rays.iter().zip(&b.rays) {
        if ra.fate != rb.fate {
            fates_differ += 1;
            continue;
        }
        if let (Some(da), Some(db)) = (ra.direction, rb.direction) {
            let d = (0..3).map(|i| (da[i] - db[i]).powi(2)).sum::<f64>().sqrt();
            worst = worst.max(d);
        }
    }
    // The two traces differ by rounding in the right-hand side only.
    assert_eq!(fates_differ, 0);
    assert!(worst < 1e-6, "escape directions differ by {worst:e}");
    let differ = a
        .image
        .pixels()
        .zip(b.image.pixels())
        .filter(|(p, q)| p != q)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ");
}

/// The Lorentz boost `Λ^a_b` to the frame moving with velocity `v`, applied to `x`.
fn boost(v: &[f64; 3], x: &[f64; 4]) -> [f64; 4] {
    let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let g = 1.0 / (1.0 - v2).sqrt();
    let vx = v[0] * x[1] + v[1] * x[2] + v[2] * x[3];
    let t = g * (x[0] - vx);
    let c = (g - 1.0) / v2 * vx - g * x[0];
    [t, x[1] + c * v[0], x[2] + c * v[1], x[3] + c * v[2]]
}

/// A covector `p_a` in the frame moving with `v`: `p'_b = p_a (Λ^-1)^a_b`, and `Λ^-1` is the
/// boost with `-v`, whose matrix is symmetric, so the components transform like those of a
/// vector under the boost with `-v`, the time component with the opposite sign twice.
fn boost_covector(v: &[f64; 3], p: &[f64; 4]) -> [f64; 4] {
    // Raise with η, boost the vector, lower with η.
    let up = [-p[0], p[1], p[2], p[3]];
    let b = boost(v, &up);
    [-b[0], b[1], b[2], b[3]]
}

#[test]
fn a_moving_hole_casts_its_rest_frame_shadow() {
    let m = 1.0;
    let b_crit = 27f64.sqrt() * m;
    for (v, p0) in [
        ([0.0, 0.5, 0.0], [0.0, 15.0, 0.0]),
        ([0.0, 0.9, 0.0], [0.0, 27.0, 0.0]),
        ([0.3, -0.6, 0.5], [-10.0, -14.0, 14.0]),
    ] {
        let s = scene(&format!(
            "[image]\nwidth = 64\nheight = 48\nfov_deg = 70.0\n\
             [camera]\nposition = [30.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [[black_hole]]\nmass = {m}\nposition = {p0:?}\nvelocity = {v:?}\n"
        ));
        let out = render_scene(&s, &Sky::Procedural, &RenderOptions::default()).unwrap();
        assert_eq!(out.summary.kernels, ["schwarzschild_moving"]);
        let HoleKernel::SchwarzschildMoving(kernel) = HoleKernel::of(&s.black_holes[0]) else {
            panic!("a moving spinless hole has the schwarzschild_moving kernel");
        };
        let camera = Camera::new(&kernel, &s.camera).unwrap();
        let rest = SchwarzschildKs {
            params: SchwarzschildKsParams { M: m },
        };
        // The camera event in the rest frame of the hole, whose worldline is p0 + v t.
        let rel = [
            camera.x[0],
            camera.x[1] - p0[0],
            camera.x[2] - p0[1],
            camera.x[3] - p0[2],
        ];
        let xr = boost(&v, &rel);
        let r = (xr[1] * xr[1] + xr[2] * xr[2] + xr[3] * xr[3]).sqrt();
        assert!(
            r > 3.5 * m,
            "the camera is outside the photon sphere: r = {r}"
        );
        let (mut captured, mut near_edge, mut checked) = (0, 0, 0);
        for j in 0..s.image.height {
            for i in 0..s.image.width {
                let k = camera.ray(&pixel_direction(&s.image, i, j));
                let pr = boost_covector(&v, &camera.covariant(&k));
                // Static Schwarzschild: E = -p_t, L = |x × p| (the rotations' Killing vectors
                // in Kerr-Schild Cartesian coordinates), captured iff b = L/E < 3√3 M and
                // the backward ray heads inward.
                let e = -pr[0];
                let l = [
                    xr[2] * pr[3] - xr[3] * pr[2],
                    xr[3] * pr[1] - xr[1] * pr[3],
                    xr[1] * pr[2] - xr[2] * pr[1],
                ];
                let b = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt() / e.abs();
                let (dx, _) = rest.hamiltonian_rhs(&xr, &pr);
                let inward = xr[1] * dx[1] + xr[2] * dx[2] + xr[3] * dx[3] < 0.0;
                let exact = inward && b < b_crit;
                let fate = out.ray(i, j).fate;
                assert_ne!(fate, Fate::Undecided);
                if (b / b_crit - 1.0).abs() < 1e-4 {
                    near_edge += 1;
                    continue;
                }
                checked += 1;
                captured += usize::from(exact);
                assert_eq!(
                    fate == Fate::Captured,
                    exact,
                    "v = {v:?}, pixel ({i}, {j}): b/b_c = {}, rendered {fate:?}",
                    b / b_crit
                );
            }
        }
        assert!(
            captured > 50 && checked - captured > 50,
            "{captured} of {checked}"
        );
        assert!(near_edge < 10, "{near_edge} pixels on the edge");
    }
}

#[test]
fn rays_toward_two_holes_stop_at_the_horizon_of_their_sum() {
    // Two mass-3 holes at z = ±20. On the axis beyond the upper hole both Kerr-Schild
    // covectors are (1, 0, 0, 1), so the sum is one term with H = H1 + H2 there and its
    // horizon is where 2 (H1 + H2) = 1: 6/d + 6/(40 + d) = 1 at distance d from the upper
    // hole, d = sqrt(436) - 14 = 6.881, not the isolated hole's 6.
    let holes = [
        BlackHole::at_rest(3.0, 0.0, [0.0, 0.0, 20.0]),
        BlackHole::at_rest(3.0, 0.0, [0.0, 0.0, -20.0]),
    ];
    let sum = superposition(&holes);
    let d = 436f64.sqrt() - 14.0;
    // The same horizon as the root of g^zz on the axis, from the metric inverted directly.
    let gzz = |z: f64| {
        let g = sum.metric(&[0.0, 0.0, 0.0, z]);
        // g^zz of the (t, z) block: g_tt / det (the other coordinates decouple on the axis).
        g[0][0] / (g[0][0] * g[3][3] - g[0][3] * g[0][3])
    };
    assert!(gzz(20.0 + d - 1e-9) < 0.0 && gzz(20.0 + d + 1e-9) > 0.0);
    let mut s = Scene::builtin();
    s.image.width = 1;
    s.image.height = 1;
    s.camera.position = [0.0, 0.0, 100.0];
    s.camera.look_at = [0.0, 0.0, 0.0];
    s.camera.up = [1.0, 0.0, 0.0];
    s.black_holes = holes.to_vec();
    // The sum of the two holes' kernels, and the pair kernel `render_scene` traces them with.
    let pair = match PairKernel::of(&holes[0], &holes[1]) {
        Some(PairKernel::Schwarzschild(k)) => k,
        other => panic!("{other:?}"),
    };
    let (centre, radius) = s.escape_sphere();
    let settings = TraceSettings::new(1e-9, 100_000, radius, centre, 6.0);
    for (spacetime, offset) in [&sum as &dyn Spacetime, &pair]
        .into_iter()
        .flat_map(|st| [0.0, 1e-3, 3e-3].map(|o| (st, o)))
    {
        // Straight down the axis, and a little off it.
        let camera = Camera::new(&spacetime, &s.camera).unwrap();
        let mut n = pixel_direction(&s.image, 0, 0);
        n[1] += offset;
        let k = camera.ray(&n);
        let t = trace(&spacetime, camera.x, camera.covariant(&k), &settings);
        assert_eq!(t.fate, Fate::Captured, "offset {offset}");
        let [_, x, y, z] = t.end;
        let rho = ((x * x + y * y).sqrt()).max(0.0);
        let from_hole = (rho * rho + (z - 20.0).powi(2)).sqrt();
        // Frozen just outside: |dt/dλ| ∝ 1/(1 - 2H) has grown by the freeze factor 1000,
        // where 1 - 2H ≈ 2e-3, a few thousandths of d (the isolated horizon is 0.88 inside).
        assert!(
            from_hole > d && from_hole < 1.005 * d,
            "offset {offset}: stopped {from_hole} from the hole, horizon at {d}"
        );
    }
}

#[test]
fn captured_rays_are_counted_by_the_hole_that_took_them() {
    // Two holes side by side, the lighter one moving: each shadow's rays end at its own hole,
    // where that hole was when the light passed.
    let s = scene(
        "[image]\nwidth = 64\nheight = 32\nfov_deg = 60.0\n\
         [camera]\nposition = [0.0, 0.0, 40.0]\nup = [0.0, 1.0, 0.0]\n\
         [[black_hole]]\nmass = 2.0\nposition = [-10.0, 0.0, 0.0]\n\
         [[black_hole]]\nmass = 1.0\nposition = [10.0, 15.0, 0.0]\nvelocity = [0.0, 0.5, 0.0]\n",
    );
    let out = render_scene(&s, &Sky::Procedural, &RenderOptions::default()).unwrap();
    assert_eq!(
        out.summary.kernels,
        ["schwarzschild_ks", "schwarzschild_moving"]
    );
    let by = &out.summary.captured_by_hole;
    assert_eq!(by.iter().sum::<u64>(), out.summary.captured);
    assert!(by[0] > 2 * by[1] && by[1] > 10, "{by:?}");
    for r in out.rays.iter().filter(|r| r.fate == Fate::Captured) {
        let [t, x, y, z] = r.end;
        let near = |h: &BlackHole| {
            let c = h.position_at(t);
            ((x - c[0]).powi(2) + (y - c[1]).powi(2) + (z - c[2]).powi(2)).sqrt()
        };
        // Frozen just outside the horizon of the sum, a few tenths of a mass beyond 2 M; the
        // moving hole's horizon is contracted along its motion to 2 M / γ = 1.73 M. In units
        // of half the heavier hole's mass:
        let d = near(&s.black_holes[0]).min(near(&s.black_holes[1]) * 2.0);
        assert!(d > 3.4 && d < 5.0, "ended {d} from the nearest hole");
    }
}
