//! `cargo xtask`: the project's commands.
//!
//! - `cargo xtask gen [MODEL...]` derives the dynamics of each model file (all of `models/` when
//!   none is given) and writes the modules of the `generated` crate, atomically: nothing is
//!   written unless every model succeeded, and each file is replaced by a rename.
//! - `cargo xtask gen --check` writes nothing and fails when a checked-in file is stale.
//! - `cargo xtask gen MODEL --crate DIR` writes a crate of its own for one model, anywhere.
//! - `cargo xtask bench` times the generated code against Pinocchio in C++ on the same model.
//! - `cargo xtask scaling` runs the scaling study into docs/scaling.md.
//! - `cargo xtask sim [MODEL] SCENARIO` simulates a scenario on a generated model and writes a CSV
//!   and plots (against a reference CSV with `--reference`, and an animation with `--animate`).
//! - `cargo xtask view MODEL` draws the model at a configuration in four views.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use cli::{Cli, Command};
use codegen::workspace::{self, GENERATED_DIR, REGENERATE};

mod cli;
mod interrupt;
mod progress;

// The generator builds and drops millions of small vectors and strings (expression nodes,
// lines of code): with mimalloc it runs in four fifths of the time it takes with the system's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            report_error(e);
            ExitCode::FAILURE
        }
    }
}

