//! The manual cannot drift from the tool: every command and every model or scenario file shown in
//! README.md, ARCHITECTURE.md and docs/*.md is checked here, and every page with a Rust example is
//! a doctest of the `generated` crate.
//!
//! - A `sh` block: each command is one the tests know how to check. `cargo xtask ...` is parsed
//!   by the command line's own parser (xtask/src/cli.rs, included below) and the files it names
//!   must exist; `cargo run --example`, `cargo bench --bench` name an example or bench that
//!   exists; the test command is the one .ci/run calls.
//! - A `toml` block says how it is checked in its info string: `toml model` (a whole model file,
//!   loaded), `toml scenario` (a whole scenario file, parsed), `toml append models/X.toml` (the
//!   block appended to that model file, loaded), `toml fragment FILE` (every setting line of the
//!   block, its comment aside, is a line of FILE). A `toml` block that says nothing is an error.

use std::path::{Path, PathBuf};

use clap::Parser;

#[path = "../xtask/src/cli.rs"]
#[allow(dead_code)]
mod cli;

/// A fenced code block of a markdown file.
struct Block {
    /// `file:line` of its opening fence.
    at: String,
    /// The info string: language, then how it is checked.
    info: String,
    /// Its lines.
    text: String,
}

fn root() -> PathBuf {
    verification::root()
}

/// Every markdown file of the manual.
fn pages() -> Vec<PathBuf> {
    let root = root();
    let mut pages = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

fn blocks(page: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(page).unwrap();
    let name = page.strip_prefix(root()).unwrap().display().to_string();
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        match (&mut open, line.strip_prefix("```")) {
            (None, Some(info)) => {
                open = Some(Block {
                    at: format!("{name}:{}", i + 1),
                    info: info.trim().to_string(),
                    text: String::new(),
                });
            }
            (Some(_), Some(_)) => out.push(open.take().unwrap()),
            (Some(block), None) => {
                block.text.push_str(line);
                block.text.push('\n');
            }
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "{name}: a code block is not closed");
    out
}

fn all_blocks() -> Vec<Block> {
    pages().iter().flat_map(|p| blocks(p)).collect()
}

/// A TOML line without its comment (a `#` outside a string) and surrounding blanks.
fn setting(line: &str) -> &str {
    let mut in_string = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => return line[..i].trim(),
            _ => {}
        }
    }
    line.trim()
}

/// The commands of a `sh` block: continuations joined, comments dropped, `&&` split.
fn commands(text: &str) -> Vec<Vec<String>> {
    let joined = text.replace("\\\n", " ");
    let mut out = Vec::new();
    for line in joined.lines() {
        let line = match line.find(" #") {
            Some(i) => &line[..i],
            None => line,
        };
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        for command in line.split("&&") {
            out.push(words(command));
        }
    }
    out
}

/// A command's words as a shell splits them: at whitespace, a "double-quoted" stretch one word.
fn words(command: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word: Option<String> = None;
    let mut quoted = false;
    for c in command.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                word.get_or_insert_with(String::new);
            }
            c if c.is_whitespace() && !quoted => out.extend(word.take()),
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    out.extend(word);
    out
}

