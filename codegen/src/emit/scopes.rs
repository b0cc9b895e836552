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

use super::text::Statement;

/// The most `let`s one run holds. rustc 1.95 overflowed at 3000 to 4000 in one chain (8 MiB
/// stack); two_puma's largest function, 2400, still built. A third of that keeps a margin.
pub(super) const MAX_LETS: usize = 1000;

/// `body`, cut into runs of at most [`MAX_LETS`] `let`s when it has more; unchanged otherwise.
pub(super) fn bounded(body: Vec<Statement>) -> Vec<Statement> {
    bounded_at(body, MAX_LETS)
}

fn bounded_at(body: Vec<Statement>, max_lets: usize) -> Vec<Statement> {
    let lets = body.iter().filter(|s| !defined(s).is_empty()).count();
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
        let is_tail = index + 1 == n && !ends_statement(&statement);
        if is_tail {
            out.extend(run.drain(..).map(|(_, s)| s));
            out.push(statement);
            return out;
        }
        if !defined(&statement).is_empty() {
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
    for (index, statement) in run {
        let mut statement = statement;
        for (name, mutable) in defined(&statement) {
            let changes = uses.changes.get(&name).map_or(&[][..], Vec::as_slice);
            let changed_in_run = changes.iter().any(|&i| i > index && i <= end);
            let changed_later = changes.iter().any(|&i| i > end);
            if mutable
                && !changed_in_run
                && let Statement::Line(line) = &mut statement
            {
                *line = line.replacen("let mut ", "let ", 1);
            }
            if uses.last.get(&name).is_some_and(|&u| u > end) {
                outputs.push((name, mutable && changed_later));
            }
        }
        body.push(statement);
    }
    vec![Statement::Scope { outputs, body }]
}

/// Where a body mentions and changes each name.
struct Uses {
    /// The last top-level statement that mentions the name.
    last: HashMap<String, usize>,
    /// The top-level statements that assign to it (`x -= ...`, `x *= ...`).
    changes: HashMap<String, Vec<usize>>,
}

impl Uses {
    fn of(body: &[Statement]) -> Uses {
        let mut uses = Uses {
            last: HashMap::default(),
            changes: HashMap::default(),
        };
        for (index, statement) in body.iter().enumerate() {
            // Most names are read several times: a key is allocated on the first only.
            for_each_identifier(statement, &mut |word| match uses.last.get_mut(word) {
                Some(last) => *last = index,
                None => {
                    uses.last.insert(word.to_string(), index);
                }
            });
            if let Some(name) = assigned(statement) {
                uses.changes.entry(name).or_default().push(index);
            }
        }
        uses
    }
}

/// The local a top-level statement assigns to, if it is an assignment to a local.
pub(super) fn assigned(statement: &Statement) -> Option<String> {
    let Statement::Line(line) = statement else {
        return None;
    };
    let (name, rest) = line.split_once(' ')?;
    let is_local = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    let assigns = ["= ", "+= ", "-= ", "*= ", "/= "]
        .iter()
        .any(|op| rest.starts_with(op));
    (is_local && name != "let" && assigns).then(|| name.to_string())
}

fn ends_statement(statement: &Statement) -> bool {
    match statement {
        Statement::Line(line) => line.ends_with(';'),
        Statement::Scope { .. } | Statement::ColumnLoop(_) => true,
    }
}

/// The names a top-level statement binds, with whether each is mutable.
pub(super) fn defined(statement: &Statement) -> Vec<(String, bool)> {
    let Statement::Line(line) = statement else {
        return Vec::new();
    };
    let Some(rest) = line.strip_prefix("let ") else {
        return Vec::new();
    };
    let pattern = rest.split(" = ").next().unwrap_or_default();
    pattern
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| match p.strip_prefix("mut ") {
            Some(name) => (name.to_string(), true),
            None => (p.to_string(), false),
        })
        .collect()
}

/// The identifiers a statement reads from the scope around it: a block's own locals (a solve's
/// `x_i`, which shadow any outer ones) are its own.
pub(super) fn for_each_identifier(statement: &Statement, f: &mut dyn FnMut(&str)) {
    match statement {
        Statement::Line(line) => identifiers(line, f),
        Statement::Scope { body: inner, .. } | Statement::ColumnLoop(inner) => {
            let own: Vec<String> = inner
                .iter()
                .flat_map(|s| defined(s).into_iter().map(|(name, _)| name))
                .collect();
            for s in inner {
                for_each_identifier(s, &mut |word| {
                    if !own.iter().any(|o| o == word) {
                        f(word);
                    }
                });
            }
        }
    }
}

/// The identifiers of a line of code: not numbers, not fields after a `.`.
fn identifiers(line: &str, f: &mut dyn FnMut(&str)) {
    let bytes = line.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            if start == 0 || bytes[start - 1] != b'.' {
                f(&line[start..i]);
            }
        } else if c.is_ascii_digit() {
            // A number, its exponent and suffix included.
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'.') {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::text::render;

    fn lines(v: &[&str]) -> Vec<Statement> {
        v.iter().map(|s| Statement::Line(s.to_string())).collect()
    }

    #[test]
    fn a_short_body_is_unchanged() {
        let body = lines(&["let a = q[0];", "let b = a * a;", "c[0] = b;"]);
        let mut out = String::new();
        render(&mut out, &bounded_at(body, 2), 1);
        assert_eq!(
            out,
            "    let a = q[0];\n    let b = a * a;\n    c[0] = b;\n"
        );
    }

    #[test]
    fn a_run_hands_on_exactly_what_is_read_after_it() {
        let body = lines(&[
            "let a = q[0];",
            "let mut b = p.a * a;",
            "let (s_a, c_a) = sincos(a);",
            "b -= c_a;",
            "let d = b * s_a;",
            "c[0] = d + 1.5e-3;",
            "d",
        ]);
        let mut out = String::new();
        render(&mut out, &bounded_at(body, 3), 1);
        let expected = "    let (mut b, s_a, c_a) = {\n        // A scope of its own: rustc nests a debug-info scope per `let`; thousands overflow it.\n        let a = q[0];\n        let b = p.a * a;\n        let (s_a, c_a) = sincos(a);\n        (b, s_a, c_a)\n    };\n    b -= c_a;\n    let d = b * s_a;\n    c[0] = d + 1.5e-3;\n    d\n";
        assert_eq!(out, expected);
    }
}
