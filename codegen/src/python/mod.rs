//! The Python package of a model (`python = true`), beside a crate of its own: a PyO3 module
//! built by maturin (`pip install DIR/python`), whose functions take and return numpy arrays.
//!
//! Written from the generated functions' signatures ([`crate::FunctionReport`]), as the C
//! interface is. Every function takes each input as an array of its shape, `(n,)` for one state,
//! or `(M, n)` for `M` states at once (an input of one state is shared by all); it returns an
//! array of the output's shape, with `M` in front for a batch, or a tuple of them. A batch is
//! evaluated in one call with the interpreter's lock released: no Python work per state. Inputs
//! must be real numbers, finite, of the documented shapes; anything else is a `TypeError` or
//! `ValueError` that names the argument and the shape expected.
//!
//! Rooms: `module` writes the PyO3 module (`python/src/lib.rs`), with the runtime every model's
//! bindings share in `runtime.rs.in` (Rust source, included as text); `stub` writes the type
//! stub; this file the package's other files and what the two share.

use crate::{Argument, FunctionReport, Generated, Sizes};

mod module;
mod stub;

pub use module::module;
pub use stub::stub;

/// The pinned versions of the Python bindings' Rust dependencies.
const PYO3: &str = "0.30";
const NUMPY: &str = "0.30";

/// `python/Cargo.toml`: the extension module's package, depending on the model's crate.
pub fn cargo_toml(model: &str, package: &str) -> String {
    format!(
        r#"[package]
name = "{model}_python"
version = "0.1.0"
edition = "2024"
description = "Python bindings of {package} (numpy arrays in and out)"
publish = false

[lib]
name = "_{model}"
crate-type = ["cdylib"]

[features]
# The copy of the module compiled for AVX2 and FMA (x86-64-v3's), which build.rs builds beside
# the baseline one; `{model}/__init__.py` imports the one the CPU runs.
v3 = []

[dependencies]
{package} = {{ path = ".." }}
numpy = "{NUMPY}"
# abi3: one wheel for every CPython from 3.9 on.
pyo3 = {{ version = "{PYO3}", features = ["extension-module", "abi3-py39"] }}

[profile.release]
codegen-units = 1
"#
    )
}

/// `python/pyproject.toml`: how pip builds it (maturin from PyPI).
pub fn pyproject(model: &str, package: &str) -> String {
    format!(
        r#"[build-system]
requires = ["maturin>=1.9,<2"]
build-backend = "maturin"

[project]
name = "{model}"
version = "0.1.0"
description = "The explicit dynamics of the model `{model}` ({package}), numpy arrays in and out"
requires-python = ">=3.9"
dependencies = ["numpy>=1.21"]

[tool.maturin]
# The compiled module inside the package `{model}/`, whose `__init__.py` chooses between it and
# the copy for AVX2 and FMA that build.rs puts beside it.
module-name = "{model}._{model}"
include = [{{ path = "{model}/_{model}_v3.abi3.so", format = "wheel" }}]
"#
    )
}

/// `python/build.rs`: on x86-64, builds the second copy of the module, compiled for AVX2 and
/// FMA, and puts it in the package beside the baseline one, so that one wheel (or one `pip
/// install`) runs at the speed of this CPU's own build where the CPU has them and still runs
/// everywhere else.
pub fn build_rs(model: &str) -> String {
    format!(
        r#"
//! Builds `{model}/_{model}_v3.abi3.so`: the module again, compiled for AVX2 and FMA (the part
//! of x86-64-v3 the generated code gains from: one instruction per multiply-add), by a Cargo of
//! its own into this build's output folder. `{model}/__init__.py` imports it where the CPU has
//! both and the baseline module elsewhere. Nothing is built for other targets, for debug
//! builds, or when cross compiling.

use std::path::PathBuf;
use std::process::Command;

/// What Cargo tells a build script about this build, which the inner Cargo must not take for
/// its own.
const BUILD_SCRIPT_VARIABLES: [&str; 13] = [
    "CARGO_ENCODED_RUSTFLAGS",
    "CARGO_MAKEFLAGS",
    "CARGO_PRIMARY_PACKAGE",
    "CARGO_CRATE_NAME",
    "CARGO_TARGET_DIR",
    "OUT_DIR",
    "TARGET",
    "HOST",
    "PROFILE",
    "DEBUG",
    "OPT_LEVEL",
    "NUM_JOBS",
    "RUSTFLAGS",
];

fn main() {{
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=../src");
    println!("cargo:rerun-if-changed={model}/_{model}_v3.abi3.so");
    let variable = |name: &str| std::env::var(name).unwrap_or_default();
    let wanted = variable("CARGO_FEATURE_V3").is_empty()
        && variable("CARGO_CFG_TARGET_ARCH") == "x86_64"
        && variable("PROFILE") == "release"
        && variable("TARGET") == variable("HOST");
    if !wanted {{
        return;
    }}
    if let Err(why) = build_v3() {{
        println!("cargo:warning=the AVX2 and FMA copy of the module was not built ({{why}}): the package runs the baseline one everywhere");
    }}
}}

fn build_v3() -> Result<(), String> {{
    let folder = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").ok_or("no CARGO_MANIFEST_DIR")?);
    let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("no OUT_DIR")?).join("v3");
    let target = std::env::var("TARGET").map_err(|e| e.to_string())?;
    let mut cargo = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    for (key, _) in std::env::vars_os() {{
        let name = key.to_string_lossy();
        let ours = ["CARGO_FEATURE_", "CARGO_CFG_", "CARGO_PKG_", "CARGO_MANIFEST_"]
            .iter()
            .any(|prefix| name.starts_with(prefix))
            || BUILD_SCRIPT_VARIABLES.contains(&name.as_ref());
        if ours {{
            cargo.env_remove(&key);
        }}
    }}
    let status = cargo
        .args(["rustc", "--release", "--lib", "--features", "v3", "--manifest-path"])
        .arg(folder.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&out)
        .args(["--target", &target])
        .env("CARGO_ENCODED_RUSTFLAGS", "-Ctarget-feature=+avx2,+fma")
        .status()
        .map_err(|e| format!("cargo: {{e}}"))?;
    if !status.success() {{
        return Err(format!("cargo exited with {{status}}"));
    }}
    let built = out.join(&target).join("release/lib_{model}.so");
    let placed = folder.join("{model}/_{model}_v3.abi3.so");
    std::fs::copy(&built, &placed).map_err(|e| format!("{{}}: {{e}}", placed.display()))?;
    Ok(())
}}
"#
    )
}

