//! Running a scenario whose `[[constraint]]` tables close kinematic loops (two hands on one
//! object): the runtime's constrained forward dynamics, integrated with the scenario's
//! integrator, `q` and `qd` projected back onto the constraints after every output interval, and
//! the loop closed by the scenario's controller (one that drives a closed chain, such as
//! [`crate::controllers::carry`]) or its applied forces.

use std::cell::RefCell;
use std::io::Write as _;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use generated::runtime::{
    Applied, Constrained, ConstrainedWorkspace, Constraint, ConstraintError, ConstraintKind,
    SimError, Stabilization, State, StepFailure, Stepper, Trajectory, constrained_hybrid_dynamics,
    constrained_hybrid_dynamics_in, constrained_static_equilibrium, constraint_errors,
    project_free,
};
use generated::{Kinematics, Parameters, generalized_forces};

use super::report::{KEPT_ROWS, Report, TimeGrid, applied, csv_line, unique_columns};
use crate::controllers::{Controller, Measured, Moment, tick_period};
use crate::scenario::{Resolved, Start};

/// Position errors below this are left to the Baumgarte terms; above, [`project`] corrects.
const PROJECTION_TOLERANCE: f64 = 1e-12;

/// Runs a resolved scenario with constraints on `M`.
pub fn simulate<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    scenario: &Resolved<N, R>,
    mut csv: Option<&mut dyn std::io::Write>,
) -> Result<Report> {
    let mut params = M::Params::default();
    for (name, value) in &scenario.parameters {
        params.set(name, *value);
    }
    let road_at = |t: f64| {
        let at: [(f64, f64); R] = std::array::from_fn(|i| scenario.road[i].height_and_rate(t));
        (at.map(|h| h.0), at.map(|h| h.1))
    };
    let free: [bool; N] = std::array::from_fn(|i| scenario.prescribed[i].is_none());
    let Beginning {
        mut state,
        initial,
        holding,
        constraints,
        mut warnings,
    } = start::<M, N, R, F>(&params, scenario)?;
    let mut controller: Option<Box<dyn Controller<M, N, R, F>>> = match &scenario.controller {
        Some(spec) => Some(
            spec.build::<M, N, R, F>(&params, &state.q)
                .map_err(anyhow::Error::msg)?,
        ),
        None => None,
    };
    // The controller's forces at `(t, y)`: at one of its ticks (held until the next) or at
    // every evaluation. Without a controller the arms are held by the forces that held them at
    // the start.
    let control = |controller: &Option<Box<dyn Controller<M, N, R, F>>>,
                   t: f64,
                   y: &State<N>|
     -> Result<Applied<N>> {
        let Some(c) = controller else {
            return Ok(holding);
        };
        let (road, road_rate) = road_at(t);
        let now = Moment::new(&params, t, y, (&road, &road_rate), &constraints);
        c.control(&now)
            .map_err(|e| anyhow::anyhow!("the simulation stopped at t = {t} s: {e}"))
    };
    let stabilization = scenario
        .constraints
        .first()
        .map(|c| c.stabilization)
        .unwrap_or(generated::runtime::Stabilization::NONE);
    // A controller evaluated at every stage of the integrator rather than held.
    let continuous = controller.as_ref().is_some_and(|c| c.rate().is_none());
    // The constrained dynamics at `(t, y)` with the prescribed coordinates on their
    // trajectories: the result, the forces the prescribed coordinates need, and the state as
    // evaluated; its buffers kept from one evaluation to the next.
    let workspace = RefCell::new(ConstrainedWorkspace::<N, F>::new());
    let evaluate = |controller: &Option<Box<dyn Controller<M, N, R, F>>>,
                    held: &Applied<N>,
                    t: f64,
                    y: &State<N>| {
        let held = if continuous {
            control(controller, t, y).map_err(|e| StepError::Controller(e.to_string()))?
        } else {
            *held
        };
        let workspace = &mut workspace.borrow_mut();
        let model = (&params, scenario, &constraints[..], stabilization);
        dynamics_at::<M, N, R, F>(workspace, model, &held, t, y)
            .map_err(|e| StepError::Sim(SimError::from(e)))
    };
    // The controller's period; without one (or continuous), no ticks.
    let period = tick_period(controller.as_ref().and_then(|c| c.rate()));
    let mut held = control(&controller, 0.0, &state)?;
    let mut ticks = 0u64;

    let mut columns = columns::<M, N, R, F>(scenario);
    if let Some(c) = &controller {
        columns.extend(c.columns().iter().map(|c| c.to_string()));
    }
    unique_columns(&columns)?;
    if let Some(out) = csv.as_mut() {
        writeln!(out, "{}", columns.join(","))?;
    }
    let grid = TimeGrid::new(scenario.duration, scenario.interval);
    let samples = (scenario.duration / scenario.interval).round() as usize;
    let stride = (samples + 1).div_ceil(KEPT_ROWS).max(1);
    let mut rows = Vec::with_capacity((samples + 1).min(KEPT_ROWS));
    let mut stepper = Stepper::new(scenario.integrator).with_horizon(0.0, scenario.duration);
    let mut t = 0.0;
    let (mut worst_before, mut worst_after) = (0.0f64, 0.0f64);
    let start = Instant::now();
    for k in 0..=samples {
        let target = (k as f64 * scenario.interval).min(scenario.duration);
        if k > 0 {
            // To the sample, stopping at every tick of the controller on the way.
            while t < target {
                let tick_time = ticks as f64 * period;
                let end = if tick_time < target - 1e-9 * period {
                    tick_time
                } else {
                    target
                };
                let mut derivative = |t: f64, y: &State<N>| {
                    evaluate(&controller, &held, t, y).map(|(c, _, y)| State { q: y.qd, qd: c.qdd })
                };
                stepper
                    .advance(&mut derivative, &mut t, &mut state, end)
                    .map_err(|e: StepError| anyhow::anyhow!("the simulation stopped: {e}"))?;
                enforce(&scenario.prescribed, t, &mut state);
                if end < target {
                    held = control(&controller, t, &state)?;
                    ticks += 1;
                }
            }
            let (translation, rotation, _) =
                constraint_errors::<M, N, R, F>(&params, &state.q, &state.qd, &constraints)?;
            worst_before = worst_before.max(translation).max(rotation);
            project_free::<M, N, R, F>(
                &params,
                &mut state.q,
                &mut state.qd,
                &constraints,
                &free,
                PROJECTION_TOLERANCE,
                5,
            )?;
        }
        // The controller ticks at the sample (always when continuous); between two ticks its
        // forces are those of its last tick.
        if continuous || ticks as f64 * period <= t + 1e-9 * period {
            held = control(&controller, t, &state)?;
            ticks += 1;
        }
        let (constrained, prescribed_forces, _) = evaluate(&controller, &held, t, &state)
            .map_err(|e| anyhow::anyhow!("the simulation stopped: {e}"))?;
        let (translation, rotation, _) =
            constraint_errors::<M, N, R, F>(&params, &state.q, &state.qd, &constraints)?;
        worst_after = worst_after.max(translation).max(rotation);
        let mut row = vec![grid.round(t)];
        row.extend_from_slice(&state.q);
        row.extend_from_slice(&state.qd);
        row.extend((0..N).filter(|&i| !free[i]).map(|i| prescribed_forces[i]));
        let road = road_at(t);
        let sample = Sampled::<M, N, R, F>::at(&params, scenario, &constraints, &state, &road);
        let squeezes = sample.row(&mut row, &constrained.lambda);
        row.extend([translation, rotation]);
        if let Some(c) = controller.as_mut() {
            let now = Moment::new(&params, t, &state, (&road.0, &road.1), &constraints);
            let measured = Measured {
                dt: if k > 0 { scenario.interval } else { 0.0 },
                squeezes: &squeezes,
            };
            let values = c
                .sample(&now, &measured)
                .map_err(|e| anyhow::anyhow!("the simulation stopped at t = {t} s: {e}"))?;
            row.extend(values);
        }
        if let Some(out) = csv.as_mut() {
            out.write_all(csv_line(&row).as_bytes())
                .context("writing the CSV")?;
        }
        if k.is_multiple_of(stride) {
            rows.push(row);
        }
    }
    if let Some(out) = csv.as_mut() {
        out.flush().context("writing the CSV")?;
    }
    warnings.push(format!(
        "constraint error: at most {worst_before:.1e} (m or rad) after each output interval before the projection, {worst_after:.1e} after it"
    ));
    Ok(Report {
        columns,
        rows,
        stride,
        warnings,
        notes: Vec::new(),
        events: Vec::new(),
        initial,
        steps: stepper.steps(),
        wall: start.elapsed(),
    })
}

