//! The generated code builds at the sizes users reach, in the debug profile that `cargo test`
//! and a user's debug build use. rustc nests one debug-info scope per `let`, and a function of a
//! few thousand of them overflowed its stack (SIGSEGV) from a 25-link chain on; the generator
//! now cuts long bodies into scopes (codegen::emit::scopes). This test generates a 40-link
//! serial chain and the paper's platform carrying a 14-link arm with derivatives (20 DOF),
//! builds them as a separate crate with `cargo build` (debug), runs it, and checks that the
//! forward dynamics undo the inverse dynamics at random states.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// A serial chain of `links` revolute links on a fixed base, axes cycling z, y, x.
fn chain(name: &str, links: usize) -> String {
    let mut out = format!("name = \"{name}\"\ngravity = [0.0, 0.0, -9.81]\n");
    out.push_str("\n[[arm]]\nname = \"a\"\nmount = [0.0, 0.0, 0.1]\n");
    let axes = ["[0.0, 0.0, 1.0]", "[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]"];
    for l in 0..links {
        let _ = write!(
            out,
            "\n[[arm.joint]]\nname = \"q{}\"\nkind = \"revolute\"\naxis = {}\norigin = [0.3, 0.0, 0.1]\nlink = {{ mass = 1.5, com = [0.15, 0.01, 0.0], inertia = [[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]] }}\n",
            l + 1,
            axes[l % 3]
        );
    }
    out
}

const MAIN: &str = r#"
/// The worst |tau - ID(FD(tau))| / (1 + |tau|) over a few pseudo-random states.
fn round_trip<M: generated::Dynamics<N, R>, const N: usize, const R: usize>() -> f64 {
    let p = M::Params::default();
    let mut worst: f64 = 0.0;
    let mut seed = 12345u64;
    let mut next = || { seed ^= seed << 13; seed ^= seed >> 7; seed ^= seed << 17; (seed % 2000) as f64 / 1000.0 - 1.0 };
    for _ in 0..5 {
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        let mut tau = [0.0; N];
        for i in 0..N { q[i] = next(); qd[i] = next(); tau[i] = 10.0 * next(); }
        if R > 0 { q[2] = 0.5; q[4] *= 0.3; }
        let (road, road_rate) = ([0.0; R], [0.0; R]);
        let mut qdd = [0.0; N];
        M::forward_dynamics(&p, &q, &qd, &tau, &road, &road_rate, &mut qdd);
        let mut back = [0.0; N];
        M::inverse_dynamics(&p, &q, &qd, &qdd, &road, &road_rate, &mut back);
        for i in 0..N { worst = worst.max((back[i] - tau[i]).abs() / (1.0 + tau[i].abs())); }
    }
    worst
}
"#;

#[test]
fn a_40_link_chain_and_a_20_dof_model_with_derivatives_build_in_debug() {
    let root = verification::root();
    let dir = root.join("target/large-models");
    let models = [
        chain("chain40", 40),
        // The scaling study's platform (the paper's, with its suspension) with one 14-link arm.
        lab::bench::family::model_text(1, 14).replacen(
            "gravity =",
            "derivatives = true\ngravity =",
            1,
        ),
    ];
    // Nothing left from an earlier layout of the generated modules.
    let _ = std::fs::remove_dir_all(dir.join("src"));
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let generated = root.join("generated");
    let manifest = format!(
        "[package]\nname = \"large-models\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\ngenerated = {{ path = {:?}, default-features = false, features = [\"std\"] }}\n\n[workspace]\n",
        generated.display().to_string()
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    let mut main = format!("{}{MAIN}", lab::bench::foreign::TRIG);
    let mut calls = String::new();
    for text in &models {
        let g = codegen::generate(text, "large.toml").expect("the model generates");
        let name = &g.model.name;
        lab::bench::foreign::write_module(&dir.join("src"), &g).unwrap();
        let ty = codegen::naming::camel_case(name);
        let _ = writeln!(main, "#[allow(dead_code)]\nmod {name};");
        let _ = writeln!(
            calls,
            "    println!(\"{name} {{:e}}\", round_trip::<{name}::{ty}, {{ {name}::DOF }}, {{ {name}::CORNERS }}>());"
        );
    }
    let _ = write!(main, "\nfn main() {{\n{calls}}}\n");
    std::fs::write(dir.join("src/main.rs"), main).unwrap();
    let start = Instant::now();
    let output = cargo(&dir, &root.join("target/large-models/target"));
    eprintln!(
        "built and ran target/large-models in debug in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "building or running the large models failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), models.len(), "{stdout}");
    for line in lines {
        let (name, error) = line.split_once(' ').unwrap();
        let error: f64 = error.parse().unwrap();
        assert!(
            error < 1e-8,
            "{name}: inverse dynamics of the forward dynamics off by {error:e}"
        );
    }
}

/// `cargo run` (debug profile) of the crate in `dir`.
fn cargo(dir: &Path, target: &Path) -> std::process::Output {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    Command::new(cargo)
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target)
        .env_remove("RUSTFLAGS")
        .args(["run", "--quiet", "--offline"])
        .output()
        .expect("cargo runs")
}
