//! Multiply-adds: `c + a * b` written `mul_add(a, b, c)`.
//!
//! Rust never fuses a multiplication and an addition by itself (the result would round once
//! instead of twice), so the generated code asks for it: `crate::math::mul_add` is one
//! instruction where the target has it (x86-64 with `fma`, AArch64) and `a * b + c` elsewhere.
//! Where it is one instruction the largest functions get a tenth shorter, and their size is
//! what they cost once it passes the instruction cache (see docs/performance.md, "The instruction cache").
//!
//! The pass works on the statements of the IR, one at a time: in every sum that has a product
//! among its terms the products are fused onto the other terms, bottom up, in chains of at most
//! four terms (`mul_add(a3, b3, mul_add(a2, b2, t1))`), the chains added up. A sum without a
//! product, and every other expression, stays as it was, with its parentheses.

use super::ir::{Assign, Expr, Func, Op, Statement};

/// `body` with its multiply-adds fused, statement by statement (into scopes and loops).
pub(super) fn body(body: Vec<Statement>) -> Vec<Statement> {
    body.into_iter().map(statement).collect()
}

fn statement(statement: Statement) -> Statement {
    match statement {
        Statement::Let(names, value) => Statement::Let(names, fuse(value)),
        Statement::Return(value) => Statement::Return(fuse(value)),
        // `x -= a * b` is `x = mul_add(a, -b, x)`.
        Statement::Assign(place, Assign::Sub, Expr::Binary(Op::Mul, a, b)) => {
            let fused = mul_add(fuse(*a), fuse(negate(*b)), place.value());
            Statement::Assign(place, Assign::Set, fused)
        }
        Statement::Assign(place, op, value) => Statement::Assign(place, op, fuse(value)),
        Statement::Scope {
            outputs,
            body: inner,
        } => Statement::Scope {
            outputs,
            body: body(inner),
        },
        Statement::ColumnLoop(inner) => Statement::ColumnLoop(body(inner)),
    }
}

/// `mul_add(a, b, c)`; an argument needs no parentheses of its own.
fn mul_add(a: Expr, b: Expr, c: Expr) -> Expr {
    let bare = |e: Expr| match e {
        Expr::Paren(inner) => *inner,
        other => other,
    };
    Expr::call(Func::MulAdd, vec![bare(a), bare(b), bare(c)])
}

/// The most terms one chain of multiply-adds takes: a longer sum is cut into chains of this
/// many, added up, so no call nests more than three deep (and the chains run in parallel).
const CHAIN: usize = 4;

/// Every sum and difference below and at `e` with its products fused (see [`chain`]).
fn fuse(e: Expr) -> Expr {
    match e {
        Expr::Atom(_) => e,
        // A sum fused into one call needs its parentheses no more.
        Expr::Paren(inner) => match fuse(*inner) {
            call @ Expr::Call(..) => call,
            inner => inner.paren(),
        },
        Expr::Neg(inner) => Expr::Neg(Box::new(fuse(*inner))),
        Expr::Call(func, args) => Expr::Call(func, args.into_iter().map(fuse).collect()),
        Expr::Binary(Op::Add | Op::Sub, ..) => {
            let terms: Vec<(bool, Expr)> = terms(e)
                .into_iter()
                .map(|(minus, t)| (minus, fuse(t)))
                .collect();
            // A sum without a product is left as it was written.
            if !terms.iter().any(|(_, t)| is_product(t)) {
                let mut terms = terms.into_iter();
                let first = terms.next().map_or(Expr::number(0.0), |(_, t)| t);
                return terms.fold(first, |sum, (minus, t)| {
                    Expr::Binary(additive(minus), Box::new(sum), Box::new(t))
                });
            }
            let mut terms = terms.into_iter();
            let mut sum = chain(terms.by_ref().take(CHAIN).collect(), true).1;
            loop {
                let group: Vec<(bool, Expr)> = terms.by_ref().take(CHAIN).collect();
                if group.is_empty() {
                    return sum;
                }
                let (minus, g) = chain(group, false);
                sum = Expr::Binary(additive(minus), Box::new(sum), Box::new(g));
            }
        }
        Expr::Binary(op, l, r) => Expr::Binary(op, Box::new(fuse(*l)), Box::new(fuse(*r))),
    }
}

fn additive(minus: bool) -> Op {
    if minus { Op::Sub } else { Op::Add }
}

/// The terms of a sum written `t1 ± t2 ± ...` (not into parentheses), each with whether it is
/// subtracted.
fn terms(e: Expr) -> Vec<(bool, Expr)> {
    let mut out = Vec::new();
    let mut e = e;
    while let Expr::Binary(op @ (Op::Add | Op::Sub), l, r) = e {
        out.push((op == Op::Sub, *r));
        e = *l;
    }
    out.push((false, e));
    out.reverse();
    out
}

/// A few terms as one chain: a term that is not a product first (the addend), then each
/// product fused onto what is before it, `mul_add(a, ±b, sum)`. The `leading` chain of a sum
/// is its value (`(false, chain)`); a later one is written for its first term added, with
/// `true` when the whole chain is to be subtracted.
fn chain(mut terms: Vec<(bool, Expr)>, leading: bool) -> (bool, Expr) {
    let base = terms.iter().position(|(_, t)| !is_product(t)).unwrap_or(0);
    let (minus, first) = terms.remove(base);
    let (minus, mut sum) = match (leading, minus) {
        (true, true) => (false, negate(first)),
        _ => (minus, first),
    };
    for (m, t) in terms {
        let subtract = m != minus;
        sum = match t {
            Expr::Binary(Op::Mul, a, b) => {
                let b = if subtract { negate(*b) } else { *b };
                mul_add(*a, b, sum)
            }
            t => Expr::Binary(additive(subtract), Box::new(sum), Box::new(t)),
        };
    }
    (minus, sum)
}

