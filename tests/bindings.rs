//! The C++ and Python bindings of a generated model, built and checked as their users build
//! them: two_puma's crate of its own (`cargo xtask gen models/two_puma.toml --crate DIR`, which
//! asks for `c_abi` and `python`), the C++ example of generated/examples/cpp configured with
//! CMake against its package and compared with the Pinocchio golden data, and its Python
//! package installed with pip (maturin) and checked by tests/bindings/check_python.py against
//! the golden data and Pinocchio's own Python bindings.
//!
//! CMake, maturin, numpy and Pinocchio come from PyPI into target/bindings-venv, made on the
//! first run (tests/bindings/requirements.txt pins them): nothing is installed by hand.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use verification::golden;

/// The virtual environment with the tools, made (or remade, when the requirements change) once.
fn venv() -> &'static Path {
    static VENV: OnceLock<PathBuf> = OnceLock::new();
    VENV.get_or_init(|| {
        let root = verification::root();
        let venv = root.join("target/bindings-venv");
        let requirements = root.join("tests/bindings/requirements.txt");
        let wanted = std::fs::read_to_string(&requirements).unwrap();
        let stamp = venv.join("requirements.installed");
        if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
            if !venv.join("bin/python").exists() {
                run(
                    Command::new("python3").args(["-m", "venv"]).arg(&venv),
                    "python3 -m venv",
                );
            }
            run(
                Command::new(venv.join("bin/python"))
                    .args(["-m", "pip", "install", "--quiet", "-r"])
                    .arg(&requirements),
                "pip install -r tests/bindings/requirements.txt",
            );
            std::fs::write(&stamp, wanted).unwrap();
        }
        venv
    })
}

/// two_puma's crate of its own (see [`model_crate`]).
fn two_puma_crate() -> &'static Path {
    static CRATE: OnceLock<PathBuf> = OnceLock::new();
    CRATE.get_or_init(|| model_crate("two_puma"))
}

/// The crate of its own of `models/<name>.toml` (and the URDF files it names), generated into a
/// folder outside the workspace (kept between runs, so that Cargo's builds in it are reused).
fn model_crate(name: &str) -> PathBuf {
    let root = verification::root();
    let repo = lab::bench::bindings::scratch_folder(&root, "bindings");
    std::fs::create_dir_all(&repo).unwrap();
    let model = repo.join(format!("{name}.toml"));
    std::fs::copy(root.join(format!("models/{name}.toml")), &model).unwrap();
    // A model's URDF files, where its model file says they are.
    copy_tree(&root.join("models/urdf"), &repo.join("urdf"));
    let dir = repo.join(format!("{name}_dynamics"));
    let krate = codegen::standalone::generate(&model, &dir).unwrap();
    codegen::standalone::write(&krate, &dir, false, true).unwrap();
    dir
}

fn copy_tree(from: &Path, to: &Path) {
    for file in codegen::workspace::files_under(from) {
        let target = to.join(&file);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(from.join(&file), target).unwrap();
    }
}

