//! Running a scenario on a generated model: the initial state, the integration, the samples.

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use generated::runtime::{Applied, Simulator, State, static_equilibrium};
use generated::{Dynamics, Kinematics, ModelVisitor, Parameters};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::scenario::{Load, Resolved, Scenario, Start};

/// The outcome of a run: a table of samples and what it took.
#[derive(Clone, Debug)]
pub struct Report {
    /// Column names: `t`, every coordinate, every `<coordinate>_rate`, `tau_<coordinate>` for
    /// every prescribed coordinate (the generalized force it needs), `<frame>_x`, `_y`, `_z` for
    /// every named frame (its origin, inertial frame), then `load_<corner>` for every corner
    /// (the wheel's normal load).
    pub columns: Vec<String>,
    /// One row per `stride`-th output sample (every sample of a run of at most
    /// [`KEPT_ROWS`]); the CSV a run streams has every one.
    pub rows: Vec<Vec<f64>>,
    /// How many samples each row of `rows` stands for.
    pub stride: usize,
    /// What the run noticed and the user must know: a wheel load that reached zero (the wheel
    /// left the ground), with the corner and the time.
    pub warnings: Vec<String>,
    /// The initial coordinates (the static equilibrium when the scenario asks for one).
    pub initial: Vec<f64>,
    /// Accepted integrator steps.
    pub steps: usize,
    /// Wall time of the integration.
    pub wall: Duration,
}

impl Report {
    /// The column named `name`, or an error naming the columns there are.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| anyhow!("no column `{name}` in {:?}", self.columns))?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }

    /// The CSV text of the rows held: a header line, then one line per row at full precision.
    pub fn csv(&self) -> String {
        let mut out = self.columns.join(",");
        out.push('\n');
        for row in &self.rows {
            out.push_str(&csv_line(row));
        }
        out
    }
}

/// The most rows a [`Report`] holds (for the figures and the summary); a longer run keeps every
/// k-th sample in memory and streams all of them to its CSV.
pub const KEPT_ROWS: usize = 100_000;

/// One CSV line of a row, at full precision.
pub(crate) fn csv_line(row: &[f64]) -> String {
    let fields: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
    fields.join(",") + "\n"
}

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
            M::Params::NAMES,
            &|name| M::Params::default().get(name),
            &M::FRAME_NAMES,
            &self.base,
        )?;
        if !resolved.constraints.is_empty() {
            return crate::constrained::simulate::<M, N, R, F>(&resolved, self.csv);
        }
        simulate::<M, N, R, F>(&resolved, self.progress, self.csv)
    }
}

/// The applied forces of the scenario at time `t`.
pub(crate) fn applied<const N: usize>(forces: &[crate::scenario::Force], t: f64) -> Applied<N> {
    let mut out = Applied::NONE;
    for f in forces.iter().filter(|f| f.start <= t && t < f.end) {
        match f.load {
            Load::Coordinate { index, value } => out.joint[index] += value,
            Load::Platform(w) => {
                for (o, x) in out.wrench.iter_mut().zip(w) {
                    *o += x;
                }
            }
        }
    }
    out
}

