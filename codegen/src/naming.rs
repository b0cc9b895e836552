//! Names: snake_case as the model file writes them, CamelCase as the generated types are named,
//! and the Rust keywords no name may be. Used by the model's validation, the emitter and the
//! workspace, so that none of them needs another for a name.

/// `two_puma` -> `TwoPuma`.
pub fn camel_case(name: &str) -> String {
    name.split('_')
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// A snake_case name for a vendor's joint name: a camelCase word boundary becomes an underscore
/// (`jointGripper` -> `joint_gripper`, `HTTPServer` -> `http_server`), then lower case, every
/// other character an underscore, no doubled, leading or trailing underscore, a leading digit
/// prefixed by `j`, a keyword suffixed by `_joint` (`FR_hip_joint` -> `fr_hip_joint`, `J1` ->
/// `j1`, `joint_8.0` -> `joint_8_0`, `2nd` -> `j2nd`).
pub fn snake_case_of(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut lowered = String::with_capacity(name.len() + 4);
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            let before = chars[i - 1];
            let after = chars.get(i + 1).copied();
            // A capital after a lower-case letter or a digit starts a word (`jointGripper`),
            // and so does the last capital of a run before a lower-case letter (`HTTPServer`).
            let starts_word = before.is_ascii_lowercase()
                || before.is_ascii_digit()
                || (before.is_ascii_uppercase() && after.is_some_and(|a| a.is_ascii_lowercase()));
            if starts_word {
                lowered.push('_');
            }
        }
        lowered.push(if c.is_ascii_alphanumeric() {
            c.to_ascii_lowercase()
        } else {
            '_'
        });
    }
    let words: Vec<&str> = lowered.split('_').filter(|w| !w.is_empty()).collect();
    let mut out = words.join("_");
    if out.is_empty() {
        out = "joint".into();
    }
    if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'j');
    }
    if RUST_KEYWORDS.contains(&out.as_str()) {
        out.push_str("_joint");
    }
    out
}

/// Whether `name` is a name of the model file: lower-case words of letters and digits joined
/// by single underscores, the first starting with a letter (`front_left`, `a1_q2`). No leading,
/// trailing or doubled underscore: those are not snake_case to rustc (a warning in every
/// generated file) and `__` would make the model's type name empty.
pub fn is_snake_case(name: &str) -> bool {
    let mut words = name.split('_');
    let first_starts_with_letter = words
        .next()
        .and_then(|w| w.chars().next())
        .is_some_and(|c| c.is_ascii_lowercase());
    first_starts_with_letter
        && name.split('_').all(|w| {
            !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())
        })
}

/// Names that cannot be identifiers in the generated code.
pub(crate) const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "box", "break", "const", "continue", "crate", "do", "dyn", "else",
    "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl", "in", "let", "loop",
    "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref", "return", "self",
    "static", "struct", "super", "trait", "true", "try", "type", "typeof", "unsafe", "unsized",
    "use", "virtual", "where", "while", "yield", "abstract", "become",
];
