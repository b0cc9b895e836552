//! `cargo xtask bench`: our generated code and Pinocchio in C++ on the same model, side by side,
//! in one run.
//!
//! Pinocchio comes from the `pin` wheel on PyPI (its C++ headers and libraries sit under
//! `site-packages/cmeel.prefix`), installed with Eigen's headers (`cmeel-eigen`) into a virtual
//! environment under `target/bench/`. Both sides are compiled for this CPU (`-O3 -march=native`,
//! `-C target-cpu=native`), timed the same way (median over repetitions of batches of calls
//! cycling through 16 states) and pinned to one core when `taskset` is there.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use codegen::model::{FrameBody, JointKind, Model};

const PIN: &str = "pin==4.1.0";
const EIGEN: &str = "cmeel-eigen==3.4.1";
const SOURCE: &str = "xtask/lab/bench/pinocchio_bench.cpp";

/// Runs both benchmarks on models/two_puma.toml (the constrained dynamics on
/// models/two_puma6.toml, the dynamics of the 25-coordinate models/trio_platform.toml) and
/// prints the tables.
pub fn run(root: &Path) -> Result<()> {
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir)?;
    let model = codegen::model::load(&root.join("models/two_puma.toml"))?;
    let description = dir.join("two_puma.txt");
    std::fs::write(&description, describe(&model))?;
    let six = codegen::model::load(&root.join("models/two_puma6.toml"))?;
    let six_description = dir.join("two_puma6.txt");
    std::fs::write(&six_description, describe(&six))?;
    let trio = codegen::model::load(&root.join("models/trio_platform.toml"))?;
    let trio_description = dir.join("trio_platform.txt");
    std::fs::write(&trio_description, describe(&trio))?;
    let tiago = codegen::model::load(&root.join("models/tiago_dual_platform.toml"))?;
    let tiago_description = dir.join("tiago_dual_platform.txt");
    std::fs::write(&tiago_description, describe(&tiago))?;
    let prefix = pinocchio_prefix(&dir)?;
    let pinocchio = build_pinocchio_bench(root, &dir, &prefix)?;
    eprintln!("bench: building ours for this CPU");
    let ours_binary = ours_binary(root)?;
    eprintln!("bench: timing, one core");
    let ours = parse(&run_pinned(&ours_binary, &["--bench"])?)?;
    let six_path = six_description.to_str().unwrap_or_default();
    let trio_path = trio_description.to_str().unwrap_or_default();
    let trio_chain = parse(&run_pinned(&pinocchio, &[trio_path, "chain"])?)?;
    let trio_free = parse(&run_pinned(&pinocchio, &[trio_path, "freeflyer"])?)?;
    let tiago_path = tiago_description.to_str().unwrap_or_default();
    let tiago_chain = parse(&run_pinned(&pinocchio, &[tiago_path, "chain"])?)?;
    let tiago_free = parse(&run_pinned(&pinocchio, &[tiago_path, "freeflyer"])?)?;
    let six_chain = parse(&run_pinned(&pinocchio, &[six_path, "chain"])?)?;
    let six_free = parse(&run_pinned(&pinocchio, &[six_path, "freeflyer"])?)?;
    let chain = parse(&run_pinned(
        &pinocchio,
        &[description.to_str().unwrap_or_default(), "chain"],
    )?)?;
    let free = parse(&run_pinned(
        &pinocchio,
        &[description.to_str().unwrap_or_default(), "freeflyer"],
    )?)?;
    print!("{}", table(&ours, &chain, &free)?);
    let (regressor, c, f) = (
        find(&ours, "runtime/regressor")?,
        find(&chain, "regressor")?,
        find(&free, "regressor")?,
    );
    println!(
        "{:<20} {regressor:>9.0} {:>9} | {:<16} {c:>9.0} {:>7.3} {f:>10.0} {:>7.3}   (runtime parameters; the regressor has 100 columns, Pinocchio's 10 per joint)",
        "ID regressor",
        "-",
        "jointTorqueRegr.",
        regressor / c,
        regressor / f
    );
    print!("{}", constrained_table(&ours, &six_chain, &six_free)?);
    print!("{}", trio_table(&ours, &trio_chain, &trio_free)?);
    print!("{}", tiago_table(&ours, &tiago_chain, &tiago_free)?);
    crate::bindings_bench::run(root, &dir, &prefix, &description)
}

/// The dynamics of trio_platform (25 coordinates: a UR5, a Jaco and an xArm7 from their URDF
/// files), runtime and baked parameters, against Pinocchio on the same model.
fn trio_table(
    ours: &[(String, f64)],
    chain: &[(String, f64)],
    free: &[(String, f64)],
) -> Result<String> {
    side_by_side(
        "\ntrio_platform (25 coordinates, UR5 + Jaco + xArm7 from URDF), nanoseconds per call (median)",
        ("trio_runtime", "trio_baked"),
        &DYNAMICS_ROWS,
        ours,
        (chain, free),
    )
}

