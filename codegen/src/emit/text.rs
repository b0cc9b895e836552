//! The printed layout of a function body: statements, blocks, and the breaking of long lines.
//!
//! The functions are most of a generated file, and their shape is simple (bindings, `let`
//! temporaries, assignments, blocks), so each statement of the IR ([`super::ir`]) is printed
//! once and laid out here as text rather than built as tokens and formatted: that was most of
//! the generator's time. The layout follows rustfmt's: four spaces per level, lines up to
//! [`WIDTH`] columns, a long expression broken before its top-level `+` and `-` with the
//! continuation indented one level more.

use super::ir::{Name, Statement};

/// The longest line the writer aims for.
pub(super) const WIDTH: usize = 100;

/// The first line of a [`Statement::ColumnLoop`].
const COLUMN_LOOP: &str = "for j in 0..DOF {";

/// Appends `statements` at `indent` levels.
pub(super) fn render(out: &mut String, statements: &[Statement], indent: usize) {
    for statement in statements {
        match statement {
            Statement::Scope { outputs, body } => render_scope(out, outputs, body, indent),
            Statement::ColumnLoop(body) => {
                write_line(out, COLUMN_LOOP, indent);
                render(out, body, indent + 1);
                write_line(out, "}", indent);
            }
            line => write_line(out, &line.line(), indent),
        }
    }
}

/// `let (a, mut b) = {`, the body, `(a, b)` and `};`, the lists broken as rustfmt would.
fn render_scope(out: &mut String, outputs: &[(Name, bool)], body: &[Statement], indent: usize) {
    let pattern: Vec<String> = outputs
        .iter()
        .map(|(name, mutable)| {
            let m = if *mutable { "mut " } else { "" };
            format!("{m}{name}")
        })
        .collect();
    let values: Vec<String> = outputs.iter().map(|(name, _)| name.to_string()).collect();
    let comment =
        "// A scope of its own: rustc nests a debug-info scope per `let`; thousands overflow it.";
    match pattern.len() {
        0 => {
            push_indent(out, indent);
            out.push_str("{\n");
            push_indent(out, indent + 1);
            out.push_str(comment);
            out.push('\n');
            render(out, body, indent + 1);
            push_indent(out, indent);
            out.push_str("}\n");
        }
        _ => {
            let single = pattern.len() == 1;
            list(out, "let ", &pattern, " = {", single, indent);
            push_indent(out, indent + 1);
            out.push_str(comment);
            out.push('\n');
            render(out, body, indent + 1);
            list(out, "", &values, "", single, indent + 1);
            push_indent(out, indent);
            out.push_str("};\n");
        }
    }
}

/// `{head}(a, b, c){tail}` (or `{head}a{tail}` for one `single` item), broken into one
/// indented, packed run of items when it does not fit.
fn list(out: &mut String, head: &str, items: &[String], tail: &str, single: bool, indent: usize) {
    if single {
        write_line(out, &format!("{head}{}{tail}", items[0]), indent);
        return;
    }
    let line = format!("{head}({}){tail}", items.join(", "));
    if fits(&line, indent, 0) {
        write_line(out, &line, indent);
        return;
    }
    push_indent(out, indent);
    out.push_str(head);
    out.push_str("(\n");
    let mut current = String::new();
    for item in items {
        let candidate = if current.is_empty() {
            format!("{item},")
        } else {
            format!("{current} {item},")
        };
        if !current.is_empty() && !fits(&candidate, indent + 1, 0) {
            write_line(out, &current, indent + 1);
            current = format!("{item},");
        } else {
            current = candidate;
        }
    }
    write_line(out, &current, indent + 1);
    push_indent(out, indent);
    out.push(')');
    out.push_str(tail);
    out.push('\n');
}

fn push_indent(out: &mut String, indent: usize) {
    for _ in 0..indent {
        out.push_str("    ");
    }
}

