//! Expressions printed for people: in the metric-file language (which reads them back), and
//! as LaTeX.
//!
//! Both print a node as the arena holds it: a sum as its terms with the constant last, a
//! product as a coefficient, the factors with positive exponents over those with negative
//! ones, `x^(1/2)` as `sqrt(x)`. Named definitions stay names (`r`, `H`): pass the node through
//! [`Arena::expand_definitions`] first to see everything in the coordinates and parameters.

use super::arena::{Arena, Node, SymKind};
use super::rational::Q;
use super::NodeId;

/// The two notations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notation {
    /// The metric-file language: `M * r^3 / (r^4 + a^2 * z^2)`.
    Text,
    /// LaTeX: `\frac{M r^{3}}{r^{4} + a^{2} z^{2}}`.
    Latex,
}

/// Binding strength of what a printed piece is, weakest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Power,
    Atom,
}

impl Arena {
    /// `id` in the metric-file language; parsing the text back in the same file gives the same
    /// node.
    pub fn to_text(&self, id: NodeId) -> String {
        Printer {
            arena: self,
            notation: Notation::Text,
        }
        .print(id)
        .0
    }

    /// `id` as LaTeX (math mode, without the surrounding `$`).
    pub fn to_latex(&self, id: NodeId) -> String {
        Printer {
            arena: self,
            notation: Notation::Latex,
        }
        .print(id)
        .0
    }

    /// A symbol's name as LaTeX: Greek letters spelled out become letters (`theta` → `\theta`),
    /// trailing digits and anything after an underscore become a subscript (`r1` → `r_{1}`,
    /// `f_r` → `f_{r}`).
    pub fn latex_name(name: &str) -> String {
        latex_name(name)
    }
}

struct Printer<'a> {
    arena: &'a Arena,
    notation: Notation,
}

const GREEK: [&str; 35] = [
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "varepsilon",
    "zeta",
    "eta",
    "theta",
    "vartheta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "varpi",
    "rho",
    "varrho",
    "sigma",
    "varsigma",
    "tau",
    "upsilon",
    "phi",
    "varphi",
    "chi",
    "psi",
    "omega",
    "Gamma",
    "Delta",
    "Theta",
    "Lambda",
    "Sigma",
    "Omega",
];

fn latex_name(name: &str) -> String {
    let (base, sub) = match name.split_once('_') {
        Some((b, s)) => (b, Some(s.to_owned())),
        None => {
            let cut = name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
            if cut > 0 && cut < name.len() {
                (&name[..cut], Some(name[cut..].to_owned()))
            } else {
                (name, None)
            }
        }
    };
    let base = if GREEK.contains(&base) {
        format!("\\{base}")
    } else if base.chars().count() > 1 {
        format!("\\mathrm{{{base}}}")
    } else {
        base.to_owned()
    };
    match sub {
        Some(s) => format!("{base}_{{{}}}", s.replace('_', ",")),
        None => base,
    }
}