/// Runs `command` to success, or fails the test with what it printed.
fn run(command: &mut Command, what: &str) -> String {
    let output = command.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        output.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

/// `PATH` with the virtual environment's tools first.
fn path_with_venv() -> std::ffi::OsString {
    lab::bench::bindings::path_with(&venv().join("bin")).unwrap()
}

fn relative(ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len());
    let scale = theirs.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    ours.iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

#[test]
fn the_header_is_c_and_cpp_without_a_warning() {
    let header = two_puma_crate().join("src/models/two_puma");
    let source = std::env::temp_dir().join(format!("header-{}.c", std::process::id()));
    std::fs::write(
        &source,
        "#include \"two_puma.h\"\nint main(void) { two_puma_params p; return two_puma_params_default(&p); }\n",
    )
    .unwrap();
    for (compiler, standard, language) in [("gcc", "-std=c99", "c"), ("g++", "-std=c++11", "c++")] {
        run(
            Command::new(compiler)
                .args([
                    standard,
                    "-Wall",
                    "-Wextra",
                    "-pedantic",
                    "-Werror",
                    "-fsyntax-only",
                    "-x",
                    language,
                ])
                .arg(format!("-I{}", header.display()))
                .arg(&source),
            &format!("{compiler} {standard} on two_puma.h"),
        );
    }
    let _ = std::fs::remove_file(source);
}

#[test]
fn the_cpp_example_links_the_static_library_and_matches_the_golden_data() {
    let root = verification::root();
    let krate = two_puma_crate();
    let build = krate.join("cpp-build");
    let path = path_with_venv();
    run(
        Command::new("cmake")
            .env("PATH", &path)
            .arg("-S")
            .arg(root.join("generated/examples/cpp"))
            .arg("-B")
            .arg(&build)
            .arg(format!(
                "-DCMAKE_PREFIX_PATH={}",
                krate.join("cmake").display()
            ))
            .arg("-DCMAKE_BUILD_TYPE=Release"),
        "cmake (configure, which builds the static library with Cargo)",
    );
    run(
        Command::new("cmake")
            .env("PATH", &path)
            .arg("--build")
            .arg(&build),
        "cmake --build",
    );
    let program = build.join("computed_torque");
    // H, C and G through the C interface at the golden states.
    let golden = golden("two_puma");
    let mut input = String::new();
    for s in &golden.states {
        for x in s.q.iter().chain(&s.qd).chain(&s.road).chain(&s.road_rate) {
            input.push_str(&format!("{x:e} "));
        }
        input.push('\n');
    }
    // From a file: the program writes as it reads, and a pipe both ways would fill.
    let states = krate.join("golden-states.txt");
    std::fs::write(&states, input).unwrap();
    let output = Command::new(&program)
        .arg("check")
        .stdin(std::fs::File::open(&states).unwrap())
        .output()
        .unwrap();
    assert!(output.status.success());
    let lines: Vec<Vec<f64>> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), golden.states.len());
    let n = 12;
    let mut worst = 0.0f64;
    for (line, s) in lines.iter().zip(&golden.states) {
        let h: Vec<f64> = s.mass_matrix.iter().flatten().copied().collect();
        worst = worst.max(relative(&line[..n * n], &h));
        worst = worst.max(relative(&line[n * n..n * n + n], &s.velocity_terms));
        worst = worst.max(relative(&line[n * n + n..], &s.gravity_terms));
    }
    println!(
        "C++ through the C interface: H, C, G at {} golden states within {worst:.1e}",
        lines.len()
    );
    assert!(worst < 1e-12, "{worst}");
    // The controller's loop: exit code 0 when the arms tracked their reference.
    let report = run(&mut Command::new(&program), "the computed-torque loop");
    println!("{}", report.trim());
}

#[test]
fn the_python_packages_install_and_match_the_golden_data_and_pinocchio() {
    let root = verification::root();
    let python = venv().join("bin/python");
    // The paper's system, and a vendor's URDF arm with a mimic finger on a branch.
    for (name, krate) in [
        ("two_puma", two_puma_crate().to_path_buf()),
        ("panda_platform", model_crate("panda_platform")),
    ] {
        run(
            Command::new(&python)
                .env("PATH", path_with_venv())
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--force-reinstall",
                    "--no-deps",
                ])
                .arg(krate.join("python")),
            &format!("pip install {name}_dynamics/python (maturin)"),
        );
        let report = run(
            Command::new(&python)
                .arg(root.join("tests/bindings/check_python.py"))
                .arg(name),
            &format!("tests/bindings/check_python.py {name}"),
        );
        println!("{name}:\n{report}");
        assert!(report.trim_end().ends_with("all checks passed"), "{report}");
    }
    // The user's example: identifying a payload with the base regressor and numpy.
    let example = run(
        Command::new(&python).arg(root.join("generated/examples/python/identify_payload.py")),
        "generated/examples/python/identify_payload.py",
    );
    println!("{example}");
}