#[test]
fn commands_split_as_a_shell_splits_them() {
    assert_eq!(
        words(r#"cargo xtask sim a.toml --name "computed law"  --out x"#),
        [
            "cargo",
            "xtask",
            "sim",
            "a.toml",
            "--name",
            "computed law",
            "--out",
            "x"
        ]
    );
}

/// A path a command names that must exist: one of this workspace, not a scratch folder.
fn must_exist(path: &Path) -> bool {
    !(path.starts_with("/tmp")
        || path.starts_with("~")
        || path.starts_with("target")
        || path.is_absolute())
}

fn check_exists(at: &str, path: &Path) {
    if must_exist(path) {
        assert!(
            root().join(path).exists(),
            "{at}: the command names {}, which does not exist",
            path.display()
        );
    }
}

/// `cargo xtask ARGS`, as its own parser reads it, naming files that exist.
fn check_xtask(at: &str, args: &[String]) {
    let cli = cli::Cli::try_parse_from(
        std::iter::once("cargo xtask".to_string()).chain(args.iter().cloned()),
    )
    .unwrap_or_else(|e| panic!("{at}: `cargo xtask {}` is refused: {e}", args.join(" ")));
    match cli.command {
        cli::Command::Gen { models, .. } => models.iter().for_each(|m| check_exists(at, m)),
        cli::Command::Sim {
            files, reference, ..
        } => {
            files.iter().for_each(|f| check_exists(at, f));
            reference.iter().for_each(|r| check_exists(at, r));
        }
        cli::Command::View { model, .. } => check_exists(at, &model),
        cli::Command::Bench | cli::Command::Scaling => {}
    }
}

/// The value after `flag` in `args`.
fn after<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn check_command(at: &str, command: &[String]) {
    let root = root();
    let words: Vec<&str> = command.iter().map(String::as_str).collect();
    match words.as_slice() {
        ["cargo", "xtask", ..] => check_xtask(at, &command[2..]),
        ["cargo", "test", "--workspace"] => {
            let ci = std::fs::read_to_string(root.join(".ci/run")).unwrap();
            assert!(
                ci.lines().any(|l| l.trim() == "cargo test --workspace"),
                "{at}: .ci/run does not call the test command the manual gives"
            );
        }
        ["cargo", "run", ..] => {
            let example = after(command, "--example")
                .unwrap_or_else(|| panic!("{at}: `cargo run` without --example"));
            assert_eq!(after(command, "-p"), Some("generated"), "{at}");
            let file = root.join(format!("generated/examples/{example}.rs"));
            assert!(file.exists(), "{at}: no example {}", file.display());
        }
        ["cargo", "bench", ..] => {
            assert_eq!(after(command, "-p"), Some("generated"), "{at}");
            let bench = after(command, "--bench").unwrap_or("dynamics");
            let file = root.join(format!("generated/benches/{bench}.rs"));
            assert!(file.exists(), "{at}: no bench {}", file.display());
        }
        ["cmake", "-S", dir, ..] => check_exists(at, Path::new(dir)),
        // Built and run as the manual shows them by tests/bindings.rs.
        ["cmake", "--build", ..] | ["pip", "install", ..] | ["maturin", "build", ..] => {}
        // Into a folder an earlier command of the page made.
        ["cd", dir] if dir.starts_with("/tmp/") => {}
        [program, ..] if program.starts_with("/tmp/") => {}
        _ => panic!(
            "{at}: the manual shows `{}`, which tests/docs.rs does not know how to check: teach it",
            command.join(" ")
        ),
    }
}

#[test]
fn every_command_of_the_manual_is_one_the_tool_takes() {
    let mut checked = 0;
    for block in all_blocks().iter().filter(|b| b.info == "sh") {
        for command in commands(&block.text) {
            check_command(&block.at, &command);
            checked += 1;
        }
    }
    assert!(checked >= 15, "only {checked} commands found");
}

fn check_toml(block: &Block) {
    let root = root();
    let models = root.join("models");
    let how = block.info.strip_prefix("toml").unwrap().trim();
    match how.split_once(' ').unwrap_or((how, "")) {
        ("model", "") => {
            codegen::model::parse_in(&block.text, &block.at, &models)
                .unwrap_or_else(|e| panic!("{}: {e:?}", block.at));
        }
        ("scenario", "") => {
            lab::scenario::Scenario::parse(block.text.clone(), &block.at)
                .unwrap_or_else(|e| panic!("{}: {e}", block.at));
        }
        ("append", file) => {
            let text = std::fs::read_to_string(root.join(file)).unwrap();
            let whole = format!("{text}\n{}", block.text);
            codegen::model::parse_in(&whole, file, &models)
                .unwrap_or_else(|e| panic!("{} appended to {file}: {e:?}", block.at));
        }
        ("fragment", file) => {
            let text = std::fs::read_to_string(root.join(file)).unwrap();
            let lines: Vec<&str> = text.lines().map(setting).collect();
            for line in block.text.lines().map(setting).filter(|l| !l.is_empty()) {
                assert!(
                    lines.contains(&line),
                    "{}: `{line}` is not a line of {file}",
                    block.at
                );
            }
        }
        _ => panic!(
            "{}: a toml block says how it is checked: `toml model`, `toml scenario`, `toml append models/X.toml` or `toml fragment FILE`",
            block.at
        ),
    }
}

#[test]
fn every_model_and_scenario_file_of_the_manual_loads() {
    let blocks: Vec<Block> = all_blocks()
        .into_iter()
        .filter(|b| b.info.split_whitespace().next() == Some("toml"))
        .collect();
    assert!(blocks.len() >= 7, "only {} toml blocks", blocks.len());
    blocks.iter().for_each(check_toml);
}

#[test]
fn every_page_with_a_rust_example_is_a_doctest() {
    let lib = std::fs::read_to_string(root().join("generated/src/lib.rs")).unwrap();
    for page in pages() {
        if blocks(&page).iter().any(|b| b.info.starts_with("rust")) {
            let name = page.strip_prefix(root()).unwrap().display().to_string();
            assert!(
                lib.contains(&format!("include_str!(\"../../{name}\")")),
                "{name} has a Rust example that is not a doctest: include it in generated/src/lib.rs"
            );
        }
    }
}

#[test]
fn the_readme_is_short_and_links_every_page_of_the_manual() {
    let root = root();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 250,
        "README.md has {lines} lines: move the detail to docs/"
    );
    let index = std::fs::read_to_string(root.join("docs/README.md")).unwrap();
    for page in pages().iter().filter(|p| p.starts_with(root.join("docs"))) {
        let name = page.file_name().unwrap().to_str().unwrap();
        if name != "README.md" {
            assert!(
                index.contains(&format!("]({name})")),
                "docs/README.md does not list {name}"
            );
        }
    }
}

#[test]
fn every_link_of_the_manual_points_at_a_file_that_exists() {
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let dir = page.parent().unwrap();
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap();
            if target.is_empty() || target.contains("://") || target.contains(' ') {
                continue;
            }
            assert!(
                dir.join(target).exists(),
                "{}: the link to {target} points at nothing",
                page.display()
            );
        }
    }
}
