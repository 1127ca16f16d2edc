//! Abstract-index notation in identifiers: `l_ab` split into a tensor name and lower index
//! letters, and the upper index groups `^ab_c^d` after a tensor name.

use super::ast::{Ident, Index, Span};
use super::lexer::Tok;
use super::{ident, misplaced, PResult, Parser};

/// Splits `l_ab` into `("l", "ab")` if there is a non-empty base and the rest is letters.
pub(super) fn split_lower(text: &str) -> Option<(&str, &str)> {
    let (base, rest) = text.split_once('_')?;
    let letters = !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_alphabetic());
    (!base.is_empty() && letters).then_some((base, rest))
}

/// Index letters of `letters`, which starts at byte `offset` after `span.start` (identifiers are
/// ASCII, so bytes and columns agree).
pub(super) fn indices_of(letters: &str, span: Span, offset: usize, upper: bool) -> Vec<Index> {
    letters
        .chars()
        .enumerate()
        .map(|(k, letter)| {
            let start = span.start + offset + k;
            Index {
                letter,
                upper,
                span: Span {
                    start,
                    end: start + 1,
                    line: span.line,
                    col: span.col + offset + k,
                },
            }
        })
        .collect()
}

/// A name part of an identifier token: `len` bytes from its start.
pub(super) fn prefix_ident(text: &str, span: Span, len: usize) -> Ident {
    let text = text.get(..len).unwrap_or(text);
    ident(
        text,
        Span {
            end: span.start + text.len(),
            ..span
        },
    )
}

impl Parser<'_> {
    /// Upper index groups `^ab_c^d` after a tensor name, appended to `indices`.
    fn upper_groups(&mut self, indices: &mut Vec<Index>) -> PResult<()> {
        while self.peek().tok == Tok::Caret {
            let Tok::Ident(text) = self.peek_at(1).tok else {
                return Ok(());
            };
            self.advance();
            let span = self.advance();
            let mut offset = 0;
            for (k, group) in text.split('_').enumerate() {
                if group.is_empty() || !group.bytes().all(|b| b.is_ascii_alphabetic()) {
                    return Err(misplaced(
                        span,
                        format!("expected index letters after `^`, found `{text}`; indices are single letters, like `^ab` or `^a_b`"),
                    ));
                }
                indices.extend(indices_of(group, span, offset, k == 0));
                offset += group.len() + 1;
            }
        }
        Ok(())
    }

    /// Upper index groups on the left of `=`, where `^` cannot be a power.
    pub(super) fn lhs_upper_groups(&mut self, indices: &mut Vec<Index>) -> PResult<()> {
        if self.peek().tok == Tok::Caret && !matches!(self.peek_at(1).tok, Tok::Ident(_)) {
            self.advance();
            return Err(self.expected("index letters after `^`"));
        }
        self.upper_groups(indices)
    }

    /// The tensor name and indices of an identifier already consumed (`l_a`, or `g` followed by
    /// `^ad`).
    pub(super) fn tensor_indices(
        &mut self,
        text: &str,
        span: Span,
    ) -> PResult<(Ident, Vec<Index>)> {
        let (name, mut indices) = match split_lower(text) {
            Some((base, letters)) => (
                prefix_ident(text, span, base.len()),
                indices_of(letters, span, base.len() + 1, false),
            ),
            None => (ident(text, span), Vec::new()),
        };
        self.upper_groups(&mut indices)?;
        Ok((name, indices))
    }
}
