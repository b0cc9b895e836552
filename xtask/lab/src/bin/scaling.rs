//! `cargo xtask scaling`: how generation and evaluation grow with the number of coordinates,
//! from one arm of two links to four arms of six on the paper's platform, and how each stage of
//! the generator grows on binary trees of 21 to 300 coordinates. Writes docs/scaling.md,
//! docs/figures/scaling.png and docs/figures/scaling_trees.png.
//!
//! Generator time is measured in-process (median of five runs). Evaluation time needs the
//! family's code compiled: it is written into a scratch crate under target/scaling, built for
//! this CPU and timed like generated/benches/side_by_side.rs; Pinocchio's times come from the
//! binary `cargo xtask bench` builds (skipped when it has not been built).

use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, ExitCode};
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use lab::bench::family::{binary_tree_text, model_text};
use lab::bench::{parse, run_pinned};
use lab::pictures::plot::{Series, line_plot};

// The generator builds and drops millions of small vectors and strings (expression nodes,
// lines of code): with mimalloc the times measured here are those `cargo xtask gen` has.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `(arms, links)`, in increasing N.
const FAMILY: [(usize, usize); 9] = [
    (1, 2),
    (1, 3),
    (2, 2),
    (1, 6),
    (2, 3),
    (4, 3),
    (2, 6),
    (3, 6),
    (4, 6),
];

/// The binary trees: arms of three joints each, so `N = 3 × arms` (21 to 300 coordinates).
const TREES: [usize; 5] = [7, 17, 33, 67, 100];

/// Real robots' models beside the family: rows of the table, kept out of the growth fits.
const REAL: [&str; 1] = ["models/trio_platform.toml"];

