//! Every shipped scene in `scenes/` parses, validates and renders (at 3 x 2 pixels).

use renderer::{render_scene, RenderOptions, Scene, Sky};
use std::path::Path;

#[test]
fn shipped_scenes_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let mut scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            scene.image.width = 3;
            scene.image.height = 2;
            let sky = Sky::for_scene(&scene).unwrap();
            let out = render_scene(&scene, &sky, &RenderOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(out.summary.nan + out.summary.undecided, 0, "{}", path.display());
            names.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    names.sort();
    for want in ["mass1", "mass2", "mass5", "spin000", "spin099", "incl00", "incl90", "panorama_v097", "panorama_hole_v097"] {
        assert!(names.iter().any(|n| n == want), "scenes/{want}.toml is missing: {names:?}");
    }
}

#[test]
fn builtin_scene_is_valid() {
    let scene = Scene::builtin();
    scene.validate().unwrap();
    assert_eq!((scene.image.width, scene.image.height, scene.image.fov_deg), (512, 512, 60.0));
    assert_eq!(scene.black_holes[0].spin, 0.9);
}