/// The dynamics of tiago_dual_platform (23 coordinates: TIAGo++ from its URDF file, a tree of
/// a torso lift carrying two arms and a head), runtime parameters, against Pinocchio on the
/// same tree.
fn tiago_table(
    ours: &[(String, f64)],
    chain: &[(String, f64)],
    free: &[(String, f64)],
) -> Result<String> {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\ntiago_dual_platform (23 coordinates, TIAGo++ as one tree from its URDF), nanoseconds per call (median)"
    );
    let _ = writeln!(
        out,
        "{:<20} {:>9} | {:<16} {:>9} {:>7} {:>10} {:>7}",
        "ours", "runtime p", "Pinocchio", "chain", "ratio", "free-flyer", "ratio"
    );
    for &(label, ours_name, pin_name, pin_label) in &DYNAMICS_ROWS {
        let runtime = find(ours, &format!("tiago_runtime/{ours_name}"))?;
        let (c, f) = (find(chain, pin_name)?, find(free, pin_name)?);
        let _ = writeln!(
            out,
            "{label:<20} {runtime:>9.0} | {pin_label:<16} {c:>9.0} {:>7.3} {f:>10.0} {:>7.3}",
            runtime / c,
            runtime / f
        );
    }
    Ok(out)
}

/// The timing named `name` of a benchmark's output.
pub(crate) fn find(list: &[(String, f64)], name: &str) -> Result<f64> {
    list.iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| *v)
        .with_context(|| format!("no timing for `{name}`"))
}

/// The constrained forward dynamics of two_puma6 (a weld between the two tools) against
/// Pinocchio's constraintDynamics with a CONTACT_6D loop closure on the same model and states.
fn constrained_table(
    ours: &[(String, f64)],
    chain: &[(String, f64)],
    free: &[(String, f64)],
) -> Result<String> {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\ntwo_puma6 (18 coordinates), a weld between the two tools, nanoseconds per call (median)"
    );
    let rows = [
        (
            "constrained FD",
            "two_puma6/constrained_dynamics",
            "constraint_dynamics",
            "constraintDynamics",
        ),
        (
            "FD, no constraint",
            "two_puma6/forward_dynamics",
            "aba",
            "aba",
        ),
    ];
    for (label, name, pin_name, pin_label) in rows {
        let ns = find(ours, name)?;
        let (c, f) = (find(chain, pin_name)?, find(free, pin_name)?);
        let _ = writeln!(
            out,
            "{label:<20} {ns:>9.0} | {pin_label:<18} chain {c:>7.0} ratio {:>6.3}, free-flyer {f:>7.0} ratio {:>6.3}",
            ns / c,
            ns / f
        );
    }
    let _ = writeln!(
        out,
        "ours with runtime parameters; the same states on both sides, the weld placed as the tools are at the first"
    );
    Ok(out)
}

