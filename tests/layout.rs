//! The code stays in rooms of a size to live in, with no import circle: among the modules of
//! each crate, at every depth, no module reaches itself through `crate::`, `super::` and `self::`
//! paths or the `use` of a child (a module and its own ancestors aside); every hand-written file
//! stays under 700 lines and every function under 150 (a few written before the limits may only
//! shrink), codegen's model/ under about 500; the generated models, and only they, carry the
//! `@generated` banner.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file below `dir`.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// The module path of a file of the crate at `src`: `controllers::carry` for
/// `controllers/carry/mod.rs` or `controllers/carry.rs`, empty for the crate's root; `None` for a
/// binary's files.
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let relative = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = relative
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect();
    if parts.first().is_some_and(|p| p == "bin") {
        return None;
    }
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    Some(parts.join("::"))
}

/// The path a `crate::`, `super::` or `self::` path (or a `use` of a child module) names, from
/// the module `module`, as far as it reads: `a::b::c`.
fn named_paths(code: &str, module: &str, children: &BTreeSet<String>) -> Vec<String> {
    let parent = |m: &str| {
        m.rsplit_once("::")
            .map_or(String::new(), |(p, _)| p.to_string())
    };
    let join = |base: &str, rest: &str| match (base.is_empty(), rest.is_empty()) {
        (true, _) => rest.to_string(),
        (_, true) => base.to_string(),
        _ => format!("{base}::{rest}"),
    };
    let mut out = Vec::new();
    let segments = |rest: &str| -> Vec<String> {
        // `a::b::{c, d}` gives `a::b::c` and `a::b::d`; `{a, b}` gives `a` and `b`.
        let path: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let path = path.trim_end_matches(':').to_string();
        let after = &rest[path.len()..];
        let after = after.strip_prefix("::").unwrap_or(after);
        match after.strip_prefix('{') {
            Some(list) => list
                .split('}')
                .next()
                .unwrap_or("")
                .split(',')
                .map(|item| {
                    let item: String = item
                        .trim()
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
                        .collect();
                    join(&path, item.trim_end_matches(':'))
                })
                .collect(),
            None => vec![path],
        }
    };
    for (at, _) in code.match_indices("crate::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        out.extend(segments(&code[at + "crate::".len()..]));
    }
    for (at, _) in code.match_indices("super::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut base = parent(module);
        let mut rest = &code[at + "super::".len()..];
        while let Some(more) = rest.strip_prefix("super::") {
            base = parent(&base);
            rest = more;
        }
        out.extend(segments(rest).into_iter().map(|p| join(&base, &p)));
    }
    for (at, _) in code.match_indices("self::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        out.extend(
            segments(&code[at + "self::".len()..])
                .into_iter()
                .map(|p| join(module, &p)),
        );
    }
    // `use child::...` of a module declared in this one.
    let trimmed = code.trim_start();
    let used = trimmed
        .strip_prefix("pub use ")
        .or_else(|| trimmed.strip_prefix("pub(crate) use "))
        .or_else(|| trimmed.strip_prefix("use "));
    if let Some(rest) = used {
        let first: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if children.contains(&first) {
            out.extend(segments(rest).into_iter().map(|p| join(module, &p)));
        }
    }
    out
}

/// The modules of the crate at `src` (by path: `controllers::carry`) and the modules each uses
/// by `crate::`, `super::` and `self::` paths and `use` of its children (comments aside), apart
/// from its own ancestors and descendants (a module using its parent's items or re-exporting
/// its children's is how Rust nests modules, not a circle), each use [`lifted`] to the children
/// of the two modules' closest common ancestor.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let files: Vec<(String, PathBuf)> = sources(src)
        .into_iter()
        .filter_map(|f| module_of(src, &f).map(|m| (m, f)))
        .collect();
    let modules: BTreeSet<String> = files.iter().map(|(m, _)| m.clone()).collect();
    let related = |a: &str, b: &str| {
        a.is_empty()
            || b.is_empty()
            || a == b
            || a.starts_with(&format!("{b}::"))
            || b.starts_with(&format!("{a}::"))
    };
    let mut edges = Vec::new();
    for (module, file) in &files {
        let children: BTreeSet<String> = modules
            .iter()
            .filter_map(|m| {
                let rest = if module.is_empty() {
                    Some(m.as_str())
                } else {
                    m.strip_prefix(&format!("{module}::"))
                };
                rest.filter(|r| !r.is_empty() && !r.contains("::"))
                    .map(str::to_string)
            })
            .collect();
        let text = std::fs::read_to_string(file).unwrap();
        let uses = &mut edges;
        for line in text.lines() {
            let code = line.split("//").next().unwrap();
            for path in named_paths(code, module, &children) {
                // The longest prefix of the path that is a module.
                let mut target = path.as_str();
                while !modules.contains(target) {
                    match target.rsplit_once("::") {
                        Some((head, _)) => target = head,
                        None => {
                            target = "";
                            break;
                        }
                    }
                }
                if !related(module, target) {
                    uses.push(lifted(module, target));
                }
            }
        }
    }
    let mut graph: BTreeMap<String, BTreeSet<String>> = modules
        .iter()
        .map(|m| (m.clone(), BTreeSet::new()))
        .collect();
    for (from, to) in edges {
        graph.entry(from).or_default().insert(to);
    }
    graph
}

