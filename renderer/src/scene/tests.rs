//! Tests of the scene format: parsing, defaults, validation, worldlines and the escape sphere.

use super::*;

#[test]
fn empty_scene_is_the_documented_defaults() {
    let s = Scene::from_toml("").unwrap();
    assert_eq!(s, Scene::default());
    assert_eq!(
        (s.image.width, s.image.height, s.image.fov_deg),
        (512, 512, 90.0)
    );
    assert_eq!(s.integrator.tolerance, 1e-8);
    assert_eq!(s.integrator.max_steps, 100_000);
    assert!(s.black_holes.is_empty());
    s.validate().unwrap();
}

#[test]
fn full_scene_parses() {
    let s = Scene::from_toml(
        r#"
        [image]
        width = 64
        height = 32
        projection = "equirectangular"
        fov_deg = 70.0
        [camera]
        position = [0.0, 50.0, 5.0]
        look_at = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, 1.0]
        velocity = [0.1, 0.0, 0.0]
        frame = "normal"
        [[black_hole]]
        mass = 2.0
        spin = 0.5
        position = [1.0, 0.0, 0.0]
        [sky]
        image = "sky.png"
        [integrator]
        tolerance = 1e-7
        max_steps = 5000
        escape_radius = 800.0
        [effects]
        redshift = true
        intensity = false
        "#,
    )
    .unwrap();
    assert_eq!(s.image.projection, Projection::Equirectangular);
    assert_eq!(s.camera.frame, Frame::Normal);
    assert_eq!(
        s.black_holes[0],
        BlackHole::at_rest(2.0, 0.5, [1.0, 0.0, 0.0])
    );
    assert_eq!(s.escape_radius(), 800.0);
    assert_eq!(s.effect_names(), vec!["redshift"]);
    s.validate().unwrap();
}

#[test]
fn integers_are_accepted_for_numbers() {
    let s =
        Scene::from_toml("[camera]\nposition = [1, 2, 50]\n[[black_hole]]\nmass = 5\n").unwrap();
    assert_eq!(s.camera.position, [1.0, 2.0, 50.0]);
    assert_eq!(s.black_holes[0].mass, 5.0);
}

#[test]
fn default_escape_radius() {
    let mut s = Scene::builtin();
    assert_eq!(s.escape_radius(), 1000.0);
    s.black_holes[0].mass = 0.01;
    s.camera.position = [0.0, 300.0, 0.0];
    assert_eq!(s.escape_radius(), 3000.0);
}