/// Writes `line` at `indent`, broken when it would be too wide (see [`layout`]).
pub(super) fn write_line(out: &mut String, line: &str, indent: usize) {
    let mut lines = Vec::new();
    layout(line, indent, 0, &mut lines);
    for (level, text) in lines {
        push_indent(out, level);
        out.push_str(&text);
        out.push('\n');
    }
}

/// Lays `text` out as `(indent, line)` pairs: whole when it fits; otherwise broken before its
/// top-level `+` and `-`, the continuation one level deeper, packing terms that fit on a line
/// together; a term that still does not fit, or an expression with no top-level operator, is
/// opened at its longest top-level parenthesis and its inside laid out one level deeper. The
/// first line will get `lead` more characters in front of it.
fn layout(text: &str, indent: usize, lead: usize, lines: &mut Vec<(usize, String)>) {
    let start = lines.len();
    let lead_here = |lines: &Vec<(usize, String)>| if lines.len() == start { lead } else { 0 };
    if fits(text, indent, lead) {
        lines.push((indent, text.to_string()));
        return;
    }
    let terms = split_at_operators(text);
    if terms.len() == 1 {
        open_parenthesis(text, indent, lead, lines);
        return;
    }
    let mut current: Option<(usize, String)> = None;
    for (k, term) in terms.iter().enumerate() {
        let level = if k == 0 { indent } else { indent + 1 };
        let term = term.trim_start();
        if let Some((l, line)) = &mut current {
            let joined = format!("{line} {term}");
            if fits(&joined, *l, lead_here(lines)) {
                *line = joined;
                continue;
            }
            lines.push((*l, std::mem::take(line)));
            current = None;
        }
        let lead = lead_here(lines);
        if fits(term, level, lead) {
            current = Some((level, term.to_string()));
        } else {
            layout(term, level, lead, lines);
        }
    }
    if let Some(last) = current {
        lines.push(last);
    }
}

fn fits(text: &str, indent: usize, lead: usize) -> bool {
    4 * indent + lead + text.len() <= WIDTH
}

/// `head(inside)tail` with the inside laid out one level deeper, `head(` starting its first
/// line and `)tail` ending its last; the text as it is when it has no such parenthesis.
fn open_parenthesis(text: &str, indent: usize, lead: usize, lines: &mut Vec<(usize, String)>) {
    let Some((open, close)) = top_level_group(text) else {
        lines.push((indent, text.to_string()));
        return;
    };
    let arguments = split_at_commas(&text[open + 1..close]);
    if arguments.len() > 1 {
        // A call's arguments, one to a line, as rustfmt writes them.
        lines.push((indent, text[..=open].to_string()));
        for argument in arguments {
            layout(&format!("{},", argument.trim()), indent + 1, 0, lines);
        }
        lines.push((indent, text[close..].to_string()));
        return;
    }
    let mut inner = Vec::new();
    // The first inner line starts at `indent` after `head(`, not at `indent + 1`.
    let head_lead = (lead + open + 1).saturating_sub(4);
    layout(&text[open + 1..close], indent + 1, head_lead, &mut inner);
    let last = inner.len() - 1;
    inner[0].1.insert_str(0, &text[..=open]);
    inner[0].0 = indent;
    inner[last].1.push_str(&text[close..]);
    lines.extend(inner);
}

/// The longest parenthesized group at depth 0 that can be broken inside (so opening it helps).
fn top_level_group(text: &str) -> Option<(usize, usize)> {
    let mut depth = 0;
    let mut open = 0;
    let mut best: Option<(usize, usize)> = None;
    for (i, b) in text.bytes().enumerate() {
        match b {
            b'(' | b'[' => {
                if depth == 0 && b == b'(' {
                    open = i;
                }
                depth += 1;
            }
            b')' | b']' => {
                depth -= 1;
                let longer = best.is_none_or(|(o, c)| i - open > c - o);
                if depth == 0 && b == b')' && longer && can_break(&text[open + 1..i]) {
                    best = Some((open, i));
                }
            }
            _ => {}
        }
    }
    best
}

