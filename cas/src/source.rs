//! Where things are in a source text, and how a located error is shown.
//!
//! The bottom layer: every error a user can cause in a metric file or a formula carries a
//! [`Span`] into the text it came from, and every layer's error type implements [`Located`],
//! so the binaries print all of them the same way (`file:line:col: error: message`, the
//! source line, and a caret under the offending token) with [`render`].

/// A piece of source text: byte offsets `start..end` into the source, and the 1-based line and
/// column (counted in characters) of `start`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte offset one past the last byte.
    pub end: usize,
    /// Line of `start`, from 1.
    pub line: usize,
    /// Column of `start` in characters, from 1.
    pub col: usize,
}

impl Span {
    /// The span from the start of `self` to the end of `other` (line and column of `self`).
    pub fn to(self, other: Span) -> Span {
        Span {
            end: other.end.max(self.start),
            ..self
        }
    }
}

/// An error that points into a source text.
pub trait Located: std::fmt::Display {
    /// The text the error is about (zero-width at the end of a line or file).
    fn span(&self) -> Span;

    /// The message without the location: lower-case, naming what was found and what was
    /// expected. By default the [`Display`](std::fmt::Display) text.
    fn message(&self) -> String {
        self.to_string()
    }

    /// `file:line:col: error: message`, the source line, and a caret (see [`render`]).
    fn render(&self, file_name: &str, src: &str) -> String {
        render(self.span(), &self.message(), file_name, src)
    }
}

/// Formats a located message like a compiler: `file:line:col: error: message`, then the
/// source line and a caret under the offending text (as many `^` as it has characters, at
/// least one).
///
/// # Example
/// ```
/// use cas::source::{render, Span};
/// let src = "metric m\nlet x = (1 + 2\n";
/// let span = Span { start: 23, end: 23, line: 2, col: 15 };
/// assert_eq!(
///     render(span, "expected `)`", "m.metric", src),
///     "m.metric:2:15: error: expected `)`\nlet x = (1 + 2\n              ^"
/// );
/// ```
pub fn render(span: Span, message: &str, file_name: &str, src: &str) -> String {
    let Span {
        start,
        end,
        line,
        col,
    } = span;
    let text = src.split('\n').nth(line.saturating_sub(1)).unwrap_or("");
    let text = text.strip_suffix('\r').unwrap_or(text);
    // Keep tabs so that the caret lines up however the terminal expands them.
    let mut pad: String = text
        .chars()
        .take(col.saturating_sub(1))
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    while pad.chars().count() < col.saturating_sub(1) {
        pad.push(' ');
    }
    let width = src
        .get(start..end.max(start))
        .and_then(|s| s.split(['\n', '\r']).next())
        .map_or(0, |s| s.chars().count())
        .max(1);
    format!(
        "{file_name}:{line}:{col}: error: {message}\n{text}\n{pad}{}",
        "^".repeat(width)
    )
}

/// Renders several located errors, one after another.
pub fn render_all<E: Located>(errors: &[E], file_name: &str, src: &str) -> String {
    let parts: Vec<String> = errors.iter().map(|e| e.render(file_name, src)).collect();
    parts.join("\n")
}