/// The model as the C++ side reads it: one record per line (see pinocchio_bench.cpp), every
/// joint with the index among the joint records of the joint it hangs from (-1: its arm's
/// mount), every arm with that of the link it is mounted on (-1: the platform), so that trees
/// are described as they are. The benchmarked models have no mimic joints and no base bodies.
pub fn describe(model: &Model) -> String {
    let mut out = String::new();
    let numbers = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(out, "gravity {}", numbers(&model.gravity));
    if let Some(p) = &model.platform {
        let order: String = p
            .euler_order
            .0
            .iter()
            .map(|a| format!("{a:?}").to_lowercase())
            .collect();
        let _ = writeln!(
            out,
            "platform {:?} {} {order}",
            p.mass,
            numbers(p.inertia.as_flattened())
        );
    }
    // The index of each arm's first joint record.
    let first: Vec<usize> = model
        .arms
        .iter()
        .scan(0, |next, arm| {
            let here = *next;
            *next += arm.joints.len();
            Some(here)
        })
        .collect();
    for (a, arm) in model.arms.iter().enumerate() {
        let carrier = arm.carrier.map_or(-1, |c| (first[c.arm] + c.joint) as i64);
        let _ = writeln!(
            out,
            "arm {} {} {carrier}",
            numbers(&arm.mount),
            numbers(arm.mount_rotation.as_flattened())
        );
        for j in &arm.joints {
            let kind = match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            };
            let parent = j.parent.map_or(-1, |p| (first[a] + p) as i64);
            let _ = writeln!(
                out,
                "joint {parent} {kind} {} {} {} {:?} {} {}",
                numbers(&j.axis),
                numbers(&j.origin),
                numbers(j.origin_rotation.as_flattened()),
                j.link.mass,
                numbers(&j.link.com),
                numbers(j.link.inertia.as_flattened())
            );
        }
    }
    // Frames: on the k-th joint record's link, or (k = -1) on the platform (or the inertial
    // frame of a fixed base), a mount's placement folded in.
    for f in &model.frames {
        let (k, position, rotation) = match f.body {
            FrameBody::Link { arm, joint } => {
                let before: usize = model.arms[..arm].iter().map(|a| a.joints.len()).sum();
                ((before + joint) as i64, f.position, f.rotation)
            }
            FrameBody::Platform => (-1, f.position, f.rotation),
            FrameBody::Mount(a) => {
                let arm = &model.arms[a];
                let r = arm.mount_rotation;
                let moved: [f64; 3] = std::array::from_fn(|i| {
                    arm.mount[i] + (0..3).map(|k| r[i][k] * f.position[k]).sum::<f64>()
                });
                let turned: [[f64; 3]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| (0..3).map(|k| r[i][k] * f.rotation[k][j]).sum())
                });
                let on = arm.carrier.map_or(-1, |c| (first[c.arm] + c.joint) as i64);
                (on, moved, turned)
            }
        };
        let _ = writeln!(
            out,
            "frame {k} {} {}",
            numbers(&position),
            numbers(rotation.as_flattened())
        );
    }
    for payload in &model.payloads {
        let link = &payload.link;
        let _ = writeln!(
            out,
            "payload {} {:?} {} {}",
            payload.frame,
            link.mass,
            numbers(&link.com),
            numbers(link.inertia.as_flattened())
        );
    }
    out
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
fn build_pinocchio_bench(root: &Path, dir: &Path, prefix: &Path) -> Result<PathBuf> {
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
fn ours_binary(root: &Path) -> Result<PathBuf> {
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

fn table(
    ours: &[(String, f64)],
    chain: &[(String, f64)],
    free: &[(String, f64)],
) -> Result<String> {
    // two_puma's own rows after the dynamics (our row, our function, Pinocchio's function, as
    // the table names it).
    let own = [
        (
            "ID derivatives",
            "inverse_dynamics_derivatives",
            "rnea_derivatives",
            "RNEA derivatives",
        ),
        (
            "FD derivatives",
            "forward_dynamics_derivatives",
            "aba_derivatives",
            "ABA derivatives",
        ),
        ("2 frame poses", "frame_poses", "frame_poses", "FK + frames"),
        (
            "2 frame Jacobians",
            "frame_jacobians",
            "frame_jacobians",
            "frame Jacobian x2",
        ),
        (
            "2 x pose + J + J̇qd",
            "frame_kinematics",
            "frame_kinematics",
            "FK(q,v,0) + J + a",
        ),
        (
            "CoM + J + J̇qd",
            "center_of_mass",
            "com_jacobian",
            "jacobianCoM",
        ),
    ];
    let rows: Vec<Row> = DYNAMICS_ROWS.iter().chain(&own).copied().collect();
    let mut out = side_by_side(
        "two_puma, nanoseconds per call (median), one core",
        ("runtime", "baked"),
        &rows,
        ours,
        (chain, free),
    )?;
    let _ = writeln!(
        out,
        "ratio = ours with parameters baked in / Pinocchio; the runtime-parameter column is the same code reading Params"
    );
    Ok(out)
}

/// A benchmark's output: `(name, nanoseconds)` per timing.
type Timings = [(String, f64)];

/// A row of a table: its label, our function, Pinocchio's function, and its name in the table.
type Row = (&'static str, &'static str, &'static str, &'static str);

/// The rows every model's table has: the equations of motion.
const DYNAMICS_ROWS: [Row; 6] = [
    ("H", "mass_matrix", "crba", "crba"),
    ("C + G", "c_plus_g", "nle", "nle"),
    ("H + C + G (fused)", "h_c_g_fused", "crba_nle", "crba + nle"),
    (
        "H + C + G (3 calls)",
        "h_c_g_separately",
        "crba_nle",
        "crba + nle",
    ),
    ("forward dynamics", "forward_dynamics", "aba", "aba"),
    ("inverse dynamics", "inverse_dynamics", "rnea", "rnea"),
];

/// A table of `rows` (label, our function, Pinocchio's, as the table names it): our timings
/// with runtime and with baked parameters (`prefixes` of their names) beside Pinocchio's on the
/// chain and the free-flyer base, with the baked / Pinocchio ratios.
fn side_by_side(
    title: &str,
    prefixes: (&str, &str),
    rows: &[Row],
    ours: &Timings,
    (chain, free): (&Timings, &Timings),
) -> Result<String> {
    let mut out = String::new();
    let _ = writeln!(out, "{title}");
    let _ = writeln!(
        out,
        "{:<20} {:>9} {:>9} | {:<16} {:>9} {:>7} {:>10} {:>7}",
        "ours", "runtime p", "baked", "Pinocchio", "chain", "ratio", "free-flyer", "ratio"
    );
    for &(label, ours_name, pin_name, pin_label) in rows {
        let runtime = find(ours, &format!("{}/{ours_name}", prefixes.0))?;
        let baked = find(ours, &format!("{}/{ours_name}", prefixes.1))?;
        let (c, f) = (find(chain, pin_name)?, find(free, pin_name)?);
        let _ = writeln!(
            out,
            "{label:<20} {runtime:>9.0} {baked:>9.0} | {pin_label:<16} {c:>9.0} {:>7.3} {f:>10.0} {:>7.3}",
            baked / c,
            baked / f
        );
    }
    Ok(out)
}
