//! Multiply-adds: `c + a * b` written `mul_add(a, b, c)`.
//!
//! Rust never fuses a multiplication and an addition by itself (the result would round once
//! instead of twice), so the generated code asks for it: `crate::math::mul_add` is one
//! instruction where the target has it (x86-64 with `fma`, AArch64) and `a * b + c` elsewhere.
//! Where it is one instruction the largest functions get a tenth shorter, and their size is
//! what they cost once it passes the instruction cache (see docs/performance.md, "The instruction cache").
//!
//! The rewrite works on the text the schedule wrote, one statement at a time: a line with a
//! product and a sum is parsed, and in every sum that has a product among its terms the
//! products are fused onto the other terms, bottom up, in chains of at most four terms
//! (`mul_add(a3, b3, mul_add(a2, b2, t1))`), the chains added up. A sum without a product, and
//! every other expression, is printed again as it was, with its parentheses; a line it cannot
//! parse is left as it is.

use super::text::Statement;

/// `body` with its multiply-adds fused, statement by statement (into scopes and loops).
pub(super) fn body(body: Vec<Statement>) -> Vec<Statement> {
    body.into_iter().map(statement).collect()
}

fn statement(statement: Statement) -> Statement {
    match statement {
        Statement::Line(line) => Statement::Line(line_fused(&line).unwrap_or(line)),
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

/// One statement as written by the emitter: `let x = e;`, `target = e;`, `x -= e;`, `x += e;`,
/// `x *= e;` or a function's final expression `e`.
fn line_fused(line: &str) -> Option<String> {
    if line.starts_with("//") || !has_product_and_sum(line) {
        return None;
    }
    let Some(body) = line.strip_suffix(';') else {
        return Some(print(&fuse(parse(line)?)));
    };
    for (op, sign) in [(" -= ", -1.0), (" += ", 1.0)] {
        if let Some((target, value)) = body.split_once(op)
            && is_place(target)
        {
            // `x -= a * b` is `x = mul_add(a, -b, x)`.
            return Some(match parse(value)? {
                Expr::Binary('*', a, b) => {
                    let b = if sign < 0.0 { negate(*b) } else { *b };
                    let fused = mul_add(fuse(*a), fuse(b), Expr::Atom(target));
                    format!("{target} = {};", print(&fused))
                }
                value => format!("{target}{op}{};", print(&fuse(value))),
            });
        }
    }
    let (head, value) = body.split_once(" = ").or_else(|| body.split_once(" *= "))?;
    let op = if body[head.len()..].starts_with(" = ") {
        " = "
    } else {
        " *= "
    };
    Some(format!("{head}{op}{};", print(&fuse(parse(value)?))))
}

/// Whether `line` has a binary `*` and a binary `+` or `-` (or `+=`, `-=`): most lines have no
/// product or no sum, nothing to fuse, and are not parsed. One pass over the bytes.
fn has_product_and_sum(line: &str) -> bool {
    let (mut product, mut sum) = (false, false);
    for w in line.as_bytes().windows(3) {
        if w[0] != b' ' {
            continue;
        }
        match (w[1], w[2]) {
            (b'*', b' ') => product = true,
            (b'+' | b'-', b' ' | b'=') => sum = true,
            _ => {}
        }
        if product && sum {
            return true;
        }
    }
    false
}

/// A local or an element of an output (`x_3`, `h[2][1]`): what a compound assignment changes.
fn is_place(text: &str) -> bool {
    !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '[' | ']'))
}

/// An expression as the emitter writes them.
#[derive(Debug, PartialEq)]
enum Expr<'t> {
    /// A name, a number, a field (`p.mass`) or an element (`qdd[3]`), as written.
    Atom(&'t str),
    /// `(e)`, kept as the emitter wrote it: its sums' shape is what lets additions run in
    /// parallel.
    Paren(Box<Expr<'t>>),
    /// `-e`.
    Neg(Box<Expr<'t>>),
    /// `l op r`, `op` one of `+ - * /`.
    Binary(char, Box<Expr<'t>>, Box<Expr<'t>>),
    /// `f(a, b, ...)`.
    Call(&'t str, Vec<Expr<'t>>),
}

/// `mul_add(a, b, c)`; an argument needs no parentheses of its own.
fn mul_add<'t>(a: Expr<'t>, b: Expr<'t>, c: Expr<'t>) -> Expr<'t> {
    let bare = |e: Expr<'t>| match e {
        Expr::Paren(inner) => *inner,
        other => other,
    };
    Expr::Call("mul_add", vec![bare(a), bare(b), bare(c)])
}