struct Member {
    /// Whether it is of the family (fitted), or a real robot's model.
    family: bool,
    name: String,
    dof: usize,
    /// Expression nodes the engine built.
    nodes: usize,
    generator: Duration,
    stages: codegen::Timings,
    ops: Vec<(&'static str, usize)>,
    generated: codegen::Generated,
    description: String,
}

fn main() -> ExitCode {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    match run(&root) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(root: &Path) -> Result<()> {
    let mut members: Vec<Member> = FAMILY
        .iter()
        .map(|&(a, l)| measure(a, l))
        .collect::<Result<_>>()?;
    for file in REAL {
        members.push(measure_file(root, file)?);
    }
    let trees: Vec<Member> = TREES
        .iter()
        .map(|&arms| {
            let text = binary_tree_text(arms);
            measured(true, || codegen::generate(&text, "tree.toml"))
        })
        .collect::<Result<_>>()?;
    let ours = evaluate_ours(root, &members)?;
    let pinocchio = evaluate_pinocchio(root, &members)?;
    let mut report = report(&members, &ours, pinocchio.as_deref());
    report.push_str(&tree_report(&trees));
    plot_trees(root, &trees)?;
    std::fs::write(root.join("docs/scaling.md"), report)?;
    plot(root, &members, &ours, pinocchio.as_deref())?;
    println!("wrote docs/scaling.md, docs/figures/scaling.png and docs/figures/scaling_trees.png");
    Ok(())
}

fn measure(arms: usize, links: usize) -> Result<Member> {
    let text = model_text(arms, links);
    measured(true, || codegen::generate(&text, "family.toml"))
}

/// A real robot's model file (its URDF files found beside it).
fn measure_file(root: &Path, file: &str) -> Result<Member> {
    let path = root.join(file);
    let text = std::fs::read_to_string(&path)?;
    let dir = path.parent().unwrap_or(root).to_path_buf();
    measured(false, || codegen::generate_in(&text, file, &dir))
}

/// The median of five generations (timed in-process) and what the model is.
fn measured(
    family: bool,
    generate: impl Fn() -> Result<codegen::Generated, codegen::Error>,
) -> Result<Member> {
    let mut runs = Vec::new();
    for _ in 0..5 {
        let start = Instant::now();
        let generated = generate()?;
        runs.push((start.elapsed(), generated));
    }
    runs.sort_by_key(|r| r.0);
    let (generator, generated) = runs.swap_remove(2);
    eprintln!(
        "{}: N = {}, generated in {:.1} ms",
        generated.model.name,
        generated.model.dof(),
        generator.as_secs_f64() * 1e3
    );
    Ok(Member {
        family,
        name: generated.model.name.clone(),
        dof: generated.model.dof(),
        nodes: generated.nodes,
        generator,
        stages: generated.timings,
        ops: generated
            .functions
            .iter()
            .map(|f| (f.name, f.ops.arithmetic()))
            .collect(),
        description: lab::bench::describe(&generated.model),
        generated,
    })
}

/// Times of the family's generated code: `(member, function) -> ns`.
fn evaluate_ours(root: &Path, members: &[Member]) -> Result<Vec<(String, f64)>> {
    let dir = root.join("target/scaling/eval");
    let _ = std::fs::remove_dir_all(dir.join("src"));
    std::fs::create_dir_all(dir.join("src"))?;
    let generated = root.join("generated");
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"scaling-eval\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\ngenerated = {{ path = {:?} }}\nlibm = \"0.2\"\n\n[workspace]\n\n[profile.release]\ncodegen-units = 16\n",
            generated.display().to_string()
        ),
    )?;
    // The family's modules call the same libm functions as the generated crate's `math`, and
    // its multiply-add (one instruction here: the crate is built for this CPU).
    let mut main = String::from(
        "#[allow(dead_code)]\nmod trig {\n    pub fn sin(x: f64) -> f64 { libm::sin(x) }\n    pub fn cos(x: f64) -> f64 { libm::cos(x) }\n    pub fn sincos(x: f64) -> (f64, f64) { libm::sincos(x) }\n    pub fn tanh(x: f64) -> f64 { libm::tanh(x) }\n    #[cfg(any(target_feature = \"fma\", target_arch = \"aarch64\"))]\n    pub fn mul_add(a: f64, b: f64, c: f64) -> f64 { a.mul_add(b, c) }\n    #[cfg(not(any(target_feature = \"fma\", target_arch = \"aarch64\")))]\n    pub fn mul_add(a: f64, b: f64, c: f64) -> f64 { a * b + c }\n}\n",
    );
    main.push_str(TIMING);
    let mut calls = String::new();
    for m in members {
        lab::bench::foreign::write_module(&dir.join("src"), &m.generated)?;
        let _ = writeln!(main, "mod {};", m.name);
        let ty = codegen::naming::camel_case(&m.name);
        let _ = writeln!(
            calls,
            "    time::<{0}::{ty}, {{ {0}::DOF }}, {{ {0}::CORNERS }}>(\"{0}\");",
            m.name
        );
    }
    let _ = write!(main, "\nfn main() {{\n{calls}}}\n");
    std::fs::write(dir.join("src/main.rs"), main)?;
    eprintln!("building the family's generated code (this takes a while)");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(&dir)
        .env("RUSTFLAGS", "-C target-cpu=native")
        .env("CARGO_TARGET_DIR", root.join("target/scaling/target"))
        .args(["build", "--release", "--quiet"])
        .status()?;
    if !status.success() {
        bail!("building target/scaling/eval failed");
    }
    let binary = root.join("target/scaling/target/release/scaling-eval");
    parse(&run_pinned(&binary, &[])?)
}

/// Pinocchio's crba + nonLinearEffects and aba on each member (chain base), if built.
fn evaluate_pinocchio(root: &Path, members: &[Member]) -> Result<Option<Vec<(String, f64)>>> {
    let binary = root.join("target/bench/pinocchio_bench");
    if !binary.exists() {
        eprintln!(
            "no {}: run `cargo xtask bench` first for Pinocchio's columns",
            binary.display()
        );
        return Ok(None);
    }
    let mut out = Vec::new();
    for m in members {
        let path = root.join(format!("target/scaling/{}.txt", m.name));
        std::fs::write(&path, &m.description)?;
        for (name, ns) in parse(&run_pinned(
            &binary,
            &[path.to_str().unwrap_or_default(), "chain"],
        )?)? {
            out.push((format!("{}/{name}", m.name), ns));
        }
    }
    Ok(Some(out))
}

