//! Every shipped scene in `scenes/` parses, validates and renders; at reduced resolution each
//! one (an animated one: its first frame) is rendered at tolerance 1e-8 (no NaN, no undecided
//! pixel) and at 1e-6 and 1e-10, whose fates must agree everywhere except within one pixel of
//! the shadow's edge.

use renderer::{render_scene, Fate, RenderOptions, RenderOutput, Scene, Sky};
use std::path::{Path, PathBuf};

fn shipped() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
}

/// `path` (its first frame) at a small size (panoramas twice as wide as high; 32 rows for
/// several holes, whose steps cost several times one hole's) and the given tolerance.
fn small(path: &Path, tolerance: f64) -> Scene {
    let animated = Scene::from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut scene = animated.frame(0).unwrap().scene;
    let aspect = scene.image.width as f64 / scene.image.height as f64;
    let rows = if scene.black_holes.len() > 1 { 32 } else { 64 };
    scene.image.height = rows;
    scene.image.width = (rows as f64 * aspect).round() as u32;
    scene.integrator.tolerance = tolerance;
    scene
}

fn render(scene: &Scene) -> RenderOutput {
    let sky = Sky::for_scene(scene).unwrap();
    render_scene(scene, &sky, &RenderOptions::default()).unwrap()
}

#[test]
fn shipped_scenes_are_there() {
    let names: Vec<String> = shipped()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "mass1",
        "mass2",
        "mass5",
        "spin000",
        "spin033",
        "spin066",
        "spin099",
        "incl00",
        "incl30",
        "incl60",
        "incl90",
        "panorama_v00",
        "panorama_v02",
        "panorama_v04",
        "panorama_v06",
        "panorama_v08",
        "panorama_v097",
        "panorama_hole_v00",
        "panorama_hole_v02",
        "panorama_hole_v04",
        "panorama_hole_v06",
        "panorama_hole_v08",
        "panorama_hole_v097",
        "panorama_ring_v00",
        "panorama_ring_v06",
        "perspective_d100",
        "perspective_d200",
        "perspective_d400",
        "perspective_d800",
        "hole_moving_v05",
        "hole_moving_v09",
        "camera_moving_v05",
        "camera_moving_v09",
        "binary_face_on",
        "binary_edge_on",
        "binary_face_on_movie",
        "binary_incl60_movie",
        "perspective_dolly_movie",
        "kerr_approach_movie",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "scenes/{want}.toml is missing: {names:?}"
        );
    }
}

#[test]
fn shipped_scenes_render_cleanly_at_1e_8() {
    for path in shipped() {
        let out = render(&small(&path, 1e-8));
        let s = &out.summary;
        assert_eq!(s.nan + s.undecided, 0, "{}: {:?}", path.display(), s);
        assert!(s.escaped > 0, "{}", path.display());
        if Scene::from_file(&path).unwrap().black_holes.is_empty() {
            assert_eq!(s.steps_max, 0, "flat space takes straight lines");
        } else {
            assert!(
                s.captured > 0,
                "{}: every hole in the scenes is in view",
                path.display()
            );
        }
    }
}

/// Whether pixel `(i, j)` of `out` has a neighbour (8-neighbourhood; equirectangular images
/// wrap round in longitude) with another fate.
fn near_edge(out: &RenderOutput, i: u32, j: u32, wrap: bool) -> bool {
    let (w, h) = (out.image.width() as i64, out.image.height() as i64);
    let mine = out.ray(i, j).fate;
    (-1..=1).any(|dj: i64| {
        (-1..=1).any(|di: i64| {
            let (mut x, y) = (i as i64 + di, j as i64 + dj);
            if wrap {
                x = x.rem_euclid(w);
            }
            x >= 0 && y >= 0 && x < w && y < h && out.ray(x as u32, y as u32).fate != mine
        })
    })
}

#[test]
fn fates_agree_between_tolerances() {
    for path in shipped() {
        let loose = small(&path, 1e-6);
        if loose.black_holes.is_empty() {
            continue;
        }
        let wrap = loose.image.projection == renderer::scene::Projection::Equirectangular;
        let a = render(&loose);
        let b = render(&small(&path, 1e-10));
        assert_eq!(
            b.summary.nan + b.summary.undecided,
            0,
            "{}: {:?}",
            path.display(),
            b.summary
        );
        let mut changed_at_edge = 0;
        for j in 0..a.image.height() {
            for i in 0..a.image.width() {
                let (fa, fb) = (a.ray(i, j).fate, b.ray(i, j).fate);
                assert!(
                    fa == Fate::Escaped || fa == Fate::Captured,
                    "{}: {fa:?}",
                    path.display()
                );
                if fa != fb {
                    assert!(
                        near_edge(&b, i, j, wrap),
                        "{}: pixel ({i}, {j}) away from the shadow's edge is {fa:?} at 1e-6, {fb:?} at 1e-10",
                        path.display()
                    );
                    changed_at_edge += 1;
                }
            }
        }
        assert!(
            changed_at_edge <= a.image.width() as usize,
            "{}: {changed_at_edge} pixels changed",
            path.display()
        );
    }
}

#[test]
fn builtin_scene_is_valid() {
    let scene = Scene::builtin();
    scene.validate().unwrap();
    assert_eq!(
        (scene.image.width, scene.image.height, scene.image.fov_deg),
        (512, 512, 60.0)
    );
    assert_eq!(scene.black_holes[0].spin, 0.9);
}