#[test]
fn typos_are_reported() {
    let e = Scene::from_toml("[image]\nwidht = 3\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("widht"), "{e}");
    let e = Scene::from_toml("[camera]\nframe = \"still\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("frame") && e.contains("static"), "{e}");
}

/// The first failing check of the values (not of what is supported): field and message.
fn value_error(s: &Scene) -> (String, String) {
    match s.check_values() {
        Err(e @ SceneError::Invalid { .. }) => {
            let SceneError::Invalid { field, .. } = &e else {
                unreachable!()
            };
            (field.clone(), e.to_string())
        }
        other => panic!("expected an invalid value, got {other:?}"),
    }
}

fn hole_scene(extra: &str) -> Scene {
    Scene::from_toml(&format!("[[black_hole]]\nmass = 1.0\n{extra}\n")).unwrap()
}

#[test]
fn moving_hole_fields_parse() {
    let s = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 80.0, 0.0]
        time = -12.5
        [[black_hole]]
        mass = 1.0
        spin = 0.3
        spin_axis = [0.0, 1.0, 1.0]
        position = [1.0, 2.0, 3.0]
        velocity = [0.1, 0.0, -0.2]
        [[black_hole]]
        mass = 0.5
        orbit = { center = [1.0, 0.0, 0.0], radius = 5.0, omega = 0.0316, phase_deg = 30.0, axis = [0.0, 0.0, 2.0] }
        [[black_hole]]
        [black_hole.orbit]
        radius = 2.0
        omega = -0.1
        "#,
    )
    .unwrap();
    assert_eq!(s.camera.time, -12.5);
    let [a, b, c] = &s.black_holes[..] else {
        panic!("three holes")
    };
    assert_eq!(a.spin_axis, [0.0, 1.0, 1.0]);
    let h = 0.5f64.sqrt();
    assert!((a.spin_direction()[1] - h).abs() < 1e-15 && (a.spin_direction()[2] - h).abs() < 1e-15);
    assert_eq!(a.position, Some([1.0, 2.0, 3.0]));
    assert_eq!(a.velocity, Some([0.1, 0.0, -0.2]));
    assert_eq!(a.position_at(10.0), [2.0, 2.0, 1.0]);
    assert_eq!(
        b.orbit,
        Some(Orbit {
            center: [1.0, 0.0, 0.0],
            radius: 5.0,
            omega: 0.0316,
            phase_deg: 30.0,
            axis: [0.0, 0.0, 2.0],
        })
    );
    let p = b.position_at(0.0);
    let (c30, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    assert!((p[0] - (1.0 + 5.0 * c30)).abs() < 1e-14 && (p[1] - 5.0 * s30).abs() < 1e-14);
    assert_eq!(
        c.orbit,
        Some(Orbit {
            radius: 2.0,
            omega: -0.1,
            ..Orbit::default()
        })
    );
    assert_eq!(c.position_at(0.0), [2.0, 0.0, 0.0]);
    assert_eq!(c.spin_axis, [0.0, 0.0, 1.0]);
    s.validate().unwrap();
    // A hole with nothing given is at rest at the origin.
    let bh = BlackHole::default();
    assert_eq!(bh.motion(), Motion::Rest { position: [0.0; 3] });
    assert_eq!(bh.position_at(1e6), [0.0; 3]);
    // Round trip through TOML keeps which fields were given.
    let text = toml::to_string(&s).unwrap();
    assert_eq!(Scene::from_toml(&text).unwrap(), s, "{text}");
    let text = toml::to_string(&Scene::builtin()).unwrap();
    assert_eq!(Scene::from_toml(&text).unwrap(), Scene::builtin(), "{text}");
}

#[test]
fn orbit_needs_radius_and_omega() {
    for (toml, missing) in [
        ("orbit = { omega = 0.1 }", "radius"),
        ("orbit = { radius = 3.0 }", "omega"),
    ] {
        let e = Scene::from_toml(&format!("[[black_hole]]\n{toml}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(missing), "{e}");
    }
    let e = Scene::from_toml("[[black_hole]]\norbit = { radius = 3.0, omega = 0.1, phase = 2 }\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("phase"), "{e}");
}

#[test]
fn camera_time_must_be_finite() {
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = Scene::builtin();
        s.camera.time = t;
        let (field, e) = value_error(&s);
        assert_eq!(field, "camera.time", "{e}");
        assert!(e.contains("finite"), "{e}");
    }
    let s = Scene::from_toml("[camera]\ntime = -inf\n").unwrap();
    assert_eq!(value_error(&s).0, "camera.time");
    let mut s = Scene::builtin();
    s.camera.time = -1e9;
    s.check_values().unwrap();
}

#[test]
fn spin_axis_must_be_a_direction() {
    for axis in ["[0.0, 0.0, 0.0]", "[0.0, nan, 1.0]", "[inf, 0.0, 0.0]"] {
        let s = hole_scene(&format!("spin = 0.5\nspin_axis = {axis}"));
        let (field, e) = value_error(&s);
        assert_eq!(field, "black_hole[0].spin_axis", "{e}");
        assert!(e.contains("nonzero direction"), "{e}");
    }
    // Normalised by the code: any length along +z is +z and renders.
    let s = hole_scene("spin = 0.5\nspin_axis = [0.0, 0.0, 2.5]");
    assert_eq!(s.black_holes[0].spin_direction(), [0.0, 0.0, 1.0]);
    s.validate().unwrap();
    let s = hole_scene("spin = 0.5\nspin_axis = [1e-300, 0.0, -0.0]");
    assert_eq!(s.black_holes[0].spin_direction(), [1.0, 0.0, 0.0]);
    s.check_values().unwrap();
}

#[test]
fn hole_velocity_is_below_light() {
    for v in ["[1.0, 0.0, 0.0]", "[0.6, 0.8, 0.0]", "[0.0, 0.0, -3.0]"] {
        let s = hole_scene(&format!("velocity = {v}"));
        let (field, e) = value_error(&s);
        assert_eq!(field, "black_hole[0].velocity", "{e}");
        assert!(e.contains("speed below 1"), "{e}");
    }
    let s = hole_scene("velocity = [nan, 0.0, 0.0]");
    let (field, e) = value_error(&s);
    assert_eq!(field, "black_hole[0].velocity", "{e}");
    assert!(e.contains("finite"), "{e}");
    let s = hole_scene("velocity = [0.6, 0.79, 0.0]");
    s.check_values().unwrap();
    let s = hole_scene("position = [0.0, inf, 0.0]");
    assert_eq!(value_error(&s).0, "black_hole[0].position");
}

#[test]
fn orbit_excludes_position_and_velocity() {
    let orbit = "orbit = { radius = 5.0, omega = 0.01 }";
    for (given, field) in [
        ("position = [0.0, 0.0, 0.0]", "black_hole[0].position"),
        ("position = [3.0, 0.0, 0.0]", "black_hole[0].position"),
        ("velocity = [0.0, 0.0, 0.0]", "black_hole[0].velocity"),
        ("velocity = [0.1, 0.0, 0.0]", "black_hole[0].velocity"),
    ] {
        let s = hole_scene(&format!("{given}\n{orbit}"));
        let (f, e) = value_error(&s);
        assert_eq!(f, field, "{e}");
        assert!(e.contains("with an orbit"), "{e}");
    }
    hole_scene(orbit).check_values().unwrap();
}

#[test]
fn orbit_values_are_checked() {
    for (orbit, field, says) in [
        ("radius = -1.0, omega = 0.01", "radius", ">= 0"),
        ("radius = inf, omega = 0.0", "radius", "finite"),
        ("radius = nan, omega = 0.0", "radius", "finite"),
        ("radius = 5.0, omega = nan", "omega", "finite"),
        ("radius = 5.0, omega = inf", "omega", "finite"),
        ("radius = 5.0, omega = 0.2", "omega", "1 / radius = 0.2"),
        ("radius = 5.0, omega = -0.25", "omega", "below 1"),
        (
            "radius = 5.0, omega = 0.1, axis = [0.0, 0.0, 0.0]",
            "axis",
            "nonzero",
        ),
        (
            "radius = 5.0, omega = 0.1, axis = [nan, 0.0, 1.0]",
            "axis",
            "nonzero",
        ),
        (
            "radius = 5.0, omega = 0.1, center = [0.0, inf, 0.0]",
            "center",
            "finite",
        ),
        (
            "radius = 5.0, omega = 0.1, phase_deg = nan",
            "phase_deg",
            "finite",
        ),
        (
            "radius = 5.0, omega = 0.1, phase_deg = -inf",
            "phase_deg",
            "finite",
        ),
    ] {
        let s = hole_scene(&format!("orbit = {{ {orbit} }}"));
        let (f, e) = value_error(&s);
        assert_eq!(f, format!("black_hole[0].orbit.{field}"), "{orbit}: {e}");
        assert!(e.contains(says), "{orbit}: {e}");
    }
    for ok in [
        "radius = 5.0, omega = 0.1999",
        "radius = 5.0, omega = -0.1999, axis = [1.0, 1.0, 0.0]",
        "radius = 0.0, omega = 1e6",
        "radius = 1e6, omega = 0.0, phase_deg = -720.0",
    ] {
        hole_scene(&format!("orbit = {{ {ok} }}"))
            .check_values()
            .unwrap();
    }
}

#[test]
fn check_supported_rejects_too_many_holes_and_intensity_with_several() {
    // Two holes at rest have a kernel of their own, with the Riemann tensor.
    let mut pair = Scene::from_toml(
        "[[black_hole]]\nmass = 1.0\n[[black_hole]]\nmass = 2.0\nposition = [0.0, 10.0, 0.0]\n",
    )
    .unwrap();
    pair.effects.intensity = true;
    pair.validate().unwrap();
    // One of them moving: the sum of two kernels, first derivatives only.
    let two = Scene::from_toml(
        "[[black_hole]]\nmass = 1.0\n[[black_hole]]\nmass = 2.0\nposition = [0.0, 10.0, 0.0]\n\
         velocity = [0.1, 0.0, 0.0]\n",
    )
    .unwrap();
    two.validate().unwrap();
    let mut lit = two.clone();
    lit.effects.intensity = true;
    lit.check_values().unwrap();
    let e = lit.validate().unwrap_err();
    assert!(
        matches!(&e, SceneError::Unsupported { field, .. } if field == "effects.intensity"),
        "{e}"
    );
    let mut one = hole_scene("velocity = [0.5, 0.0, 0.0]");
    one.effects.intensity = true;
    one.validate().unwrap();
    let mut many = Scene::builtin();
    many.black_holes = (0..=MAX_HOLES)
        .map(|i| BlackHole::at_rest(1.0, 0.0, [0.0, 10.0 * i as f64, 0.0]))
        .collect();
    many.camera.position = [500.0, 0.0, 0.0];
    many.check_values().unwrap();
    let e = many.validate().unwrap_err();
    assert!(
        matches!(&e, SceneError::Invalid { field, allowed, .. }
            if field == "black_hole" && allowed.contains("at most 16")),
        "{e}"
    );
    many.black_holes.pop();
    many.validate().unwrap();
    // Moving, orbiting, tilted holes and later camera times are drawn.
    for extra in [
        "velocity = [0.1, 0.0, 0.0]",
        "orbit = { radius = 5.0, omega = 0.01 }",
        "spin = 0.5\nspin_axis = [0.0, 1.0, 0.0]",
    ] {
        hole_scene(extra).validate().unwrap();
    }
    let mut later = Scene::builtin();
    later.camera.time = 5.0;
    later.validate().unwrap();
}

/// Today's rule for one hole at rest: centre the hole, radius max(1000 M, 10 d).
fn old_escape_sphere(s: &Scene) -> ([f64; 3], f64) {
    let bh = &s.black_holes[0];
    let p = bh.position.unwrap_or([0.0; 3]);
    let c = &s.camera.position;
    let d = norm(&[c[0] - p[0], c[1] - p[1], c[2] - p[2]]);
    (p, (1000.0 * bh.mass).max(10.0 * d))
}

#[test]
fn escape_sphere_of_one_hole_at_rest_is_unchanged() {
    let bits = |(c, r): ([f64; 3], f64)| (c.map(f64::to_bits), r.to_bits());
    for (mass, position, camera) in [
        (1.0, [0.0; 3], [30.0, 0.0, 3.0]),
        (0.01, [0.0, -0.0, 0.0], [0.0, 300.0, 0.0]),
        (3.7, [0.1, -7.3, 1e-3], [123.456, -0.7, 9.0]),
        (1e-3, [-40.0, 3.0, 7.0], [-43.0, 1e3, 1e-9]),
        (0.3, [1.0 / 3.0, 2.0 / 7.0, -5.0 / 11.0], [0.1, 0.2, 0.3]),
    ] {
        let mut s = Scene::builtin();
        s.black_holes[0] = BlackHole::at_rest(mass, 0.5, position);
        s.camera.position = camera;
        assert_eq!(
            bits(s.escape_sphere()),
            bits(old_escape_sphere(&s)),
            "{s:?}"
        );
        assert_eq!(s.escape_radius(), s.escape_sphere().1);
        s.black_holes[0].velocity = Some([0.0; 3]);
        assert_eq!(
            bits(s.escape_sphere()),
            bits(old_escape_sphere(&s)),
            "{s:?}"
        );
        s.black_holes[0].position = None;
        assert_eq!(
            bits(s.escape_sphere()),
            bits(old_escape_sphere(&s)),
            "{s:?}"
        );
    }
    let mut s = Scene::default();
    assert_eq!(s.escape_sphere(), ([0.0; 3], 1000.0));
    s.integrator.escape_radius = Some(77.0);
    assert_eq!(s.escape_sphere(), ([0.0; 3], 77.0));
}

#[test]
fn escape_sphere_centre_is_the_centre_of_mass_at_the_camera_time() {
    let mut s = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 0.0, 400.0]
        up = [0.0, 1.0, 0.0]
        time = 10.0
        [[black_hole]]
        mass = 1.0
        position = [-6.0, 0.0, 0.0]
        [[black_hole]]
        mass = 3.0
        position = [0.0, 2.0, 0.0]
        velocity = [0.2, 0.0, 0.0]
        "#,
    )
    .unwrap();
    // At t = 10 the second hole is at (2, 2, 0): centre (1/4)(-6, 0, 0) + (3/4)(2, 2, 0).
    let (c, r) = s.escape_sphere();
    assert_eq!(c, [0.0, 1.5, 0.0]);
    let d = norm(&[0.0, -1.5, 400.0]);
    assert_eq!(r, (1000.0 * 4.0f64).max(10.0 * d));
    s.check_values().unwrap();
    // A hole on an orbit counts where it is at the camera's time.
    s.black_holes[1].position = None;
    s.black_holes[1].velocity = None;
    s.black_holes[1].orbit = Some(Orbit {
        radius: 4.0,
        omega: std::f64::consts::PI / 20.0,
        ..Orbit::default()
    });
    // A quarter turn at t = 10: (0, 4, 0).
    let (c, _) = s.escape_sphere();
    assert!(
        (c[0] + 1.5).abs() < 1e-15 && (c[1] - 3.0).abs() < 1e-14 && c[2] == 0.0,
        "{c:?}"
    );
}

/// Whether every hole stays strictly inside the escape sphere at every time
/// `camera.time - s`, `0 <= s <= radius + d`, sampled.
fn sphere_holds_the_holes(s: &Scene) -> bool {
    let (centre, r) = s.escape_sphere();
    let d = s.camera_distance(&centre);
    s.black_holes.iter().all(|bh| {
        (0..=10_000).all(|k| {
            let t = s.camera.time - (r + d) * k as f64 / 10_000.0;
            let p = bh.position_at(t);
            norm(&[p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]]) < r
        })
    })
}