/// How a constrained run begins.
struct Beginning<const N: usize> {
    /// The state on the constraints.
    state: State<N>,
    /// The coordinates before they were put on the constraints, as the report gives them.
    initial: Vec<f64>,
    /// The forces that hold the state.
    holding: Applied<N>,
    /// The constraints as placed.
    constraints: Vec<Constraint>,
    /// A warning when the projection changed the rates.
    warnings: Vec<String>,
}

/// The state a run starts from, on the constraints: [`initial_state`], the prescribed
/// coordinates on their trajectories, the rank checked, the state projected.
fn start<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    params: &M::Params,
    scenario: &Resolved<N, R>,
) -> Result<Beginning<N>> {
    let free: [bool; N] = std::array::from_fn(|i| scenario.prescribed[i].is_none());
    let (mut state, holding, constraints) = initial_state::<M, N, R, F>(params, scenario)?;
    enforce(&scenario.prescribed, 0.0, &mut state);
    let initial = state.q.to_vec();
    check_rank::<M, N, R, F>(params, &state, scenario, &constraints)?;
    let rates = state.qd;
    project_free::<M, N, R, F>(
        params,
        &mut state.q,
        &mut state.qd,
        &constraints,
        &free,
        PROJECTION_TOLERANCE,
        10,
    )
    .context("putting the initial state on the constraints")?;
    let warnings = changed_rates::<M, N, R, F>(&rates, &state.qd, scenario)
        .into_iter()
        .collect();
    Ok(Beginning {
        state,
        initial,
        holding,
        constraints,
        warnings,
    })
}