/// A model error as a source snippet with the span marked (miette), anything else as text.
fn report_error(e: anyhow::Error) {
    match e.downcast::<codegen::Error>() {
        Ok(model_error) => eprintln!("{:?}", miette::Report::new(model_error)),
        Err(e) => eprintln!("error: {e:#}"),
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let root = workspace_root();
    interrupt::install();
    match cli.command {
        Command::Gen {
            models,
            check,
            force,
            crate_dir: Some(dir),
        } => standalone(&models, &dir, Mode { check, force }),
        Command::Gen {
            models,
            check: true,
            ..
        } if models.is_empty() => check_all(&root),
        Command::Gen {
            models,
            check,
            force,
            crate_dir: None,
        } => generate(&root, &models, Mode { check, force }),
        Command::Bench => run_lab("bench", &[]),
        Command::Scaling => run_lab("scaling", &[]),
        Command::Sim {
            files,
            out,
            reference,
            name,
            reference_name,
            animate,
        } => {
            let mut args: Vec<std::ffi::OsString> =
                files.into_iter().map(PathBuf::into_os_string).collect();
            if let Some(out) = out {
                args.extend(["--out".into(), out.into_os_string()]);
            }
            if let Some(reference) = reference {
                args.extend(["--reference".into(), reference.into_os_string()]);
            }
            args.extend(["--name".into(), name.into()]);
            args.extend(["--reference-name".into(), reference_name.into()]);
            if animate {
                args.push("--animate".into());
            }
            run_lab("sim", &args)
        }
        Command::View {
            model,
            q,
            equilibrium,
            out,
        } => {
            let mut args = vec![model.into_os_string()];
            for assignment in q {
                args.extend(["--q".into(), assignment.into()]);
            }
            if equilibrium {
                args.push("--equilibrium".into());
            }
            if let Some(out) = out {
                args.extend(["--out".into(), out.into_os_string()]);
            }
            run_lab("view", &args)
        }
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

fn check_all(root: &Path) -> Result<ExitCode> {
    let problems = workspace::stale_files(root)?;
    if problems.is_empty() {
        println!("generated code is fresh");
        return Ok(ExitCode::SUCCESS);
    }
    for p in &problems {
        eprintln!("{p}");
    }
    eprintln!("run `{REGENERATE}` to regenerate");
    Ok(ExitCode::FAILURE)
}

/// What `gen` may do to the files.
#[derive(Clone, Copy)]
struct Mode {
    /// Write nothing, report stale files.
    check: bool,
    /// Overwrite files edited by hand.
    force: bool,
}

fn generate(root: &Path, models: &[PathBuf], mode: Mode) -> Result<ExitCode> {
    generate_unless(root, models, mode, interrupt::requested)
}

/// [`generate`], asking `interrupted` whether a Ctrl-C came while the files were written.
fn generate_unless(
    root: &Path,
    models: &[PathBuf],
    mode: Mode,
    interrupted: fn() -> bool,
) -> Result<ExitCode> {
    let Mode { check, force } = mode;
    let files = if models.is_empty() {
        workspace::model_files(root).context("listing models/")?
    } else {
        models
            .iter()
            .map(|m| std::env::current_dir().map(|d| d.join(m)))
            .collect::<Result<_, _>>()?
    };
    for file in &files {
        workspace::check_in_models(root, file).map_err(anyhow::Error::msg)?;
    }
    // One generator at a time writes the generated files; a second waits here.
    let _lock = workspace::GenerationLock::acquire(root).context("locking the generated files")?;
    // Everything is generated in memory first, so a bad model leaves every file untouched.
    let mut all = Vec::new();
    let progress = progress::Lines::default();
    for file in &files {
        let start = Instant::now();
        let generated = workspace::generate_file_reporting(root, file, &progress)?;
        for warning in &generated.model.warnings {
            eprintln!("warning: {warning}");
        }
        report(&generated, start.elapsed());
        all.push(generated);
    }
    let pairs: Vec<(&Path, &codegen::Generated)> =
        files.iter().map(PathBuf::as_path).zip(all.iter()).collect();
    workspace::check_c_identifiers(root, &pairs)?;
    let mut outputs = Vec::new();
    for generated in all {
        for file in generated.files {
            outputs.push((format!("{GENERATED_DIR}/{}", file.path), file.source));
        }
    }
    // Declare every model whose module exists or is being written: a model file that has never
    // generated must not be declared, or the crate would not build.
    let names: Vec<String> = workspace::model_names(root)?
        .into_iter()
        .filter(|n| {
            let path = format!("{GENERATED_DIR}/{n}/mod.rs");
            root.join(&path).exists() || outputs.iter().any(|(p, _)| *p == path)
        })
        .collect();
    let index = workspace::module_index(&names);
    outputs.push((format!("{GENERATED_DIR}/mod.rs"), index));
    // A generated file edited by hand is not overwritten without --force: nothing a user has
    // written is lost silently.
    if !check && !force {
        let edited: Vec<&String> = outputs
            .iter()
            .map(|(path, _)| path)
            .filter(|path| {
                std::fs::read_to_string(root.join(path))
                    .is_ok_and(|old| workspace::edited_by_hand(&old))
            })
            .collect();
        if !edited.is_empty() {
            for path in &edited {
                eprintln!(
                    "{path} was edited by hand: its content no longer matches the hash in its header"
                );
            }
            anyhow::bail!(
                "nothing was written; move the edits into the model file or the generator, or pass --force to overwrite them"
            );
        }
    }
    let mut stale = false;
    let writing = interrupt::Writing::begin();
    // A model's module was once one file, `<name>.rs`; beside its folder it would not build.
    let mut legacy_files = Vec::new();
    for (path, _) in &outputs {
        let Some(folder) = path.strip_suffix("/mod.rs") else {
            continue;
        };
        let legacy = root.join(format!("{folder}.rs"));
        if legacy.exists() {
            if check {
                eprintln!("{folder}.rs is a module of the old one-file layout");
                stale = true;
            } else {
                legacy_files.push((legacy, folder.to_string()));
            }
        }
    }
    // Every file is written before any takes its place: a failure part-way changes nothing.
    let mut staged = workspace::Staged::default();
    let mut report = Vec::new();
    for (path, content) in &outputs {
        let target = root.join(path);
        let fresh = std::fs::read_to_string(&target).is_ok_and(|old| &old == content);
        if check {
            if !fresh {
                eprintln!("{path} is stale");
                stale = true;
            }
        } else if !fresh {
            staged
                .stage(&target, content)
                .with_context(|| format!("writing {path}"))?;
            report.push(format!("wrote {path}"));
        } else {
            report.push(format!("unchanged {path}"));
        }
    }
    if interrupted() {
        drop(staged);
        eprintln!("interrupted: nothing was written");
        return Ok(ExitCode::from(interrupt::EXIT_STATUS));
    }
    staged
        .commit()
        .context("moving the generated files into place")?;
    for (legacy, folder) in legacy_files {
        std::fs::remove_file(&legacy).with_context(|| format!("removing {folder}.rs"))?;
        report.push(format!(
            "removed {folder}.rs (a model's module is a folder now)"
        ));
    }
    drop(writing);
    for line in report {
        println!("{line}");
    }
    if interrupted() {
        eprintln!("interrupted: every file was written before stopping");
        return Ok(ExitCode::from(interrupt::EXIT_STATUS));
    }
    if stale {
        eprintln!("run `{REGENERATE}` to regenerate");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// `gen MODEL --crate DIR`: the model's own crate in `DIR` (codegen::standalone).
fn standalone(models: &[PathBuf], dir: &Path, mode: Mode) -> Result<ExitCode> {
    let [model] = models else {
        anyhow::bail!(
            "--crate writes the crate of one model: give exactly one model file (got {})",
            models.len()
        );
    };
    codegen::standalone::refuse_inside_workspace(dir, &workspace_root())?;
    let start = Instant::now();
    let krate = codegen::standalone::generate_reporting(model, dir, &progress::Lines::default())?;
    for warning in &krate.generated.model.warnings {
        eprintln!("warning: {warning}");
    }
    report(&krate.generated, start.elapsed());
    let writing = interrupt::Writing::begin();
    let outcome = codegen::standalone::write(&krate, dir, mode.check, mode.force)?;
    drop(writing);
    let shown = |path: &str| dir.join(path).display().to_string();
    if mode.check {
        let stale: Vec<&String> = outcome.written.iter().chain(&outcome.removed).collect();
        if stale.is_empty() {
            println!("{} is fresh", dir.display());
            return Ok(ExitCode::SUCCESS);
        }
        for path in stale {
            eprintln!("{} is stale", shown(path));
        }
        eprintln!(
            "run `{REGENERATE} {} --crate {}` to regenerate",
            model.display(),
            dir.display()
        );
        return Ok(ExitCode::FAILURE);
    }
    for path in &outcome.written {
        println!("wrote {}", shown(path));
    }
    for path in &outcome.removed {
        println!("removed {} (no longer generated)", shown(path));
    }
    println!(
        "{} unchanged; the crate `{}` is in {}",
        outcome.unchanged.len(),
        krate.package,
        dir.display()
    );
    if interrupt::requested() {
        eprintln!("interrupted: every file was written before stopping");
        return Ok(ExitCode::from(interrupt::EXIT_STATUS));
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs a binary of the `lab` package, which links the generated models (see xtask/Cargo.toml
/// for why it is a separate process).
fn run_lab(binary: &str, args: &[std::ffi::OsString]) -> Result<ExitCode> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = std::process::Command::new(cargo)
        .args([
            "run",
            "--quiet",
            "--release",
            "--package",
            "lab",
            "--bin",
            binary,
            "--",
        ])
        .args(args)
        .status()
        .with_context(|| format!("running `{binary}` of the lab package"))?;
    Ok(if status.success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn report(g: &codegen::Generated, total: std::time::Duration) {
    let t = &g.timings;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    println!(
        "{}: {} coordinates, {} expression nodes; parse {:.1} ms, kinematics {:.1} ms, derivation {:.1} ms, emission {:.1} ms, formatting {:.1} ms, total {:.1} ms",
        g.model.name,
        g.model.dof(),
        g.nodes,
        ms(t.parse),
        ms(t.kinematics),
        ms(t.derive.saturating_sub(t.kinematics)),
        ms(t.emit.saturating_sub(t.format)),
        ms(t.format),
        ms(total),
    );
    let width = g.functions.iter().map(|f| f.name.len()).max().unwrap_or(0);
    for f in &g.functions {
        println!(
            "  {:<width$} {}  = {:>5} ops, {:>5} lines",
            f.name,
            f.ops,
            f.ops.arithmetic(),
            f.lines
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PENDULUM: &str = include_str!("../../models/pendulum.toml");
    const WRITE: Mode = Mode {
        check: false,
        force: false,
    };

    /// A scratch workspace with a models/ and a generated/ folder, removed on drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(tag: &str) -> Scratch {
            let dir = std::env::temp_dir().join(format!("xtask-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(dir.join("models")).unwrap();
            std::fs::create_dir_all(dir.join(GENERATED_DIR)).unwrap();
            Scratch(dir)
        }

        fn write(&self, path: &str, text: &str) -> PathBuf {
            let p = self.0.join(path);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, text).unwrap();
            p
        }

        fn read(&self, path: &str) -> String {
            std::fs::read_to_string(self.0.join(path)).unwrap()
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn a_ctrl_c_while_the_files_are_staged_leaves_every_generated_file_untouched() {
        let s = Scratch::new("interrupted");
        let model = s.write("models/pendulum.toml", PENDULUM);
        let old = codegen::workspace::seal("// old\n", "old body\n");
        s.write("generated/src/models/pendulum/mod.rs", &old);
        s.write("generated/src/models/mod.rs", &old);
        let outcome = generate_unless(&s.0, &[model], WRITE, || true);
        assert_eq!(outcome.unwrap(), ExitCode::from(interrupt::EXIT_STATUS));
        assert_eq!(s.read("generated/src/models/pendulum/mod.rs"), old);
        assert_eq!(s.read("generated/src/models/mod.rs"), old);
        let leftovers = workspace::files_under(&s.0.join(GENERATED_DIR));
        assert_eq!(leftovers.len(), 2, "{leftovers:?}");
    }

    #[test]
    fn a_broken_model_leaves_every_generated_file_untouched() {
        let s = Scratch::new("broken");
        let good = s.write("models/pendulum.toml", PENDULUM);
        let bad = s.write(
            "models/broken.toml",
            &PENDULUM
                .replace("pendulum", "broken")
                .replace("mass = 2.0", "mass = nan"),
        );
        let old = codegen::workspace::seal("// old\n", "old body\n");
        s.write("generated/src/models/pendulum/mod.rs", &old);
        s.write("generated/src/models/mod.rs", &old);
        let err = generate(&s.0, &[good.clone(), bad], WRITE)
            .unwrap_err()
            .to_string();
        assert!(err.contains("models/broken.toml:16:"), "{err}");
        assert!(err.contains("link mass must be a finite number"), "{err}");
        assert_eq!(s.read("generated/src/models/pendulum/mod.rs"), old);
        assert_eq!(s.read("generated/src/models/mod.rs"), old);
        // No temporary file is left behind either.
        let leftovers = workspace::files_under(&s.0.join(GENERATED_DIR));
        assert_eq!(leftovers.len(), 2, "{leftovers:?}");
    }

    #[test]
    fn a_model_outside_models_is_refused() {
        let s = Scratch::new("outside");
        std::fs::create_dir_all(s.0.join("other")).unwrap();
        let stray = s.write("other/pendulum.toml", PENDULUM);
        let err = generate(&s.0, &[stray], WRITE).unwrap_err().to_string();
        assert!(
            err.contains("a model file must be `models/<name>.toml`"),
            "{err}"
        );
        assert!(!s.0.join("generated/src/models/pendulum").exists());
    }

    #[test]
    fn two_generators_at_once_both_succeed() {
        let s = Scratch::new("concurrent");
        let good = s.write("models/pendulum.toml", PENDULUM);
        let runs: Vec<_> = (0..4)
            .map(|_| {
                let (root, model) = (s.0.clone(), good.clone());
                std::thread::spawn(move || {
                    generate(&root, &[model], WRITE).map_err(|e| e.to_string())
                })
            })
            .collect();
        for run in runs {
            assert_eq!(run.join().unwrap(), Ok(ExitCode::SUCCESS));
        }
        assert!(!workspace::edited_by_hand(
            &s.read("generated/src/models/pendulum/dynamics.rs")
        ));
    }

    #[test]
    fn an_edit_of_the_banner_counts_as_a_hand_edit() {
        let sealed = codegen::workspace::seal("// banner: N = 1\n", "body\n");
        assert!(!workspace::edited_by_hand(&sealed));
        assert!(workspace::edited_by_hand(&sealed.replace("N = 1", "N = 2")));
    }

    #[test]
    fn generation_writes_the_module_and_an_index_of_generated_models_only() {
        let s = Scratch::new("good");
        let good = s.write("models/pendulum.toml", PENDULUM);
        s.write("models/broken.toml", "not a model");
        assert_eq!(
            generate(&s.0, std::slice::from_ref(&good), WRITE).unwrap(),
            ExitCode::SUCCESS
        );
        assert!(
            s.read("generated/src/models/pendulum/mod.rs")
                .starts_with("// @generated by `cargo xtask gen models/pendulum.toml`")
        );
        let index = s.read("generated/src/models/mod.rs");
        assert!(
            index.contains("pub mod pendulum;") && !index.contains("broken"),
            "{index}"
        );
        assert_eq!(
            generate(
                &s.0,
                &[good],
                Mode {
                    check: true,
                    force: false
                }
            )
            .unwrap(),
            ExitCode::SUCCESS,
            "fresh after writing"
        );
    }
}

#[cfg(test)]
mod hand_edits {
    use super::*;

    #[test]
    fn a_hand_edited_file_is_kept_unless_forced() {
        let dir = std::env::temp_dir().join(format!("xtask-edited-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("models")).unwrap();
        std::fs::create_dir_all(dir.join(GENERATED_DIR)).unwrap();
        let model = dir.join("models/pendulum.toml");
        std::fs::write(&model, include_str!("../../models/pendulum.toml")).unwrap();
        let write = Mode {
            check: false,
            force: false,
        };
        generate(&dir, std::slice::from_ref(&model), write).unwrap();
        let target = dir.join(GENERATED_DIR).join("pendulum/dynamics.rs");
        let edited = std::fs::read_to_string(&target)
            .unwrap()
            .replace("pub fn mass_matrix", "pub fn my_mass_matrix");
        std::fs::write(&target, &edited).unwrap();
        let err = generate(&dir, std::slice::from_ref(&model), write)
            .unwrap_err()
            .to_string();
        assert!(err.contains("--force"), "{err}");
        assert_eq!(
            std::fs::read_to_string(&target).unwrap(),
            edited,
            "the edit survives"
        );
        generate(
            &dir,
            std::slice::from_ref(&model),
            Mode {
                check: false,
                force: true,
            },
        )
        .unwrap();
        assert!(
            !std::fs::read_to_string(&target)
                .unwrap()
                .contains("my_mass_matrix")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
