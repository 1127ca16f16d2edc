//! The scene reference (`docs/scenes.md`) documents exactly the keys the scene parser takes.
//!
//! The documented keys are read from the reference's TOML blocks (tables, their keys, and the
//! keys of inline tables such as `orbit = { ... }`, commented out or not). The accepted keys are
//! observed from the parser itself: a scene with an unknown key in a table is refused with the
//! list of the keys that table takes, and that list is compared with the reference's.
use renderer::Scene;
use std::collections::{BTreeMap, BTreeSet};

const PROBE: &str = "zz_not_a_key";

/// Inline tables whose keys are the user's, not the format's: a metric file's parameters.
const FREE_FORM: [&str; 1] = ["metric.parameters"];

/// How a table is written in the reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// `[name]`.
    Table,
    /// `[[name]]`.
    Array,
    /// `name = { ... }`.
    Inline,
}

/// Documented keys by table path (`""` the top level, `"camera"`, `"black_hole.orbit"`), and
/// how each table is written.
fn documented() -> (BTreeMap<String, BTreeSet<String>>, BTreeMap<String, Kind>) {
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/scenes.md"),
    )
    .unwrap();
    let mut keys: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut arrays = BTreeMap::new();
    let mut in_block = false;
    let mut table = String::new();
    for line in doc.lines() {
        if line.starts_with("```") {
            in_block = line.trim() == "```toml";
            table.clear();
            continue;
        }
        if !in_block {
            continue;
        }
        let mut t = line.trim();
        // A commented-out table header (`# [metric]`, an alternative to another table) counts.
        if let Some(h) = t
            .strip_prefix('#')
            .map(str::trim)
            .filter(|h| h.starts_with('['))
        {
            t = h;
        }
        if let Some(h) = t.strip_prefix("[[").and_then(|h| h.split("]]").next()) {
            table = h.trim().to_owned();
            arrays.insert(table.clone(), Kind::Array);
            add_table(&mut keys, &table);
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|h| h.split(']').next()) {
            table = h.trim().to_owned();
            arrays.insert(table.clone(), Kind::Table);
            add_table(&mut keys, &table);
            continue;
        }
        // `key = value`, or a commented-out `# key = { ... }`.
        let body = t.strip_prefix('#').map(str::trim).unwrap_or(t);
        let Some((key, value)) = body.split_once('=') else {
            continue;
        };
        let key = key.trim();
        let is_key = !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !is_key || (t.starts_with('#') && !value.trim_start().starts_with('{')) {
            continue;
        }
        keys.entry(table.clone())
            .or_default()
            .insert(key.to_owned());
        if let Some(inner) = value.trim().strip_prefix('{') {
            let path = join(&table, key);
            if FREE_FORM.contains(&path.as_str()) {
                continue;
            }
            let set = keys.entry(path.clone()).or_default();
            for part in inner.split(',') {
                if let Some((k, _)) = part.split_once('=') {
                    set.insert(k.trim().to_owned());
                }
            }
            arrays.entry(path).or_insert(Kind::Inline);
        }
    }
    (keys, arrays)
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_owned()
    } else {
        format!("{a}.{b}")
    }
}

/// Registers `table` (and its parents) as keys of the table above it.
fn add_table(keys: &mut BTreeMap<String, BTreeSet<String>>, table: &str) {
    let parts: Vec<&str> = table.split('.').collect();
    for i in 0..parts.len() {
        let parent = parts[..i].join(".");
        keys.entry(parent).or_default().insert(parts[i].to_owned());
    }
    keys.entry(table.to_owned()).or_default();
}

/// The keys the parser takes in the table at `path`, from the error on an unknown key there.
fn accepted(path: &str, kinds: &BTreeMap<String, Kind>) -> BTreeSet<String> {
    let parts: Vec<&str> = if path.is_empty() {
        vec![]
    } else {
        path.split('.').collect()
    };
    // The innermost table written as a header; the rest are inline tables inside it.
    let mut header = parts.len();
    while header > 0 && kinds.get(&parts[..header].join(".")) == Some(&Kind::Inline) {
        header -= 1;
    }
    let head = parts[..header].join(".");
    let mut inline = format!("{PROBE} = 1");
    for p in parts[header..].iter().rev() {
        inline = format!("{p} = {{ {inline} }}");
    }
    let text = match kinds.get(&head) {
        _ if head.is_empty() => format!("{inline}\n"),
        Some(Kind::Array) => format!("[[{head}]]\n{inline}\n"),
        _ => format!("[{head}]\n{inline}\n"),
    };
    let err = match Scene::from_toml(&text) {
        Ok(_) => panic!("`{PROBE}` accepted in `{path}`:\n{text}"),
        Err(e) => e.to_string(),
    };
    let tail = err
        .split(&format!("unknown field `{PROBE}`"))
        .nth(1)
        .unwrap_or_else(|| panic!("`{path}`: unexpected error for\n{text}\n{err}"));
    let list = tail.lines().next().unwrap_or_default();
    list.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect()
}

#[test]
fn the_reference_documents_exactly_the_keys_the_parser_takes() {
    let (keys, kinds) = documented();
    assert!(keys.len() >= 8, "{keys:?}");
    let mut problems = Vec::new();
    for (path, documented) in &keys {
        // Only tables: a path that is a table somewhere (a header or an inline table).
        if !path.is_empty() && !kinds.contains_key(path) {
            continue;
        }
        let taken = accepted(path, &kinds);
        for k in taken.difference(documented) {
            problems.push(format!("`{}` is taken but not documented", join(path, k)));
        }
        for k in documented.difference(&taken) {
            problems.push(format!("`{}` is documented but refused", join(path, k)));
        }
    }
    assert!(problems.is_empty(), "docs/scenes.md: {problems:#?}");
}
