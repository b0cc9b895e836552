//! The importer's side of tests/reference/probe_urdf.py (not part of CI): reads one model file,
//! validates and derives it as `cargo xtask gen` would (the check of `H` included, no code
//! written), and prints one line of JSON: the coordinates, the warnings, and `H`, `C`, `G` at
//! the state given on the command line; or the error.
//!
//! Usage: `urdf_probe <model.toml> <q,q,...> <qd,qd,...>`; the first N values of each list are
//! the state, so that a caller that does not know N yet can give more.

use std::process::ExitCode;

use codegen::expr::Symbol;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, q, qd] = args.as_slice() else {
        eprintln!("usage: urdf_probe <model.toml> <q,q,...> <qd,qd,...>");
        return ExitCode::from(2);
    };
    let out = probe(path, &numbers(q), &numbers(qd))
        .unwrap_or_else(|message| serde_json::json!({ "error": message }));
    println!("{out}");
    ExitCode::SUCCESS
}

fn numbers(list: &str) -> Vec<f64> {
    list.split(',')
        .filter_map(|x| x.trim().parse().ok())
        .collect()
}

fn probe(path: &str, q: &[f64], qd: &[f64]) -> Result<serde_json::Value, String> {
    let file = std::path::Path::new(path);
    let text = std::fs::read_to_string(file).map_err(|e| e.to_string())?;
    let dir = file.parent().unwrap_or(std::path::Path::new("."));
    let model = codegen::model::parse_in(&text, path, dir).map_err(|e| e.to_string())?;
    let d = codegen::derivation::derive(&model);
    codegen::check::derived_equations(&text, path, &model, &d).map_err(|e| e.to_string())?;
    let n = d.dof;
    if q.len() < n || qd.len() < n {
        return Err(format!(
            "the state has {} and {} values for {n} coordinates",
            q.len(),
            qd.len()
        ));
    }
    let params = d.params.list();
    let value = |s: Symbol| match s {
        Symbol::Coordinate(i) => q[i],
        Symbol::Speed(i) => qd[i],
        Symbol::Param(i) => params[i].value,
        _ => 0.0,
    };
    let eval = |id| d.arena.eval(id, &value);
    let h: Vec<Vec<f64>> = d
        .mass_matrix
        .iter()
        .map(|row| row.iter().map(|&e| eval(e)).collect())
        .collect();
    let c: Vec<f64> = d.velocity_terms.iter().map(|&e| eval(e)).collect();
    let g: Vec<f64> = d.gravity_terms.iter().map(|&e| eval(e)).collect();
    Ok(serde_json::json!({
        "coordinates": model.coordinate_names(),
        "warnings": model.warnings,
        "H": h,
        "C": c,
        "G": g,
    }))
}
