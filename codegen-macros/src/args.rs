//! The attribute's arguments: `key = "string"` pairs, checked, and the inline form assembled
//! into metric-file text that remembers which literal each line came from.
//!
//! Invariant: parsing never stops at the first mistake; every one lands in `errors`.

use proc_macro2::{Delimiter, Span, TokenStream, TokenTree};
use syn::LitStr;

/// Keys that may appear once.
const SINGLE: [&str; 7] = [
    "file",
    "numeric",
    "name",
    "coordinates",
    "chart",
    "parameters",
    "capture",
];
/// Keys that may repeat (their statements are concatenated).
const REPEATED: [&str; 4] = ["functions", "let", "g", "escape"];

/// One `key = "value"` argument.
pub struct Arg {
    pub key: syn::Ident,
    pub value: LitStr,
}

/// Where the metric comes from, and the numeric forms of its opaque functions.
pub struct Parsed {
    /// The metric.
    pub source: Source,
    /// `numeric = "A = crate::a, A_dr = crate::da"`, if given.
    pub numeric: Option<LitStr>,
}

/// Where the metric comes from.
pub enum Source {
    /// `file = "..."`.
    File(LitStr),
    /// The inline keys, in the order written.
    Inline(Vec<Arg>),
}

/// Parses and checks the arguments. `None` when there is nothing to hand to `cas`.
pub fn parse(attr: TokenStream, errors: &mut Vec<syn::Error>) -> Option<Parsed> {
    let mut numeric = None;
    let source = parse_source(attr, errors, &mut numeric)?;
    Some(Parsed { source, numeric })
}

fn parse_source(
    attr: TokenStream,
    errors: &mut Vec<syn::Error>,
    numeric: &mut Option<LitStr>,
) -> Option<Source> {
    // Split at top-level commas; a literal's commas are inside its token.
    let mut entries: Vec<Vec<TokenTree>> = vec![Vec::new()];
    for tt in attr {
        match &tt {
            TokenTree::Punct(p) if p.as_char() == ',' => match entries.last() {
                Some(e) if e.is_empty() => errors.push(syn::Error::new(p.span(), "unexpected `,`")),
                _ => entries.push(Vec::new()),
            },
            _ => entries.last_mut().expect("never empty").push(tt),
        }
    }
    let mut args: Vec<Arg> = Vec::new();
    for entry in entries.iter().filter(|e| !e.is_empty()) {
        match parse_entry(entry) {
            Ok(arg) => args.push(arg),
            Err(e) => errors.push(e),
        }
    }

    let mut seen: Vec<String> = Vec::new();
    let mut file = None;
    for arg in &args {
        let k = arg.key.to_string();
        if !SINGLE.contains(&k.as_str()) && !REPEATED.contains(&k.as_str()) {
            errors.push(syn::Error::new(
                arg.key.span(),
                format!(
                    "unknown key `{k}`; expected `file`, or the inline keys `name`, \
                     `coordinates`, `chart`, `parameters`, `functions`, `let`, `g`, `capture`, \
                     `escape`; and `numeric` for the Rust functions computing opaque functions"
                ),
            ));
            continue;
        }
        if SINGLE.contains(&k.as_str()) && seen.contains(&k) {
            errors.push(syn::Error::new(
                arg.key.span(),
                format!("`{k}` is given twice"),
            ));
            continue;
        }
        seen.push(k.clone());
        if k == "file" {
            file = Some(arg.value.clone());
        }
        if k == "numeric" {
            *numeric = Some(arg.value.clone());
        }
    }
    // The metric's own keys (`numeric` is about the generated code, and goes with either form).
    let known = |a: &&Arg| {
        let k = a.key.to_string();
        k != "numeric" && (SINGLE.contains(&k.as_str()) || REPEATED.contains(&k.as_str()))
    };
    if let Some(file) = file {
        for arg in args.iter().filter(known).filter(|a| a.key != "file") {
            errors.push(syn::Error::new(
                arg.key.span(),
                format!(
                    "`{}` cannot be combined with `file`; the metric file states the whole metric",
                    arg.key
                ),
            ));
        }
        return Some(Source::File(file));
    }
    let has = |k: &str| seen.iter().any(|s| s == k);
    match (has("coordinates"), has("g")) {
        (true, true) => {}
        (false, false) => {
            errors.push(syn::Error::new(
                Span::call_site(),
                "expected `file = \"NAME.metric\"`, or an inline metric with \
                 `coordinates = \"...\"` and `g = \"...\"`",
            ));
            return None;
        }
        (has_coordinates, _) => {
            let (key, what) = if has_coordinates {
                (
                    "g",
                    "the metric's components `g[t,t] = ...` or an index formula `g_ab = ...`",
                )
            } else {
                (
                    "coordinates",
                    "the chart's coordinate names, e.g. \"t r theta phi\"",
                )
            };
            errors.push(syn::Error::new(
                Span::call_site(),
                format!("missing `{key} = \"...\"`: {what}"),
            ));
            return None;
        }
    }
    Some(Source::Inline(
        args.into_iter().filter(|a| known(&a)).collect(),
    ))
}

