//! `sim [MODEL] SCENARIO [--out DIR]`: simulates a scenario on a generated model and writes
//! `trajectory.csv` and the plots. `cargo xtask sim` runs this.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use codegen::workspace::{self, GENERATED_DIR, REGENERATE};

#[derive(Parser)]
#[command(
    name = "cargo xtask sim",
    about = "Simulate a scenario on a generated model; write a CSV and plots"
)]
struct Cli {
    /// The model file (its generated code must be fresh), then the scenario file; the scenario
    /// alone names its model (`model = "two_puma"`), read from the scenario's folder.
    #[arg(value_name = "[MODEL] SCENARIO", num_args = 1..=2, required = true)]
    files: Vec<PathBuf>,
    /// Output folder; target/sim/<scenario name> when not given.
    #[arg(long)]
    out: Option<PathBuf>,
    /// A CSV of a reference run (a header of column names, `t` among them): every time series
    /// whose column it has too is drawn against it, with the difference below.
    #[arg(long, value_name = "FILE.csv")]
    reference: Option<PathBuf>,
    /// What the figures call this run against the reference.
    #[arg(long, value_name = "NAME", default_value = "ours")]
    name: String,
    /// What the figures call the reference run (`reference` for an independent one; name
    /// another law's run by its law).
    #[arg(long, value_name = "NAME", default_value = "reference")]
    reference_name: String,
    /// Also write animation.gif: the side and top views of the model over the run.
    #[arg(long)]
    animate: bool,
}

fn report(report: miette::Report) -> ExitCode {
    eprintln!("{report:?}");
    ExitCode::FAILURE
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    match simulate(&root, &cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Model and scenario errors as a source snippet with the span marked.
            let e = match e.downcast::<codegen::Error>() {
                Ok(model_error) => return report(miette::Report::new(model_error)),
                Err(e) => e,
            };
            match e.downcast::<lab::scenario::ScenarioError>() {
                Ok(scenario_error) => report(miette::Report::new(scenario_error)),
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}

/// The model file and the scenario file of the command line, as given there: both, or the
/// scenario alone with the model file its `model` names beside it.
fn files(cwd: &Path, given: &[PathBuf]) -> Result<(PathBuf, PathBuf)> {
    let [scenario] = given else {
        return Ok((given[0].clone(), given[given.len() - 1].clone()));
    };
    let text = std::fs::read_to_string(cwd.join(scenario)).unwrap_or_default();
    if let Some(message) = lab::scenario::files::model_file_given_alone(scenario, &text) {
        anyhow::bail!(message);
    }
    // The scenario's own errors, located, come before anything about its model.
    let loaded =
        lab::scenario::Scenario::load(&cwd.join(scenario), &scenario.display().to_string())?;
    let model =
        lab::scenario::files::model_beside(scenario, loaded.model()).map_err(anyhow::Error::msg)?;
    Ok((model, scenario.clone()))
}

fn simulate(root: &Path, cli: &Cli) -> Result<()> {
    let cwd = std::env::current_dir()?;
    let (model_path, scenario_path) = &files(&cwd, &cli.files)?;
    // A bad reference is found before the run, not after it.
    let reference = match &cli.reference {
        Some(file) => Some(lab::run::Table::load(&cwd.join(file))?),
        None => None,
    };
    let model_file = cwd.join(model_path);
    let generated = workspace::generate_file(root, &model_file)?;
    let fresh = generated.files.iter().all(|f| {
        std::fs::read_to_string(root.join(GENERATED_DIR).join(&f.path))
            .is_ok_and(|checked_in| checked_in == f.source)
    });
    if !fresh {
        anyhow::bail!(
            "the generated code of {} is stale or missing: run `{REGENERATE}` and rebuild",
            model_path.display()
        );
    }
    let scenario_file = cwd.join(scenario_path);
    let display = workspace::display_path(root, &scenario_file);
    let scenario = lab::scenario::Scenario::load(&scenario_file, &display)?;
    if scenario.model() != generated.model.name {
        anyhow::bail!(
            "{display} is a scenario for `{}`, not for `{}`",
            scenario.model(),
            generated.model.name
        );
    }
    scenario.check_against(&generated.model)?;
    let base = scenario_file.parent().unwrap_or(root).to_path_buf();
    let stem = scenario_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    let out = cli
        .out
        .as_ref()
        .map(|o| cwd.join(o))
        .unwrap_or_else(|| root.join("target/sim").join(stem));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    // The rows stream into a temporary file, renamed into place once the run has finished.
    let partial = out.join(".trajectory.csv.partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("creating {}", partial.display()))?;
    let mut csv = std::io::BufWriter::new(file);
    let report = lab::run::run_to(&scenario, &base, true, Some(&mut csv));
    drop(csv);
    let report = match report {
        Ok(report) => report,
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            return Err(e);
        }
    };
    std::fs::rename(&partial, out.join("trajectory.csv"))?;
    for note in &report.notes {
        println!("{note}");
    }
    for warning in &report.warnings {
        eprintln!("warning: {warning}");
    }
    let runs = lab::pictures::plot::Runs {
        ours: &cli.name,
        reference: &cli.reference_name,
    };
    let figures = lab::pictures::figures::plot_report(
        &report,
        &generated.model,
        &out,
        reference.as_ref(),
        runs,
    )?;
    summarize(&report, &generated.model);
    if let Some(file) = &cli.reference {
        if figures.compared.is_empty() {
            eprintln!(
                "warning: {} has none of the plotted columns; nothing was compared",
                file.display()
            );
        } else {
            println!(
                "compared with {}: {}",
                file.display(),
                figures.compared.join(", ")
            );
        }
    }
    println!("wrote {}", out.join("trajectory.csv").display());
    for p in &figures.files {
        println!("wrote {}", p.display());
    }
    if cli.animate {
        let corners: Vec<&str> = generated
            .model
            .corners
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        let roads = scenario.road_under(&corners, &base)?;
        let path = out.join("animation.gif");
        let animation =
            lab::pictures::animate::animation(&path, &generated.model, &report, &roads, true)?;
        let pace = if animation.interval > lab::pictures::animate::FRAME_INTERVAL {
            format!(
                ", one every {:.3} s of the run: at most {} frames are drawn",
                animation.interval,
                lab::pictures::animate::MAX_FRAMES
            )
        } else {
            String::new()
        };
        println!(
            "wrote {} ({} frames{pace})",
            path.display(),
            animation.frames
        );
    }
    Ok(())
}

fn summarize(report: &lab::run::Report, model: &codegen::Model) {
    // The simulated time over the wall time of the integration (the samples' CSV and
    // measures included): how many times faster than real time the run went.
    let simulated = report.rows.last().map_or(0.0, |row| row[0]);
    let wall = report.wall.as_secs_f64();
    println!(
        "simulated {simulated} s ({} samples) in {:.1} ms, {} times real time ({} integrator steps)",
        report.rows.len() * report.stride,
        wall * 1e3,
        lab::run::significant(simulated / wall.max(1e-9)),
        report.steps
    );
    let names = model.coordinate_names();
    let initial: Vec<String> = names
        .iter()
        .zip(&report.initial)
        .filter(|(_, v)| v.abs() > 1e-12)
        .map(|(n, v)| format!("{n} = {v:.9}"))
        .collect();
    println!("initial coordinates (others zero): {}", initial.join(", "));
    if let Some(platform) = &model.platform {
        for name in &platform.coordinate_names[2..] {
            if let Ok(values) = report.column(name) {
                let (lo, hi) = values
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
                println!("  {name:<8} from {lo:+.6} to {hi:+.6}");
            }
        }
    }
}