/// What a sample of a constrained run shows of the machine: the frames' positions, the wheel
/// loads, and each constraint's wrench and squeeze.
struct Sampled<'a, M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize> {
    scenario: &'a Resolved<N, R>,
    constraints: &'a [Constraint],
    position: [[f64; 3]; F],
    loads: [f64; R],
    model: std::marker::PhantomData<M>,
}

impl<'a, M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>
    Sampled<'a, M, N, R, F>
{
    /// The machine at `state` on `road` (heights and rates).
    fn at(
        params: &M::Params,
        scenario: &'a Resolved<N, R>,
        constraints: &'a [Constraint],
        state: &State<N>,
        (road, road_rate): &([f64; R], [f64; R]),
    ) -> Self {
        let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
        M::frame_poses(params, &state.q, &mut position, &mut rotation);
        let mut loads = [0.0; R];
        M::wheel_loads(params, &state.q, &state.qd, road, road_rate, &mut loads);
        Sampled {
            scenario,
            constraints,
            position,
            loads,
            model: std::marker::PhantomData,
        }
    }

    /// Adds its columns to `row`, the constraints' forces `lambda` read in their order; each
    /// constraint's squeeze, its force along the line from frame `a` to frame `b`.
    fn row(&self, row: &mut Vec<f64>, lambda: &[f64]) -> Vec<f64> {
        row.extend(self.position.iter().flatten());
        row.extend(self.loads);
        let mut first_row = 0;
        let mut squeezes = Vec::with_capacity(self.constraints.len());
        for (spec, c) in self.scenario.constraints.iter().zip(self.constraints) {
            let lambda = &lambda[first_row..first_row + c.kind.rows()];
            let mut wrench = [0.0; 6];
            wrench[..lambda.len()].copy_from_slice(lambda);
            let between: [f64; 3] =
                std::array::from_fn(|i| self.position[spec.b][i] - self.position[spec.a][i]);
            let length = (between.iter().map(|x| x * x).sum::<f64>())
                .sqrt()
                .max(1e-12);
            let squeeze = (0..3).map(|i| wrench[i] * between[i] / length).sum();
            row.extend(wrench);
            row.push(squeeze);
            squeezes.push(squeeze);
            first_row += c.kind.rows();
        }
        squeezes
    }
}