/// Every CSV column named once. Columns are named from the model's names (`<coordinate>`,
/// `<coordinate>_rate`, `tau_<coordinate>`, `<frame>_x`, `load_<corner>`, `<constraint>_fx`),
/// and names the model validator accepts can spell one column twice (a coordinate `tau_t0` beside
/// the torque of a prescribed `t0`, a coordinate named `t`): the run is refused before anything is
/// written, rather than writing a CSV that no reader can take apart.
pub fn unique_columns(columns: &[String]) -> Result<()> {
    for (i, column) in columns.iter().enumerate() {
        if let Some(j) = columns[..i].iter().position(|c| c == column) {
            anyhow::bail!(
                "the CSV would have two columns `{column}` (columns {} and {}): the columns are named `t`, `<coordinate>`, `<coordinate>_rate`, `tau_<coordinate>`, `<frame>_x|y|z`, `load_<corner>` and `<constraint>_fx...`, and the model's names spell this one twice; rename a coordinate, frame, corner or constraint",
                j + 1,
                i + 1
            );
        }
    }
    Ok(())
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
    let mut sim = Simulator::<M, _, N, R>::new(
        params,
        scenario.prescribed.clone(),
        scenario.road.clone(),
        move |t, _: &State<N>| applied::<N>(&forces, t),
    );
    let initial = initial_state(&mut sim, scenario)?;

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
    columns.extend(M::CORNER_NAMES.iter().map(|c| format!("load_{c}")));
    unique_columns(&columns)?;
    let (params, road) = (sim.params.clone(), scenario.road.clone());
    let mut lifted: [Option<f64>; R] = [None; R];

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
        .run(
            scenario.integrator,
            0.0,
            initial,
            scenario.duration,
            scenario.interval,
            |sample| {
                let mut row = Vec::with_capacity(1 + 2 * N + prescribed.len());
                row.push(sample.t);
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
                let at_t = road.clone().map(|r| r.height_and_rate(sample.t));
                let (heights, rates) = (at_t.map(|h| h.0), at_t.map(|h| h.1));
                let mut loads = [0.0; R];
                M::wheel_loads(&params, q, qd, &heights, &rates, &mut loads);
                row.extend(loads);
                for (first, load) in lifted.iter_mut().zip(loads) {
                    if load <= 0.0 && first.is_none() {
                        *first = Some(sample.t);
                    }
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
            },
        )
        .map_err(|e| anyhow!("the simulation stopped: {e}"))?;
    bar.finish_and_clear();
    written.context("writing the CSV")?;
    let warnings = lifted
        .iter()
        .zip(M::CORNER_NAMES)
        .filter_map(|(t, corner)| {
            t.map(|t| format!("the wheel load at corner `{corner}` reached zero by t = {t} s (the first output sample where it is not positive): the wheel has left the ground, and the linear spring model pulls it back down, which a real wheel cannot do"))
        })
        .collect();
    if let Some(out) = csv.as_mut() {
        out.flush().context("writing the CSV")?;
    }
    Ok(Report {
        columns,
        rows,
        stride,
        warnings,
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
        let free: [bool; N] = std::array::from_fn(|i| scenario.prescribed[i].is_none());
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

/// A table of named columns read from a CSV file (a header line of names, then rows of
/// numbers): a reference run to compare a report with.
#[derive(Clone, Debug)]
pub struct Table {
    /// Column names, from the header line.
    pub columns: Vec<String>,
    /// The rows, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads the reference CSV file at `path`; an error names the file, and the line and field
    /// of what is wrong (see [`Table::parse`]).
    pub fn load(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the reference {}", path.display()))?;
        Table::parse(&text).with_context(|| format!("in the reference {}", path.display()))
    }

    /// Parses the CSV text of a reference run: a header of distinct names with `t` among them,
    /// then at least two rows of as many finite numbers, their times strictly increasing (a
    /// reference is compared by interpolation in time, which needs all of it).
    pub fn parse(text: &str) -> Result<Table> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| anyhow!("the file is empty"))?;
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if let Err(e) = unique_columns(&columns) {
            anyhow::bail!("line 1: {e}");
        }
        let time = columns
            .iter()
            .position(|c| c == "t")
            .ok_or_else(|| anyhow!("line 1: the header has no column `t` (time)"))?;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for (index, line) in lines {
            let row = line
                .split(',')
                .enumerate()
                .map(|(k, field)| match field.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    Ok(_) => Err(anyhow!(
                        "line {}, field {}: `{}` is not a finite number",
                        index + 1,
                        k + 1,
                        field.trim()
                    )),
                    Err(_) => Err(anyhow!(
                        "line {}, field {}: `{field}` is not a number",
                        index + 1,
                        k + 1
                    )),
                })
                .collect::<Result<Vec<f64>>>()?;
            if row.len() != columns.len() {
                anyhow::bail!(
                    "line {} has {} fields, the header {}",
                    index + 1,
                    row.len(),
                    columns.len()
                );
            }
            if let Some(last) = rows.last()
                && row[time] <= last[time]
            {
                anyhow::bail!(
                    "line {}: the time {} does not come after the time before it, {}: a reference's times must increase",
                    index + 1,
                    row[time],
                    last[time]
                );
            }
            rows.push(row);
        }
        if rows.len() < 2 {
            anyhow::bail!(
                "the reference has {} rows of numbers; a curve to compare with needs at least 2",
                rows.len()
            );
        }
        Ok(Table { columns, rows })
    }

    /// The column named `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// What the time-series figures are drawn from: the run, and the reference it is compared with.
struct Curves<'a> {
    report: &'a Report,
    t: Vec<f64>,
    reference: Option<(&'a Table, Vec<f64>)>,
    /// The columns that the reference had too, as they are found.
    compared: std::cell::RefCell<Vec<String>>,
}

impl<'a> Curves<'a> {
    fn new(report: &'a Report, reference: Option<&'a Table>) -> Result<Self> {
        let reference = match reference {
            Some(table) => {
                // Table::parse refuses a reference without one.
                let t = table.column("t").unwrap_or_default();
                Some((table, t))
            }
            None => None,
        };
        Ok(Curves {
            report,
            t: report.column("t")?,
            reference,
            compared: Default::default(),
        })
    }

    /// Our column `name` against time, its values mapped by `f`, labelled `label`.
    fn ours<'l>(
        &self,
        name: &str,
        label: &'l str,
        f: fn(f64) -> f64,
    ) -> Result<crate::plot::Series<'l>> {
        let values = self.report.column(name)?;
        Ok(crate::plot::Series {
            label,
            points: self
                .t
                .iter()
                .copied()
                .zip(values.into_iter().map(f))
                .collect(),
        })
    }

    /// The reference's column `name` against its time, mapped and labelled as [`Curves::ours`].
    fn reference<'l>(
        &self,
        name: &str,
        label: &'l str,
        f: fn(f64) -> f64,
    ) -> Option<crate::plot::Series<'l>> {
        let (table, t) = self.reference.as_ref()?;
        let values = table.column(name)?;
        self.compared.borrow_mut().push(name.to_string());
        Some(crate::plot::Series {
            label,
            points: t.iter().copied().zip(values.into_iter().map(f)).collect(),
        })
    }

    /// One figure of the columns `names` (labelled `labels`) against time, at `path`.
    fn plot(
        &self,
        path: &Path,
        title: &str,
        unit: &str,
        names: &[&str],
        labels: &[&str],
        f: fn(f64) -> f64,
    ) -> Result<()> {
        let mut ours = Vec::new();
        let mut reference = Vec::new();
        for (name, label) in names.iter().zip(labels) {
            ours.push(self.ours(name, label, f)?);
            reference.extend(self.reference(name, label, f));
        }
        crate::plot::line_plot_against(path, title, "time (s)", unit, &ours, &reference)
    }
}

