//! The crate's layers only use the layers below them.
//!
//! Every source file under `cas/src` belongs to the layer its top-level module names; a
//! `crate::MODULE` path in code (not in comments or strings) must name a module of the same or a lower
//! layer. The order is the one `cas/src/lib.rs` documents.

use proc_macro2::TokenTree;
use std::path::{Path, PathBuf};

/// The layers from the bottom up; modules on one line are one layer.
const LAYERS: &[&[&str]] = &[
    &["source"],
    &["expr"],
    &["model"],
    &["parse"],
    &["tensor"],
    &["symmetry"],
    &["lower"],
    &["derive"],
    &["optimize"],
    &["emit"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable source folder") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `crate::NAME` in the code of `text`, read as Rust tokens (so comments and string
/// literals do not count), in order of appearance.
fn crate_paths(text: &str) -> Vec<String> {
    fn walk(tokens: proc_macro2::TokenStream, found: &mut Vec<String>) {
        let tokens: Vec<TokenTree> = tokens.into_iter().collect();
        for (i, t) in tokens.iter().enumerate() {
            match t {
                TokenTree::Group(g) => walk(g.stream(), found),
                TokenTree::Ident(id) if id == "crate" => {
                    if let [TokenTree::Punct(a), TokenTree::Punct(b), TokenTree::Ident(name), ..] =
                        &tokens[i + 1..]
                    {
                        if a.as_char() == ':' && b.as_char() == ':' {
                            found.push(name.to_string());
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let tokens: proc_macro2::TokenStream = text.parse().expect("source files are Rust tokens");
    let mut found = Vec::new();
    walk(tokens, &mut found);
    found
}

/// Violations in the library: one line per upward use.
fn violations(src: &Path) -> Vec<String> {
    let mut files = Vec::new();
    sources(src, &mut files);
    files.sort();
    let mut bad = Vec::new();
    for file in files {
        let rel = file.strip_prefix(src).expect("inside src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .unwrap_or("")
            .trim_end_matches(".rs")
            .to_string();
        let Some(own) = layer_of(&top) else {
            // lib.rs and the binaries sit above every layer.
            continue;
        };
        let text = std::fs::read_to_string(&file).expect("readable source");
        for used in crate_paths(&text) {
            let used_layer = layer_of(&used);
            if used_layer.is_none_or(|l| l > own) {
                bad.push(format!(
                    "{}: `{top}` uses `crate::{used}`, which is not below it",
                    rel.display()
                ));
            }
        }
    }
    bad
}

#[test]
fn lower_layers_never_use_upper_ones() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let bad = violations(&src);
    assert!(bad.is_empty(), "layering violations:\n{}", bad.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    for line in lib.lines() {
        if let Some(name) = line.strip_prefix("pub mod ").or(line.strip_prefix("mod ")) {
            let name = name.trim_end_matches(';');
            assert!(layer_of(name).is_some(), "module `{name}` has no layer");
        }
    }
}

#[test]
fn the_check_sees_an_upward_use() {
    let dir = std::env::temp_dir().join(format!("cas-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("expr")).unwrap();
    std::fs::write(
        dir.join("expr/arena.rs"),
        "// crate::emit in a comment is fine\nconst S: &str = \"crate::emit\";\nuse crate::source::Span;\nuse crate::derive::Derivation;\n",
    )
    .unwrap();
    let bad = violations(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].contains("expr/arena.rs: `expr` uses `crate::derive`"),
        "{bad:?}"
    );
}