/// `python/<model>/__init__.py`: the package, importing the copy of the compiled module the CPU
/// runs fastest.
pub fn init_py(model: &str) -> String {
    let upper = model.to_uppercase();
    format!(
        r#"
"""The explicit dynamics of the model `{model}`, numpy arrays in and out.

The compiled module comes in two copies: `_{model}_v3`, compiled for AVX2 and FMA, imported where
the CPU has both, and `_{model}`, for any CPU of the platform. `CPU` says which one runs;
`{upper}_CPU=baseline` in the environment makes it the baseline one.
"""

import os as _os


def _cpu():
    if _os.environ.get("{upper}_CPU", "") == "baseline":
        return "baseline"
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:
        try:
            from numpy.core._multiarray_umath import __cpu_features__ as features
        except ImportError:
            features = {{}}
    if features.get("AVX2") and features.get("FMA3"):
        try:
            from . import _{model}_v3  # noqa: F401
        except ImportError:
            return "baseline"
        return "avx2-fma"
    return "baseline"


CPU = _cpu()
"""Which copy of the compiled module runs: "avx2-fma" or "baseline"."""

if CPU == "avx2-fma":
    from ._{model}_v3 import *  # noqa: F401,F403
    from ._{model}_v3 import __all__, __version__  # noqa: F401
else:
    from ._{model} import *  # noqa: F401,F403
    from ._{model} import __all__, __version__  # noqa: F401
"#
    )
}

/// `python/.gitignore`: what a build leaves in the package's folder.
pub fn gitignore(model: &str) -> String {
    format!("/{model}/_{model}_v3.abi3.so\n/target/\n")
}

fn is_road(a: &Argument) -> bool {
    a.name == "road" || a.name == "road_rate"
}

/// What a function's docstring (at run time and in the stub) says after its first lines: each
/// argument's shape, the batch's M, the units.
fn shapes_doc(f: &FunctionReport, sizes: &Sizes, singular: bool) -> String {
    let mut doc = String::from("\nShapes (one state; a batch of M states adds M in front):");
    for a in &f.arguments {
        doc.push_str(&format!(
            "\n{} {}: {}",
            if a.output { "returns" } else { "takes" },
            a.name,
            python_shape(a, sizes)
        ));
    }
    if f.returns_scalar {
        doc.push_str("\nreturns a float (an array of M for a batch)");
    }
    doc.push_str(
        "\n\nout: the array(s) to write into (a tuple, one per output, when there are several),\n\
         float64 and C-contiguous of the shapes above, returned; by default new ones.",
    );
    if singular {
        doc.push_str(
            "\n\nA state within 1e-3 of the platform's Euler singularity (euler_singularity_margin(q)\n\
             below 1e-3), where H loses rank, gives NaN in every output.",
        );
    }
    doc.push_str(
        "\n\nSI units: lengths in m, angles in rad, their rates in m/s and rad/s, forces in N,\n\
         torques in N m, energies in J.",
    );
    doc
}

/// The Python shape of `a` for the stub's documentation: `(12, 12)`.
fn python_shape(a: &Argument, sizes: &Sizes) -> String {
    let dims: Vec<String> = a
        .dimensions(&|n| sizes.size(n))
        .iter()
        .map(usize::to_string)
        .collect();
    match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    }
}

/// The names the module exports (its `__all__`), in the order the module adds them.
fn module_names(generated: &Generated) -> Vec<&str> {
    let mut names = vec!["Params"];
    names.extend(generated.functions.iter().map(|f| f.name));
    names.push("euler_singularity_margin");
    names.push("__version__");
    names.extend(CONSTANTS);
    if generated.sizes.parameters.is_some() {
        names.extend(REGRESSOR_CONSTANTS);
    }
    names
}

/// The module's constants, every model's.
const CONSTANTS: [&str; 6] = [
    "DOF",
    "CORNERS",
    "FRAMES",
    "COORDINATES",
    "CORNER_NAMES",
    "FRAME_NAMES",
];

/// The regressor's constants, of a model with `regressor = true`.
const REGRESSOR_CONSTANTS: [&str; 4] = [
    "PARAMETER_NAMES",
    "BASE_PARAMETER_NAMES",
    "BASE_PARAMETER_COMBINATIONS",
    "BASE_REGRESSOR_GEOMETRY",
];