/// A use of module `to` by module `from` (neither inside the other) as the use of one child of
/// their closest common ancestor by another: a subtree that uses a module which uses the
/// subtree back is a circle, whichever of its modules the uses are written in.
fn lifted(from: &str, to: &str) -> (String, String) {
    let (a, b): (Vec<&str>, Vec<&str>) = (from.split("::").collect(), to.split("::").collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    (a[..=common].join("::"), b[..=common].join("::"))
}

/// A circle of modules, if there is one.
fn circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        module: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|m| m == module) {
            let mut found = path[at..].to_vec();
            found.push(module.to_string());
            return Some(found);
        }
        if !done.insert(module.to_string()) {
            return None;
        }
        path.push(module.to_string());
        for next in graph.get(module).into_iter().flatten() {
            if graph.contains_key(next)
                && let Some(found) = visit(next, graph, path, done)
            {
                return Some(found);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_crate_has_an_import_circle() {
    let root = verification::root();
    for src in ["codegen/src", "xtask/lab/src", "generated/src", "xtask/src"] {
        let graph = graph(&root.join(src));
        assert!(graph.len() >= 3 || src == "xtask/src", "{src}: {graph:?}");
        if let Some(found) = circle(&graph) {
            panic!(
                "{src}: the modules import each other in a circle: {}",
                found.join(" -> ")
            );
        }
    }
}

#[test]
fn the_graph_sees_modules_at_every_depth_and_not_a_module_and_its_parent() {
    let dir = std::env::temp_dir().join(format!("layout-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let write = |path: &str, text: &str| {
        let file = dir.join(path);
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(file, text).unwrap();
    };
    write("lib.rs", "pub mod outer;\n");
    write(
        "outer/mod.rs",
        "pub mod a;\npub mod b;\npub use a::Thing;\n",
    );
    write(
        "outer/a.rs",
        "use super::b::{helper, Other};\npub struct Thing;\n",
    );
    write(
        "outer/b.rs",
        "use super::a::Thing; // a circle two levels down\nfn helper() {}\n",
    );
    let found = graph(&dir);
    assert_eq!(found["outer::a"], BTreeSet::from(["outer::b".to_string()]));
    assert_eq!(found["outer::b"], BTreeSet::from(["outer::a".to_string()]));
    assert!(
        found["outer"].is_empty(),
        "a parent re-exporting its child: {found:?}"
    );
    assert_eq!(
        circle(&found).unwrap(),
        ["outer::a", "outer::b", "outer::a"]
    );
    // A child reaching its parent's items through `crate::` is no circle either.
    write("outer/b.rs", "use crate::outer::Thing;\nfn helper() {}\n");
    assert!(circle(&graph(&dir)).is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_circle_check_finds_a_circle() {
    let mut graph = BTreeMap::new();
    graph.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    graph.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    graph.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(circle(&graph).unwrap(), ["a", "b", "c", "a"]);
    graph.get_mut("c").unwrap().clear();
    assert!(circle(&graph).is_none());
}

fn lines(file: &Path) -> usize {
    std::fs::read_to_string(file).unwrap().lines().count()
}

/// The most lines a hand-written file may have, and a function.
const FILE_LINES: usize = 700;
const FUNCTION_LINES: usize = 150;

/// Files and functions written before the limits, with the size they had then: each may shrink
/// but not grow, and leaves this list once it is within the limit (the test says so).
const OVER_THE_LIMIT: &[(&str, usize)] = &[
    ("codegen/src/standalone.rs", 934),
    ("codegen/src/urdf.rs", 995),
    ("xtask/lab/src/run/constrained.rs::simulate", 184),
    ("xtask/lab/src/run/mod.rs::simulate", 171),
];

/// Whether a file is machine-written: its first line is a `@generated` banner.
fn is_generated(text: &str) -> bool {
    text.lines()
        .next()
        .is_some_and(|l| l.starts_with("// @generated"))
}

/// Every hand-written `.rs` file of the workspace, relative to `root`: the crates' sources and
/// the tests, without the generated models.
fn hand_written(root: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in ["codegen", "generated/src", "xtask", "tests"] {
        for file in sources(&root.join(dir)) {
            let relative = file
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let text = std::fs::read_to_string(&file).unwrap();
            if !is_generated(&text) {
                out.push((relative, text));
            }
        }
    }
    out
}

/// Each function of `code` (a `fn` item at any depth) with its length in lines, from its
/// signature to its closing brace; a declaration without a body has none.
fn functions(code: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let trimmed = line.trim_start();
        let signature = [
            "fn ",
            "pub fn ",
            "pub(crate) fn ",
            "pub(super) fn ",
            "const fn ",
        ]
        .iter()
        .find_map(|p| trimmed.strip_prefix(p));
        let Some(rest) = signature else { continue };
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let indent = line.len() - trimmed.len();
        // The body ends at the first `}` at the signature's indentation.
        let Some(opening) = (i..lines.len()).find(|&j| {
            let l = lines[j].trim_end();
            l.ends_with('{') || l.ends_with(';')
        }) else {
            continue;
        };
        if lines[opening].trim_end().ends_with(';') {
            continue;
        }
        let closing = (opening..lines.len()).find(|&j| {
            let l = lines[j];
            l.len() > indent && l[..indent].trim().is_empty() && l[indent..].starts_with('}')
        });
        if let Some(end) = closing {
            out.push((name, end - i + 1));
        }
    }
    out
}

/// What is over its limit: `(place, lines, limit)` for every file and function of `files`.
fn oversized(files: &[(String, String)]) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    for (path, text) in files {
        let n = text.lines().count();
        if n > FILE_LINES {
            out.push((path.clone(), n, FILE_LINES));
        }
        for (name, n) in functions(text) {
            if n > FUNCTION_LINES {
                out.push((format!("{path}::{name}"), n, FUNCTION_LINES));
            }
        }
    }
    out
}

/// The places of `found` that break the limits, given the ones written before them.
fn breaches(found: &[(String, usize, usize)], known: &[(&str, usize)]) -> Vec<String> {
    let mut out = Vec::new();
    for (place, n, limit) in found {
        match known.iter().find(|(k, _)| k == place) {
            None => out.push(format!("{place}: {n} lines (at most {limit}); split it by idea")),
            Some((_, was)) if n > was => out.push(format!(
                "{place}: {n} lines, more than the {was} it had when the limit came; it may only shrink"
            )),
            Some(_) => {}
        }
    }
    for (place, _) in known {
        if !found.iter().any(|(p, _, _)| p == place) {
            out.push(format!(
                "{place} is within the limit now: take it off OVER_THE_LIMIT"
            ));
        }
    }
    out
}

#[test]
fn the_rooms_are_of_a_size_to_live_in() {
    let root = verification::root();
    let files = hand_written(&root);
    assert!(files.len() > 100, "{} files", files.len());
    let problems = breaches(&oversized(&files), OVER_THE_LIMIT);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    for file in sources(&root.join("codegen/src/model")) {
        let n = lines(&file);
        assert!(
            n <= 550,
            "{}: {n} lines (about 500 at most)",
            file.display()
        );
    }
}

#[test]
fn the_generated_models_and_only_they_carry_the_banner() {
    let root = verification::root();
    let models = sources(&root.join("generated/src/models"));
    assert!(models.len() > 20);
    for file in models {
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(is_generated(&text), "{} has no banner", file.display());
    }
    assert!(
        hand_written(&root)
            .iter()
            .all(|(path, _)| !path.starts_with("generated/src/models"))
    );
    // In the crate named `generated`, every file written by hand says so.
    for file in sources(&root.join("generated/src")) {
        let text = std::fs::read_to_string(&file).unwrap();
        if is_generated(&text) {
            continue;
        }
        let doc: String = text.lines().filter(|l| l.starts_with("//!")).collect();
        assert!(
            doc.contains("Written by hand") || doc.contains("written by hand"),
            "{} is written by hand and its module documentation does not say so",
            file.display()
        );
    }
}

#[test]
fn a_planted_long_file_and_a_long_function_are_found() {
    let long_function = format!("fn long() {{\n{}}}\n", "    let x = 1;\n".repeat(200));
    let file = format!("{long_function}{}", "// filler\n".repeat(800));
    let found = oversized(&[("planted.rs".to_string(), file)]);
    assert_eq!(
        found,
        [
            ("planted.rs".to_string(), 1002, FILE_LINES),
            ("planted.rs::long".to_string(), 202, FUNCTION_LINES)
        ]
    );
    let problems = breaches(&found, &[("planted.rs", 1002)]);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].starts_with("planted.rs::long: 202 lines"));
    // A known place that grows is a breach too, and one back within the limit must leave.
    assert_eq!(
        breaches(&found, &[("planted.rs", 1000), ("planted.rs::long", 202)]).len(),
        1
    );
    assert_eq!(breaches(&[], &[("gone.rs", 900)]).len(), 1);
    let nested = "impl A {\n    fn short(&self) {\n        x();\n    }\n\n    fn decl(&self);\n}\n";
    assert_eq!(functions(nested), [("short".to_string(), 3)]);
}
