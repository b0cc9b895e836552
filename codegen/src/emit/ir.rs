//! The statement IR of a generated function: a typed list of statements, each a binding, a
//! store or an update over expressions of locals, parameters, numbers and array elements.
//!
//! The schedule, the factorization and the outputs write their code in it; every later pass
//! works on it (stores moved up, long bodies cut into scopes, multiply-adds formed, operations
//! counted), and [`Statement::line`] prints a statement once, at the end, for
//! [`super::text::render`] to lay out.
//!
//! An expression is kept in the shape Rust reads its printed text in: sums and products lean to
//! the left (`a - b + c` is `(a - b) + c`), a unary minus takes the operand right after it
//! (`-a * b` is `(-a) * b`), and parentheses are nodes of their own. [`Expr::then`] and
//! [`Expr::minus`] build that shape as the text would read, so [`Expr::write`] gives back
//! exactly the text, with no parenthesis added or lost.

use std::sync::Arc;

use super::OpCount;

/// A float literal as Rust reads it back exactly: the shortest representation, with `.0`
/// when it would otherwise read as an integer.
fn float(x: f64) -> String {
    let mut s = format!("{x}");
    if !s.contains('.') && !s.contains('e') && !s.contains("inf") && !s.contains("NaN") {
        s.push_str(".0");
    }
    s
}

/// `-x` for negative numbers, the literal otherwise.
fn signed_float(x: f64) -> String {
    if x < 0.0 {
        format!("-{}", float(-x))
    } else {
        float(x)
    }
}

/// A local's or a parameter's name, shared by every place that reads it.
pub(super) type Name = Arc<str>;

/// One index of an array element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Index {
    /// A fixed index.
    At(usize),
    /// The column `j` of a loop over the columns ([`Statement::ColumnLoop`]).
    Column,
}

/// What an expression reads.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Atom {
    /// A local: a temporary, a bound input element, a factor.
    Local(Name),
    /// A field of `p: &Params`.
    Param(Name),
    /// A number, never negative (a negative one is the [`Expr::Neg`] of its magnitude).
    Number(f64),
    /// An element of an argument array (`q[3]`, `h[2][j]`).
    Element(&'static str, Vec<Index>),
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

impl Op {
    fn symbol(self) -> char {
        match self {
            Op::Add => '+',
            Op::Sub => '-',
            Op::Mul => '*',
            Op::Div => '/',
        }
    }

    fn is_additive(self) -> bool {
        matches!(self, Op::Add | Op::Sub)
    }
}

/// A function of `crate::math` the generated code calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Func {
    Cos,
    MulAdd,
    Sin,
    Sincos,
    Tanh,
}

impl Func {
    /// Every one, in the order `use crate::math::{...}` lists them.
    pub(super) const ALL: [Func; 5] =
        [Func::Cos, Func::MulAdd, Func::Sin, Func::Sincos, Func::Tanh];

    /// Its name in `crate::math`.
    pub(super) fn name(self) -> &'static str {
        match self {
            Func::Cos => "cos",
            Func::MulAdd => "mul_add",
            Func::Sin => "sin",
            Func::Sincos => "sincos",
            Func::Tanh => "tanh",
        }
    }
}

/// An expression, in the shape Rust reads its text in (see the module's documentation).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Expr {
    Atom(Atom),
    /// `(e)`, kept as written: a sum's grouping is what lets its additions run in parallel.
    Paren(Box<Expr>),
    /// `-e`.
    Neg(Box<Expr>),
    Binary(Op, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
}

impl Expr {
    pub(super) fn local(name: &Name) -> Expr {
        Expr::Atom(Atom::Local(name.clone()))
    }

    /// `x`, written `-|x|` when it is negative.
    pub(super) fn number(x: f64) -> Expr {
        let magnitude = Expr::Atom(Atom::Number(x.abs()));
        if x < 0.0 {
            Expr::Neg(Box::new(magnitude))
        } else {
            magnitude
        }
    }

    pub(super) fn element(array: &'static str, index: Vec<Index>) -> Expr {
        Expr::Atom(Atom::Element(array, index))
    }

    pub(super) fn paren(self) -> Expr {
        Expr::Paren(Box::new(self))
    }

    pub(super) fn call(func: Func, args: Vec<Expr>) -> Expr {
        Expr::Call(func, args)
    }

    /// `self op rhs` as Rust reads the text of the two written side by side: the operator
    /// takes the nearest operands its precedence lets it (`a * ` before `x + y` is
    /// `(a * x) + y`).
    pub(super) fn then(self, op: Op, rhs: Expr) -> Expr {
        match rhs {
            Expr::Binary(inner, l, r) if !op.is_additive() || inner.is_additive() => {
                Expr::Binary(inner, Box::new(self.then(op, *l)), r)
            }
            rhs => match self {
                Expr::Binary(outer, l, r) if outer.is_additive() && !op.is_additive() => {
                    Expr::Binary(outer, l, Box::new(r.then(op, rhs)))
                }
                lhs => Expr::Binary(op, Box::new(lhs), Box::new(rhs)),
            },
        }
    }

