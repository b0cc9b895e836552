//! Scenarios run end to end: the paper's against an independent reference, the runtime's energy
//! balances, closed chains, what a run writes, and the mistakes a scenario file can hold. One
//! test binary (each links the generated models and the lab), one module per idea.

use generated::models::two_puma::{self, TwoPuma};
use generated::runtime::{Applied, Integrator, Road, Simulator, State};
use lab::run::{self as simulation, Report};
use lab::scenario::Scenario;

mod closed_chains;
mod energy;
mod figures;
mod mistakes;
mod paper;
mod runs;

fn run_file(path: &str) -> Report {
    let root = verification::root();
    let scenario = Scenario::load(&root.join(path), path).unwrap_or_else(|e| panic!("{e}"));
    simulation::run(&scenario, &root.join("models"), false).unwrap_or_else(|e| panic!("{e:#}"))
}

/// The reference CSV made by tests/reference/simulate_paper.py: header, then rows.
fn reference() -> (Vec<String>, Vec<Vec<f64>>) {
    let table = reference_table();
    (table.columns, table.rows)
}

fn reference_table() -> simulation::Table {
    let path = verification::root().join("tests/golden/two_puma_paper.csv");
    simulation::Table::load(&path).unwrap_or_else(|e| panic!("{e:#}"))
}

/// A fresh folder under the system's temporary directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height of a PNG file, from its header.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is a PNG",
        path.display()
    );
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

/// A carrying scenario of models/ cut to `duration` seconds, with `changes` made to its text.
fn shortened_carry(file: &str, duration: f64, changes: &[(&str, &str)]) -> Report {
    let root = verification::root();
    let mut text = std::fs::read_to_string(root.join("models").join(file)).unwrap();
    text = text.replace("duration = 12.5", &format!("duration = {duration}"));
    for (from, to) in changes {
        assert!(text.contains(from), "{file} has no `{from}`");
        text = text.replace(from, to);
    }
    let scenario = Scenario::parse(text, &format!("{file} (shortened)")).unwrap();
    simulation::run(&scenario, &root.join("models"), false).unwrap()
}

/// A short scenario of `model` with `extra` tables, explicit start at rest.
fn short_scenario(model: &str, integrator: &str, extra: &str) -> String {
    format!(
        "model = \"{model}\"\nduration = 10.0\noutput_interval = 0.01\n\n[integrator]\n{integrator}\n\n[initial]\nkind = \"explicit\"\n{extra}"
    )
}

fn scenario_error(text: String, path: &str) -> String {
    let root = verification::root();
    match Scenario::parse(text, path) {
        Err(e) => e.to_string(),
        Ok(s) => match simulation::run(&s, &root.join("models"), false) {
            Err(e) => format!("{e:#}"),
            Ok(_) => "accepted".to_string(),
        },
    }
}

/// Every coordinate free, a flat road, gravity and springs; `damping` on every corner.
fn free_platform(
    damping: f64,
) -> Simulator<TwoPuma, impl FnMut(f64, &State<12>) -> Applied<12>, 12, 4> {
    let params = two_puma::Params {
        front_left_damping: damping,
        front_right_damping: damping,
        rear_left_damping: damping,
        rear_right_damping: damping,
        ..Default::default()
    };
    let road = std::array::from_fn(|_| Road::Flat);
    Simulator::new(
        params,
        std::array::from_fn(|_| None),
        road,
        |_, _: &State<12>| Applied::NONE,
    )
}

/// A lively start: the platform tilted and bouncing, the arms swinging.
fn lively_start() -> State<12> {
    let mut q = [0.0; 12];
    let mut qd = [0.0; 12];
    (q[2], q[4], q[5], q[7], q[10]) = (0.52, 0.02, -0.03, 0.4, -0.3);
    (qd[0], qd[2], qd[3], qd[6], qd[8], qd[11]) = (2.0, 0.1, 0.05, 0.5, -0.8, 0.6);
    State { q, qd }
}

fn total_energy(
    sim: &Simulator<TwoPuma, impl FnMut(f64, &State<12>) -> Applied<12>, 12, 4>,
    t: f64,
    s: &State<12>,
) -> f64 {
    let (t_kin, u, _) = sim.energies(t, s);
    t_kin + u
}
