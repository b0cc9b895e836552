//! Where model files and generated modules live in the workspace, and how they are compared.
//!
//! Shared by `cargo xtask gen` and the freshness test, so both judge staleness the same way.

use std::path::{Path, PathBuf};

use crate::{Error, Generated};

/// Folder of the model files, relative to the workspace root.
pub const MODELS_DIR: &str = "models";
/// Folder of the generated modules, relative to the workspace root.
pub const GENERATED_DIR: &str = "generated/src/models";
/// The command that regenerates every model.
pub const REGENERATE: &str = "cargo xtask gen";

/// Every `*.toml` in `models/` (scenario files, `*.<scenario>.toml`, excluded), sorted.
pub fn model_files(root: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(MODELS_DIR))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            p.file_stem()
                .is_some_and(|s| !s.to_string_lossy().contains('.'))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// The path of `file` relative to `root`, with `/` separators, as banners and errors show it.
pub fn display_path(root: &Path, file: &Path) -> String {
    match file.strip_prefix(root) {
        Ok(relative) => relative
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/"),
        Err(_) => file.display().to_string(),
    }
}

/// Reads and generates one model file. The model's `name` must be the file's stem, so that the
/// generated module of `models/<name>.toml` is always `generated/src/models/<name>/`.
pub fn generate_file(root: &Path, file: &Path) -> Result<Generated, Error> {
    generate_file_reporting(root, file, &crate::Quiet)
}

/// [`generate_file`], telling `progress` how it goes.
pub fn generate_file_reporting(
    root: &Path,
    file: &Path,
    progress: &dyn crate::Progress,
) -> Result<Generated, Error> {
    let path = display_path(root, file);
    let text = crate::model::read_source(file, &path)?;
    let command = format!("{REGENERATE} {path}");
    let dir = file.parent().unwrap_or(root);
    let generated = crate::generate_reporting(&text, &path, dir, &command, progress)?;
    check_name_is_stem(&generated, file, &text, &path)?;
    Ok(generated)
}

/// The model's `name` must be the stem of its file (`text`, shown as `path` in the error).
pub fn check_name_is_stem(
    generated: &Generated,
    file: &Path,
    text: &str,
    path: &str,
) -> Result<(), Error> {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if generated.model.name != stem {
        let message = format!(
            "the model name `{}` must equal the file name `{stem}`",
            generated.model.name
        );
        return Err(crate::model::located_at_key(text, path, "name", message).into());
    }
    Ok(())
}

