//! Running a scenario on a generated model: the initial state, the integration, the samples.
//!
//! Rooms: [`report`] (what a run gives), [`table`] (a reference CSV), [`constrained`] (runs
//! with closed loops) and `controlled` (a plain run's controller); the figures of a run are [`crate::pictures::figures`].

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use generated::runtime::{Applied, Simulator, State, Ticks, static_equilibrium};
use generated::{Dynamics, Kinematics, ModelVisitor, Parameters};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use std::cell::RefCell;

use crate::scenario::{Resolved, Scenario, Start};
use controlled::Controlled;

pub mod constrained;
mod controlled;
pub mod report;
pub mod support;
pub mod table;

pub use report::{KEPT_ROWS, Report, TimeGrid, significant, unique_columns};
pub(crate) use report::{applied, csv_line};
pub use table::Table;

/// Runs `scenario` on the compiled model it names; `base` is where relative files are found.
pub fn run(scenario: &Scenario, base: &Path, progress: bool) -> Result<Report> {
    run_to(scenario, base, progress, None)
}

/// [`run`], streaming every sample to `csv` (a header line, then one line per sample) as the
/// run goes, so that a long run holds no more than [`KEPT_ROWS`] rows.
pub fn run_to(
    scenario: &Scenario,
    base: &Path,
    progress: bool,
    csv: Option<&mut dyn std::io::Write>,
) -> Result<Report> {
    let visitor = Run {
        scenario,
        base: base.to_path_buf(),
        progress,
        csv,
    };
    generated::models::visit(scenario.model(), visitor).ok_or_else(|| {
        anyhow!(
            "no generated model `{}`; the generated models are {}",
            scenario.model(),
            generated::models::MODEL_NAMES.join(", ")
        )
    })?
}

struct Run<'a, 'w> {
    scenario: &'a Scenario,
    base: PathBuf,
    progress: bool,
    csv: Option<&'w mut dyn std::io::Write>,
}

impl ModelVisitor for Run<'_, '_> {
    type Output = Result<Report>;

    fn visit<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
        self,
    ) -> Result<Report> {
        let resolved: Resolved<N, R> = self.scenario.resolve(
            &M::COORDINATES,
            &M::CORNER_NAMES,
            &M::CORNER_CONTACT,
            M::Params::NAMES,
            &|name| M::Params::default().get(name),
            &M::FRAME_NAMES,
            &self.base,
        )?;
        if !resolved.constraints.is_empty() {
            return constrained::simulate::<M, N, R, F>(&resolved, self.csv);
        }
        simulate::<M, N, R, F>(&resolved, self.progress, self.csv)
    }
}

