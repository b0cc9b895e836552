//! The two sides of a benchmark as processes: Pinocchio from PyPI into a virtual environment,
//! its C++ bench compiled against the wheel, ours built for this CPU, each run pinned to one
//! core, their output parsed.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

const PIN: &str = "pin==4.1.0";

pub(crate) const EIGEN: &str = "cmeel-eigen==3.4.1";

pub(crate) const SOURCE: &str = "xtask/lab/bench/pinocchio_bench.cpp";

/// The timing named `name` of a benchmark's output.
pub(crate) fn find(list: &[(String, f64)], name: &str) -> Result<f64> {
    list.iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| *v)
        .with_context(|| format!("no timing for `{name}`"))
}

/// `site-packages/cmeel.prefix` of a virtual environment with `pin` and Eigen, made if missing.
pub(crate) fn pinocchio_prefix(dir: &Path) -> Result<PathBuf> {
    let venv = dir.join("venv");
    let python = venv.join("bin/python");
    if !python.exists() {
        eprintln!(
            "bench: installing {PIN} and {EIGEN} into {}",
            venv.display()
        );
        let log = dir.join("install.log");
        logged(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
            &log,
        )?;
        logged(
            Command::new(&python).args(["-m", "pip", "install", "--quiet", PIN, EIGEN]),
            "pip install",
            &log,
        )?;
    }
    let output = Command::new(&python)
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ])
        .output()
        .context("asking the virtual environment for site-packages")?;
    let site = String::from_utf8(output.stdout)?.trim().to_string();
    Ok(Path::new(&site).join("cmeel.prefix"))
}

/// Compiles the C++ benchmark unless its binary is newer than its source.
pub(crate) fn build_pinocchio_bench(root: &Path, dir: &Path, prefix: &Path) -> Result<PathBuf> {
    compile_pinocchio_bench(root, &dir.join("pinocchio_bench"), prefix, &[], &[])
}

/// Compiles the C++ benchmark into `binary` with `extra` arguments (defines, include folders,
/// libraries), unless it is newer than its source and every file of `inputs`.
pub(crate) fn compile_pinocchio_bench(
    root: &Path,
    binary: &Path,
    prefix: &Path,
    extra: &[std::ffi::OsString],
    inputs: &[PathBuf],
) -> Result<PathBuf> {
    let source = root.join(SOURCE);
    let dir = binary.parent().unwrap_or(root);
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let fresh = match modified(binary) {
        Some(built) => std::iter::once(source.as_path())
            .chain(inputs.iter().map(PathBuf::as_path))
            .all(|input| modified(input).is_some_and(|m| m <= built)),
        None => false,
    };
    if !fresh {
        eprintln!("bench: compiling {SOURCE} against Pinocchio (a few minutes)");
        let (include, lib) = (prefix.join("include"), prefix.join("lib"));
        logged(
            Command::new("g++")
                .args(["-O3", "-march=native", "-std=c++17", "-DNDEBUG"])
                // The definitions Pinocchio's CMake config exports for its Boost variant.
                .args([
                    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
                    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
                    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
                ])
                .arg(format!("-I{}", include.display()))
                .arg(format!("-I{}", include.join("eigen3").display()))
                .arg(&source)
                .args(extra)
                .arg("-o")
                .arg(binary)
                .arg(format!("-L{}", lib.display()))
                .arg("-lpinocchio_default")
                .arg(format!("-Wl,-rpath,{}", lib.display())),
            "g++",
            &dir.join("compile.log"),
        )?;
    }
    Ok(binary.to_path_buf())
}

/// Builds generated/benches/side_by_side.rs for this CPU and returns its executable.
pub(crate) fn ours_binary(root: &Path) -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(root)
        .env("RUSTFLAGS", "-C target-cpu=native")
        .args([
            "bench",
            "--no-run",
            "--package",
            "generated",
            "--features",
            "runtime",
            "--bench",
            "side_by_side",
            "--message-format",
            "json",
        ])
        .output()
        .context("building the side-by-side benchmark")?;
    if !output.status.success() {
        bail!(
            "building the side-by-side benchmark failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let stdout = String::from_utf8(output.stdout)?;
    stdout
        .lines()
        .filter(|l| l.contains("\"side_by_side\""))
        .find_map(|l| {
            let key = "\"executable\":\"";
            let start = l.find(key)? + key.len();
            let end = start + l[start..].find('"')?;
            Some(PathBuf::from(&l[start..end]))
        })
        .context("cargo did not report the benchmark's executable")
}

/// Runs a benchmark binary on one core when `taskset` is available.
pub fn run_pinned(binary: &Path, args: &[&str]) -> Result<String> {
    let pinned = Command::new("taskset")
        .arg("-c")
        .arg("1")
        .arg(binary)
        .args(args)
        .output();
    let output = match pinned {
        Ok(o) if o.status.success() => o,
        _ => Command::new(binary)
            .args(args)
            .output()
            .with_context(|| format!("running {}", binary.display()))?,
    };
    if !output.status.success() {
        bail!(
            "{} failed:\n{}",
            binary.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    Ok(String::from_utf8(output.stdout)?)
}

/// Runs `command` with its output appended to `log` (Pinocchio's and Eigen's headers make g++
/// print thousands of warning lines): the user sees the stage's one line, and the log's path
/// only when it fails.
pub(crate) fn logged(command: &mut Command, what: &str, log: &Path) -> Result<()> {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .with_context(|| format!("opening {}", log.display()))?;
    let status = command
        .stdout(file.try_clone()?)
        .stderr(file)
        .status()
        .with_context(|| format!("running {what}"))?;
    if !status.success() {
        bail!(
            "{what} failed ({status}); its output is in {}",
            log.display()
        );
    }
    Ok(())
}

/// `name nanoseconds` lines.
pub fn parse(text: &str) -> Result<Vec<(String, f64)>> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, ns) = l
                .rsplit_once(' ')
                .with_context(|| format!("unexpected benchmark line `{l}`"))?;
            Ok((name.to_string(), ns.parse()?))
        })
        .collect()
}