fn lookup(list: &[(String, f64)], key: &str) -> Option<f64> {
    list.iter().find(|(n, _)| n == key).map(|(_, v)| *v)
}

fn ops_of(m: &Member, function: &str) -> usize {
    m.ops
        .iter()
        .find(|(n, _)| *n == function)
        .map_or(0, |(_, o)| *o)
}

/// The least-squares slope of `ln y` against `ln N`: the growth exponent.
fn exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let cov: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    cov / var
}

fn report(
    members: &[Member],
    ours: &[(String, f64)],
    pinocchio: Option<&[(String, f64)]>,
) -> String {
    let mut out = String::from(
        "# Scaling study\n\nMade by `cargo xtask scaling` (after `cargo xtask bench`, which builds Pinocchio's side); do not edit by hand.\n\nThe family: the paper's platform, suspension and road inputs carrying `arms` arms of `links` revolute links each\n(waist about z, shoulder and elbow about y, then wrist joints alternating x and y); `N = 6 + arms × links`. The last\nrow, in bold, is a real model beside the family (not in the fits): `models/trio_platform.toml`, a UR5, a Kinova Jaco 2\nand an xArm7 from their vendors' URDF files on the paper's kind of platform.\nGenerator time is in-process, release build, median of five runs. Operation counts are additions, multiplications and\ndivisions of the generated functions (parameters as run-time fields). Evaluation times are medians per call on one\ncore, both sides compiled for this CPU; Pinocchio's base is a chain of six joints (our coordinates).\n\n",
    );
    out.push_str("| model | N | generator (ms) | parse / kinematics / derivation / emission / formatting (ms) | ops H | ops C | ops G | ops H+C+G fused | ops forward dyn. | H+C+G (ns) | Pinocchio crba+nle (ns) | ratio | forward dyn. (ns) | Pinocchio aba (ns) | ratio |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for m in members {
        let fused = lookup(ours, &format!("{}/h_c_g_fused", m.name)).unwrap_or(f64::NAN);
        let name = if m.family {
            m.name.clone()
        } else {
            format!("**{}** (URDF)", m.name)
        };
        let fd = lookup(ours, &format!("{}/forward_dynamics", m.name)).unwrap_or(f64::NAN);
        let (pc, pa) = match pinocchio {
            Some(p) => (
                lookup(p, &format!("{}/crba_nle", m.name)).unwrap_or(f64::NAN),
                lookup(p, &format!("{}/aba", m.name)).unwrap_or(f64::NAN),
            ),
            None => (f64::NAN, f64::NAN),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {:.1} / {:.1} / {:.1} / {:.1} / {:.1} | {} | {} | {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.0} | {:.0} | {:.2} |",
            name,
            m.dof,
            ms(m.generator),
            ms(m.stages.parse),
            ms(m.stages.kinematics),
            ms(m.stages.derive.saturating_sub(m.stages.kinematics)),
            ms(m.stages.emit.saturating_sub(m.stages.format)),
            ms(m.stages.format),
            ops_of(m, "mass_matrix"),
            ops_of(m, "velocity_terms"),
            ops_of(m, "gravity_terms"),
            ops_of(m, "dynamics_terms"),
            ops_of(m, "forward_dynamics"),
            fused,
            pc,
            fused / pc,
            fd,
            pa,
            fd / pa
        );
    }
    let growth = |f: &dyn Fn(&Member) -> f64| {
        exponent(
            &members
                .iter()
                .filter(|m| m.family)
                .map(|m| (m.dof as f64, f(m)))
                .collect::<Vec<_>>(),
        )
    };
    let _ = write!(
        out,
        "\nGrowth exponents (least-squares slope of log y against log N over the family):\n\n- generator time: N^{:.2}\n- operations of H + C + G (fused): N^{:.2}; of H alone: N^{:.2}; of C: N^{:.2}; of the forward dynamics: N^{:.2}\n- evaluation time of H + C + G: N^{:.2}; of the forward dynamics: N^{:.2}\n",
        growth(&|m| ms(m.generator)),
        growth(&|m| ops_of(m, "dynamics_terms") as f64),
        growth(&|m| ops_of(m, "mass_matrix") as f64),
        growth(&|m| ops_of(m, "velocity_terms") as f64),
        growth(&|m| ops_of(m, "forward_dynamics") as f64),
        growth(&|m| lookup(ours, &format!("{}/h_c_g_fused", m.name)).unwrap_or(f64::NAN)),
        growth(&|m| lookup(ours, &format!("{}/forward_dynamics", m.name)).unwrap_or(f64::NAN)),
    );
    if pinocchio.is_none() {
        out.push_str(
            "\nPinocchio's columns are empty: `cargo xtask bench` had not built its binary.\n",
        );
    }
    out.push_str("\n![operations and times against N](figures/scaling.png)\n");
    out
}