/// The constrained dynamics at `(t, y)` under the scenario's forces and `held` (the
/// controller's), with the prescribed coordinates on their trajectories: the result, the forces
/// the prescribed coordinates need, and the state as evaluated. Not inlined into the
/// integrator's stages: one copy per model keeps the build fast.
#[inline(never)]
#[allow(clippy::type_complexity)]
fn dynamics_at<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    workspace: &mut ConstrainedWorkspace<N, F>,
    (params, scenario, constraints, stabilization): (
        &M::Params,
        &Resolved<N, R>,
        &[Constraint],
        Stabilization,
    ),
    held: &Applied<N>,
    t: f64,
    y: &State<N>,
) -> Result<(Constrained<N>, [f64; N], State<N>), ConstraintError> {
    let mut y = *y;
    let prescribed = enforce(&scenario.prescribed, t, &mut y);
    let mut forces = applied::<N>(&scenario.forces, t);
    for i in 0..N {
        forces.joint[i] += held.joint[i];
    }
    for i in 0..6 {
        forces.wrench[i] += held.wrench[i];
    }
    let mut jb = [[0.0; N]; 6];
    M::platform_jacobian(params, &y.q, &mut jb);
    let tau = generalized_forces(&jb, &forces.joint, &forces.wrench);
    let at: [(f64, f64); R] = std::array::from_fn(|i| scenario.road[i].height_and_rate(t));
    let (road, road_rate) = (at.map(|h| h.0), at.map(|h| h.1));
    let (constrained, prescribed_forces) = constrained_hybrid_dynamics_in::<M, N, R, F>(
        workspace,
        params,
        &y.q,
        &y.qd,
        &tau,
        &road,
        &road_rate,
        constraints,
        stabilization,
        &prescribed,
    )?;
    Ok((constrained, prescribed_forces, y))
}

/// Puts the prescribed coordinates of `y` on their trajectories at `t`; their accelerations.
fn enforce<const N: usize>(
    prescribed: &[Option<Trajectory>; N],
    t: f64,
    y: &mut State<N>,
) -> [Option<f64>; N] {
    std::array::from_fn(|i| {
        prescribed[i].as_ref().map(|tr| {
            let (q, qd, qdd) = tr.eval(t);
            (y.q[i], y.qd[i]) = (q, qd);
            qdd
        })
    })
}

/// Why a step of a constrained run failed: the dynamics, or a controller evaluated at every
/// stage.
#[derive(Debug)]
enum StepError {
    Sim(SimError),
    Controller(String),
}

impl From<StepFailure> for StepError {
    fn from(failure: StepFailure) -> Self {
        StepError::Sim(SimError::from(failure))
    }
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::Sim(e) => write!(f, "{e}"),
            StepError::Controller(e) => f.write_str(e),
        }
    }
}

/// The initial state and the forces that hold it: `q` and the rates as the scenario gives them
/// (the prescribed coordinates where their trajectories start); for a static equilibrium, the
/// platform's six coordinates balanced and every other coordinate held where `q` puts it, with
/// the joint forces that hold the arms against gravity and the constraints
/// ([`constrained_static_equilibrium`]); those forces are zero for an explicit start. The
/// constraints are placed at the returned state.
fn initial_state<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    params: &M::Params,
    scenario: &Resolved<N, R>,
) -> Result<(State<N>, Applied<N>, Vec<Constraint>)> {
    let mut state = State {
        q: scenario.q,
        qd: [0.0; N],
    };
    for (i, trajectory) in scenario.prescribed.iter().enumerate() {
        if let Some(tr) = trajectory {
            state.q[i] = tr.eval(0.0).0;
        }
    }
    let mut holding = Applied::NONE;
    if let Start::StaticEquilibrium { on_road } = scenario.start {
        let road = if on_road {
            scenario.road.clone().map(|r| r.height_and_rate(0.0).0)
        } else {
            [0.0; R]
        };
        let free: [bool; N] =
            std::array::from_fn(|i| i < 6.min(N) && scenario.prescribed[i].is_none());
        let constraints = placed::<M, N, R, F>(params, &state.q, scenario);
        let forces = applied::<N>(&scenario.forces, 0.0);
        let rest = constrained_static_equilibrium::<M, N, R, F>(
            params,
            &state,
            &free,
            &road,
            &forces,
            &constraints,
        )
        .context("the initial static equilibrium (the platform balanced, the arms held)")?;
        state = rest.state;
        holding.joint = std::array::from_fn(|i| {
            if scenario.prescribed[i].is_some() {
                0.0
            } else {
                rest.holding[i]
            }
        });
    }
    state.qd = scenario.qd;
    let constraints = placed::<M, N, R, F>(params, &state.q, scenario);
    Ok((state, holding, constraints))
}