/// Every column of the run whose name starts with `prefix`, against time, in one figure at
/// `path` (labelled without the prefix); `None` when there is no such column.
fn plot_prefixed(
    curves: &Curves,
    prefix: &str,
    path: &Path,
    title: &str,
    unit: &str,
) -> Result<Option<PathBuf>> {
    let names: Vec<&str> = curves
        .report
        .columns
        .iter()
        .map(String::as_str)
        .filter(|c| c.starts_with(prefix))
        .collect();
    if names.is_empty() {
        return Ok(None);
    }
    let labels: Vec<&str> = names.iter().map(|c| c.trim_start_matches(prefix)).collect();
    curves.plot(path, title, unit, &names, &labels, |v| v)?;
    Ok(Some(path.to_path_buf()))
}

/// The figures of a run, and the columns compared with a reference.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The columns the reference had too and that were drawn against it.
    pub compared: Vec<String>,
}

/// Draws the paper's figures into `out`: the platform's height and each Euler angle against
/// time (Figs 4-6: pitch, roll, z), the forces of the prescribed coordinates, the paths of the
/// named frames (side view) and the wheel loads. With a `reference` table, every time series
/// whose column the reference has too is drawn against it, with the difference below.
pub fn plot_report(
    report: &Report,
    model: &codegen::Model,
    out: &Path,
    reference: Option<&Table>,
) -> Result<Figures> {
    use crate::plot::{Series, line_plot};
    let curves = Curves::new(report, reference)?;
    let mut written = Vec::new();
    if let Some(platform) = &model.platform {
        let names = &platform.coordinate_names;
        let path = out.join(format!("{}.png", names[2]));
        let title = format!("Platform height {}", names[2]);
        curves.plot(
            &path,
            &title,
            "height (m)",
            &[&names[2]],
            &[&names[2]],
            |v| v,
        )?;
        written.push(path);
        for name in &names[3..] {
            let path = out.join(format!("{name}.png"));
            let unit = format!("{name} (deg)");
            let title = format!("Platform {name}");
            curves.plot(&path, &title, &unit, &[name], &[name], f64::to_degrees)?;
            written.push(path);
        }
    }
    let prefixed = [
        (
            "tau_",
            "joint_torques.png",
            "Generalized forces of the prescribed coordinates",
            "torque (N m) or force (N)",
        ),
        (
            "load_",
            "wheel_loads.png",
            "Wheel loads (spring-damper force along the vertical)",
            "load (N)",
        ),
    ];
    for (prefix, file, title, unit) in prefixed {
        if let Some(path) = plot_prefixed(&curves, prefix, &out.join(file), title, unit)? {
            written.push(path);
        }
    }
    let t = &curves.t;
    let frames: Vec<&str> = report
        .columns
        .iter()
        .filter_map(|c| c.strip_suffix("_x"))
        .filter(|f| report.columns.iter().any(|c| *c == format!("{f}_z")))
        .filter(|f| model.frames.iter().any(|m| m.name == *f))
        .collect();
    if !frames.is_empty() {
        let mut series = Vec::new();
        for f in &frames {
            let x = report.column(&format!("{f}_x"))?;
            let z = report.column(&format!("{f}_z"))?;
            series.push(Series {
                label: f,
                points: x.into_iter().zip(z).collect(),
            });
        }
        let path = out.join("frame_paths.png");
        line_plot(
            &path,
            "Paths of the named frames, side view",
            "x (m)",
            "z (m)",
            &series,
        )?;
        written.push(path);
    }
    if report.columns.iter().any(|c| c == "path_x") {
        written.extend(plot_carry(report, model, t, out)?);
    }
    Ok(Figures {
        files: written,
        compared: curves.compared.into_inner(),
    })
}