fn plot(
    root: &Path,
    members: &[Member],
    ours: &[(String, f64)],
    pinocchio: Option<&[(String, f64)]>,
) -> Result<()> {
    let points = |f: &dyn Fn(&Member) -> f64| {
        members
            .iter()
            .filter(|m| m.family)
            .map(|m| ((m.dof as f64).log10(), f(m).log10()))
            .collect::<Vec<_>>()
    };
    let mut series = vec![
        Series {
            label: "ops of H + C + G",
            points: points(&|m| ops_of(m, "dynamics_terms") as f64),
        },
        Series {
            label: "ops of the forward dynamics",
            points: points(&|m| ops_of(m, "forward_dynamics") as f64),
        },
        Series {
            label: "H + C + G time (ns)",
            points: points(&|m| lookup(ours, &format!("{}/h_c_g_fused", m.name)).unwrap_or(1.0)),
        },
        Series {
            label: "generator time (µs)",
            points: points(&|m| m.generator.as_secs_f64() * 1e6),
        },
    ];
    if let Some(p) = pinocchio {
        let crba_nle = points(&|m| lookup(p, &format!("{}/crba_nle", m.name)).unwrap_or(1.0));
        series.push(Series {
            label: "Pinocchio crba + nle time (ns)",
            points: crba_nle,
        });
    }
    line_plot(
        &root.join("docs/figures/scaling.png"),
        "Growth with the number of coordinates N",
        "log10 N",
        "log10 of the value",
        &series,
    )
}

/// The operations of every generated function together: the size of what the generator writes.
fn total_ops(m: &Member) -> usize {
    m.ops.iter().map(|(_, o)| o).sum()
}