    /// `-` written before the text of `self`: it negates the first operand (`-a * b`).
    pub(super) fn minus(self) -> Expr {
        match self {
            Expr::Binary(op, l, r) => Expr::Binary(op, Box::new(l.minus()), r),
            other => Expr::Neg(Box::new(other)),
        }
    }

    /// Whether it is written as a plain name or number, cheap to write twice.
    pub(super) fn is_name(&self) -> bool {
        matches!(
            self,
            Expr::Atom(Atom::Local(_) | Atom::Param(_) | Atom::Number(_))
        )
    }

    /// Binding strength: sums, products, negation, then what needs no parentheses.
    fn precedence(&self) -> u8 {
        match self {
            Expr::Binary(op, ..) if op.is_additive() => 1,
            Expr::Binary(..) => 2,
            Expr::Neg(_) => 3,
            Expr::Atom(_) | Expr::Paren(_) | Expr::Call(..) => 4,
        }
    }

    /// Appends its text.
    pub(super) fn write(&self, out: &mut String) {
        match self {
            Expr::Atom(atom) => atom.write(out),
            Expr::Paren(inner) => {
                out.push('(');
                inner.write(out);
                out.push(')');
            }
            Expr::Neg(inner) => {
                out.push('-');
                inner.write_wrapped(inner.precedence() < 3, out);
            }
            Expr::Binary(op, l, r) => {
                let own = self.precedence();
                l.write_wrapped(l.precedence() < own, out);
                out.push(' ');
                out.push(op.symbol());
                out.push(' ');
                r.write_wrapped(r.precedence() <= own, out);
            }
            Expr::Call(func, args) => {
                out.push_str(func.name());
                out.push('(');
                for (i, arg) in args.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    arg.write(out);
                }
                out.push(')');
            }
        }
    }

    fn write_wrapped(&self, wrap: bool, out: &mut String) {
        if wrap {
            out.push('(');
            self.write(out);
            out.push(')');
        } else {
            self.write(out);
        }
    }

    /// Every node of the expression, itself first, then its operands left to right.
    fn visit(&self, f: &mut dyn FnMut(&Expr)) {
        f(self);
        match self {
            Expr::Atom(_) => {}
            Expr::Paren(inner) | Expr::Neg(inner) => inner.visit(f),
            Expr::Binary(_, l, r) => {
                l.visit(f);
                r.visit(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.visit(f)),
        }
    }

    /// Every atom, left to right.
    fn for_each_atom(&self, f: &mut dyn FnMut(&Atom)) {
        self.visit(&mut |e| {
            if let Expr::Atom(atom) = e {
                f(atom);
            }
        });
    }

    /// Adds its operations: one per binary operator, a multiplication and an addition per
    /// multiply-add (rounded once), one transcendental per sine, cosine or `tanh`, two per
    /// `sincos`. A negation is free (a sign flip the compiler folds into its user).
    fn count(&self, ops: &mut OpCount) {
        self.visit(&mut |e| match e {
            Expr::Binary(Op::Add | Op::Sub, ..) => ops.add += 1,
            Expr::Binary(Op::Mul, ..) => ops.mul += 1,
            Expr::Binary(Op::Div, ..) => ops.div += 1,
            Expr::Call(Func::MulAdd, _) => {
                ops.add += 1;
                ops.mul += 1;
            }
            Expr::Call(Func::Sin | Func::Cos | Func::Tanh, _) => ops.trig += 1,
            Expr::Call(Func::Sincos, _) => ops.trig += 2,
            _ => {}
        });
    }

    /// Every function of `crate::math` it calls.
    fn for_each_call(&self, f: &mut dyn FnMut(Func)) {
        self.visit(&mut |e| {
            if let Expr::Call(func, _) = e {
                f(*func);
            }
        });
    }
}

impl Atom {
    fn write(&self, out: &mut String) {
        match self {
            Atom::Local(name) => out.push_str(name),
            Atom::Param(name) => {
                out.push_str("p.");
                out.push_str(name);
            }
            Atom::Number(x) => out.push_str(&signed_float(*x)),
            Atom::Element(array, index) => {
                out.push_str(array);
                write_index(index, out);
            }
        }
    }
}

fn write_index(index: &[Index], out: &mut String) {
    for i in index {
        match i {
            Index::At(k) => {
                out.push('[');
                out.push_str(&k.to_string());
                out.push(']');
            }
            Index::Column => out.push_str("[j]"),
        }
    }
}

