//! Differentiation by the chain rule, and substitution.
//!
//! Derivatives are memoised per `(node, variable)` in the arena, so `∂g` computed for the
//! Christoffel symbols is reused, node for node, by the Riemann tensor. Named definitions stay
//! symbols: `∂_x H` is built from `∂_x r`, which for an implicitly defined `r` (a `such that`
//! relation `F(r, …) = 0`) is `-F_x / F_r` with `r` held fixed in `F_x`.

use crate::expr::rational::Q;
use crate::expr::{Arena, Func, Node, NodeId, SymId, SymKind};
use rustc_hash::FxHashMap;

/// The pieces of an implicit definition `F(s, …) = 0`, with `s` replaced by a placeholder
/// `held` so that partial derivatives can hold `s` fixed.
#[derive(Clone, Copy, Debug)]
pub struct Implicit {
    /// `F` with `s` replaced by `held`.
    pub relation: NodeId,
    /// `∂F/∂s`, still in terms of `held`.
    pub d_relation: NodeId,
    /// The placeholder symbol.
    pub held: SymId,
}

impl Arena {
    /// `∂ id / ∂ var`, where `var` is a coordinate, a parameter or a placeholder symbol.
    pub fn diff(&mut self, id: NodeId, var: SymId) -> NodeId {
        if let Some(&d) = self.diff_memo.get(&(id, var)) {
            return d;
        }
        let d = match self.node(id).clone() {
            Node::Num(_) => self.int(0),
            Node::Sym(s) => self.diff_symbol(s, var),
            Node::Add(_, ts) => {
                let ds: Vec<NodeId> = ts.iter().map(|&t| self.diff(t, var)).collect();
                self.add(&ds)
            }
            Node::Mul(c, fs) => {
                let mut terms = Vec::with_capacity(fs.len());
                for (i, (b, e)) in fs.iter().enumerate() {
                    let db = self.diff(*b, var);
                    if self.is_zero(db) {
                        continue;
                    }
                    let mut factors: Vec<(NodeId, Q)> = Vec::with_capacity(fs.len() + 1);
                    for (j, (bj, ej)) in fs.iter().enumerate() {
                        if i == j {
                            factors.push((*bj, ej - &Q::one()));
                        } else {
                            factors.push((*bj, ej.clone()));
                        }
                    }
                    factors.push((db, Q::one()));
                    terms.push(self.mul_pow(&c * e, &factors));
                }
                self.add(&terms)
            }
            Node::Call(f, x) => {
                let dx = self.diff(x, var);
                if self.is_zero(dx) {
                    dx
                } else {
                    let outer = match f {
                        Func::Sin => self.call(Func::Cos, x),
                        Func::Cos => {
                            let s = self.call(Func::Sin, x);
                            self.neg(s)
                        }
                        Func::Tan => {
                            let c = self.call(Func::Cos, x);
                            self.powi(c, -2)
                        }
                        Func::Exp => id,
                        Func::Log => self.powi(x, -1),
                    };
                    self.mul(&[outer, dx])
                }
            }
        };
        self.diff_memo.insert((id, var), d);
        d
    }

    /// `∂s/∂var` for a symbol.
    fn diff_symbol(&mut self, s: SymId, var: SymId) -> NodeId {
        if s == var {
            return self.int(1);
        }
        if let Some(&d) = self.sym_diff.get(&(s, var)) {
            return d;
        }
        let d = match self.symbol(s).kind.clone() {
            SymKind::Coord(_) | SymKind::Param | SymKind::Temp => self.int(0),
            SymKind::Def {
                value,
                relation: None,
            } => self.diff(value, var),
            SymKind::Def {
                relation: Some(_), ..
            } => {
                let imp = self.implicit(s);
                let s_node = self.sym(s);
                let held_node = self.sym(imp.held);
                let back: FxHashMap<NodeId, NodeId> = [(held_node, s_node)].into_iter().collect();
                let f_var = self.diff(imp.relation, var);
                if self.is_zero(f_var) {
                    f_var
                } else {
                    let f_var = self.subst(f_var, &back);
                    let f_s = self.subst(imp.d_relation, &back);
                    let q = self.div(f_var, f_s);
                    self.neg(q)
                }
            }
            SymKind::Opaque { base, deps, orders } => match self.symbol(var).kind {
                SymKind::Coord(c) => match deps.iter().position(|&d| d == c) {
                    Some(k) => {
                        let mut orders = orders.clone();
                        orders[k] += 1;
                        let ds = self.opaque_derivative(base, &deps, orders);
                        self.sym(ds)
                    }
                    None => self.int(0),
                },
                _ => self.int(0),
            },
        };
        self.sym_diff.insert((s, var), d);
        d
    }

    /// The symbol for a partial derivative of an opaque function, created on first use.
    fn opaque_derivative(&mut self, base: SymId, deps: &[usize], orders: Vec<u32>) -> SymId {
        let mut name = format!("{}_d", self.symbol(base).name);
        for (k, &o) in orders.iter().enumerate() {
            let cname = self.coordinate_name(deps[k]);
            for _ in 0..o {
                name.push_str(&cname);
            }
        }
        if let Some(s) = self.symbol_by_name(&name) {
            return s;
        }
        self.new_symbol(
            name,
            SymKind::Opaque {
                base,
                deps: deps.to_vec(),
                orders,
            },
        )
    }

