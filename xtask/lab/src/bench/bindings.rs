//! The bindings' part of `cargo xtask bench`: two_puma's functions as a C++ and a Python user
//! call them, against Pinocchio from the same language in the same run.
//!
//! - C++: the C++ benchmark compiled once more with `-DTWO_PUMA_C_ABI` and linked with two_puma's
//!   static library (its crate of its own, built for this CPU), so that one binary times our C
//!   functions and Pinocchio's C++ algorithms in the same loop on the same states.
//! - Python: two_puma's Python package (built for this CPU with maturin) against Pinocchio's
//!   Python bindings (tests/bindings/bench_python.py), per call and over a batch of 10 000
//!   states.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use super::tools::{compile_pinocchio_bench, find, logged, parse, run_pinned};

/// What the Python side needs beside Pinocchio (which the bench's environment has).
const PYTHON_TOOLS: [&str; 2] = ["maturin==1.16.0", "numpy==2.4.6"];

/// Builds two_puma's crate of its own and both bindings, times them, prints the tables.
pub fn run(root: &Path, dir: &Path, prefix: &Path, description: &Path) -> Result<()> {
    let krate = two_puma_crate(root)?;
    eprintln!("bench: building two_puma's static library for this CPU");
    let log = dir.join("bindings.log");
    logged(
        Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
            .env("RUSTFLAGS", "-C target-cpu=native")
            .args(["build", "--release", "--manifest-path"])
            .arg(krate.join("Cargo.toml"))
            .arg("--target-dir")
            .arg(krate.join("target")),
        "cargo build (two_puma_dynamics)",
        &log,
    )?;
    let library = krate.join("target/release/libtwo_puma_dynamics.a");
    let extra: Vec<OsString> = vec![
        "-DTWO_PUMA_C_ABI".into(),
        format!("-I{}", krate.join("src/models/two_puma").display()).into(),
        library.clone().into(),
        "-lpthread".into(),
        "-ldl".into(),
        "-lm".into(),
    ];
    let binary = compile_pinocchio_bench(
        root,
        &dir.join("pinocchio_c_abi_bench"),
        prefix,
        &extra,
        &[library],
    )?;
    let model = description.to_str().unwrap_or_default();
    let chain = parse(&run_pinned(&binary, &[model, "chain"])?)?;
    let free = parse(&run_pinned(&binary, &[model, "freeflyer"])?)?;
    println!("two_puma from C++ (one binary, the C interface against Pinocchio's C++)");
    for (label, ours, theirs) in [
        ("H + C + G (fused)", "c_dynamics_terms", "crba_nle"),
        ("forward dynamics", "c_forward_dynamics", "aba"),
        ("inverse dynamics", "c_inverse_dynamics", "rnea"),
    ] {
        let ns = find(&free, ours)?;
        let (c, f) = (find(&chain, theirs)?, find(&free, theirs)?);
        println!(
            "{label:<20} {ns:>7.0} | {theirs:<10} chain {c:>7.0} ratio {:>6.3}, free-flyer {f:>7.0} ratio {:>6.3}",
            ns / c,
            ns / f
        );
    }
    python(root, dir, &krate)
}

/// A folder for generated crates outside the workspace of `root` (Cargo would take a crate
/// inside it for a member), one per checkout and `purpose`: two clones on one machine must not
/// share one (CMake's build folder remembers its source).
pub fn scratch_folder(root: &Path, purpose: &str) -> PathBuf {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::hash::DefaultHasher::new();
    root.hash(&mut hasher);
    std::env::temp_dir().join(format!("dynamics-{purpose}-{:016x}", hasher.finish()))
}

/// `PATH` with `bin` (a virtual environment's tools) first.
pub fn path_with(bin: &Path) -> Result<OsString> {
    let mut paths = vec![bin.to_path_buf()];
    paths.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    Ok(std::env::join_paths(paths)?)
}

/// two_puma's crate of its own, generated into a folder outside the workspace.
fn two_puma_crate(root: &Path) -> Result<PathBuf> {
    let repo = scratch_folder(root, "bench");
    std::fs::create_dir_all(&repo)?;
    let model = repo.join("two_puma.toml");
    std::fs::copy(root.join("models/two_puma.toml"), &model)?;
    let dir = repo.join("two_puma_dynamics");
    // The Python starters as this generator writes them (the folder is kept between runs).
    for starter in ["python/Cargo.toml", "python/pyproject.toml"] {
        let _ = std::fs::remove_file(dir.join(starter));
    }
    let krate = codegen::standalone::generate(&model, &dir)?;
    codegen::standalone::write(&krate, &dir, false, true)?;
    Ok(dir)
}

/// The Python package as a user's `pip install` builds it (no flags: the package's two copies of
/// the compiled module, the one for AVX2 and FMA imported where the CPU has them), into the
/// bench's environment, against Pinocchio.
fn python(root: &Path, dir: &Path, krate: &Path) -> Result<()> {
    let python = dir.join("venv/bin/python");
    let log = dir.join("bindings.log");
    eprintln!("bench: building two_puma's Python package as pip does by default");
    logged(
        Command::new(&python)
            .args(["-m", "pip", "install", "--quiet"])
            .args(PYTHON_TOOLS),
        "pip install maturin numpy",
        &log,
    )?;
    logged(
        Command::new(&python)
            .env("PATH", path_with(&dir.join("venv/bin"))?)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(krate.join("python")),
        "pip install <crate>/python",
        &log,
    )?;
    let output = Command::new("taskset")
        .args(["-c", "1"])
        .arg(&python)
        .arg(root.join("tests/bindings/bench_python.py"))
        .output()
        .context("running tests/bindings/bench_python.py")?;
    anyhow::ensure!(
        output.status.success(),
        "tests/bindings/bench_python.py failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rows = parse(&String::from_utf8(output.stdout)?)?;
    let (ours, pin) = (
        find(&rows, "python_dynamics_terms")?,
        find(&rows, "python_pin_crba_nle")?,
    );
    let (batched, pin_loop) = (
        find(&rows, "python_dynamics_terms_batched")?,
        find(&rows, "python_pin_loop")?,
    );
    let cpu = Command::new(&python)
        .args(["-c", "import two_puma; print(two_puma.CPU)"])
        .output()
        .context("asking two_puma which module it runs")?;
    println!(
        "two_puma from Python (ns per state; the default install, running its {} module)",
        String::from_utf8_lossy(&cpu.stdout).trim()
    );
    println!(
        "dynamics_terms, per call  {ours:>7.0} | pin.crba + pin.nonLinearEffects {pin:>7.0} ratio {:>6.3}",
        ours / pin
    );
    println!(
        "dynamics_terms, 10 000 states in one call {batched:>7.0} | a Python loop over Pinocchio {pin_loop:>7.0}: {:.1} times faster per state",
        pin_loop / batched
    );
    Ok(())
}