/// The figures of a carry run (crate::carry): the platform's path in the plane against the
/// reference, the object's position and orientation errors, and each constraint's squeeze
/// against its command.
fn plot_carry(
    report: &Report,
    model: &codegen::Model,
    t: &[f64],
    out: &Path,
) -> Result<Vec<PathBuf>> {
    use crate::plot::{Series, line_plot};
    let mut written = Vec::new();
    let names = match &model.platform {
        Some(p) => [p.coordinate_names[0].clone(), p.coordinate_names[1].clone()],
        None => ["x".to_string(), "y".to_string()],
    };
    let plane = |x: &str, y: &str| -> Result<Vec<(f64, f64)>> {
        Ok(report
            .column(x)?
            .into_iter()
            .zip(report.column(y)?)
            .collect())
    };
    let path = out.join("platform_path.png");
    line_plot(
        &path,
        "Platform path in the plane",
        "x (m)",
        "y (m)",
        &[
            Series {
                label: "reference",
                points: plane("path_x", "path_y")?,
            },
            Series {
                label: "platform",
                points: plane(&names[0], &names[1])?,
            },
        ],
    )?;
    written.push(path);
    let millimetres = |name: &str| -> Result<Vec<(f64, f64)>> {
        Ok(t.iter()
            .copied()
            .zip(report.column(name)?.into_iter().map(|x| 1e3 * x))
            .collect())
    };
    let path = out.join("object_error.png");
    line_plot(
        &path,
        "Object position error (target minus actual) and orientation error",
        "time (s)",
        "error (mm, mrad)",
        &[
            Series {
                label: "x (mm)",
                points: millimetres("object_error_x")?,
            },
            Series {
                label: "y (mm)",
                points: millimetres("object_error_y")?,
            },
            Series {
                label: "z (mm)",
                points: millimetres("object_error_z")?,
            },
            Series {
                label: "angle (mrad)",
                points: millimetres("object_error_angle")?,
            },
        ],
    )?;
    written.push(path);
    let command = report.column("squeeze_command")?;
    for squeeze in report.columns.iter().filter(|c| c.ends_with("_squeeze")) {
        let path = out.join(format!("{squeeze}.png"));
        line_plot(
            &path,
            "Squeeze (internal force between the hands) and its command",
            "time (s)",
            "force (N)",
            &[
                Series {
                    label: "command",
                    points: t.iter().copied().zip(command.iter().copied()).collect(),
                },
                Series {
                    label: squeeze,
                    points: t.iter().copied().zip(report.column(squeeze)?).collect(),
                },
            ],
        )?;
        written.push(path);
    }
    Ok(written)
}
