//! Compile-fail tests for `#[metric]` misuse: each `tests/ui/<mistake>.rs` must fail with
//! exactly its committed `.stderr`. Regenerate with
//! `TRYBUILD=overwrite cargo test -p codegen-macros --test ui` and review the diff.
//!
//! The pass test `tests/ui/pass-schwarzschild.rs` is a `[[test]]` target of its own (see
//! Cargo.toml) rather than `TestCases::pass`: a trybuild pass test switches trybuild's private
//! build of `cas` and `kernels` from `cargo check` to `cargo build`, which costs about two
//! minutes more on the 2-core CI machine.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    for mistake in [
        "unknown-coordinate",
        "component-twice",
        "syntax-error",
        "missing-file",
        "degenerate-metric",
        "opaque-without-numeric",
    ] {
        t.compile_fail(format!("tests/ui/{mistake}.rs"));
    }
}
