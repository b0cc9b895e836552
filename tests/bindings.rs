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
    // The Python starters as this generator writes them (the folder is kept between runs, and
    // the user's files in it are never rewritten).
    for starter in ["python/Cargo.toml", "python/pyproject.toml"] {
        let _ = std::fs::remove_file(dir.join(starter));
    }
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
        // The stub describes the package as it is (its two compiled modules are private:
        // their names are the package's, checked there).
        run(
            Command::new(&python).args(["-m", "mypy.stubtest", name]),
            &format!("stubtest {name}"),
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
    the_wheel_is_abi3_and_manylinux_and_installs_without_rust(&python);
    // The user's example: identifying a payload with the base regressor and numpy.
    let example = run(
        Command::new(&python).arg(root.join("generated/examples/python/identify_payload.py")),
        "generated/examples/python/identify_payload.py",
    );
    println!("{example}");
}

/// A pendulum's model file with the C interface: one link of `mass` (its centre 0.6 m out,
/// Iyy 0.12), and with `second` a second link of 1 kg on a joint 1.2 m out (centre 0.5 m out,
/// Iyy 0.05).
fn pendulum_model(mass: f64, second: bool) -> String {
    let mut text = format!(
        "name = \"pendulum\"\ngravity = [0.0, 0.0, -9.81]\nc_abi = true\n\n\
         [[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\n\n\
         [[arm.joint]]\nname = \"q1\"\nkind = \"revolute\"\naxis = [0.0, 1.0, 0.0]\n\
         origin = [0.0, 0.0, 0.0]\nlink = {{ mass = {mass:?}, com = [0.6, 0.0, 0.0], inertia = \
         [[0.01, 0.0, 0.0], [0.0, 0.12, 0.0], [0.0, 0.0, 0.12]] }}\n"
    );
    if second {
        text.push_str(
            "\n[[arm.joint]]\nname = \"q2\"\nkind = \"revolute\"\naxis = [0.0, 1.0, 0.0]\n\
             origin = [1.2, 0.0, 0.0]\nlink = { mass = 1.0, com = [0.5, 0.0, 0.0], inertia = \
             [[0.01, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]] }\n",
        );
    }
    text
}

/// A C project using the pendulum's package as a user's would: a program printing the number of
/// coordinates and H[0][0] at q = 0, and a shared library (a plugin) that calls the library.
const PENDULUM_PROJECT: [(&str, &str); 3] = [
    (
        "CMakeLists.txt",
        "cmake_minimum_required(VERSION 3.13)\nproject(controller C)\n\
         find_package(pendulum_dynamics 0.1 REQUIRED PATHS ${PENDULUM_CRATE}/cmake NO_DEFAULT_PATH)\n\
         add_executable(inertia inertia.c)\n\
         target_link_libraries(inertia PRIVATE pendulum_dynamics::pendulum_dynamics)\n\
         add_library(plugin SHARED plugin.c)\n\
         target_link_libraries(plugin PRIVATE pendulum_dynamics::pendulum_dynamics)\n\
         pendulum_dynamics_install()\n",
    ),
    (
        "inertia.c",
        "#include <stdio.h>\n#include \"pendulum.h\"\n\
         int main(void) {\n\
         \x20   pendulum_params p;\n\
         \x20   double q[PENDULUM_DOF] = {0.0};\n\
         \x20   double h[PENDULUM_DOF * PENDULUM_DOF];\n\
         \x20   if (pendulum_params_default(&p) != PENDULUM_OK) return 1;\n\
         \x20   if (pendulum_mass_matrix(&p, q, h) != PENDULUM_OK) return 2;\n\
         \x20   if (pendulum_layout() != PENDULUM_LAYOUT) return 3;\n\
         \x20   printf(\"%d %.17g\\n\", PENDULUM_DOF, h[0]);\n\
         \x20   return 0;\n\
         }\n",
    ),
    (
        "plugin.c",
        "#include \"pendulum.h\"\n\
         double plugin_inertia(void) {\n\
         \x20   pendulum_params p;\n\
         \x20   double q[PENDULUM_DOF] = {0.0};\n\
         \x20   double h[PENDULUM_DOF * PENDULUM_DOF];\n\
         \x20   pendulum_params_default(&p);\n\
         \x20   return pendulum_mass_matrix(&p, q, h) == PENDULUM_OK ? h[0] : -1.0;\n\
         }\n",
    ),
];

/// The pendulum's crate of its own, (re)generated from `model` into `repo/pendulum_dynamics`.
fn write_pendulum_crate(repo: &Path, model: &str) -> PathBuf {
    let file = repo.join("pendulum.toml");
    std::fs::write(&file, model).unwrap();
    let dir = repo.join("pendulum_dynamics");
    let krate = codegen::standalone::generate(&file, &dir).unwrap();
    codegen::standalone::write(&krate, &dir, false, true).unwrap();
    dir
}

