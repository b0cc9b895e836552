//! Long function bodies cut into nested scopes that hand on only what is used later.
//!
//! rustc gives every `let` a lexical scope nested in the one before, and its debug-info pass
//! recurses through that nesting: a function of a few thousand `let`s overflows rustc's stack
//! (SIGSEGV) in the debug profile, the one `cargo test` and a user's debug build use, at any
//! `debug` level but 0. So a body with more than [`MAX_LETS`] `let`s at its top level is cut
//! into runs of that many, each in a block of its own that returns the names later statements
//! read:
//!
//! ```text
//! let (s_yaw, mut h_3_2, t17) = {
//!     ...
//!     (s_yaw, h_3_2, t17)
//! };
//! ```
//!
//! The nesting is then at most the number of runs plus one run. The values are the same, and
//! optimized code is the same too (the tuple is only names).

use rustc_hash::FxHashMap as HashMap;

use super::ir::{Name, Statement};

/// The most `let`s one run holds. rustc 1.95 overflowed at 3000 to 4000 in one chain (8 MiB
/// stack); two_puma's largest function, 2400, still built. A third of that keeps a margin.
pub(super) const MAX_LETS: usize = 1000;

/// `body`, cut into runs of at most [`MAX_LETS`] `let`s when it has more; unchanged otherwise.
pub(super) fn bounded(body: Vec<Statement>) -> Vec<Statement> {
    bounded_at(body, MAX_LETS)
}

fn bounded_at(body: Vec<Statement>, max_lets: usize) -> Vec<Statement> {
    let lets = body.iter().filter(|s| !s.defined().is_empty()).count();
    if lets <= max_lets {
        return body;
    }
    let uses = Uses::of(&body);
    let n = body.len();
    let mut out = Vec::new();
    let mut run: Vec<(usize, Statement)> = Vec::new();
    let mut run_lets = 0;
    for (index, statement) in body.into_iter().enumerate() {
        // A final expression (the value a function returns) stays outside every run.
        let is_tail = index + 1 == n && !statement.ends_statement();
        if is_tail {
            out.extend(run.drain(..).map(|(_, s)| s));
            out.push(statement);
            return out;
        }
        if !statement.defined().is_empty() {
            run_lets += 1;
        }
        run.push((index, statement));
        if run_lets == max_lets {
            out.extend(close(std::mem::take(&mut run), &uses));
            run_lets = 0;
        }
    }
    // What is left runs at the top level: it is shorter than a run.
    out.extend(run.into_iter().map(|(_, s)| s));
    out
}

/// The run as a scope that returns what statements after it read. A name is mutable inside
/// the run only if the run changes it, and outside only if later statements do.
fn close(run: Vec<(usize, Statement)>, uses: &Uses) -> Vec<Statement> {
    let Some(&(end, _)) = run.last() else {
        return Vec::new();
    };
    let mut outputs = Vec::new();
    let mut body = Vec::with_capacity(run.len());
    for (index, mut statement) in run {
        if let Statement::Let(names, _) = &mut statement {
            for binding in names {
                let changes = uses
                    .changes
                    .get(&binding.name)
                    .map_or(&[][..], Vec::as_slice);
                let changed_in_run = changes.iter().any(|&i| i > index && i <= end);
                let changed_later = changes.iter().any(|&i| i > end);
                let mutable = binding.mutable;
                if mutable && !changed_in_run {
                    binding.mutable = false;
                }
                if uses.last.get(&binding.name).is_some_and(|&u| u > end) {
                    outputs.push((binding.name.clone(), mutable && changed_later));
                }
            }
        }
        body.push(statement);
    }
    vec![Statement::Scope { outputs, body }]
}

/// Where a body mentions and changes each local.
struct Uses {
    /// The last top-level statement that mentions the name.
    last: HashMap<Name, usize>,
    /// The top-level statements that assign to it (`x -= ...`, `x *= ...`).
    changes: HashMap<Name, Vec<usize>>,
}

impl Uses {
    fn of(body: &[Statement]) -> Uses {
        let mut uses = Uses {
            last: HashMap::default(),
            changes: HashMap::default(),
        };
        for (index, statement) in body.iter().enumerate() {
            // Most names are read several times: a key is cloned on the first only.
            statement.for_each_local(&mut |name| match uses.last.get_mut(name) {
                Some(last) => *last = index,
                None => {
                    uses.last.insert(name.clone(), index);
                }
            });
            if let Some(name) = statement.assigned() {
                uses.changes.entry(name.clone()).or_default().push(index);
            }
        }
        uses
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::ir::{Assign, Binding, Expr, Func, Index, Op, Place};
    use crate::emit::text::render;

    fn v(name: &str) -> Expr {
        Expr::local(&Name::from(name))
    }

    fn bind(name: &str, value: Expr) -> Statement {
        Statement::bind(&Name::from(name), value)
    }

    fn q0() -> Expr {
        Expr::element("q", vec![Index::At(0)])
    }

    #[test]
    fn a_short_body_is_unchanged() {
        let body = vec![
            bind("a", q0()),
            bind("b", v("a").then(Op::Mul, v("a"))),
            Statement::store("c", vec![Index::At(0)], v("b")),
        ];
        let mut out = String::new();
        render(&mut out, &bounded_at(body, 2), 1);
        assert_eq!(
            out,
            "    let a = q[0];\n    let b = a * a;\n    c[0] = b;\n"
        );
    }

    #[test]
    fn a_run_hands_on_exactly_what_is_read_after_it() {
        let param = Expr::Atom(crate::emit::ir::Atom::Param(Name::from("a")));
        let sincos = Expr::call(Func::Sincos, vec![v("a")]);
        let names = |n: [&str; 2]| n.map(|n| Binding::new(&Name::from(n))).to_vec();
        let body = vec![
            bind("a", q0()),
            Statement::Let(
                vec![Binding::mutable(&Name::from("b"))],
                param.then(Op::Mul, v("a")),
            ),
            Statement::Let(names(["s_a", "c_a"]), sincos),
            Statement::Assign(Place::Local(Name::from("b")), Assign::Sub, v("c_a")),
            bind("d", v("b").then(Op::Mul, v("s_a"))),
            Statement::store(
                "c",
                vec![Index::At(0)],
                v("d").then(Op::Add, Expr::number(1.5e-3)),
            ),
            Statement::Return(v("d")),
        ];
        let mut out = String::new();
        render(&mut out, &bounded_at(body, 3), 1);
        let expected = "    let (mut b, s_a, c_a) = {\n        // A scope of its own: rustc nests a debug-info scope per `let`; thousands overflow it.\n        let a = q[0];\n        let b = p.a * a;\n        let (s_a, c_a) = sincos(a);\n        (b, s_a, c_a)\n    };\n    b -= c_a;\n    let d = b * s_a;\n    c[0] = d + 0.0015;\n    d\n";
        assert_eq!(out, expected);
    }
}