impl Printer<'_> {
    fn latex(&self) -> bool {
        self.notation == Notation::Latex
    }

    /// The piece, wrapped in parentheses if it binds less than `min`.
    fn at(&self, id: NodeId, min: Prec) -> String {
        let (s, p) = self.print(id);
        if p < min {
            self.paren(&s)
        } else {
            s
        }
    }

    fn paren(&self, s: &str) -> String {
        if self.latex() {
            format!("\\left({s}\\right)")
        } else {
            format!("({s})")
        }
    }

    fn number(&self, q: &Q) -> (String, Prec) {
        let big = q.to_big();
        let (n, d) = (big.numer().to_string(), big.denom().to_string());
        let prec = if q.is_negative() {
            Prec::Sum
        } else if q.is_integer() {
            Prec::Atom
        } else {
            Prec::Product
        };
        match (q.is_integer(), self.latex()) {
            (true, _) => (n, prec),
            (false, false) => (format!("{n}/{d}"), prec),
            (false, true) => {
                let sign = if q.is_negative() { "-" } else { "" };
                let n = n.trim_start_matches('-');
                (format!("{sign}\\frac{{{n}}}{{{d}}}"), prec)
            }
        }
    }

    fn print(&self, id: NodeId) -> (String, Prec) {
        let a = self.arena;
        match a.node(id) {
            Node::Num(q) => self.number(q),
            Node::Sym(s) => {
                let sym = a.symbol(*s);
                let name = match (&sym.kind, self.latex()) {
                    (_, false) => sym.name.clone(),
                    (SymKind::Temp, true) => format!("\\tau_{{{}}}", sym.name),
                    (_, true) => latex_name(&sym.name),
                };
                (name, Prec::Atom)
            }
            Node::Add(c, terms) => {
                let mut out = String::new();
                let mut pieces: Vec<(bool, String)> = terms
                    .iter()
                    .map(|&t| {
                        let (neg, body) = self.signed_term(t);
                        (neg, body)
                    })
                    .collect();
                if !c.is_zero() {
                    pieces.push((c.is_negative(), self.number(&c.abs()).0));
                }
                for (i, (neg, body)) in pieces.iter().enumerate() {
                    match (i, neg) {
                        (0, true) => out.push('-'),
                        (0, false) => {}
                        (_, true) => out.push_str(" - "),
                        (_, false) => out.push_str(" + "),
                    }
                    out.push_str(body);
                }
                (out, Prec::Sum)
            }
            Node::Mul(c, factors) => {
                let (body, prec) = self.product(&c.abs(), factors);
                if c.is_negative() {
                    (format!("-{body}"), Prec::Sum)
                } else {
                    (body, prec)
                }
            }
            Node::Call(f, x) => {
                let arg = self.print(*x).0;
                if self.latex() {
                    (format!("\\{}\\left({arg}\\right)", f.name()), Prec::Atom)
                } else {
                    (format!("{}({arg})", f.name()), Prec::Atom)
                }
            }
        }
    }

    /// A term of a sum as its sign and the rest (at product strength or tighter).
    fn signed_term(&self, id: NodeId) -> (bool, String) {
        match self.arena.node(id) {
            Node::Mul(c, factors) if c.is_negative() => {
                let (body, prec) = self.product(&c.abs(), factors);
                let body = if prec < Prec::Product {
                    self.paren(&body)
                } else {
                    body
                };
                (true, body)
            }
            Node::Num(q) if q.is_negative() => (true, self.number(&q.abs()).0),
            _ => (false, self.at(id, Prec::Product)),
        }
    }

    /// `c · Π b_i^e_i` with `c > 0`: the numerator over the denominator.
    fn product(&self, c: &Q, factors: &[(NodeId, Q)]) -> (String, Prec) {
        let big = c.to_big();
        let (cn, cd) = (big.numer().to_string(), big.denom().to_string());
        let mut num: Vec<String> = Vec::new();
        let mut den: Vec<String> = Vec::new();
        let unit = cn == "1";
        if !unit {
            num.push(cn);
        }
        if cd != "1" {
            den.push(cd);
        }
        for (b, e) in factors {
            if e.is_negative() {
                den.push(self.power(*b, &e.abs()));
            } else {
                num.push(self.power(*b, e));
            }
        }
        let sep = if self.latex() { " " } else { " * " };
        let numer = if num.is_empty() {
            "1".to_owned()
        } else {
            num.join(sep)
        };
        if den.is_empty() {
            let prec = if num.len() == 1 && factors.len() == 1 && unit {
                self.power_prec(factors[0].0, &factors[0].1)
            } else {
                Prec::Product
            };
            return (numer, prec);
        }
        if self.latex() {
            return (
                format!("\\frac{{{numer}}}{{{}}}", den.join(sep)),
                Prec::Atom,
            );
        }
        // `a * b / c` reads left to right as `(a * b) / c`, which is what is meant.
        let denom = if den.len() > 1 {
            format!("({})", den.join(sep))
        } else {
            den.remove(0)
        };
        (format!("{numer} / {denom}"), Prec::Product)
    }

    /// What [`Printer::power`] of `b^e` binds as (a base that binds less is parenthesized).
    fn power_prec(&self, b: NodeId, e: &Q) -> Prec {
        if e.is_one() {
            self.print(b).1.max(Prec::Power)
        } else {
            Prec::Power
        }
    }

    /// `b^e` with `e > 0`.
    fn power(&self, b: NodeId, e: &Q) -> String {
        if e.is_one() {
            return self.at(b, Prec::Power);
        }
        if *e == Q::new(1, 2) {
            let inner = self.print(b).0;
            return if self.latex() {
                format!("\\sqrt{{{inner}}}")
            } else {
                format!("sqrt({inner})")
            };
        }
        let base = self.at(b, Prec::Atom);
        let exp = self.number(e).0;
        match (self.latex(), e.is_integer()) {
            (true, _) => format!("{base}^{{{exp}}}"),
            (false, true) => format!("{base}^{exp}"),
            (false, false) => format!("{base}^({exp})"),
        }
    }
}