/// What the program `inertia` prints: the number of coordinates and H[0][0].
fn inertia(build: &Path) -> (usize, f64) {
    let printed = run(&mut Command::new(build.join("inertia")), "inertia");
    let (dof, h) = printed.trim().split_once(' ').unwrap();
    (dof.parse().unwrap(), h.parse().unwrap())
}

#[test]
fn cmake_build_alone_rebuilds_a_regenerated_model_and_a_stale_library_does_not_link() {
    let root = verification::root();
    let repo = lab::bench::bindings::scratch_folder(&root, "rebuild");
    let _ = std::fs::remove_dir_all(&repo);
    // Flags no compiler takes, in the configuration of the folder above the crate, the project
    // and the build: the library must be built with the package's own flags wherever CMake runs.
    std::fs::create_dir_all(repo.join(".cargo")).unwrap();
    std::fs::write(
        repo.join(".cargo/config.toml"),
        "[build]\nrustflags = [\"-C\", \"no-such-codegen-option=1\"]\n",
    )
    .unwrap();
    let krate = write_pendulum_crate(&repo, &pendulum_model(2.0, false));
    let project = repo.join("controller");
    std::fs::create_dir_all(&project).unwrap();
    for (file, text) in PENDULUM_PROJECT {
        std::fs::write(project.join(file), text).unwrap();
    }
    let build = repo.join("build");
    let path = path_with_venv();
    run(
        Command::new("cmake")
            .current_dir(&project)
            .env("PATH", &path)
            .arg("-S")
            .arg(&project)
            .arg("-B")
            .arg(&build)
            .arg(format!("-DPENDULUM_CRATE={}", krate.display())),
        "cmake (configure)",
    );
    let cmake_build = || {
        run(
            Command::new("cmake")
                .current_dir(&repo)
                .env("PATH", &path)
                .arg("--build")
                .arg(&build),
            "cmake --build",
        )
    };
    cmake_build();
    // H = m lc^2 + Iyy for one link.
    let (dof, h) = inertia(&build);
    assert_eq!(dof, 1);
    assert!((h - (2.0 * 0.36 + 0.12)).abs() < 1e-14, "{h}");

    // Installed, the package needs neither Cargo nor the crate: a project elsewhere finds it
    // under the prefix and builds with no Rust on PATH.
    let prefix = repo.join("prefix");
    run(
        Command::new("cmake")
            .env("PATH", &path)
            .args(["--install"])
            .arg(&build)
            .arg("--prefix")
            .arg(&prefix),
        "cmake --install",
    );
    let elsewhere = repo.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(
        elsewhere.join("CMakeLists.txt"),
        format!(
            "cmake_minimum_required(VERSION 3.13)\nproject(elsewhere C)\n\
             find_package(pendulum_dynamics 0.1 REQUIRED PATHS {} NO_DEFAULT_PATH)\n\
             add_executable(inertia {})\n\
             target_link_libraries(inertia PRIVATE pendulum_dynamics::pendulum_dynamics)\n",
            prefix.display(),
            project.join("inertia.c").display()
        ),
    )
    .unwrap();
    let installed_build = repo.join("elsewhere-build");
    for (what, arguments) in [
        (
            "configure",
            vec![
                "-S".into(),
                elsewhere.clone(),
                "-B".into(),
                installed_build.clone(),
            ],
        ),
        ("build", vec!["--build".into(), installed_build.clone()]),
    ] {
        run(
            Command::new(venv().join("bin/cmake"))
                .env("PATH", "/usr/bin:/bin")
                .env("HOME", &repo)
                .args(&arguments),
            &format!("the installed package: cmake {what} without cargo"),
        );
    }
    let (dof, h) = inertia(&installed_build);
    assert_eq!(dof, 1);
    assert!((h - (2.0 * 0.36 + 0.12)).abs() < 1e-14, "installed: {h}");

    // The plugin keeps the library's symbols to itself: it exports its own function only.
    let symbols = run(
        Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(build.join("libplugin.so")),
        "nm -D",
    );
    let exported: Vec<&str> = symbols
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    assert!(exported.contains(&"plugin_inertia"), "{symbols}");
    assert!(
        exported
            .iter()
            .all(|s| !s.starts_with("pendulum_") && !s.starts_with("_ZN") && !s.contains("rust")),
        "the plugin exports the library's symbols:\n{symbols}"
    );

    // The model changes (a heavier first link, a second joint: Params and the header grow);
    // the crate is regenerated and `cmake --build` alone gives the new model's numbers.
    let library = build.join("pendulum_dynamics-cargo/release/libpendulum_dynamics.a");
    let stale = repo.join("stale.a");
    std::fs::copy(&library, &stale).unwrap();
    write_pendulum_crate(&repo, &pendulum_model(3.0, true));
    cmake_build();
    let (dof, h) = inertia(&build);
    assert_eq!(dof, 2);
    // The double pendulum's H11 at q = 0: I1 + m1 c1^2 + I2 + m2 (l1 + c2)^2.
    let expected = 0.12 + 3.0 * 0.36 + 0.05 + 1.0 * (1.2f64 + 0.5).powi(2);
    assert!((h - expected).abs() < 1e-13, "{h} against {expected}");

    // The new header against the old library: a link error naming the layout, not a program
    // computing with the old model.
    let output = Command::new("gcc")
        .arg(project.join("inertia.c"))
        .arg(format!("-I{}", krate.join("src/models/pendulum").display()))
        .arg(&stale)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(repo.join("stale-inertia"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "linked against the stale library");
    assert!(stderr.contains("pendulum_layout_"), "{stderr}");
}

#[test]
fn the_cmake_package_names_its_version_and_a_missing_cargo() {
    let root = verification::root();
    let repo = lab::bench::bindings::scratch_folder(&root, "package");
    let _ = std::fs::remove_dir_all(&repo);
    std::fs::create_dir_all(&repo).unwrap();
    let krate = write_pendulum_crate(&repo, &pendulum_model(2.0, false));
    let configure = |version: &str, path: &std::ffi::OsStr| {
        let project = repo.join(format!("project-{version}"));
        std::fs::create_dir_all(&project).unwrap();
        std::fs::write(
            project.join("CMakeLists.txt"),
            format!(
                "cmake_minimum_required(VERSION 3.13)\nproject(p C)\n\
                 find_package(pendulum_dynamics {version} REQUIRED PATHS {}/cmake NO_DEFAULT_PATH)\n",
                krate.display()
            ),
        )
        .unwrap();
        Command::new(venv().join("bin/cmake"))
            .env("PATH", path)
            .env("HOME", &repo)
            .env_remove("CARGO_HOME")
            .arg("-S")
            .arg(&project)
            .arg("-B")
            .arg(project.join("build"))
            .output()
            .unwrap()
    };
    let path = path_with_venv();
    // The crate is 0.1.0: 0.1 is met, 0.2 and 1.0 are not (Cargo's rule).
    assert!(configure("0.1", &path).status.success());
    for version in ["0.2", "1.0"] {
        let output = configure(version, &path);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{version} accepted");
        assert!(stderr.contains("0.1.0"), "{version}: {stderr}");
    }
    // Without cargo on PATH nor in ~/.cargo/bin (HOME is the scratch folder), the package says so.
    let output = configure("0.1.0", std::ffi::OsStr::new("/usr/bin:/bin"));
    // CMake folds its messages: compare word by word.
    let stderr = String::from_utf8_lossy(&output.stderr)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(!output.status.success());
    assert!(stderr.contains("cargo not found"), "{stderr}");
}

/// What a Python without the generator's tools prints for two_puma's wheel: the copy of the
/// compiled module it runs, and the largest relative deviation of H from the golden data.
const WHEEL_CHECK: &str = r#"
import json, sys
import numpy as np
import two_puma
states = json.load(open(sys.argv[1]))["states"]
q = np.array([s["q"] for s in states])
h = np.array([s["mass_matrix"] for s in states])
ours = two_puma.mass_matrix(q)
print(two_puma.CPU, float(np.max(np.abs(ours - h)) / np.max(np.abs(h))))
"#;

/// two_puma's wheel as one is handed to a colleague: built with maturin for manylinux2014 (zig
/// links it against glibc 2.17), abi3 for every CPython from 3.9, both copies of the compiled
/// module inside; installed with pip into a fresh virtual environment with no Rust on `PATH`,
/// each copy agrees with the golden data and the CPU's own is the one imported.
fn the_wheel_is_abi3_and_manylinux_and_installs_without_rust(python: &Path) {
    let root = verification::root();
    let krate = two_puma_crate();
    let wheels = krate.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    run(
        Command::new(venv().join("bin/maturin"))
            .env("PATH", path_with_venv())
            .current_dir(krate.join("python"))
            .args([
                "build",
                "--release",
                "--zig",
                "--compatibility",
                "manylinux2014",
                "--out",
            ])
            .arg(&wheels),
        "maturin build --zig --compatibility manylinux2014",
    );
    let wheel = std::fs::read_dir(&wheels)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "whl"))
        .expect("a wheel");
    let name = wheel.file_name().unwrap().to_string_lossy().to_string();
    assert!(
        name.contains("-cp39-abi3-") && name.contains("manylinux"),
        "{name}"
    );
    let shown = run(
        Command::new(venv().join("bin/auditwheel"))
            .arg("show")
            .arg(&wheel),
        "auditwheel show",
    );
    assert!(shown.contains("manylinux_2_17_x86_64"), "{shown}");
    let listing = run(
        Command::new(python)
            .args(["-m", "zipfile", "-l"])
            .arg(&wheel),
        "the wheel's files",
    );
    assert!(
        listing.contains("two_puma/_two_puma.abi3.so")
            && listing.contains("two_puma/_two_puma_v3.abi3.so"),
        "{listing}"
    );
    println!(
        "{name}: {}",
        shown.split_whitespace().collect::<Vec<_>>().join(" ")
    );

    let fresh = lab::bench::bindings::scratch_folder(&root, "fresh-venv");
    let _ = std::fs::remove_dir_all(&fresh);
    run(
        Command::new("python3").args(["-m", "venv"]).arg(&fresh),
        "python3 -m venv (fresh)",
    );
    // No cargo, no rustc: only the system's tools on PATH.
    let bare = "/usr/bin:/bin";
    run(
        Command::new(fresh.join("bin/pip"))
            .env("PATH", bare)
            .args(["install", "--quiet"])
            .arg(&wheel),
        "pip install the wheel into a fresh venv",
    );
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let flags = |flag: &str| cpuinfo.split_whitespace().any(|w| w == flag);
    let fastest = if flags("avx2") && flags("fma") {
        "avx2-fma"
    } else {
        "baseline"
    };
    for (choice, expected) in [("", fastest), ("baseline", "baseline")] {
        let printed = run(
            Command::new(fresh.join("bin/python"))
                .env("PATH", bare)
                .env("TWO_PUMA_CPU", choice)
                .args(["-c", WHEEL_CHECK])
                .arg(root.join("tests/golden/two_puma.json")),
            "the wheel in the fresh venv",
        );
        let (cpu, deviation) = printed.trim().split_once(' ').unwrap();
        let deviation: f64 = deviation.parse().unwrap();
        println!("the wheel's {cpu} module: H within {deviation:.1e} of the golden data");
        assert_eq!(cpu, expected, "TWO_PUMA_CPU={choice:?}");
        assert!(deviation < 1e-12, "{deviation}");
    }
}