/// Names of the modules `generated/src/models/mod.rs` declares: the stems of the model files.
pub fn model_names(root: &Path) -> std::io::Result<Vec<String>> {
    Ok(model_files(root)?
        .iter()
        .filter_map(|f| f.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect())
}

/// The last line of every generated file's banner starts with this, then the SHA-256 of the
/// banner above it and everything after that line: a file whose banner or content no longer
/// matches was edited by hand.
pub const CONTENT_HASH: &str = "// Content sha256: ";

/// The content-hash line of a generated file whose comments start with `#` (CMake, Python).
pub const HASH_CONTENT_HASH: &str = "# Content sha256: ";

/// `banner` (ending in a newline), the content-hash line, then `body`. A banner of `#`
/// comments gets a `#` hash line, any other a `//` one.
pub fn seal(banner: &str, body: &str) -> String {
    let marker = if banner.starts_with('#') {
        HASH_CONTENT_HASH
    } else {
        CONTENT_HASH
    };
    format!(
        "{banner}{marker}{}\n{body}",
        sha256_hex(&format!("{banner}{body}"))
    )
}

/// Whether a generated file's banner or content no longer matches the hash in its banner (or
/// it has none).
pub fn edited_by_hand(text: &str) -> bool {
    let marker = if text.starts_with('#') {
        HASH_CONTENT_HASH
    } else {
        CONTENT_HASH
    };
    let Some(start) = text.find(marker) else {
        return true;
    };
    let banner = &text[..start];
    let after = &text[start + marker.len()..];
    let Some((hash, body)) = after.split_once('\n') else {
        return true;
    };
    hash != sha256_hex(&format!("{banner}{body}"))
}

/// The SHA-256 of `text` as 64 lowercase hex digits.
pub(crate) fn sha256_hex(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The source of `generated/src/models/mod.rs`, declaring one module per model name.
pub fn module_index(names: &[String]) -> String {
    module_index_as(
        names,
        REGENERATE,
        "The generated models, one module per model file in `models/`.",
    )
}

/// [`module_index`] with `command` in its banner and `doc` as the module's documentation.
pub fn module_index_as(names: &[String], command: &str, doc: &str) -> String {
    let mut names = names.to_vec();
    names.sort();
    let banner = format!("// @generated by `{command}`. Do not edit this file by hand.\n");
    let mut out = format!("\n//! {doc}\n\n");
    for n in &names {
        out.push_str(&format!("pub mod {n};\n"));
    }
    out.push_str("\n/// Names of every generated model.\n");
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    out.push_str(&format!(
        "pub const MODEL_NAMES: &[&str] = &[{}];\n",
        quoted.join(", ")
    ));
    out.push_str("\n/// Calls `visitor` with the type of the model named `name`; `None` when there is none.\n");
    out.push_str(
        "pub fn visit<V: crate::ModelVisitor>(name: &str, visitor: V) -> Option<V::Output> {\n",
    );
    out.push_str("    match name {\n");
    for n in &names {
        let ty = crate::naming::camel_case(n);
        out.push_str(&format!("        {n:?} => Some(visitor.visit::<{n}::{ty}, {{ {n}::DOF }}, {{ {n}::CORNERS }}, {{ {n}::FRAMES }}>()),\n"));
    }
    out.push_str("        _ => None,\n    }\n}\n");
    seal(&banner, &out)
}

/// A generated file and the content it must have.
#[derive(Clone, Debug)]
pub struct Expected {
    /// Path relative to the workspace root.
    pub path: String,
    /// The content the generator produces now.
    pub content: String,
}

/// Everything `generated/src/models/` must contain, generated in memory from every model file.
pub fn expected_files(root: &Path) -> Result<Vec<Expected>, Error> {
    let files = model_files(root).map_err(|source| crate::ModelError::Read {
        path: MODELS_DIR.into(),
        source,
    })?;
    let mut expected = Vec::new();
    let mut names = Vec::new();
    let mut all = Vec::new();
    for file in &files {
        all.push(generate_file(root, file)?);
    }
    let pairs: Vec<(&Path, &Generated)> =
        files.iter().map(PathBuf::as_path).zip(all.iter()).collect();
    check_c_identifiers(root, &pairs)?;
    for generated in all {
        names.push(generated.model.name.clone());
        expected.extend(generated.files.into_iter().map(|f| Expected {
            path: format!("{GENERATED_DIR}/{}", f.path),
            content: f.source,
        }));
    }
    expected.push(Expected {
        path: format!("{GENERATED_DIR}/mod.rs"),
        content: module_index(&names),
    });
    Ok(expected)
}

/// Checks the C identifiers of the models being generated (each with its model file) against
/// each other's and against the checked-in headers of the workspace's other models: the
/// generated crate links every model's C functions into one library, and a C program may
/// include any two headers. A clash is an error at the `name` of the later model.
pub fn check_c_identifiers(root: &Path, generated: &[(&Path, &Generated)]) -> Result<(), Error> {
    let header = |g: &Generated| {
        g.files
            .iter()
            .find(|f| f.path.ends_with(".h"))
            .map(|f| f.source.clone())
    };
    let now: Vec<&str> = generated
        .iter()
        .map(|(_, g)| g.model.name.as_str())
        .collect();
    let names = model_names(root).map_err(|source| crate::ModelError::Read {
        path: MODELS_DIR.into(),
        source,
    })?;
    let mut known: Vec<(String, String)> = names
        .into_iter()
        .filter(|n| !now.contains(&n.as_str()))
        .filter_map(|n| {
            let text =
                std::fs::read_to_string(root.join(GENERATED_DIR).join(&n).join(format!("{n}.h")));
            text.ok().map(|t| (n, t))
        })
        .collect();
    for (file, g) in generated {
        let Some(mine) = header(g) else { continue };
        let borrowed: Vec<(&str, &str)> = known
            .iter()
            .map(|(n, t)| (n.as_str(), t.as_str()))
            .collect();
        if let Some((identifier, other)) = crate::foreign_names::c_clash(&borrowed, &mine) {
            let path = display_path(root, file);
            let text = crate::model::read_source(file, &path)?;
            let message = format!(
                "the C header of model `{}` declares `{identifier}`, which the header of model `{other}` declares too: a C program that includes both, and the library that links both, would see one of them; rename one of the models",
                g.model.name
            );
            return Err(crate::model::located_at_key(&text, &path, "name", message).into());
        }
        known.push((g.model.name.clone(), mine));
    }
    Ok(())
}

/// What is wrong with the checked-in generated files: stale, missing or orphaned ones. Empty
/// when everything is fresh.
pub fn stale_files(root: &Path) -> Result<Vec<String>, Error> {
    let expected = expected_files(root)?;
    let mut problems = Vec::new();
    for e in &expected {
        match std::fs::read_to_string(root.join(&e.path)) {
            Ok(actual) if actual == e.content => {}
            Ok(_) => problems.push(format!("{} is stale", e.path)),
            Err(_) => problems.push(format!("{} is missing", e.path)),
        }
    }
    let mut orphans: Vec<String> = files_under(&root.join(GENERATED_DIR))
        .into_iter()
        .map(|relative| format!("{GENERATED_DIR}/{relative}"))
        .filter(|p| !expected.iter().any(|e| &e.path == p))
        .collect();
    orphans.sort();
    problems.extend(orphans.into_iter().map(|p| {
        format!("{p} has no model file in {MODELS_DIR}/ (or is not a file the generator writes)")
    }));
    Ok(problems)
}

/// Every file in `dir` and its folders, as paths relative to `dir` with `/` separators.
pub fn files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for entry in entries.filter_map(|e| e.ok()) {
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.path().is_dir() {
            out.extend(
                files_under(&entry.path())
                    .into_iter()
                    .map(|inner| format!("{name}/{inner}")),
            );
        } else {
            out.push(name);
        }
    }
    out
}

/// Files written as one: each is first written as a sibling temporary, and only when every one
/// is written are they renamed into place, so a failure part-way (a full disk, a name the file
/// system refuses) leaves every target as it was, and a reader never sees a half-written file. Dropped before [`Staged::commit`], it removes
/// its temporaries and the folders it created.
#[derive(Debug, Default)]
pub struct Staged {
    renames: Vec<(PathBuf, PathBuf)>,
    created: Vec<PathBuf>,
}

impl Staged {
    /// Writes `content` beside `target`, to be renamed over it by [`Staged::commit`].
    pub fn stage(&mut self, target: &Path, content: &str) -> std::io::Result<()> {
        let dir = target.parent().unwrap_or(Path::new("."));
        let mut missing: Vec<PathBuf> = dir
            .ancestors()
            .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(dir)?;
        missing.reverse();
        self.created.extend(missing);
        let temporary = temporary_beside(target);
        std::fs::write(&temporary, content).inspect_err(|_| {
            let _ = std::fs::remove_file(&temporary);
        })?;
        self.renames.push((temporary, target.to_path_buf()));
        Ok(())
    }

    /// Renames every staged file into place.
    pub fn commit(mut self) -> std::io::Result<()> {
        for (temporary, target) in std::mem::take(&mut self.renames) {
            std::fs::rename(&temporary, &target)?;
        }
        self.created.clear();
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (temporary, _) in &self.renames {
            let _ = std::fs::remove_file(temporary);
        }
        // Innermost first; a folder that holds anything else stays.
        for dir in self.created.iter().rev() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// A sibling temporary of `target` whose name is unique to this process and call, so two
/// generators at once never write into each other's.
fn temporary_beside(target: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = target.parent().unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let unique = format!(
        "{}.{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    dir.join(format!(".{name}.{unique}.tmp"))
}

/// An exclusive lock on the workspace's generated files, held while it lives: a second
/// `cargo xtask gen` waits for the first instead of racing it.
pub struct GenerationLock(#[allow(dead_code)] std::fs::File);

impl GenerationLock {
    /// Waits for and takes the lock (a file under `target/`, outside every generated folder).
    pub fn acquire(root: &Path) -> std::io::Result<GenerationLock> {
        let dir = root.join("target");
        std::fs::create_dir_all(&dir)?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(dir.join(".xtask-gen.lock"))?;
        file.lock()?;
        Ok(GenerationLock(file))
    }
}

/// A model file given on the command line must be `models/<name>.toml` of this workspace: its
/// module is `generated/src/models/<name>/`, declared from the files in `models/`, so a file
/// elsewhere would overwrite the module of a model of the same name, or never be declared.
pub fn check_in_models(root: &Path, file: &Path) -> Result<(), String> {
    let models = root.join(MODELS_DIR);
    let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let parent = file.parent().map(canonical);
    let is_scenario = file
        .file_stem()
        .is_some_and(|s| s.to_string_lossy().contains('.'));
    if parent.as_deref() != Some(canonical(&models).as_path()) || is_scenario {
        return Err(format!(
            "{}: a model file must be `{MODELS_DIR}/<name>.toml` of this workspace (its module is `{GENERATED_DIR}/<name>/`); copy it into `{MODELS_DIR}/`",
            file.display()
        ));
    }
    Ok(())
}