/// A name a `let` binds.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Binding {
    pub(super) name: Name,
    pub(super) mutable: bool,
}

impl Binding {
    pub(super) fn new(name: &Name) -> Binding {
        Binding {
            name: name.clone(),
            mutable: false,
        }
    }

    pub(super) fn mutable(name: &Name) -> Binding {
        Binding {
            name: name.clone(),
            mutable: true,
        }
    }
}

/// What an assignment changes.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Place {
    /// A local bound `let mut` before.
    Local(Name),
    /// An element of an output array.
    Element(&'static str, Vec<Index>),
}

impl Place {
    /// The place read as a value (`x` in `x = mul_add(a, b, x)`).
    pub(super) fn value(&self) -> Expr {
        match self {
            Place::Local(name) => Expr::local(name),
            Place::Element(array, index) => Expr::element(array, index.clone()),
        }
    }

    fn write(&self, out: &mut String) {
        match self {
            Place::Local(name) => out.push_str(name),
            Place::Element(array, index) => {
                out.push_str(array);
                write_index(index, out);
            }
        }
    }
}

/// `=`, `-=` or `*=`: what the factorization and its solves update a local by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Assign {
    Set,
    Sub,
    Mul,
}

/// One statement of a function body.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Statement {
    /// `let a = e;`, or `let (a, b) = e;` for two names (a `sincos`).
    Let(Vec<Binding>, Expr),
    /// `place = e;`, `place -= e;` or `place *= e;`.
    Assign(Place, Assign, Expr),
    /// The function's final expression, the `f64` it returns.
    Return(Expr),
    /// `let (a, mut b) = { ...; (a, b) };`: statements in a scope of their own that hand the
    /// names `outputs` (with whether each is mutable after) to the statements after it.
    Scope {
        outputs: Vec<(Name, bool)>,
        body: Vec<Statement>,
    },
    /// `for j in 0..DOF { ... }`: the body once per column `j`, its locals its own.
    ColumnLoop(Vec<Statement>),
}

impl Statement {
    /// `let name = value;`.
    pub(super) fn bind(name: &Name, value: Expr) -> Statement {
        Statement::Let(vec![Binding::new(name)], value)
    }

    /// `array[index] = value;`.
    pub(super) fn store(array: &'static str, index: Vec<Index>, value: Expr) -> Statement {
        Statement::Assign(Place::Element(array, index), Assign::Set, value)
    }

    /// The text of a statement on one line (a [`Statement::Let`], [`Statement::Assign`] or
    /// [`Statement::Return`]); blocks are laid out by [`super::text::render`].
    pub(super) fn line(&self) -> String {
        let mut out = String::new();
        match self {
            Statement::Let(names, value) => {
                out.push_str("let ");
                let pattern = names.len() != 1;
                if pattern {
                    out.push('(');
                }
                for (i, b) in names.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    if b.mutable {
                        out.push_str("mut ");
                    }
                    out.push_str(&b.name);
                }
                if pattern {
                    out.push(')');
                }
                out.push_str(" = ");
                value.write(&mut out);
                out.push(';');
            }
            Statement::Assign(place, op, value) => {
                place.write(&mut out);
                out.push_str(match op {
                    Assign::Set => " = ",
                    Assign::Sub => " -= ",
                    Assign::Mul => " *= ",
                });
                value.write(&mut out);
                out.push(';');
            }
            Statement::Return(value) => value.write(&mut out),
            Statement::Scope { .. } | Statement::ColumnLoop(_) => {}
        }
        out
    }

    /// The names a statement binds, with whether each is mutable.
    pub(super) fn defined(&self) -> &[Binding] {
        match self {
            Statement::Let(names, _) => names,
            _ => &[],
        }
    }

    /// The local an assignment changes, if it changes one.
    pub(super) fn assigned(&self) -> Option<&Name> {
        match self {
            Statement::Assign(Place::Local(name), ..) => Some(name),
            _ => None,
        }
    }

    /// Whether it ends with `;` (every statement but a final expression).
    pub(super) fn ends_statement(&self) -> bool {
        !matches!(self, Statement::Return(_))
    }

    /// The locals a statement reads or changes from the scope around it: a block's own
    /// locals (a solve's `x_i`, which shadow any outer ones) are its own.
    pub(super) fn for_each_local(&self, f: &mut dyn FnMut(&Name)) {
        let read = |e: &Expr, f: &mut dyn FnMut(&Name)| {
            e.for_each_atom(&mut |atom| {
                if let Atom::Local(name) = atom {
                    f(name);
                }
            })
        };
        match self {
            Statement::Let(_, value) | Statement::Return(value) => read(value, f),
            Statement::Assign(place, _, value) => {
                if let Place::Local(name) = place {
                    f(name);
                }
                read(value, f);
            }
            Statement::Scope { body: inner, .. } | Statement::ColumnLoop(inner) => {
                let own: Vec<&Name> = inner
                    .iter()
                    .flat_map(|s| s.defined().iter().map(|b| &b.name))
                    .collect();
                for s in inner {
                    s.for_each_local(&mut |name| {
                        if !own.contains(&name) {
                            f(name);
                        }
                    });
                }
            }
        }
    }

    /// Every function of `crate::math` it calls.
    pub(super) fn for_each_call(&self, f: &mut dyn FnMut(Func)) {
        match self {
            Statement::Let(_, value)
            | Statement::Assign(_, _, value)
            | Statement::Return(value) => value.for_each_call(f),
            Statement::Scope { body, .. } | Statement::ColumnLoop(body) => {
                body.iter().for_each(|s| s.for_each_call(f))
            }
        }
    }
}