/// The generator's stages of a member: parse, kinematics, derivation, emission, formatting.
fn stage_times(m: &Member) -> [(&'static str, Duration); 5] {
    let t = &m.stages;
    [
        ("parse", t.parse),
        ("kinematics", t.kinematics),
        ("derivation", t.derive.saturating_sub(t.kinematics)),
        ("emission", t.emit.saturating_sub(t.format)),
        ("formatting", t.format),
    ]
}

/// The binary trees' section: each stage's time against the size of what is generated.
fn tree_report(trees: &[Member]) -> String {
    let mut out = String::from(
        "
## Binary trees

Fixed-base binary trees of arms of three revolute joints (axes z, y, x, joint origins 0.1 m apart; arm k
mounted on the last link of arm (k - 1) / 2), `N = 3 × arms`, about log2(arms) arms deep: the branching kind of
model a humanoid with its hands is. Generation only (their code is not compiled here), in-process, release build,
median of five runs. `ops` is the operation count of all generated functions together: the size of what the
generator writes.

| model | N | expression nodes | ops | parse / kinematics / derivation / emission / formatting (ms) | generator (ms) |
|---|---|---|---|---|---|
",
    );
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for m in trees {
        let stages: Vec<String> = stage_times(m)
            .iter()
            .map(|(_, d)| format!("{:.1}", ms(*d)))
            .collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {:.1} |",
            m.name,
            m.dof,
            m.nodes,
            total_ops(m),
            stages.join(" / "),
            ms(m.generator)
        );
    }
    let growth = |f: &dyn Fn(&Member) -> f64| {
        exponent(
            &trees
                .iter()
                .map(|m| (total_ops(m) as f64, f(m)))
                .collect::<Vec<_>>(),
        )
    };
    out.push_str("
Growth exponents against the size of the output (least-squares slope of log time against log ops; 1 is linear):

");
    for (k, (stage, _)) in stage_times(&trees[0]).iter().enumerate() {
        let slope = growth(&|m| ms(stage_times(m)[k].1).max(1e-3));
        let _ = writeln!(out, "- {stage}: ops^{slope:.2}");
    }
    let _ = writeln!(
        out,
        "- the whole generator: ops^{:.2}; expression nodes against ops: ops^{:.2}; ops against N: N^{:.2}",
        growth(&|m| ms(m.generator)),
        growth(&|m| m.nodes as f64),
        exponent(
            &trees
                .iter()
                .map(|m| (m.dof as f64, total_ops(m) as f64))
                .collect::<Vec<_>>()
        ),
    );
    out.push_str(
        "
![each stage's time against the size of the output](figures/scaling_trees.png)
",
    );
    out
}

fn plot_trees(root: &Path, trees: &[Member]) -> Result<()> {
    let series: Vec<Series> = (0..5)
        .map(|k| Series {
            label: stage_times(&trees[0])[k].0,
            points: trees
                .iter()
                .map(|m| {
                    let ms = stage_times(m)[k].1.as_secs_f64() * 1e3;
                    ((total_ops(m) as f64).log10(), ms.max(1e-3).log10())
                })
                .collect(),
        })
        .collect();
    line_plot(
        &root.join("docs/figures/scaling_trees.png"),
        "Binary trees: each stage's time against the size of the output",
        "log10 ops of the generated functions",
        "log10 time (ms)",
        &series,
    )
}

/// The timing harness of the scratch crate, the same method as side_by_side.rs.
const TIMING: &str = r#"
use std::hint::black_box;
use std::time::Instant;
use generated::Dynamics;

fn median_ns(mut f: impl FnMut(usize)) -> f64 {
    let (batch, repetitions) = (1000, 31);
    for i in 0..batch { f(i); }
    let mut times: Vec<f64> = (0..repetitions).map(|_| {
        let start = Instant::now();
        for i in 0..batch { f(i); }
        start.elapsed().as_nanos() as f64 / batch as f64
    }).collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn time<M: Dynamics<N, R>, const N: usize, const R: usize>(label: &str) {
    let p = M::Params::default();
    let states: Vec<([f64; N], [f64; N])> = (0..16).map(|k| {
        let x = k as f64;
        (std::array::from_fn(|i| 0.3 * (x + i as f64).sin() + if i == 2 { 0.55 } else { 0.0 }),
         std::array::from_fn(|i| (0.7 * x + i as f64).cos()))
    }).collect();
    let (road, rate) = ([0.01; R], [0.1; R]);
    let (mut h, mut c, mut g, mut out) = ([[0.0; N]; N], [0.0; N], [0.0; N], [0.0; N]);
    let tau = [10.0; N];
    let fused = median_ns(|i| {
        let (q, qd) = &states[i % 16];
        M::dynamics_terms(black_box(&p), black_box(q), black_box(qd), black_box(&road), black_box(&rate), &mut h, &mut c, &mut g);
        black_box((&h, &c, &g));
    });
    println!("{label}/h_c_g_fused {fused:.1}");
    let fd = median_ns(|i| {
        let (q, qd) = &states[i % 16];
        M::forward_dynamics(black_box(&p), black_box(q), black_box(qd), black_box(&tau), black_box(&road), black_box(&rate), &mut out);
        black_box(&out);
    });
    println!("{label}/forward_dynamics {fd:.1}");
}
"#;