/// Runs a resolved scenario on `M`.
pub fn simulate<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    scenario: &Resolved<N, R>,
    progress: bool,
    mut csv: Option<&mut dyn std::io::Write>,
) -> Result<Report> {
    let mut params = M::Params::default();
    for (name, value) in &scenario.parameters {
        params.set(name, *value);
    }
    let forces = scenario.forces.clone();
    // The controller, built once the initial state is known.
    let controlled = Controlled::<M, N, R, F>::new(params.clone(), scenario.road.clone());
    let mut sim = Simulator::<M, _, N, R>::new(
        params,
        scenario.prescribed.clone(),
        scenario.road.clone(),
        |t, state: &State<N>| {
            let mut out = applied::<N>(&forces, t);
            if let Some(by_controller) = controlled.forces(t, state) {
                for (o, x) in out.joint.iter_mut().zip(by_controller.joint) {
                    *o += x;
                }
                for (o, x) in out.wrench.iter_mut().zip(by_controller.wrench) {
                    *o += x;
                }
            }
            out
        },
    );
    if let Some(contact) = scenario.contact {
        sim.contact = [contact; R];
    }
    let initial = initial_state(&mut sim, scenario)?;
    if let Some(spec) = &scenario.controller {
        let built = spec.build::<M, N, R, F>(&sim.params, &initial.q);
        controlled.set(built.map_err(anyhow::Error::msg)?);
    }
    let ticks = Ticks {
        period: controlled.period(),
        on_tick: |t: f64, state: &State<N>| controlled.tick(t, state),
    };

    let mut columns = vec!["t".to_string()];
    columns.extend(M::COORDINATES.iter().map(|c| c.to_string()));
    columns.extend(M::COORDINATES.iter().map(|c| format!("{c}_rate")));
    let prescribed: Vec<usize> = (0..N)
        .filter(|&i| scenario.prescribed[i].is_some())
        .collect();
    columns.extend(
        prescribed
            .iter()
            .map(|&i| format!("tau_{}", M::COORDINATES[i])),
    );
    for frame in M::FRAME_NAMES {
        columns.extend(["x", "y", "z"].map(|axis| format!("{frame}_{axis}")));
    }
    columns.extend(support::columns(&M::CORNER_NAMES));
    columns.extend(controlled.columns());
    unique_columns(&columns)?;
    let (params, road) = (sim.params.clone(), scenario.road.clone());
    let linear = sim
        .contact
        .map(|c| c == generated::Contact::Linear)
        .to_vec();
    let mut watch = support::Watch::new(
        &M::CORNER_NAMES,
        linear,
        scenario.stability,
        scenario.interval,
    );
    let events = RefCell::new(Vec::new());
    let mut previous = 0.0;

    let grid = TimeGrid::new(scenario.duration, scenario.interval);
    let samples = (scenario.duration / scenario.interval).ceil() as u64;
    let stride = (samples as usize + 1).div_ceil(KEPT_ROWS).max(1);
    if let Some(out) = csv.as_mut() {
        writeln!(out, "{}", columns.join(","))?;
    }
    let mut written: std::io::Result<()> = Ok(());
    let mut index = 0usize;
    let bar = progress_bar(progress, samples + 1, SIMULATING);
    // Without a terminal the bar is hidden; a line now and then says the run is alive.
    let quiet_progress = progress && !std::io::stderr().is_terminal();
    let mut reported = 0;
    let mut rows = Vec::with_capacity((samples as usize + 1).min(KEPT_ROWS));
    let start = Instant::now();
    let run = sim
        .run_with_ticks(
            scenario.integrator,
            0.0,
            initial,
            scenario.duration,
            scenario.interval,
            ticks,
            |sample| {
                let mut row = Vec::with_capacity(columns.len());
                let t = grid.round(sample.t);
                row.push(t);
                row.extend_from_slice(&sample.state.q);
                row.extend_from_slice(&sample.state.qd);
                row.extend(
                    prescribed
                        .iter()
                        .map(|&i| sample.evaluation.prescribed_forces[i]),
                );
                let (q, qd) = (&sample.state.q, &sample.state.qd);
                let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
                M::frame_poses(&params, q, &mut position, &mut rotation);
                row.extend(position.iter().flatten());
                let at_t: [(f64, f64); R] =
                    std::array::from_fn(|i| road[i].height_and_rate(sample.t));
                let (heights, rates) = (at_t.map(|h| h.0), at_t.map(|h| h.1));
                let mut loads = [0.0; R];
                M::wheel_loads(&params, q, qd, &heights, &rates, &mut loads);
                watch.events.append(&mut events.borrow_mut());
                row.extend(watch.sample::<M, N, R, F>(
                    &params,
                    t,
                    q,
                    qd,
                    &sample.evaluation.qdd,
                    &heights,
                    &loads,
                ));
                let dt = sample.t - std::mem::replace(&mut previous, sample.t);
                let road_now = (&heights, &rates);
                if let Some(values) = controlled.sample(sample.t, &sample.state, road_now, dt) {
                    row.extend(values);
                }
                if let Some(out) = csv.as_mut()
                    && written.is_ok()
                {
                    written = out.write_all(csv_line(&row).as_bytes());
                }
                if index.is_multiple_of(stride) {
                    rows.push(row);
                }
                index += 1;
                bar.inc(1);
                report_progress(quiet_progress, sample.t, scenario.duration, &mut reported);
                if watch.tipped.is_some() || controlled.failure().is_some() {
                    std::ops::ControlFlow::Break(())
                } else {
                    std::ops::ControlFlow::Continue(())
                }
            },
            |event| events.borrow_mut().push(event),
        )
        .map_err(|e| anyhow!("the simulation stopped: {e}"))?;
    bar.finish_and_clear();
    if let Some(e) = controlled.failure() {
        return Err(anyhow!("the simulation stopped {e}"));
    }
    written.context("writing the CSV")?;
    watch.events.append(&mut events.borrow_mut());
    if let Some(out) = csv.as_mut() {
        out.flush().context("writing the CSV")?;
    }
    Ok(Report {
        columns,
        rows,
        stride,
        warnings: watch.warnings(),
        notes: watch.notes(),
        events: watch.events.clone(),
        initial: initial.q.to_vec(),
        steps: run.steps,
        wall: start.elapsed(),
    })
}

fn initial_state<M, F, const N: usize, const R: usize>(
    sim: &mut Simulator<M, F, N, R>,
    scenario: &Resolved<N, R>,
) -> Result<State<N>>
where
    M: Dynamics<N, R>,
    F: FnMut(f64, &State<N>) -> Applied<N>,
{
    let mut state = State {
        q: scenario.q,
        qd: [0.0; N],
    };
    sim.enforce(0.0, &mut state);
    if let Start::StaticEquilibrium { on_road } = scenario.start {
        let road = if on_road {
            sim.road_at(0.0).0
        } else {
            [0.0; R]
        };
        // A controller holds the arms where `q` puts them from the first instant: only the
        // platform's coordinates settle.
        let controlled = scenario.controller.is_some();
        let free: [bool; N] =
            std::array::from_fn(|i| scenario.prescribed[i].is_none() && !(controlled && i >= 6));
        let forces = (sim.forces)(0.0, &state);
        state = static_equilibrium::<M, N, R>(&sim.params, &state, &free, &road, &forces)
            .context("the initial static equilibrium")?;
    }
    for i in (0..N).filter(|&i| scenario.prescribed[i].is_none()) {
        state.qd[i] = scenario.qd[i];
    }
    sim.enforce(0.0, &mut state);
    Ok(state)
}

/// Prints `simulated t of duration` to stderr at every further tenth of the run, when `wanted`.
fn report_progress(wanted: bool, t: f64, duration: f64, reported: &mut u32) {
    let tenths = (10.0 * t / duration).floor() as u32;
    if wanted && tenths > *reported && tenths < 10 {
        *reported = tenths;
        eprintln!("simulating: t = {t:.3} s of {duration} s ({}0%)", tenths);
    }
}

/// A progress bar of `len` steps on stderr when `wanted` and not in CI, hidden otherwise;
/// `template` is indicatif's (`{bar:40}`, `{pos}`, `{eta}`, ...).
pub(crate) fn progress_bar(wanted: bool, len: u64, template: &str) -> ProgressBar {
    let interactive = wanted && std::env::var_os("CI").is_none();
    let bar = ProgressBar::with_draw_target(
        Some(len),
        if interactive {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The template of a simulation's progress bar.
pub(crate) const SIMULATING: &str = "{spinner} simulating [{bar:40}] {percent}% ({eta} left)";
