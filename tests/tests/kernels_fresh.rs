//! The committed kernels are exactly what `metricgen` generates from the committed metric
//! files, byte for byte (CSE'd modules and raw variants). Set `METRICGEN_BLESS=1` to rewrite
//! them after changing a metric file or the generator.
use cas::emit::{emit_file, EmitOptions};
use std::path::PathBuf;

/// The metrics whose raw variants ship (`kernels/src/raw/`, for the raw-against-CSE
/// benchmarks); the others have CSE'd modules only.
const WITH_RAW: [&str; 7] = [
    "kerr",
    "kerr_bl",
    "kerr_newman",
    "minkowski",
    "reissner_nordstrom",
    "schwarzschild",
    "schwarzschild_ks",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn committed_kernels_are_fresh() {
    let bless = std::env::var_os("METRICGEN_BLESS").is_some();
    let mut metrics: Vec<PathBuf> = std::fs::read_dir(root().join("kernels/metrics"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "metric"))
        .collect();
    metrics.sort();
    assert!(metrics.len() >= 7);
    let mut stale = Vec::new();
    for path in &metrics {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        for raw in [false, true] {
            if raw && !WITH_RAW.contains(&stem.as_str()) {
                continue;
            }
            let mut l = cas::load_file(path).unwrap();
            let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
            let opts = EmitOptions {
                raw,
                raw_limit: 0,
                source_name: format!("{stem}.metric"),
                ..EmitOptions::default()
            };
            let (text, _) = emit_file(&l.arena, &l.metric, &ks, &opts).unwrap();
            let out = root()
                .join("kernels/src")
                .join(if raw { "raw" } else { "" })
                .join(format!("{stem}.rs"));
            let committed = std::fs::read_to_string(&out).unwrap_or_default();
            if committed != text {
                if bless {
                    std::fs::write(&out, &text).unwrap();
                } else {
                    stale.push(out.display().to_string());
                }
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale generated kernels (rerun `METRICGEN_BLESS=1 cargo test --release -p metricgen-tests --test kernels_fresh`):\n{}",
        stale.join("\n")
    );
}

#[test]
fn generation_is_deterministic() {
    let path = root().join("kernels/metrics/kerr.metric");
    let gen = || {
        let mut l = cas::load_file(&path).unwrap();
        let ks = cas::kernels(&mut l.arena, &l.metric).unwrap();
        emit_file(
            &l.arena,
            &l.metric,
            &ks,
            &EmitOptions {
                source_name: "kerr.metric".into(),
                ..Default::default()
            },
        )
        .unwrap()
        .0
    };
    assert_eq!(gen(), gen());
}
