//! Which files `cargo xtask sim` reads: the model file and the scenario, or the scenario alone,
//! whose `model = "..."` names the model file beside it.

use std::path::{Path, PathBuf};

/// The model file of a scenario given alone: `<model>.toml` in the scenario's folder, as
/// `models/` keeps them. An error says what to give instead when there is none.
pub fn model_beside(scenario_file: &Path, model: &str) -> Result<PathBuf, String> {
    let folder = scenario_file.parent().unwrap_or(Path::new("."));
    let model_file = folder.join(format!("{model}.toml"));
    if model_file.is_file() {
        return Ok(model_file);
    }
    Err(format!(
        "{} is a scenario for model `{model}`, and its folder has no {model}.toml: give the model file first, as `cargo xtask sim MODEL.toml {}`",
        scenario_file.display(),
        scenario_file.display()
    ))
}

/// When `text` (of the file at `path`) is a model file rather than a scenario (a `name` and
/// no `model`), the error that says so and names the scenarios beside it.
pub fn model_file_given_alone(path: &Path, text: &str) -> Option<String> {
    let table: toml::Table = text.parse().ok()?;
    if table.contains_key("model") {
        return None;
    }
    let name = table.get("name")?.as_str()?;
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut scenarios: Vec<String> = std::fs::read_dir(folder)
        .into_iter()
        .flatten()
        .flatten()
        .map(|entry| entry.file_name().to_string_lossy().into_owned())
        .filter(|file| {
            file.starts_with(&format!("{name}."))
                && file.ends_with(".toml")
                && *file != format!("{name}.toml")
        })
        .collect();
    scenarios.sort();
    let shown = |file: &String| folder.join(file).display().to_string();
    let example = scenarios
        .first()
        .map_or_else(|| "SCENARIO.toml".to_string(), shown);
    let beside = if scenarios.is_empty() {
        String::new()
    } else {
        format!(
            " (the scenarios of `{name}` beside it: {})",
            scenarios.iter().map(shown).collect::<Vec<_>>().join(", ")
        )
    };
    Some(format!(
        "{} is the model file of `{name}`, not a scenario: give a scenario after it, as `cargo xtask sim {} {example}`{beside}",
        path.display(),
        path.display()
    ))
}