/// The operations of `body` (see [`Expr::count`]); an update (`x -= e`) is one more, and
/// the body of a loop over the columns counts `dof` times.
pub(super) fn count_ops(body: &[Statement], dof: usize) -> OpCount {
    let mut ops = OpCount::default();
    for statement in body {
        match statement {
            Statement::Let(_, value) | Statement::Return(value) => value.count(&mut ops),
            Statement::Assign(_, op, value) => {
                match op {
                    Assign::Set => {}
                    Assign::Sub => ops.add += 1,
                    Assign::Mul => ops.mul += 1,
                }
                value.count(&mut ops);
            }
            Statement::Scope { body, .. } => ops.add_times(count_ops(body, dof), 1),
            Statement::ColumnLoop(body) => ops.add_times(count_ops(body, dof), dof),
        }
    }
    ops
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a(name: &str) -> Expr {
        Expr::local(&Name::from(name))
    }

    fn text(e: &Expr) -> String {
        let mut out = String::new();
        e.write(&mut out);
        out
    }

    #[test]
    fn floats_read_back_exactly() {
        for x in [0.5, 2.0, 9.81, 1e-12, 3000.0, 1.0 / 3.0, 1e300] {
            let s = float(x);
            assert_eq!(s.parse::<f64>().unwrap(), x);
            assert!(s.contains('.') || s.contains('e'), "{s}");
        }
        assert_eq!(signed_float(-0.25), "-0.25");
    }

    #[test]
    fn then_builds_what_the_text_reads_as() {
        // `a * ` written before `x + y` multiplies `x` only.
        let e = a("a").then(Op::Mul, a("x").then(Op::Add, a("y")));
        assert_eq!(
            e,
            a("a").then(Op::Mul, a("x")).then(Op::Add, a("y")),
            "{e:?}"
        );
        assert_eq!(text(&e), "a * x + y");
        // A product written after a product continues it, leaning left.
        let e = a("a").then(Op::Mul, a("b").then(Op::Mul, a("c")));
        assert!(matches!(&e, Expr::Binary(Op::Mul, l, _) if matches!(**l, Expr::Binary(..))));
        assert_eq!(text(&e), "a * b * c");
        // A sum before a product gives the product its last term.
        let e = a("a").then(Op::Sub, a("b")).then(Op::Div, a("c"));
        assert_eq!(text(&e), "a - b / c");
        assert!(matches!(e, Expr::Binary(Op::Sub, ..)));
    }

    #[test]
    fn minus_negates_the_first_operand_and_numbers_carry_no_sign() {
        let e = a("a").then(Op::Mul, a("b")).minus();
        assert!(matches!(&e, Expr::Binary(Op::Mul, l, _) if matches!(**l, Expr::Neg(_))));
        assert_eq!(text(&e), "-a * b");
        assert_eq!(text(&Expr::number(-0.25).paren()), "(-0.25)");
        assert_eq!(text(&Expr::number(-0.25).minus()), "--0.25");
        assert_eq!(
            text(&a("a").then(Op::Add, a("b")).paren().minus()),
            "-(a + b)"
        );
    }

    #[test]
    fn operations_are_counted_as_written() {
        let e = Expr::call(
            Func::MulAdd,
            vec![a("a"), a("b").minus(), a("c").then(Op::Div, a("d"))],
        );
        let body = vec![
            Statement::bind(&Name::from("t"), e),
            Statement::Assign(Place::Local(Name::from("x")), Assign::Sub, a("t")),
            Statement::ColumnLoop(vec![Statement::Assign(
                Place::Local(Name::from("y")),
                Assign::Mul,
                Expr::call(Func::Sincos, vec![a("q")]),
            )]),
        ];
        let ops = count_ops(&body, 3);
        assert_eq!((ops.add, ops.mul, ops.div, ops.trig), (2, 4, 1, 6));
    }
}