#[test]
fn default_escape_radius_holds_moving_holes() {
    let fast = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 50.0, 0.0]
        [[black_hole]]
        mass = 0.1
        velocity = [0.9, 0.0, 0.0]
        "#,
    )
    .unwrap();
    let far_orbit = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 30.0, 0.0]
        time = 3.0
        [[black_hole]]
        mass = 1.0
        [[black_hole]]
        mass = 1e-3
        orbit = { center = [2000.0, 0.0, 0.0], radius = 100.0, omega = 0.005 }
        "#,
    )
    .unwrap();
    let binary = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 0.0, 60.0]
        up = [0.0, 1.0, 0.0]
        [[black_hole]]
        orbit = { radius = 5.0, omega = 0.0316 }
        [[black_hole]]
        orbit = { radius = 5.0, omega = 0.0316, phase_deg = 180.0 }
        "#,
    )
    .unwrap();
    for s in [&fast, &far_orbit, &binary] {
        s.check_values().unwrap();
        assert!(sphere_holds_the_holes(s), "{s:?}");
        // The default passes the check of a given radius.
        let mut given = s.clone();
        given.integrator.escape_radius = Some(s.escape_radius());
        given.check_values().unwrap();
    }
    // Moving holes made the sphere larger than the old rule where they need it: the fast
    // hole needs 1.5 R* with R* the root of |-0.9 * 50 x - 0.9 R x| = ... see min_escape_radius.
    let r_star = Motion::Uniform {
        position: [0.0; 3],
        velocity: [0.9, 0.0, 0.0],
    }
    .min_escape_radius(&[0.0; 3], 0.0, 50.0);
    assert_eq!(
        fast.escape_radius(),
        (100.0f64).max(500.0).max(1.5 * r_star)
    );
    assert!(fast.escape_radius() > 500.0);
    let (c, r) = far_orbit.escape_sphere();
    assert!(r >= 1.5 * (norm(&[2000.0 - c[0], -c[1], -c[2]]) + 100.0));
    // The binary about its centre of mass: 1000 M = 2000 holds it easily.
    assert_eq!(binary.escape_radius(), 2000.0);
}