/// Each constraint alone, then all of them, must have independent rows at the initial state
/// (`Jc H⁻¹ Jcᵀ` invertible), or the run could not solve for their forces: a point constraint
/// whose frames cannot move apart in some direction, an arm at a singularity, two constraints
/// that hold the same thing. The error names the constraint and where it is written.
fn check_rank<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    params: &M::Params,
    state: &State<N>,
    scenario: &Resolved<N, R>,
    constraints: &[Constraint],
) -> Result<()> {
    let road = scenario.road.clone().map(|r| r.height_and_rate(0.0));
    let prescribed: [Option<f64>; N] =
        std::array::from_fn(|i| scenario.prescribed[i].as_ref().map(|tr| tr.eval(0.0).2));
    let singular = |subset: &[Constraint]| {
        constrained_hybrid_dynamics::<M, N, R, F>(
            params,
            &state.q,
            &state.qd,
            &[0.0; N],
            &road.map(|h| h.0),
            &road.map(|h| h.1),
            subset,
            generated::runtime::Stabilization::NONE,
            &prescribed,
        )
        .err()
        .filter(|e| *e == ConstraintError::SingularConstraints)
        .is_some()
    };
    for (spec, constraint) in scenario.constraints.iter().zip(constraints) {
        if singular(std::slice::from_ref(constraint)) {
            bail!(
                "{}: constraint `{}`: its rows are not independent at the initial state (Jc H⁻¹ Jcᵀ is singular): its frames cannot move relative to each other in every direction it holds (an arm stretched to a singularity, or frames whose bodies do not move apart)",
                spec.location,
                spec.name
            );
        }
    }
    if singular(constraints) {
        let names: Vec<String> = scenario
            .constraints
            .iter()
            .map(|c| format!("`{}` ({})", c.name, c.location))
            .collect();
        bail!(
            "constraints {} hold the same motion twice: together their rows are not independent at the initial state (Jc H⁻¹ Jcᵀ is singular)",
            names.join(", ")
        );
    }
    Ok(())
}

/// What the projection onto the constraints changed of the scenario's initial rates, as a
/// warning (the rates must satisfy the constraints, and silently changed ones would surprise).
fn changed_rates<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    given: &[f64; N],
    kept: &[f64; N],
    scenario: &Resolved<N, R>,
) -> Option<String> {
    let changed: Vec<String> = M::COORDINATES
        .iter()
        .zip(given.iter().zip(kept))
        .filter(|(_, (g, k))| (*g - *k).abs() > 1e-9 * (1.0 + g.abs()))
        .map(|(name, (g, k))| format!("{name} {g} -> {k:.6}"))
        .collect();
    if changed.is_empty() {
        return None;
    }
    let names: Vec<&str> = scenario
        .constraints
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    Some(format!(
        "the initial rates violate the constraints ({}); the run starts from the nearest rates that keep them: {}",
        names.join(", "),
        changed.join(", ")
    ))
}

/// The scenario's constraints, placed as the frames are at `q`.
fn placed<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    params: &M::Params,
    q: &[f64; N],
    scenario: &Resolved<N, R>,
) -> Vec<Constraint> {
    let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
    M::frame_poses(params, q, &mut position, &mut rotation);
    scenario
        .constraints
        .iter()
        .map(|c| match c.kind {
            ConstraintKind::Weld => Constraint::weld_as_placed(c.a, c.b, &position, &rotation),
            ConstraintKind::Point => Constraint::point_as_placed(c.a, c.b, &position, &rotation),
        })
        .collect()
}

/// The CSV columns of a constrained run: those of an unconstrained one (the prescribed
/// coordinates' forces included), then per constraint its wrench on frame `b` and the squeeze,
/// and the constraint errors; the controller's columns follow.
fn columns<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    scenario: &Resolved<N, R>,
) -> Vec<String> {
    let mut columns = vec!["t".to_string()];
    columns.extend(M::COORDINATES.iter().map(|c| c.to_string()));
    columns.extend(M::COORDINATES.iter().map(|c| format!("{c}_rate")));
    columns.extend(
        (0..N)
            .filter(|&i| scenario.prescribed[i].is_some())
            .map(|i| format!("tau_{}", M::COORDINATES[i])),
    );
    for frame in M::FRAME_NAMES {
        columns.extend(["x", "y", "z"].map(|axis| format!("{frame}_{axis}")));
    }
    columns.extend(M::CORNER_NAMES.iter().map(|c| format!("load_{c}")));
    for c in &scenario.constraints {
        columns.extend(
            ["fx", "fy", "fz", "tx", "ty", "tz", "squeeze"].map(|x| format!("{}_{x}", c.name)),
        );
    }
    columns.extend(["constraint_error_position", "constraint_error_rotation"].map(String::from));
    columns
}