/// Whether `text` has a top-level `+`/`-` or `,` to break at, or a group that has one.
fn can_break(text: &str) -> bool {
    split_at_operators(text).len() > 1
        || split_at_commas(text).len() > 1
        || top_level_group(text).is_some()
}

/// The items of `text` separated by commas outside parentheses and brackets.
fn split_at_commas(text: &str) -> Vec<&str> {
    let mut pieces = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, b) in text.bytes().enumerate() {
        match b {
            b'(' | b'[' => depth += 1,
            b')' | b']' => depth -= 1,
            b',' if depth == 0 => {
                pieces.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    pieces.push(&text[start..]);
    pieces
}

/// `line` cut before every binary `+` or `-` outside parentheses and brackets; unary minus is
/// written without a space after it, so `" + "` and `" - "` are always binary.
fn split_at_operators(line: &str) -> Vec<&str> {
    let bytes = line.as_bytes();
    let mut pieces = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for i in 0..bytes.len() {
        match bytes[i] {
            b'(' | b'[' => depth += 1,
            b')' | b']' => depth -= 1,
            b'+' | b'-'
                if depth == 0
                    && i > 0
                    && bytes[i - 1] == b' '
                    && bytes.get(i + 1) == Some(&b' ')
                    && i - 1 > start =>
            {
                pieces.push(&line[start..i - 1]);
                start = i - 1;
            }
            _ => {}
        }
    }
    pieces.push(&line[start..]);
    pieces
}

/// How often `line` calls the function `name` (as a whole word, not a method).
pub(super) fn calls(line: &str, name: &str) -> usize {
    let pattern = format!("{name}(");
    line.match_indices(&pattern)
        .filter(|&(i, _)| {
            let before = line[..i].chars().next_back();
            !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
        })
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_lines_stay_whole() {
        let mut out = String::new();
        write_line(&mut out, "let t0 = a * b + c;", 1);
        assert_eq!(out, "    let t0 = a * b + c;\n");
    }

    #[test]
    fn long_lines_break_before_top_level_operators_only() {
        let term = "alpha_beta_gamma * delta_epsilon";
        let line = format!("let t = {term} + ({term} - {term}) - {term} + -{term} + {term};");
        let mut out = String::new();
        write_line(&mut out, &line, 1);
        for l in out.lines() {
            assert!(l.len() <= WIDTH, "{l}");
        }
        assert_eq!(rejoined(&out), line);
        assert!(
            out.lines()
                .skip(1)
                .all(|l| l.starts_with("        + ") || l.starts_with("        - "))
        );
        // The parenthesized difference is never cut.
        assert!(out.contains(&format!("({term} - {term})")));
    }

    /// The lines joined back: what was written, but for the breaks.
    fn rejoined(out: &str) -> String {
        out.lines()
            .map(str::trim)
            .collect::<Vec<_>>()
            .join(" ")
            .replace("( ", "(")
    }

    #[test]
    fn long_groups_are_opened_and_nothing_is_lost() {
        let term = "alpha_beta_gamma * delta_epsilon";
        let inner = [term; 8].join(" - ");
        let line = format!("let t = -zeta * ({inner}) * eta;");
        let mut out = String::new();
        write_line(&mut out, &line, 2);
        assert!(out.lines().count() > 1, "{out}");
        assert!(out.lines().all(|l| l.len() <= WIDTH), "{out}");
        assert_eq!(rejoined(&out), line);
    }

    #[test]
    fn a_long_call_has_one_argument_to_a_line() {
        let term = "alpha_beta_gamma * delta_epsilon";
        let line = format!("let t = mul_add({term}, -mul_add({term}, zeta, eta), {term});");
        let mut out = String::new();
        write_line(&mut out, &line, 1);
        let expected = format!(
            "    let t = mul_add(\n        {term},\n        -mul_add({term}, zeta, eta),\n        {term},\n    );\n"
        );
        assert_eq!(out, expected);
    }
}