/// The most terms one chain of multiply-adds takes: a longer sum is cut into chains of this
/// many, added up, so no call nests more than three deep (and the chains run in parallel).
const CHAIN: usize = 4;

/// Every sum and difference below and at `e` with its products fused (see [`chain`]).
fn fuse(e: Expr<'_>) -> Expr<'_> {
    match e {
        Expr::Atom(_) => e,
        // A sum fused into one call needs its parentheses no more.
        Expr::Paren(inner) => match fuse(*inner) {
            call @ Expr::Call(..) => call,
            inner => Expr::Paren(Box::new(inner)),
        },
        Expr::Neg(inner) => Expr::Neg(Box::new(fuse(*inner))),
        Expr::Call(name, args) => Expr::Call(name, args.into_iter().map(fuse).collect()),
        Expr::Binary('+' | '-', ..) => {
            let terms: Vec<(bool, Expr)> = terms(e)
                .into_iter()
                .map(|(minus, t)| (minus, fuse(t)))
                .collect();
            // A sum without a product is left as it was written.
            if !terms.iter().any(|(_, t)| is_product(t)) {
                let mut terms = terms.into_iter();
                let first = terms.next().map_or(Expr::Atom("0.0"), |(_, t)| t);
                return terms.fold(first, |sum, (minus, t)| {
                    let op = if minus { '-' } else { '+' };
                    Expr::Binary(op, Box::new(sum), Box::new(t))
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
                let op = if minus { '-' } else { '+' };
                sum = Expr::Binary(op, Box::new(sum), Box::new(g));
            }
        }
        Expr::Binary(op, l, r) => Expr::Binary(op, Box::new(fuse(*l)), Box::new(fuse(*r))),
    }
}

/// The terms of a sum written `t1 ± t2 ± ...` (not into parentheses), each with whether it is
/// subtracted.
fn terms(e: Expr<'_>) -> Vec<(bool, Expr<'_>)> {
    let mut out = Vec::new();
    let mut e = e;
    while let Expr::Binary(op @ ('+' | '-'), l, r) = e {
        out.push((op == '-', *r));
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
fn chain(mut terms: Vec<(bool, Expr<'_>)>, leading: bool) -> (bool, Expr<'_>) {
    let base = terms.iter().position(|(_, t)| !is_product(t)).unwrap_or(0);
    let (minus, first) = terms.remove(base);
    let (minus, mut sum) = match (leading, minus) {
        (true, true) => (false, negate(first)),
        _ => (minus, first),
    };
    for (m, t) in terms {
        let subtract = m != minus;
        sum = match t {
            Expr::Binary('*', a, b) => {
                let b = if subtract { negate(*b) } else { *b };
                mul_add(*a, b, sum)
            }
            t => {
                let op = if subtract { '-' } else { '+' };
                Expr::Binary(op, Box::new(sum), Box::new(t))
            }
        };
    }
    (minus, sum)
}

/// Whether `e` is a product `a * b` (`a` the product of the factors before the last).
fn is_product(e: &Expr) -> bool {
    matches!(e, Expr::Binary('*', ..))
}

/// `-e`, written without a double negation, a product as `-a * b`.
fn negate(e: Expr<'_>) -> Expr<'_> {
    match e {
        Expr::Neg(inner) => *inner,
        Expr::Binary('*', a, b) => Expr::Binary('*', Box::new(negate(*a)), b),
        other => Expr::Neg(Box::new(other)),
    }
}

/// Binding strength: sums, products, negation, then what needs no parentheses.
fn precedence(e: &Expr) -> u8 {
    match e {
        Expr::Binary('+' | '-', ..) => 1,
        Expr::Binary(..) => 2,
        Expr::Neg(_) => 3,
        Expr::Atom(_) | Expr::Paren(_) | Expr::Call(..) => 4,
    }
}

fn print(e: &Expr) -> String {
    let mut out = String::new();
    write(e, &mut out);
    out
}

fn write(e: &Expr, out: &mut String) {
    match e {
        Expr::Atom(text) => out.push_str(text),
        Expr::Paren(inner) => {
            out.push('(');
            write(inner, out);
            out.push(')');
        }
        Expr::Neg(inner) => {
            out.push('-');
            write_wrapped(inner, precedence(inner) < 3, out);
        }
        Expr::Binary(op, l, r) => {
            let own = precedence(e);
            write_wrapped(l, precedence(l) < own, out);
            out.push(' ');
            out.push(*op);
            out.push(' ');
            write_wrapped(r, precedence(r) <= own, out);
        }
        Expr::Call(name, args) => {
            out.push_str(name);
            out.push('(');
            for (i, arg) in args.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write(arg, out);
            }
            out.push(')');
        }
    }
}

fn write_wrapped(e: &Expr, wrap: bool, out: &mut String) {
    if wrap {
        out.push('(');
        write(e, out);
        out.push(')');
    } else {
        write(e, out);
    }
}

/// The expression `text`, or `None` when it is not one of the emitter's.
fn parse(text: &str) -> Option<Expr<'_>> {
    let mut parser = Parser {
        bytes: text.as_bytes(),
        text,
        at: 0,
    };
    let e = parser.sum()?;
    parser.skip_spaces();
    (parser.at == text.len()).then_some(e)
}

struct Parser<'t> {
    bytes: &'t [u8],
    text: &'t str,
    at: usize,
}

impl<'t> Parser<'t> {
    fn skip_spaces(&mut self) {
        while self.bytes.get(self.at) == Some(&b' ') {
            self.at += 1;
        }
    }

    /// The next binary operator of the given kind (` + `, ` - ` or ` * `, ` / `), taken.
    fn operator(&mut self, kinds: &[u8]) -> Option<char> {
        let save = self.at;
        self.skip_spaces();
        match self.bytes.get(self.at) {
            Some(&c) if kinds.contains(&c) && self.bytes.get(self.at + 1) == Some(&b' ') => {
                self.at += 1;
                Some(c as char)
            }
            _ => {
                self.at = save;
                None
            }
        }
    }

    fn sum(&mut self) -> Option<Expr<'t>> {
        let mut e = self.product()?;
        while let Some(op) = self.operator(b"+-") {
            let r = self.product()?;
            e = Expr::Binary(op, Box::new(e), Box::new(r));
        }
        Some(e)
    }

    fn product(&mut self) -> Option<Expr<'t>> {
        let mut e = self.unary()?;
        while let Some(op) = self.operator(b"*/") {
            let r = self.unary()?;
            e = Expr::Binary(op, Box::new(e), Box::new(r));
        }
        Some(e)
    }

    fn unary(&mut self) -> Option<Expr<'t>> {
        self.skip_spaces();
        if self.bytes.get(self.at) == Some(&b'-') {
            self.at += 1;
            return Some(Expr::Neg(Box::new(self.unary()?)));
        }
        self.primary()
    }

    fn primary(&mut self) -> Option<Expr<'t>> {
        self.skip_spaces();
        let start = self.at;
        match *self.bytes.get(self.at)? {
            b'(' => {
                self.at += 1;
                let inner = self.sum()?;
                self.skip_spaces();
                self.expect(b')')?;
                Some(Expr::Paren(Box::new(inner)))
            }
            c if c.is_ascii_digit() => {
                // A number, its exponent's sign included (`1.5e-3`).
                while let Some(&c) = self.bytes.get(self.at) {
                    let exponent_sign =
                        matches!(c, b'-' | b'+') && matches!(self.bytes[self.at - 1], b'e' | b'E');
                    if !(c.is_ascii_alphanumeric() || c == b'.' || exponent_sign) {
                        break;
                    }
                    self.at += 1;
                }
                Some(Expr::Atom(&self.text[start..self.at]))
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                self.name();
                if self.bytes.get(self.at) == Some(&b'(') {
                    let name = &self.text[start..self.at];
                    self.at += 1;
                    return Some(Expr::Call(name, self.arguments()?));
                }
                // Fields and elements: `p.mass`, `qdd[3]`, `h[2][j]`.
                loop {
                    match self.bytes.get(self.at) {
                        Some(b'.') => {
                            self.at += 1;
                            self.name();
                        }
                        Some(b'[') => {
                            let close = self.text[self.at..].find(']')?;
                            self.at += close + 1;
                        }
                        _ => break,
                    }
                }
                Some(Expr::Atom(&self.text[start..self.at]))
            }
            _ => None,
        }
    }

    fn name(&mut self) {
        while let Some(&c) = self.bytes.get(self.at) {
            if !(c.is_ascii_alphanumeric() || c == b'_') {
                break;
            }
            self.at += 1;
        }
    }

    /// `a, b, ...)` after a call's `(`.
    fn arguments(&mut self) -> Option<Vec<Expr<'t>>> {
        let mut args = Vec::new();
        loop {
            args.push(self.sum()?);
            self.skip_spaces();
            match *self.bytes.get(self.at)? {
                b',' => self.at += 1,
                b')' => {
                    self.at += 1;
                    return Some(args);
                }
                _ => return None,
            }
        }
    }

    fn expect(&mut self, c: u8) -> Option<()> {
        (self.bytes.get(self.at) == Some(&c)).then(|| self.at += 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fused(line: &str) -> String {
        line_fused(line).unwrap_or_else(|| line.to_string())
    }

    #[test]
    fn a_product_in_a_sum_is_fused_with_what_it_is_added_to() {
        assert_eq!(fused("let t = a + b * c;"), "let t = mul_add(b, c, a);");
        assert_eq!(fused("let t = b * c + a;"), "let t = mul_add(b, c, a);");
        assert_eq!(fused("let t = a - b * c;"), "let t = mul_add(b, -c, a);");
        assert_eq!(fused("let t = b * c - a;"), "let t = mul_add(b, c, -a);");
        assert_eq!(
            fused("let t = a * b * c + d;"),
            "let t = mul_add(a * b, c, d);"
        );
        assert_eq!(
            fused("h[0][1] = a * b + c * d - e;"),
            "h[0][1] = mul_add(c, d, mul_add(a, b, -e));"
        );
    }

    #[test]
    fn the_shape_of_sums_and_every_other_expression_stay() {
        assert_eq!(
            fused("let t = (a * b + c) + (d - 0.5 * e);"),
            "let t = mul_add(a, b, c) + mul_add(0.5, -e, d);"
        );
        for line in [
            "let t = a + b - c;",
            "let (s, c) = sincos(q_1);",
            "let t = -a * b;",
            "let t = a / (b + c);",
            "let t = 2.5 * p.mass_1 * qdd[3];",
            "let t = -(a + b);",
        ] {
            assert_eq!(fused(line), line);
        }
        assert_eq!(fused("let t = -(a * b + c);"), "let t = -mul_add(a, b, c);");
        assert_eq!(
            fused("let t = 1.5e-3 * a + b;"),
            "let t = mul_add(1.5e-3, a, b);"
        );
        assert_eq!(
            fused("let t = 2.0 * (a + b) + c;"),
            "let t = mul_add(2.0, a + b, c);"
        );
        assert_eq!(fused("a + b * c"), "mul_add(b, c, a)");
        assert_eq!(
            fused("let t = x - a * b - c - d * e - f * g;"),
            "let t = mul_add(d, -e, mul_add(a, -b, x) - c) - f * g;"
        );
    }

    #[test]
    fn a_long_sum_becomes_chains_of_four_terms_added_up() {
        let sum = (1..=9)
            .map(|i| format!("a{i} * b{i}"))
            .collect::<Vec<_>>()
            .join(" + ");
        assert_eq!(
            fused(&format!("let t = x - {sum};")),
            "let t = mul_add(a3, b3, mul_add(a2, b2, mul_add(a1, -b1, x))) \
             + mul_add(a7, b7, mul_add(a6, b6, mul_add(a5, b5, a4 * b4))) \
             + mul_add(a9, b9, a8 * b8);"
        );
    }

    #[test]
    fn a_compound_update_by_a_product_becomes_one_multiply_add() {
        assert_eq!(
            fused("x_3 -= l_4_3 * x_4;"),
            "x_3 = mul_add(l_4_3, -x_4, x_3);"
        );
        assert_eq!(fused("h_2_1 += a * b;"), "h_2_1 = mul_add(a, b, h_2_1);");
        assert_eq!(fused("x_3 *= inv_d_3;"), "x_3 *= inv_d_3;");
        assert_eq!(fused("qdd[2] = x_2;"), "qdd[2] = x_2;");
    }

    #[test]
    fn a_line_it_cannot_read_is_left_alone() {
        assert_eq!(fused("// a * b + c"), "// a * b + c");
        assert_eq!(line_fused("let t = a +;"), None);
    }
}
