//! The lexer: source text to [`Token`]s. Lexical errors become [`Tok::Error`] tokens, reported
//! when the parser reaches them; a comment is skipped, and the newline after it points at
//! where it began.

use super::ast::Span;

/// A token; `Error` carries a lexical error message, reported when the parser reaches it.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Tok<'s> {
    Ident(&'s str),
    Number(&'s str),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    LBracket,
    RBracket,
    Comma,
    Eq,
    Lt,
    Le,
    Gt,
    Ge,
    Newline,
    Eof,
    Error(String),
}

#[derive(Clone, Debug)]
pub(super) struct Token<'s> {
    pub(super) tok: Tok<'s>,
    pub(super) span: Span,
}

struct Lexer<'s> {
    src: &'s str,
    pos: usize,
    line: usize,
    col: usize,
    toks: Vec<Token<'s>>,
}

impl<'s> Lexer<'s> {
    fn nth(&self, n: usize) -> Option<char> {
        self.src.get(self.pos..).and_then(|s| s.chars().nth(n))
    }

    fn bump(&mut self) {
        if let Some(c) = self.nth(0) {
            self.pos += c.len_utf8();
            if c == '\n' {
                self.line += 1;
                self.col = 1;
            } else {
                self.col += 1;
            }
        }
    }

    fn mark(&self) -> Span {
        Span {
            start: self.pos,
            end: self.pos,
            line: self.line,
            col: self.col,
        }
    }

    fn push(&mut self, tok: Tok<'s>, start: Span) {
        self.toks.push(Token {
            tok,
            span: Span {
                end: self.pos,
                ..start
            },
        });
    }

    fn text(&self, start: Span) -> &'s str {
        self.src.get(start.start..self.pos).unwrap_or("")
    }

    fn bump_while(&mut self, f: impl Fn(char) -> bool) {
        while self.nth(0).is_some_and(&f) {
            self.bump();
        }
    }

    fn number(&mut self, start: Span) {
        let digit = |c: Option<char>| c.is_some_and(|c| c.is_ascii_digit());
        self.bump_while(|c| c.is_ascii_digit());
        if self.nth(0) == Some('.') {
            if !digit(self.nth(1)) {
                self.bump();
                let msg = format!(
                    "expected a digit after the decimal point in `{}`",
                    self.text(start)
                );
                return self.push(Tok::Error(msg), start);
            }
            self.bump();
            self.bump_while(|c| c.is_ascii_digit());
        }
        if matches!(self.nth(0), Some('e' | 'E'))
            && (digit(self.nth(1))
                || (matches!(self.nth(1), Some('+' | '-')) && digit(self.nth(2))))
        {
            self.bump();
            self.bump();
            self.bump_while(|c| c.is_ascii_digit());
        }
        let number = self.text(start);
        if self.nth(0).is_some_and(is_ident_char) {
            let name_start = self.mark();
            self.bump_while(is_ident_char);
            let msg = format!(
                "a number must be separated from the name after it by a space or an operator: write `{number} {}`",
                self.text(name_start)
            );
            return self.push(Tok::Error(msg), start);
        }
        self.push(Tok::Number(number), start);
    }

    fn run(mut self) -> Vec<Token<'s>> {
        // Where the comment on the current line began: "end of line" errors point there.
        let mut comment: Option<Span> = None;
        while let Some(c) = self.nth(0) {
            let start = self.mark();
            let single = match c {
                '+' => Some(Tok::Plus),
                '-' => Some(Tok::Minus),
                '*' => Some(Tok::Star),
                '/' => Some(Tok::Slash),
                '^' => Some(Tok::Caret),
                '(' => Some(Tok::LParen),
                ')' => Some(Tok::RParen),
                '[' => Some(Tok::LBracket),
                ']' => Some(Tok::RBracket),
                ',' => Some(Tok::Comma),
                '=' => Some(Tok::Eq),
                _ => None,
            };
            if let Some(tok) = single {
                self.bump();
                self.push(tok, start);
                continue;
            }
            match c {
                ' ' | '\t' => self.bump(),
                '\r' if self.nth(1) != Some('\n') => self.bump(),
                '\r' | '\n' => {
                    let at = comment.take().unwrap_or(start);
                    self.bump_while(|c| c == '\r');
                    self.bump();
                    self.toks.push(Token {
                        tok: Tok::Newline,
                        span: Span {
                            end: at.start,
                            ..at
                        },
                    });
                }
                '#' => {
                    comment = Some(start);
                    self.bump_while(|c| c != '\n' && c != '\r');
                }
                '<' | '>' => {
                    self.bump();
                    let eq = self.nth(0) == Some('=');
                    if eq {
                        self.bump();
                    }
                    let tok = match (c, eq) {
                        ('<', false) => Tok::Lt,
                        ('<', true) => Tok::Le,
                        (_, false) => Tok::Gt,
                        (_, true) => Tok::Ge,
                    };
                    self.push(tok, start);
                }
                '0'..='9' => self.number(start),
                c if c.is_ascii_alphabetic() || c == '_' => {
                    self.bump_while(is_ident_char);
                    let text = self.text(start);
                    self.push(Tok::Ident(text), start);
                }
                '.' if self.nth(1).is_some_and(|c| c.is_ascii_digit()) => {
                    self.bump();
                    self.bump_while(|c| c.is_ascii_digit());
                    let msg = format!(
                        "a decimal number must start with a digit: write `0{}`",
                        self.text(start)
                    );
                    self.push(Tok::Error(msg), start);
                }
                c => {
                    self.bump();
                    let shown = if c.is_control() || c.is_whitespace() {
                        format!("U+{:04X}", u32::from(c))
                    } else {
                        format!("`{c}`")
                    };
                    let hint = if c.is_alphabetic() {
                        "; names use ASCII letters, digits and `_`"
                    } else {
                        "; expected a name, a number or an operator"
                    };
                    self.push(
                        Tok::Error(format!("unexpected character {shown}{hint}")),
                        start,
                    );
                }
            }
        }
        let start = comment.unwrap_or_else(|| self.mark());
        self.toks.push(Token {
            tok: Tok::Eof,
            span: Span {
                end: start.start,
                ..start
            },
        });
        self.toks
    }
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

pub(super) fn lex(src: &str) -> Vec<Token<'_>> {
    Lexer {
        src,
        pos: 0,
        line: 1,
        col: 1,
        toks: Vec::new(),
    }
    .run()
}