#[test]
fn given_escape_radius_must_hold_the_worldlines() {
    let mut s = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 50.0, 0.0]
        [[black_hole]]
        mass = 0.1
        velocity = [0.9, 0.0, 0.0]
        "#,
    )
    .unwrap();
    let r_min = Motion::Uniform {
        position: [0.0; 3],
        velocity: [0.9, 0.0, 0.0],
    }
    .min_escape_radius(&[0.0; 3], 0.0, 50.0);
    s.integrator.escape_radius = Some(r_min * 0.999);
    let (field, e) = value_error(&s);
    assert_eq!(field, "integrator.escape_radius", "{e}");
    assert!(e.contains(&format!("expected more than {r_min}")), "{e}");
    assert!(e.contains("black_hole[0]"), "{e}");
    s.integrator.escape_radius = Some(r_min);
    assert_eq!(value_error(&s).0, "integrator.escape_radius");
    s.integrator.escape_radius = Some(r_min * 1.001);
    s.check_values().unwrap();
    assert!(sphere_holds_the_holes(&s));

    // An orbit: |center - centre| + radius. At t = 0 the orbiting hole is at (10, 15, 0),
    // the centre of mass at (0, 7.5, 0), so the smallest radius is 12.5 + 15 = 27.5.
    let mut s = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 0.0, 20.0]
        up = [0.0, 1.0, 0.0]
        [[black_hole]]
        mass = 1.0
        position = [-10.0, 0.0, 0.0]
        [[black_hole]]
        mass = 1.0
        orbit = { center = [10.0, 0.0, 0.0], radius = 15.0, omega = 0.01, phase_deg = 90.0 }
        [integrator]
        escape_radius = 25.0
        "#,
    )
    .unwrap();
    let (field, e) = value_error(&s);
    assert_eq!(field, "integrator.escape_radius", "{e}");
    assert!(
        e.contains("black_hole[1]") && e.contains("more than 27.5,"),
        "{e}"
    );
    s.integrator.escape_radius = Some(27.500001);
    s.check_values().unwrap();
}

#[test]
fn given_escape_radius_is_beyond_every_horizon_and_the_camera() {
    let mut s = Scene::from_toml(
        r#"
        [camera]
        position = [0.0, 0.0, 100.0]
        up = [0.0, 1.0, 0.0]
        [[black_hole]]
        mass = 1.0
        position = [-10.0, 0.0, 0.0]
        [[black_hole]]
        mass = 90.0
        position = [10.0, 0.0, 0.0]
        [integrator]
        escape_radius = 150.0
        "#,
    )
    .unwrap();
    let (field, e) = value_error(&s);
    assert_eq!(field, "integrator.escape_radius", "{e}");
    assert!(e.contains("horizon radius of black_hole[1] (180)"), "{e}");
    // The camera's distance is measured from the centre of mass (490 / 51, 0, 0).
    s.black_holes[1].mass = 50.0;
    s.integrator.escape_radius = Some(100.3);
    let (field, e) = value_error(&s);
    assert_eq!(field, "integrator.escape_radius", "{e}");
    assert!(e.contains("camera's distance"), "{e}");
    s.integrator.escape_radius = Some(100.5);
    s.check_values().unwrap();
}