/// `key = "value"` from the tokens between two commas.
fn parse_entry(entry: &[TokenTree]) -> syn::Result<Arg> {
    let usage = "expected `key = \"value\"`";
    let key = match &entry[0] {
        TokenTree::Ident(i) => i.clone(),
        t => return Err(syn::Error::new(t.span(), usage)),
    };
    match entry.get(1) {
        Some(TokenTree::Punct(p)) if p.as_char() == '=' => {}
        Some(t) => return Err(syn::Error::new(t.span(), format!("{usage} after `{key}`"))),
        None => {
            return Err(syn::Error::new(
                key.span(),
                format!("{usage}: `{key}` has no value"),
            ))
        }
    }
    let rest: TokenStream = entry[2..].iter().cloned().collect();
    let first = entry.get(2).map_or(entry[1].span(), |t| t.span());
    match syn::parse2::<LitStr>(unwrap_none_group(rest)) {
        Ok(value) => Ok(Arg { key, value }),
        Err(_) => Err(syn::Error::new(
            first,
            format!("the value of `{key}` must be a string literal: `{key} = \"...\"`"),
        )),
    }
}

/// A literal passed through `macro_rules!` arrives wrapped in an invisible group.
fn unwrap_none_group(ts: TokenStream) -> TokenStream {
    let mut it = ts.clone().into_iter();
    match (it.next(), it.next()) {
        (Some(TokenTree::Group(g)), None) if g.delimiter() == Delimiter::None => g.stream(),
        _ => ts,
    }
}

/// Where one line of the assembled text came from.
pub struct Origin {
    /// The key (`g`, `let`, ...), or `name` for the defaulted name.
    pub key: String,
    /// The literal (or, for a defaulted name, the struct's name).
    pub span: Span,
    /// The literal's value.
    pub value: std::rc::Rc<str>,
    /// Byte offset in `value` where the statement's own text starts.
    pub offset: usize,
    /// Bytes the assembly put before it on the line (`let `, `coordinates `, ...).
    pub prefix: usize,
}

/// Metric-file text built from the inline keys, one statement a line.
pub struct Assembled {
    pub text: String,
    /// `lines[i]` is the origin of line `i + 1`.
    pub lines: Vec<Origin>,
}

/// Assembles the inline keys in the metric-file order; `default_name` (with its span) is used
/// when there is no `name` key.
pub fn assemble(args: &[Arg], default_name: (&str, Span)) -> Assembled {
    let mut out = Assembled {
        text: String::new(),
        lines: Vec::new(),
    };
    let of = |k: &'static str| args.iter().filter(move |a| a.key == k);
    if of("name").next().is_none() {
        out.push(
            "metric ",
            "name",
            default_name.1,
            default_name.0.into(),
            0,
            default_name.0,
        );
    }
    let order: [(&str, &str); 9] = [
        ("name", "metric "),
        ("coordinates", "coordinates "),
        ("chart", "chart "),
        ("parameters", "parameters "),
        ("functions", "function "),
        ("let", "let "),
        ("g", ""),
        ("capture", "capture "),
        ("escape", "escape "),
    ];
    for (key, prefix) in order {
        for arg in of(key) {
            let value: std::rc::Rc<str> = arg.value.value().into();
            // One statement for the single keys; `;`/newline-separated for the others.
            let pieces = if REPEATED.contains(&key) {
                split_statements(&value)
            } else {
                vec![(value.len() - value.trim_start().len(), value.trim())]
            };
            for (offset, stmt) in pieces {
                if key == "let" && stmt.starts_with("such ") {
                    out.push("    ", key, arg.value.span(), value.clone(), offset, stmt);
                } else if key == "let" && stmt.starts_with("let ") {
                    out.push("", key, arg.value.span(), value.clone(), offset, stmt);
                } else {
                    out.push(prefix, key, arg.value.span(), value.clone(), offset, stmt);
                }
            }
        }
    }
    out
}

impl Assembled {
    fn push(
        &mut self,
        prefix: &str,
        key: &str,
        span: Span,
        value: std::rc::Rc<str>,
        offset: usize,
        stmt: &str,
    ) {
        self.text.push_str(prefix);
        self.text.push_str(stmt);
        self.text.push('\n');
        self.lines.push(Origin {
            key: key.to_string(),
            span,
            value,
            offset,
            prefix: prefix.len(),
        });
    }
}

/// Non-empty statements separated by newlines or `;`, trimmed, with their byte offsets.
fn split_statements(s: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, c) in s.char_indices().chain(std::iter::once((s.len(), '\n'))) {
        if c == '\n' || c == ';' {
            let piece = &s[start..i];
            let trimmed = piece.trim();
            if !trimmed.is_empty() {
                out.push((start + piece.len() - piece.trim_start().len(), trimmed));
            }
            start = i + c.len_utf8();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statements_split_at_newlines_and_semicolons() {
        let s = "  a = 1;b = 2\n\n   c = 3 ; ";
        let v = split_statements(s);
        assert_eq!(v, vec![(2, "a = 1"), (8, "b = 2"), (18, "c = 3")]);
        for (off, st) in v {
            assert!(s[off..].starts_with(st));
        }
    }
}
