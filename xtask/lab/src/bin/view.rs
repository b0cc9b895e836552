//! `view MODEL [--q NAME=VALUE ...] [--equilibrium] [--out FILE]`: a PNG of the model at a
//! configuration in four views (front, side, top, isometric). `cargo xtask view` runs this.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use codegen::workspace::{self, GENERATED_DIR, REGENERATE};

#[derive(Parser)]
#[command(
    name = "cargo xtask view",
    about = "Draw a model at a configuration: platform, springs, links, joint axes, centres of mass, frames"
)]
struct Cli {
    /// The model file.
    model: PathBuf,
    /// A coordinate's value, `NAME=VALUE` (m or rad); repeat for more. Others are 0.
    #[arg(long = "q", value_name = "NAME=VALUE")]
    q: Vec<String>,
    /// Balance the platform on its springs first (static equilibrium on flat ground, the arms
    /// held where `--q` puts them); needs the model's generated code to be fresh.
    #[arg(long)]
    equilibrium: bool,
    /// The PNG to write (`.png` is added to a name without an extension); target/view/<model>.png
    /// when not given.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    match view(&root, &cli) {
        Ok(path) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            match e.downcast::<codegen::ModelError>() {
                Ok(model_error) => eprintln!("{:?}", miette::Report::new(model_error)),
                Err(e) => eprintln!("error: {e:#}"),
            }
            ExitCode::FAILURE
        }
    }
}

fn view(root: &Path, cli: &Cli) -> Result<PathBuf> {
    let cwd = std::env::current_dir()?;
    let file = cwd.join(&cli.model);
    let display = workspace::display_path(root, &file);
    let text = codegen::model::read_source(&file, &display)?;
    let model = codegen::model::parse_in(&text, &display, file.parent().unwrap_or(root))?;
    for warning in &model.warnings {
        eprintln!("warning: {warning}");
    }
    let names = model.coordinate_names();
    let mut q = vec![0.0; names.len()];
    let mut given = vec![false; names.len()];
    for assignment in &cli.q {
        let (name, value) = assignment
            .split_once('=')
            .ok_or_else(|| anyhow!("`--q {assignment}`: expected NAME=VALUE"))?;
        let k = names.iter().position(|n| n == name.trim()).ok_or_else(|| {
            anyhow!(
                "`--q {assignment}`: the model has no coordinate `{}`; it has {}",
                name.trim(),
                names.join(", ")
            )
        })?;
        q[k] = coordinate_value(assignment, value.trim())?;
        given[k] = true;
    }
    let mut title = format!("{} ({display})", model.name);
    if cli.equilibrium {
        ensure_fresh(root, &file, &display)?;
        if !given.get(2).copied().unwrap_or(true) {
            // Start from the height where the springs have their free length.
            q[2] = rest_height(&model);
        }
        q = lab::pictures::view::equilibrium(&model.name, &q).context("the static equilibrium")?;
        title.push_str(&format!(
            ", static equilibrium: z = {:.4} m",
            q.get(2).copied().unwrap_or(0.0)
        ));
    } else if cli.q.is_empty() {
        title.push_str(", q = 0");
    }
    let shown: Vec<String> = names
        .iter()
        .zip(&q)
        .zip(&given)
        .filter(|((_, _), g)| **g)
        .map(|((n, v), _)| format!("{n} = {v}"))
        .collect();
    if !shown.is_empty() {
        title.push_str(&format!(", {}", shown.join(", ")));
    }
    let skeleton = codegen::skeleton::at(&model, &q, &[]);
    let out = match &cli.out {
        Some(o) => png_path(&cwd.join(o))?,
        None => root.join("target/view").join(format!("{}.png", model.name)),
    };
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    lab::pictures::view::picture(&out, &skeleton, &title)?;
    Ok(out)
}

/// The largest coordinate `--q` takes, m or rad: beyond it a picture's geometry is lost in the
/// rounding of its coordinates (at 1e17 m, one f64 step is 16 m).
const MAX_COORDINATE: f64 = 1e6;

/// The value of `--q NAME=VALUE`: a finite number within ±[`MAX_COORDINATE`].
fn coordinate_value(assignment: &str, value: &str) -> Result<f64> {
    let x: f64 = value
        .parse()
        .map_err(|_| anyhow!("`--q {assignment}`: `{value}` is not a number"))?;
    if !x.is_finite() {
        anyhow::bail!("`--q {assignment}`: `{value}` is not a finite number");
    }
    if x.abs() > MAX_COORDINATE {
        anyhow::bail!(
            "`--q {assignment}`: {value} is out of range: a coordinate is drawn within ±{MAX_COORDINATE:e} (m or rad)"
        );
    }
    Ok(x)
}

/// The picture is a PNG: a path without an extension gets `.png`, one with another is refused.
fn png_path(path: &Path) -> Result<PathBuf> {
    match path.extension().and_then(|e| e.to_str()) {
        None => Ok(path.with_extension("png")),
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(path.to_path_buf()),
        Some(e) => anyhow::bail!(
            "--out {}: the picture is written as PNG; give a file ending in .png (not .{e})",
            path.display()
        ),
    }
}

/// The platform height at which every spring has its free length, on flat ground.
fn rest_height(model: &codegen::Model) -> f64 {
    let n = model.corners.len().max(1) as f64;
    model
        .corners
        .iter()
        .map(|c| c.free_length - c.point[2])
        .sum::<f64>()
        / n
}

/// The generated code of the model at `file` must match the model file, or the equilibrium
/// would be that of another model.
fn ensure_fresh(root: &Path, file: &Path, display: &str) -> Result<()> {
    let generated = workspace::generate_file(root, file)?;
    let fresh = generated.files.iter().all(|f| {
        std::fs::read_to_string(root.join(GENERATED_DIR).join(&f.path))
            .is_ok_and(|checked_in| checked_in == f.source)
    });
    if !fresh {
        anyhow::bail!(
            "--equilibrium needs the generated code of {display}, which is stale or missing: run `{REGENERATE}` and rebuild"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coordinate_must_be_a_finite_number_of_a_drawable_size() {
        assert_eq!(coordinate_value("x=2", "2").unwrap(), 2.0);
        for (value, message) in [
            ("inf", "`--q x=inf`: `inf` is not a finite number"),
            ("nan", "`--q x=nan`: `nan` is not a finite number"),
            ("1e17", "`--q x=1e17`: 1e17 is out of range"),
            ("two", "`--q x=two`: `two` is not a number"),
        ] {
            let e = coordinate_value(&format!("x={value}"), value)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(message), "{e}");
        }
    }

    #[test]
    fn the_extension_of_the_picture_is_png() {
        assert_eq!(
            png_path(Path::new("a/picture")).unwrap(),
            Path::new("a/picture.png")
        );
        assert_eq!(png_path(Path::new("p.PNG")).unwrap(), Path::new("p.PNG"));
        let e = png_path(Path::new("p.svg")).unwrap_err().to_string();
        assert!(e.contains("the picture is written as PNG"), "{e}");
    }

    #[test]
    fn a_model_far_from_the_origin_is_drawn() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let out = std::env::temp_dir().join(format!("view-far-{}", std::process::id()));
        let cli = Cli {
            model: root.join("models/two_puma.toml"),
            q: vec!["x=1e6".into(), "z=0.5".into()],
            equilibrium: false,
            out: Some(out.clone()),
        };
        let written = view(&root, &cli).unwrap();
        assert_eq!(written, out.with_extension("png"));
        assert!(std::fs::metadata(&written).unwrap().len() > 1000);
        let _ = std::fs::remove_file(written);
    }
}
