//! Metric files: the parser (text to syntax tree) and the lowering into expressions.
//!
//! [`load`] does both and returns every error found, each located by line and column;
//! [`render_errors`] formats them like a compiler, with a caret under the token.

/// The syntax tree of a metric file.
pub mod ast;
/// Names, indices and the metric itself, checked and lowered into an arena.
pub mod lower;
/// Text to syntax tree, with located errors.
pub mod parse;

pub use lower::Lowered;
pub use parse::ParseError;

/// Parses and lowers a metric file's text.
pub fn load(src: &str) -> Result<Lowered, Vec<ParseError>> {
    let file = parse::parse(src)?;
    lower::lower(&file)
}

/// Formats errors as `file:line:col: error: message`, the source line, and a caret.
pub fn render_errors(errors: &[ParseError], file_name: &str, src: &str) -> String {
    let parts: Vec<String> = errors.iter().map(|e| e.render(file_name, src)).collect();
    parts.join("\n")
}

/// Reads, parses and lowers a metric file; errors come back rendered.
pub fn load_file(path: &std::path::Path) -> Result<Lowered, String> {
    let src = std::fs::read_to_string(path)
        .map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    load(&src).map_err(|errs| render_errors(&errs, &name, &src))
}
