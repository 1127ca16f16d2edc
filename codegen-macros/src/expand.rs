//! The expansion: arguments → metric text → one call into `cas` → the generated module, or
//! every error found, located at the attribute argument it comes from.

use crate::args::{self, Assembled, Source};
use cas::emit::numeric::NumericForms;
use cas::emit::{emit_module, EmitOptions};
use cas::source::Located;
use cas::Lowered;
use proc_macro2::{Span, TokenStream};
use quote::quote;
use std::path::PathBuf;

/// Expands `#[metric(attr)] item`. On any error returns the errors and `item` unchanged.
pub fn metric(attr: TokenStream, item: TokenStream) -> TokenStream {
    match try_metric(attr, item.clone()) {
        Ok(tokens) => tokens,
        Err(err) => {
            let err = err.to_compile_error();
            quote!(#err #item)
        }
    }
}

/// The expansion, or every error found, combined.
pub fn try_metric(attr: TokenStream, item: TokenStream) -> syn::Result<TokenStream> {
    let mut errors = Vec::new();
    let strukt = check_item(item, &mut errors);
    let parsed = args::parse(attr, &mut errors);
    let generated = match (parsed, &strukt) {
        (Some(parsed), Some(s)) => generate(parsed, s, &mut errors),
        _ => None,
    };
    match (generated, combine(errors)) {
        (Some(tokens), None) => Ok(tokens),
        (_, Some(err)) => Err(err),
        // Every path that generates nothing records why; this is a fallback only.
        (None, None) => Err(syn::Error::new(
            Span::call_site(),
            "`#[metric]` generated nothing",
        )),
    }
}

fn combine(errors: Vec<syn::Error>) -> Option<syn::Error> {
    errors.into_iter().reduce(|mut a, b| {
        a.combine(b);
        a
    })
}

/// The unit struct the attribute replaces.
fn check_item(item: TokenStream, errors: &mut Vec<syn::Error>) -> Option<syn::ItemStruct> {
    let s: syn::ItemStruct = match syn::parse2(item) {
        Ok(s) => s,
        Err(e) => {
            errors.push(syn::Error::new(
                e.span(),
                "`#[metric]` goes on a unit struct, such as `pub struct Kerr;`",
            ));
            return None;
        }
    };
    let before = errors.len();
    if !matches!(s.fields, syn::Fields::Unit) {
        errors.push(syn::Error::new_spanned(
            &s.fields,
            "`#[metric]` replaces the struct by the generated one (which has a `params` \
             field); write a unit struct, such as `pub struct Kerr;`",
        ));
    }
    if !s.generics.params.is_empty() || s.generics.where_clause.is_some() {
        errors.push(syn::Error::new_spanned(
            &s.generics,
            "`#[metric]` structs take no generics",
        ));
    }
    for attr in s.attrs.iter().filter(|a| a.path().is_ident("derive")) {
        errors.push(syn::Error::new_spanned(
            attr,
            "the generated struct already derives Clone, Copy, Debug, Default and PartialEq",
        ));
    }
    (errors.len() == before).then_some(s)
}

/// Loads the metric, derives its kernels and emits the module, or records why not.
fn generate(
    parsed: args::Parsed,
    item: &syn::ItemStruct,
    errors: &mut Vec<syn::Error>,
) -> Option<TokenStream> {
    let args::Parsed { source, numeric } = parsed;
    let numeric = match numeric.map(|lit| (NumericForms::parse(&lit.value()), lit)) {
        None => NumericForms::default(),
        Some((Ok(forms), _)) => forms,
        Some((Err(e), lit)) => {
            errors.push(syn::Error::new(lit.span(), e.to_string()));
            return None;
        }
    };
    // Where later errors (derivation, emission) are shown: the file or the inline arguments.
    let origin: Option<Origin>;
    let (lowered, source_name, include) = match &source {
        Source::File(lit) => {
            let rel = lit.value();
            let dir =
                std::env::var_os("CARGO_MANIFEST_DIR").map_or_else(PathBuf::new, PathBuf::from);
            let path = dir.join(&rel);
            let text = match std::fs::read_to_string(&path) {
                Ok(t) => t,
                Err(e) => {
                    errors.push(syn::Error::new(
                        lit.span(),
                        format!("cannot read `{rel}` (relative to CARGO_MANIFEST_DIR): {e}"),
                    ));
                    return None;
                }
            };
            let lowered = match cas::load(&text) {
                Ok(l) => l,
                Err(errs) => {
                    errors.extend(errs.iter().map(|e| file_error(e, lit, &rel, &text)));
                    return None;
                }
            };
            let name = path
                .file_name()
                .map_or(rel.clone(), |n| n.to_string_lossy().into_owned());
            origin = Some(Origin::File {
                lit: lit.clone(),
                rel: rel.clone(),
                text: text.clone(),
            });
            let include = path.to_str().map(|abs| {
                quote!(
                    const _: &[u8] = ::core::include_bytes!(#abs);
                )
            });
            (lowered, name, include)
        }
        Source::Inline(args) => {
            let ident = item.ident.to_string();
            let name = snake_case(ident.trim_start_matches("r#"));
            let assembled = args::assemble(args, (&name, item.ident.span()));
            let lowered = match cas::load(&assembled.text) {
                Ok(l) => l,
                Err(errs) => {
                    errors.extend(errs.iter().map(|e| inline_error(e, &assembled)));
                    return None;
                }
            };
            origin = Some(Origin::Inline(assembled));
            (lowered, format!("#[metric] on `{ident}`"), None)
        }
    };
    let Lowered { mut arena, metric } = lowered;
    let locate = |e: &dyn Located| match &origin {
        Some(Origin::File { lit, rel, text }) => file_error(e, lit, rel, text),
        Some(Origin::Inline(assembled)) => inline_error(e, assembled),
        None => syn::Error::new(Span::call_site(), e.message()),
    };
    let kernels = match cas::kernels(&mut arena, &metric) {
        Ok(k) => k,
        Err(e) => {
            errors.push(locate(&e));
            return None;
        }
    };
    let opts = EmitOptions {
        source_name: source_name.clone(),
        numeric,
        ..EmitOptions::default()
    };
    let body = match emit_module(&arena, &metric, &kernels, &opts) {
        Ok((body, _report)) => body,
        Err(e) => {
            errors.push(locate(&e));
            return None;
        }
    };
    let module = cas::emit::names::module_ident(&metric.name);
    let generated = cas::emit::names::struct_ident(&metric.name);
    let user = &item.ident;
    let rename = (generated != *user).then(|| quote!(as #user));
    let vis = &item.vis;
    let cfgs: Vec<_> = item
        .attrs
        .iter()
        .filter(|a| a.path().is_ident("cfg") || a.path().is_ident("cfg_attr"))
        .collect();
    let attrs = &item.attrs;
    let include = include.map(|inc| quote!(#(#cfgs)* #inc));
    let doc = format!(
        " Kernels of the `{}` metric, generated by `#[metric]` from {source_name}.",
        metric.name
    );
    Some(quote! {
        #(#cfgs)*
        #[doc = #doc]
        #[allow(missing_docs)]
        #vis mod #module {
            #body
        }
        #(#attrs)*
        #vis use #module::#generated #rename;
        #include
    })
}

/// The text a metric came from, for placing errors.
enum Origin {
    /// A metric file, named by the `file = "..."` literal.
    File {
        /// The literal.
        lit: syn::LitStr,
        /// The path as written.
        rel: String,
        /// The file's text.
        text: String,
    },
    /// The attribute's own arguments, assembled into one text.
    Inline(Assembled),
}

/// `file:line:col: message`, the line and a caret, at the `file = "..."` literal (the
/// message alone for an error that points at no text).
fn file_error(e: &dyn Located, lit: &syn::LitStr, file: &str, text: &str) -> syn::Error {
    let span = e.span();
    if span.line == 0 {
        return syn::Error::new(lit.span(), format!("{file}: {}", e.message()));
    }
    let rendered = e.render(file, text);
    let snippet = rendered.split_once('\n').map_or("", |(_, s)| s);
    syn::Error::new(
        lit.span(),
        format!("{file}:{}:{}: {}\n{snippet}", span.line, span.col, e.message()),
    )
}

/// An error in the assembled inline text, moved back into the literal it came from: ``in `g`
/// at line:col: message``, the literal's line and a caret, at that literal.
fn inline_error(e: &dyn Located, assembled: &Assembled) -> syn::Error {
    let span = e.span();
    let message = e.message();
    let line_start = |line: usize| -> usize {
        assembled
            .text
            .split_inclusive('\n')
            .take(line - 1)
            .map(str::len)
            .sum()
    };
    let Some(origin) = span
        .line
        .checked_sub(1)
        .and_then(|l| assembled.lines.get(l))
    else {
        return syn::Error::new(Span::call_site(), message);
    };
    let value = &*origin.value;
    // A byte offset into the assembled line → a byte offset into the literal's value.
    let in_value = |byte_in_line: usize| -> usize {
        (origin.offset + byte_in_line.saturating_sub(origin.prefix)).min(value.len())
    };
    let start = in_value(span.start.saturating_sub(line_start(span.line)));
    let end = (start + span.end.saturating_sub(span.start)).min(value.len());
    let (line, col) = line_col(value, start);
    // `opened at L:C` and the like name assembled positions: rename them, on the same line.
    let message = rewrite_positions(&message, |l, c| {
        let text = assembled.text.split('\n').nth(l.checked_sub(1)?)?;
        if l != span.line {
            return None;
        }
        let byte = text
            .char_indices()
            .nth(c.checked_sub(1)?)
            .map_or(text.len(), |(b, _)| b);
        Some(line_col(value, in_value(byte)))
    });
    let moved = cas::source::Span {
        start,
        end,
        line,
        col,
    };
    let rendered = cas::source::render(moved, &message, &origin.key, value);
    let snippet = rendered.split_once('\n').map_or("", |(_, s)| s);
    syn::Error::new(
        origin.span,
        format!("in `{}` at {line}:{col}: {message}\n{snippet}", origin.key),
    )
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    (line, col)
}

/// Replaces each `at LINE:COL` in a message by `map(LINE, COL)` where that gives a position.
fn rewrite_positions(
    message: &str,
    map: impl Fn(usize, usize) -> Option<(usize, usize)>,
) -> String {
    let mut out = String::new();
    let mut rest = message;
    while let Some(i) = rest.find("at ") {
        out.push_str(&rest[..i + 3]);
        rest = &rest[i + 3..];
        let digits = |s: &str| s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
        let n = digits(rest);
        if n > 0 && rest[n..].starts_with(':') {
            let m = digits(&rest[n + 1..]);
            if m > 0 {
                let (l, c) = (
                    rest[..n].parse().unwrap_or(0),
                    rest[n + 1..n + 1 + m].parse().unwrap_or(0),
                );
                if let Some((l, c)) = map(l, c) {
                    out.push_str(&format!("{l}:{c}"));
                    rest = &rest[n + 1 + m..];
                }
            }
        }
    }
    out.push_str(rest);
    out
}

/// `KerrBl` → `kerr_bl`.
fn snake_case(name: &str) -> String {
    let mut out = String::new();
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_uppercase() && prev_lower {
            out.push('_');
        }
        prev_lower = c.is_lowercase() || c.is_ascii_digit();
        out.extend(c.to_lowercase());
    }
    out
}

#[cfg(test)]
mod tests;