    /// The name of coordinate `i`, or `x{i}` if none is declared.
    pub fn coordinate_name(&self, i: usize) -> String {
        self.symbols()
            .iter()
            .find(|s| matches!(s.kind, SymKind::Coord(j) if j == i))
            .map(|s| s.name.clone())
            .unwrap_or_else(|| format!("x{i}"))
    }

    /// The implicit relation of a definition, prepared for differentiation (cached).
    pub fn implicit(&mut self, s: SymId) -> Implicit {
        if let Some(imp) = self.implicits.get(&s) {
            return *imp;
        }
        let relation = match self.symbol(s).kind {
            SymKind::Def {
                relation: Some(f), ..
            } => f,
            _ => panic!("implicit() called on a symbol without a relation"),
        };
        let name = format!("{}#held", self.symbol(s).name);
        let held = self.new_symbol(name, SymKind::Temp);
        let map: FxHashMap<NodeId, NodeId> = [(self.sym(s), self.sym(held))].into_iter().collect();
        let relation = self.subst(relation, &map);
        let d_relation = self.diff(relation, held);
        let imp = Implicit {
            relation,
            d_relation,
            held,
        };
        self.implicits.insert(s, imp);
        imp
    }

    /// Replaces nodes by nodes (typically symbols by expressions), rebuilding canonically.
    /// Definitions' values are not entered: substitute into a definition's symbol node.
    pub fn subst(&mut self, id: NodeId, map: &FxHashMap<NodeId, NodeId>) -> NodeId {
        let mut memo: FxHashMap<NodeId, NodeId> = FxHashMap::default();
        self.subst_memo(id, map, &mut memo)
    }

    fn subst_memo(
        &mut self,
        id: NodeId,
        map: &FxHashMap<NodeId, NodeId>,
        memo: &mut FxHashMap<NodeId, NodeId>,
    ) -> NodeId {
        if let Some(&r) = map.get(&id) {
            return r;
        }
        if let Some(&r) = memo.get(&id) {
            return r;
        }
        let r = match self.node(id).clone() {
            Node::Num(_) | Node::Sym(_) => id,
            Node::Add(c, ts) => {
                let mut parts: Vec<NodeId> =
                    ts.iter().map(|&t| self.subst_memo(t, map, memo)).collect();
                let cn = self.num(c);
                parts.push(cn);
                self.add(&parts)
            }
            Node::Mul(c, fs) => {
                let parts: Vec<(NodeId, Q)> = fs
                    .iter()
                    .map(|(b, e)| (self.subst_memo(*b, map, memo), e.clone()))
                    .collect();
                self.mul_pow(c, &parts)
            }
            Node::Call(f, x) => {
                let x = self.subst_memo(x, map, memo);
                self.call(f, x)
            }
        };
        memo.insert(id, r);
        r
    }

    /// Replaces every definition symbol by its value, recursively (for checks and the raw,
    /// un-shared form of an expression).
    pub fn expand_definitions(&mut self, id: NodeId) -> NodeId {
        let mut map: FxHashMap<NodeId, NodeId> = FxHashMap::default();
        let defs: Vec<(SymId, NodeId)> = self
            .symbols()
            .iter()
            .enumerate()
            .filter_map(|(i, s)| match s.kind {
                SymKind::Def { value, .. } => Some((SymId(i as u32), value)),
                _ => None,
            })
            .collect();
        for (s, value) in defs {
            // Definitions are declared in dependence order, so earlier ones are already mapped.
            let v = self.subst(value, &map);
            map.insert(self.sym(s), v);
        }
        self.subst(id, &map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn implicit_derivative_matches_explicit() {
        // r^2 = x^2 + y^2 defined implicitly: dr/dx = x / r.
        let mut a = Arena::new();
        let x = a.new_symbol("x", SymKind::Coord(0));
        let y = a.new_symbol("y", SymKind::Coord(1));
        let (xn, yn) = (a.sym(x), a.sym(y));
        let x2 = a.powi(xn, 2);
        let y2 = a.powi(yn, 2);
        let s = a.add(&[x2, y2]);
        let value = a.sqrt(s);
        let r = a.new_symbol(
            "r",
            SymKind::Def {
                value,
                relation: None,
            },
        );
        let rn = a.sym(r);
        let r2 = a.powi(rn, 2);
        let rel = a.sub(r2, s);
        a.set_symbol_kind(
            r,
            SymKind::Def {
                value,
                relation: Some(rel),
            },
        );
        let d = a.diff(rn, x);
        let expect = a.div(xn, rn);
        assert_eq!(d, expect, "{}", a.display(d));
    }

    #[test]
    fn product_rule_and_chain_rule() {
        let mut a = Arena::new();
        let x = a.new_symbol("x", SymKind::Coord(0));
        let xn = a.sym(x);
        let s = a.call(Func::Sin, xn);
        let p = a.mul(&[xn, s]);
        let d = a.diff(p, x);
        let c = a.call(Func::Cos, xn);
        let xc = a.mul(&[xn, c]);
        let expect = a.add(&[s, xc]);
        assert_eq!(d, expect);
    }
}