/// Whether `e` is a product `a * b` (`a` the product of the factors before the last).
fn is_product(e: &Expr) -> bool {
    matches!(e, Expr::Binary(Op::Mul, ..))
}

/// `-e`, written without a double negation, a product as `-a * b`.
fn negate(e: Expr) -> Expr {
    match e {
        Expr::Neg(inner) => *inner,
        Expr::Binary(Op::Mul, a, b) => Expr::Binary(Op::Mul, Box::new(negate(*a)), b),
        other => Expr::Neg(Box::new(other)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::ir::{Atom, Index, Name, Place};

    fn v(name: &str) -> Expr {
        Expr::local(&Name::from(name))
    }

    fn add(a: Expr, b: Expr) -> Expr {
        a.then(Op::Add, b)
    }

    fn sub(a: Expr, b: Expr) -> Expr {
        a.then(Op::Sub, b)
    }

    fn mul(a: Expr, b: Expr) -> Expr {
        a.then(Op::Mul, b)
    }

    /// The text of `let t = e;` once fused.
    fn fused(e: Expr) -> String {
        statement(Statement::bind(&Name::from("t"), e)).line()
    }

    #[test]
    fn a_product_in_a_sum_is_fused_with_what_it_is_added_to() {
        let (a, b, c) = (v("a"), v("b"), v("c"));
        assert_eq!(
            fused(add(a.clone(), mul(b.clone(), c.clone()))),
            "let t = mul_add(b, c, a);"
        );
        assert_eq!(
            fused(add(mul(b.clone(), c.clone()), a.clone())),
            "let t = mul_add(b, c, a);"
        );
        assert_eq!(
            fused(sub(a.clone(), mul(b.clone(), c.clone()))),
            "let t = mul_add(b, -c, a);"
        );
        assert_eq!(
            fused(sub(mul(b.clone(), c.clone()), a.clone())),
            "let t = mul_add(b, c, -a);"
        );
        assert_eq!(
            fused(add(mul(mul(a.clone(), b.clone()), c.clone()), v("d"))),
            "let t = mul_add(a * b, c, d);"
        );
        let store = Statement::store(
            "h",
            vec![Index::At(0), Index::At(1)],
            sub(add(mul(a, b), mul(c, v("d"))), v("e")),
        );
        assert_eq!(
            statement(store).line(),
            "h[0][1] = mul_add(c, d, mul_add(a, b, -e));"
        );
    }

    #[test]
    fn the_shape_of_sums_and_every_other_expression_stay() {
        let (a, b, c, d, e) = (v("a"), v("b"), v("c"), v("d"), v("e"));
        let grouped = add(
            add(mul(a.clone(), b.clone()), c.clone()).paren(),
            sub(d.clone(), mul(Expr::number(0.5), e.clone())).paren(),
        );
        assert_eq!(
            fused(grouped),
            "let t = mul_add(a, b, c) + mul_add(0.5, -e, d);"
        );
        for unchanged in [
            sub(add(a.clone(), b.clone()), c.clone()),
            mul(a.clone(), b.clone()).minus(),
            a.clone().then(Op::Div, add(b.clone(), c.clone()).paren()),
            mul(
                mul(
                    Expr::number(2.5),
                    Expr::Atom(Atom::Param(Name::from("mass_1"))),
                ),
                v("x"),
            ),
            add(a.clone(), b.clone()).paren().minus(),
        ] {
            let mut text = String::new();
            unchanged.write(&mut text);
            assert_eq!(fused(unchanged), format!("let t = {text};"));
        }
        assert_eq!(
            fused(add(mul(a.clone(), b.clone()), c.clone()).paren().minus()),
            "let t = -mul_add(a, b, c);"
        );
        assert_eq!(
            fused(add(
                mul(Expr::number(2.0), add(a.clone(), b.clone()).paren()),
                c.clone()
            )),
            "let t = mul_add(2.0, a + b, c);"
        );
        let terms = [mul(a.clone(), b.clone()), c, mul(d, e), mul(v("f"), v("g"))];
        let sum = terms.into_iter().fold(v("x"), sub);
        assert_eq!(
            fused(sum),
            "let t = mul_add(d, -e, mul_add(a, -b, x) - c) - f * g;"
        );
    }

    #[test]
    fn a_long_sum_becomes_chains_of_four_terms_added_up() {
        let sum = (1..=9)
            .map(|i| mul(v(&format!("a{i}")), v(&format!("b{i}"))))
            .reduce(add)
            .unwrap();
        assert_eq!(
            fused(sub(v("x"), sum)),
            "let t = mul_add(a3, b3, mul_add(a2, b2, mul_add(a1, -b1, x))) \
             + mul_add(a7, b7, mul_add(a6, b6, mul_add(a5, b5, a4 * b4))) \
             + mul_add(a9, b9, a8 * b8);"
        );
    }

    #[test]
    fn a_compound_update_by_a_product_becomes_one_multiply_add() {
        let update = |x: &str, op, value| {
            statement(Statement::Assign(Place::Local(Name::from(x)), op, value)).line()
        };
        assert_eq!(
            update("x_3", Assign::Sub, mul(v("l_4_3"), v("x_4"))),
            "x_3 = mul_add(l_4_3, -x_4, x_3);"
        );
        assert_eq!(update("x_3", Assign::Mul, v("inv_d_3")), "x_3 *= inv_d_3;");
        assert_eq!(update("x_2", Assign::Set, v("y")), "x_2 = y;");
    }
}