#[test]
fn cross_compiling_asks_for_the_rust_target_and_builds_for_it() {
    let root = verification::root();
    let repo = lab::bench::bindings::scratch_folder(&root, "cross");
    let _ = std::fs::remove_dir_all(&repo);
    std::fs::create_dir_all(&repo).unwrap();
    let krate = write_pendulum_crate(&repo, &pendulum_model(2.0, false));
    let project = repo.join("controller");
    std::fs::create_dir_all(&project).unwrap();
    for (file, text) in PENDULUM_PROJECT {
        std::fs::write(project.join(file), text).unwrap();
    }
    let path = path_with_venv();
    // CMAKE_SYSTEM_NAME given makes CMake cross compile; the package cannot guess Rust's target.
    let configure = |build: &Path, target: Option<&str>| {
        let mut command = Command::new("cmake");
        command
            .env("PATH", &path)
            .arg("-S")
            .arg(&project)
            .arg("-B")
            .arg(build)
            .arg("-DCMAKE_SYSTEM_NAME=Linux")
            .arg(format!("-DPENDULUM_CRATE={}", krate.display()));
        if let Some(target) = target {
            command.arg(format!("-Dpendulum_dynamics_RUST_TARGET={target}"));
        }
        command.output().unwrap()
    };
    let output = configure(&repo.join("build-guess"), None);
    // CMake folds its messages: compare word by word.
    let stderr = String::from_utf8_lossy(&output.stderr)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(!output.status.success());
    assert!(
        stderr.contains("needs the Rust target the library is built for"),
        "{stderr}"
    );
    // With the target named (this machine's own, the one installed here) Cargo builds for it.
    let build = repo.join("build-target");
    let output = configure(&build, Some("x86_64-unknown-linux-gnu"));
    assert!(output.status.success(), "{output:?}");
    run(
        Command::new("cmake")
            .env("PATH", &path)
            .arg("--build")
            .arg(&build),
        "cmake --build (a Rust target)",
    );
    assert!(
        build
            .join("pendulum_dynamics-cargo/x86_64-unknown-linux-gnu/release/libpendulum_dynamics.a")
            .exists()
    );
    let (dof, h) = inertia(&build);
    assert_eq!(dof, 1);
    assert!((h - (2.0 * 0.36 + 0.12)).abs() < 1e-14, "{h}");
}
