//! The scenario file: what to simulate on a model (TOML, beside the model in `models/`).
//!
//! Parsing gives a [`Scenario`] that still names coordinates, corners and parameters as text;
//! [`Scenario::resolve`] checks those names against a compiled model and builds the runtime's
//! types. Every error names the file, line and column.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use codegen::diagnostic::SourceError;
use generated::runtime::{ConstraintKind, Integrator, Road, Stabilization, Trajectory};
use serde::Deserialize;
use toml::Spanned;

/// An error in a scenario file.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read the scenario file: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a valid scenario: where, and what is wrong.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Invalid(Box<SourceError>),
}

/// A parsed scenario.
#[derive(Debug)]
pub struct Scenario {
    path: String,
    text: String,
    raw: RawScenario,
}

/// How the run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// The state is given: `q` and `qd` as listed, zero elsewhere.
    Explicit,
    /// The free coordinates at static equilibrium (with `q` as the initial guess), then the
    /// listed rates. `on_road`: balanced on the scenario's road at t = 0 rather than on flat
    /// ground.
    StaticEquilibrium {
        /// Balance on the road at t = 0 instead of flat ground.
        on_road: bool,
    },
}

/// A constant applied force during a time window.
#[derive(Clone, Debug, PartialEq)]
pub struct Force {
    /// Start of the window, s.
    pub start: f64,
    /// End of the window, s.
    pub end: f64,
    /// What is applied.
    pub load: Load,
}

/// The load of a [`Force`].
#[derive(Clone, Debug, PartialEq)]
pub enum Load {
    /// A generalized force on coordinate `index`.
    Coordinate {
        /// The coordinate.
        index: usize,
        /// The force or torque.
        value: f64,
    },
    /// A wrench on the platform at its CM, inertial frame: `[F; τ]`.
    Platform([f64; 6]),
}

/// A scenario resolved against a model with `N` coordinates and `R` corners.
#[derive(Clone, Debug)]
pub struct Resolved<const N: usize, const R: usize> {
    /// Simulated time, s.
    pub duration: f64,
    /// Time between output samples, s.
    pub interval: f64,
    /// The integrator.
    pub integrator: Integrator,
    /// How the run starts.
    pub start: Start,
    /// Initial coordinates (or the equilibrium guess).
    pub q: [f64; N],
    /// Initial rates.
    pub qd: [f64; N],
    /// Parameter overrides, by name.
    pub parameters: Vec<(String, f64)>,
    /// Road per corner.
    pub road: [Road; R],
    /// Trajectory per prescribed coordinate.
    pub prescribed: [Option<Trajectory>; N],
    /// Applied forces.
    pub forces: Vec<Force>,
    /// Constraints between named frames, kept from the initial state on.
    pub constraints: Vec<ConstraintSpec>,
    /// The controller that closes the loop, if any.
    pub controller: Option<crate::carry::CarrySpec>,
}

/// A `[[constraint]]` of a scenario, its frames resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintSpec {
    /// Name, for the CSV columns `<name>_fx` ... `<name>_tz` and `<name>_squeeze`.
    pub name: String,
    /// Weld or point.
    pub kind: ConstraintKind,
    /// Index of frame `a` in the model's frames.
    pub a: usize,
    /// Index of frame `b`.
    pub b: usize,
    /// Baumgarte stabilization.
    pub stabilization: Stabilization,
    /// Where the constraint is written, `file:line:column`, for what the run finds wrong
    /// with it.
    pub location: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    model: Spanned<String>,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    duration: Spanned<f64>,
    output_interval: Spanned<f64>,
    integrator: Spanned<RawIntegrator>,
    initial: RawInitial,
    #[serde(default)]
    parameters: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    road: BTreeMap<Spanned<String>, Spanned<RawRoad>>,
    #[serde(default)]
    prescribed: BTreeMap<Spanned<String>, Spanned<RawTrajectory>>,
    #[serde(default, rename = "force")]
    forces: Vec<Spanned<RawForce>>,
    #[serde(default, rename = "constraint")]
    constraints: Vec<RawConstraint>,
    #[serde(default)]
    controller: Option<Spanned<crate::carry::CarrySpec>>,
}

/// A `[[constraint]]` table: frames `a` and `b` held together from the initial state on.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraint {
    name: Spanned<String>,
    kind: Spanned<String>,
    a: Spanned<String>,
    b: Spanned<String>,
    #[serde(default)]
    stabilization: Option<Spanned<RawStabilization>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStabilization {
    frequency: f64,
    damping_ratio: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum RawIntegrator {
    Rk4 { step: f64 },
    Adaptive { tolerance: f64, max_step: f64 },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    kind: Spanned<String>,
    #[serde(default)]
    road: Option<Spanned<String>>,
    #[serde(default)]
    q: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    rates: BTreeMap<Spanned<String>, Spanned<f64>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum RawRoad {
    Flat,
    Sinusoid {
        amplitude: f64,
        wavelength: f64,
        speed: f64,
        #[serde(default)]
        offset: f64,
    },
    Step {
        time: f64,
        height: f64,
    },
    Bump {
        start: f64,
        duration: f64,
        height: f64,
    },
    Table {
        file: String,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum RawTrajectory {
    Constant {
        value: f64,
    },
    Sinusoid {
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        offset: f64,
        #[serde(default)]
        phase: f64,
    },
    Quintic {
        start: f64,
        end: f64,
        from: f64,
        to: f64,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawForce {
    #[serde(default)]
    coordinate: Option<String>,
    #[serde(default)]
    value: Option<f64>,
    #[serde(default)]
    platform_force: Option<Vec<f64>>,
    #[serde(default)]
    platform_torque: Option<Vec<f64>>,
    #[serde(default)]
    start: Option<f64>,
    #[serde(default)]
    end: Option<f64>,
}

impl Scenario {
    /// Reads and parses a scenario file.
    pub fn load(path: &Path, display: &str) -> Result<Scenario, ScenarioError> {
        let text = codegen::model::read_source(path, display).map_err(|e| match e {
            codegen::ModelError::Read { source, .. } => ScenarioError::Read {
                path: display.to_string(),
                source,
            },
            codegen::ModelError::Invalid(located) => ScenarioError::Invalid(located),
        })?;
        Scenario::parse(text, display)
    }

    /// Parses scenario text; `path` labels errors and anchors relative table files.
    pub fn parse(text: String, path: &str) -> Result<Scenario, ScenarioError> {
        let raw: RawScenario = match toml::from_str(&text) {
            Ok(raw) => raw,
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                return Err(locate(
                    &text,
                    path,
                    span,
                    e.message().trim_end().to_string(),
                ));
            }
        };
        if let Some((span, value)) = codegen::diagnostic::first_non_finite(&text) {
            return Err(locate(
                &text,
                path,
                span,
                format!(
                    "`{value}` is not a finite number; every number of a scenario must be finite"
                ),
            ));
        }
        if let Some((span, message)) = codegen::diagnostic::first_out_of_range(&text) {
            return Err(locate(&text, path, span, message));
        }
        Ok(Scenario {
            path: path.to_string(),
            text,
            raw,
        })
    }

    /// The model the scenario is written for.
    pub fn model(&self) -> &str {
        self.raw.model.get_ref()
    }

    fn error(&self, span: Range<usize>, message: impl Into<String>) -> ScenarioError {
        locate(&self.text, &self.path, span, message.into())
    }

    /// An unknown name, with the nearest known one as a hint.
    fn unknown(
        &self,
        span: Range<usize>,
        message: String,
        name: &str,
        known: &[&str],
    ) -> ScenarioError {
        let error = SourceError::new(&self.text, &self.path, span, message);
        match codegen::diagnostic::nearest(name, known.iter().copied()) {
            Some(best) => {
                ScenarioError::Invalid(Box::new(error.with_help(format!("did you mean `{best}`?"))))
            }
            None => ScenarioError::Invalid(Box::new(error)),
        }
    }

    /// Checks every name against the model's and builds the runtime's types; `defaults` gives
    /// the model's value of each parameter, `base` is the folder relative table files are read
    /// from.
    pub fn resolve<const N: usize, const R: usize>(
        &self,
        coordinates: &[&str; N],
        corners: &[&str; R],
        parameters: &[&str],
        defaults: &dyn Fn(&str) -> Option<f64>,
        frames: &[&str],
        base: &Path,
    ) -> Result<Resolved<N, R>, ScenarioError> {
        let raw = &self.raw;
        let positive = |v: &Spanned<f64>, what: &str| {
            let x = *v.get_ref();
            if x > 0.0 && x.is_finite() {
                Ok(x)
            } else {
                Err(self.error(v.span(), format!("{what} must be positive, got {x}")))
            }
        };
        let duration = positive(&raw.duration, "duration")?;
        let interval = positive(&raw.output_interval, "output interval")?;
        let span = raw.integrator.span();
        let in_integrator = |x: f64, what: &str| positive(&Spanned::new(span.clone(), x), what);
        let integrator = match *raw.integrator.get_ref() {
            RawIntegrator::Rk4 { step } => Integrator::Rk4 {
                step: in_integrator(step, "the integrator's step")?,
            },
            RawIntegrator::Adaptive {
                tolerance,
                max_step,
            } => Integrator::Adaptive {
                tolerance: in_integrator(tolerance, "the integrator's tolerance")?,
                max_step: in_integrator(max_step, "the integrator's max_step")?,
            },
        };
        self.check_work(&integrator, duration, interval, span)?;
        let coordinate = |name: &Spanned<String>| {
            coordinates
                .iter()
                .position(|c| c == name.get_ref())
                .ok_or_else(|| {
                    self.unknown(
                        name.span(),
                        format!(
                            "the model has no coordinate `{}`; it has {}",
                            name.get_ref(),
                            coordinates.join(", ")
                        ),
                        name.get_ref(),
                        coordinates,
                    )
                })
        };
        let start = match raw.initial.kind.get_ref().as_str() {
            "explicit" => Start::Explicit,
            "static_equilibrium" => {
                let on_road = match raw
                    .initial
                    .road
                    .as_ref()
                    .map(|r| (r.get_ref().as_str(), r.span()))
                {
                    None | Some(("flat", _)) => false,
                    Some(("road", _)) => true,
                    Some((other, span)) => {
                        return Err(self.error(
                            span,
                            format!(
                                "unknown equilibrium road `{other}`, expected `flat` or `road`"
                            ),
                        ));
                    }
                };
                Start::StaticEquilibrium { on_road }
            }
            other => {
                return Err(self.error(
                    raw.initial.kind.span(),
                    format!("unknown initial state `{other}`, expected `explicit` or `static_equilibrium`"),
                ));
            }
        };
        let mut q = [0.0; N];
        for (name, value) in &raw.initial.q {
            q[coordinate(name)?] = *value.get_ref();
        }
        let mut qd = [0.0; N];
        for (name, value) in &raw.initial.rates {
            qd[coordinate(name)?] = *value.get_ref();
        }
        let overrides = self.overrides(parameters, defaults)?;
        let road = self.roads(corners, base)?;
        let mut prescribed: [Option<Trajectory>; N] = std::array::from_fn(|_| None);
        for (name, trajectory) in &raw.prescribed {
            prescribed[coordinate(name)?] = Some(self.trajectory(trajectory)?);
        }
        let mut forces = Vec::new();
        for force in &raw.forces {
            forces.push(self.force(force, &coordinate, duration)?);
        }
        let constraints = self.constraints(frames)?;
        if let (Some(first), Some((name, _))) = (constraints.first(), raw.prescribed.iter().next())
        {
            return Err(self.error(
                name.span(),
                format!(
                    "coordinate `{}` is prescribed, and a scenario with [[constraint]] tables (`{}`, {}) has no [prescribed] coordinates yet: let a controller drive it",
                    name.get_ref(),
                    first.name,
                    first.location
                ),
            ));
        }
        let controller = match &raw.controller {
            Some(c) => {
                c.get_ref()
                    .check()
                    .map_err(|message| self.error(c.span(), message))?;
                if constraints.is_empty() {
                    return Err(self.error(
                        c.span(),
                        "the `carry` controller needs the [[constraint]] that closes the loop between the two hands",
                    ));
                }
                Some(c.get_ref().clone())
            }
            None => None,
        };
        Ok(Resolved {
            duration,
            interval,
            integrator,
            start,
            q,
            qd,
            parameters: overrides,
            road,
            prescribed,
            forces,
            constraints,
            controller,
        })
    }

    /// Checks the constraints against the bodies of the model's frames: a constraint between
    /// two frames of one rigid body (the platform and the arms' mounts on it, or one link with
    /// everything fixed to it) holds nothing, and its rows are zero. Frame names the model does
    /// not have are left to [`Scenario::resolve`].
    pub fn check_against(&self, model: &codegen::Model) -> Result<(), ScenarioError> {
        use codegen::model::FrameBody;
        let body = |name: &str| {
            let frame = model.frames.iter().find(|f| f.name == name)?;
            Some(match frame.body {
                FrameBody::Platform | FrameBody::Mount(_) => None,
                FrameBody::Link { arm, joint } => Some((arm, joint)),
            })
        };
        for c in &self.raw.constraints {
            let (Some(a), Some(b)) = (body(c.a.get_ref()), body(c.b.get_ref())) else {
                continue;
            };
            if a == b {
                let what = match a {
                    None if model.platform.is_some() => {
                        "the platform (or an arm's mount on it)".to_string()
                    }
                    None => "the ground (the arms' fixed mounts)".to_string(),
                    Some((arm, joint)) => format!(
                        "the link of joint `{}` of arm `{}`",
                        model.arms[arm].joints[joint].name, model.arms[arm].name
                    ),
                };
                return Err(self.error(
                    c.name.span(),
                    format!(
                        "constraint `{}` joins frames `{}` and `{}`, which are both fixed to {what}: nothing moves between them, so it holds nothing",
                        c.name.get_ref(),
                        c.a.get_ref(),
                        c.b.get_ref()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The `[parameters]` overrides, each checked as the model file's values are: by the kind
    /// of value its name says (a mass positive, a friction not negative, ...), and an inertia
    /// matrix with an overridden entry positive semi-definite with the entries it keeps
    /// (`defaults` gives the model's value of each field).
    fn overrides(
        &self,
        parameters: &[&str],
        defaults: &dyn Fn(&str) -> Option<f64>,
    ) -> Result<Vec<(String, f64)>, ScenarioError> {
        let mut overrides: Vec<(String, f64)> = Vec::new();
        for (name, value) in &self.raw.parameters {
            if !parameters.contains(&name.get_ref().as_str()) {
                return Err(self.unknown(
                    name.span(),
                    format!("the model has no parameter `{}`", name.get_ref()),
                    name.get_ref(),
                    parameters,
                ));
            }
            let v = *value.get_ref();
            if let Some(rule) = codegen::params::value_problem(name.get_ref(), v) {
                return Err(self.error(
                    value.span(),
                    format!("parameter `{}` {rule}, got {v}", name.get_ref()),
                ));
            }
            overrides.push((name.get_ref().clone(), v));
        }
        let value_of = |field: &str| {
            overrides
                .iter()
                .find(|(n, _)| n == field)
                .map(|(_, v)| *v)
                .or_else(|| defaults(field))
        };
        for (name, value) in &self.raw.parameters {
            let Some((matrix, _, _)) = codegen::params::inertia_entry(name.get_ref()) else {
                continue;
            };
            let inertia = codegen::params::inertia_matrix(matrix, value_of);
            if let Some(problem @ codegen::model::InertiaProblem::NotPositive(_)) =
                codegen::model::inertia_problem(&inertia)
            {
                return Err(self.error(
                    value.span(),
                    format!(
                        "with `{}` = {}, `{matrix}`: {problem}",
                        name.get_ref(),
                        value.get_ref()
                    ),
                ));
            }
        }
        Ok(overrides)
    }

    /// The `[[constraint]]` tables, their frames checked against the model's.
    fn constraints(&self, frames: &[&str]) -> Result<Vec<ConstraintSpec>, ScenarioError> {
        let mut out: Vec<ConstraintSpec> = Vec::new();
        let mut rows = 0;
        for c in &self.raw.constraints {
            let name = c.name.get_ref().clone();
            if !codegen::model::is_snake_case(&name) {
                return Err(self.error(
                    c.name.span(),
                    format!("constraint name `{name}` must be snake_case"),
                ));
            }
            if out.iter().any(|o| o.name == name) {
                return Err(self.error(
                    c.name.span(),
                    format!("constraint name `{name}` is used twice"),
                ));
            }
            let kind = match c.kind.get_ref().as_str() {
                "weld" => ConstraintKind::Weld,
                "point" => ConstraintKind::Point,
                other => {
                    return Err(self.error(
                        c.kind.span(),
                        format!("unknown constraint kind `{other}`, expected `weld` or `point`"),
                    ));
                }
            };
            let frame = |f: &Spanned<String>| {
                frames.iter().position(|n| n == f.get_ref()).ok_or_else(|| {
                    self.unknown(
                        f.span(),
                        format!(
                            "the model has no frame `{}`; it has {}",
                            f.get_ref(),
                            if frames.is_empty() {
                                "none".to_string()
                            } else {
                                frames.join(", ")
                            }
                        ),
                        f.get_ref(),
                        frames,
                    )
                })
            };
            let (a, b) = (frame(&c.a)?, frame(&c.b)?);
            if a == b {
                return Err(self.error(c.b.span(), "a constraint joins two different frames"));
            }
            if let Some(twin) = out
                .iter()
                .find(|o| (o.a, o.b) == (a, b) || (o.a, o.b) == (b, a))
            {
                return Err(self.error(
                    c.name.span(),
                    format!(
                        "constraint `{name}` joins the frames that constraint `{}` ({}) joins already: its rows would be redundant",
                        twin.name, twin.location
                    ),
                ));
            }
            let stabilization = self.stabilization(c)?;
            if let Some(first) = out.first()
                && first.stabilization != stabilization
            {
                return Err(self.error(
                    c.stabilization.as_ref().map_or(c.name.span(), |s| s.span()),
                    format!(
                        "constraint `{name}` asks for another stabilization than constraint `{}` ({}): the runtime applies one to every constraint row, so give them all the same",
                        first.name, first.location
                    ),
                ));
            }
            rows += kind.rows();
            if rows > generated::runtime::MAX_ROWS {
                return Err(self.error(
                    c.name.span(),
                    format!(
                        "the constraints have more than {} rows in all (two welds)",
                        generated::runtime::MAX_ROWS
                    ),
                ));
            }
            let location = {
                let (line, column) =
                    codegen::diagnostic::line_column(&self.text, c.name.span().start);
                format!("{}:{line}:{column}", self.path)
            };
            out.push(ConstraintSpec {
                name,
                kind,
                a,
                b,
                stabilization,
                location,
            });
        }
        Ok(out)
    }

    /// A constraint's Baumgarte stabilization: 20 rad/s, critically damped, unless it says.
    fn stabilization(&self, c: &RawConstraint) -> Result<Stabilization, ScenarioError> {
        let Some(s) = &c.stabilization else {
            return Ok(Stabilization {
                frequency: 20.0,
                damping_ratio: 1.0,
            });
        };
        let v = s.get_ref();
        if !(v.frequency >= 0.0 && v.damping_ratio >= 0.0) {
            return Err(self.error(
                s.span(),
                "the stabilization's frequency and damping ratio must not be negative",
            ));
        }
        if v.frequency > MAX_STABILIZATION_FREQUENCY || v.damping_ratio > MAX_DAMPING_RATIO {
            return Err(self.error(
                s.span(),
                format!(
                    "the stabilization's frequency {} rad/s and damping ratio {} must be at most {MAX_STABILIZATION_FREQUENCY:e} rad/s and {MAX_DAMPING_RATIO}: stiffer terms make the run stiff without holding the constraint any better",
                    v.frequency, v.damping_ratio
                ),
            ));
        }
        Ok(Stabilization {
            frequency: v.frequency,
            damping_ratio: v.damping_ratio,
        })
    }

    /// Rejects a run whose integrator cannot meet what it is asked or whose work is unbounded
    /// in practice: a tolerance below what f64 arithmetic delivers, a step below the resolution
    /// of the time itself, more steps or output rows than a run can hold.
    fn check_work(
        &self,
        integrator: &Integrator,
        duration: f64,
        interval: f64,
        span: Range<usize>,
    ) -> Result<(), ScenarioError> {
        let raw = &self.raw;
        // Below a step of 1e-12 of the time, t + step rounds to a few bits of the step.
        let resolution = 1e-12 * duration.max(1.0);
        let step = match *integrator {
            Integrator::Rk4 { step } => step,
            Integrator::Adaptive {
                tolerance,
                max_step,
            } => {
                if tolerance < MIN_TOLERANCE {
                    return Err(self.error(
                        span,
                        format!("the integrator's tolerance {tolerance:e} is below what f64 arithmetic can deliver; use at least {MIN_TOLERANCE:e}"),
                    ));
                }
                max_step
            }
        };
        if step < resolution {
            return Err(self.error(
                span,
                format!("the integrator's step {step:e} s is below the resolution of the time over this run ({resolution:e} s): steps would not advance it"),
            ));
        }
        if let Integrator::Rk4 { step } = *integrator
            && duration / step > MAX_STEPS
        {
            return Err(self.error(
                span,
                format!("{duration} s in steps of {step} s is {:.1e} steps, more than a run takes ({MAX_STEPS:e}); use a longer step or a shorter duration", duration / step),
            ));
        }
        if duration / interval > MAX_ROWS {
            return Err(self.error(
                raw.output_interval.span(),
                format!("{duration} s at an output interval of {interval} s is {:.1e} rows, more than a run writes ({MAX_ROWS:e}); use a longer interval", duration / interval),
            ));
        }
        Ok(())
    }

    fn roads<const R: usize>(
        &self,
        corners: &[&str; R],
        base: &Path,
    ) -> Result<[Road; R], ScenarioError> {
        let roads = self.road_under(corners, base)?;
        Ok(std::array::from_fn(|i| roads[i].clone()))
    }

    /// The road under each of `corners` (the model's corner names, in order), flat where the
    /// scenario names none; `base` is where road tables are found.
    pub fn road_under(&self, corners: &[&str], base: &Path) -> Result<Vec<Road>, ScenarioError> {
        let mut road: Vec<Road> = vec![Road::Flat; corners.len()];
        for (name, raw) in &self.raw.road {
            let Some(i) = corners.iter().position(|c| c == name.get_ref()) else {
                return Err(self.unknown(
                    name.span(),
                    format!(
                        "the model has no corner `{}`; it has {}",
                        name.get_ref(),
                        corners.join(", ")
                    ),
                    name.get_ref(),
                    corners,
                ));
            };
            road[i] = match raw.get_ref().clone() {
                RawRoad::Flat => Road::Flat,
                RawRoad::Sinusoid {
                    amplitude,
                    wavelength,
                    speed,
                    offset,
                } => {
                    if wavelength <= 0.0 {
                        return Err(self.error(raw.span(), "the wavelength must be positive"));
                    }
                    Road::Sinusoid {
                        amplitude,
                        wavelength,
                        speed,
                        offset,
                    }
                }
                RawRoad::Step { time, height } => Road::Step { time, height },
                RawRoad::Bump {
                    start,
                    duration,
                    height,
                } => {
                    if duration <= 0.0 {
                        return Err(self.error(raw.span(), "the bump's duration must be positive"));
                    }
                    Road::Bump {
                        start,
                        duration,
                        height,
                    }
                }
                RawRoad::Table { file } => {
                    let (times, heights) = read_table(&base.join(&file))
                        .map_err(|m| self.error(raw.span(), format!("road table `{file}`: {m}")))?;
                    Road::Table { times, heights }
                }
            };
        }
        Ok(road)
    }

    fn trajectory(&self, raw: &Spanned<RawTrajectory>) -> Result<Trajectory, ScenarioError> {
        Ok(match raw.get_ref().clone() {
            RawTrajectory::Constant { value } => Trajectory::Constant(value),
            RawTrajectory::Sinusoid {
                amplitude,
                frequency,
                offset,
                phase,
            } => Trajectory::Sinusoid {
                offset,
                amplitude,
                frequency,
                phase,
            },
            RawTrajectory::Quintic {
                start,
                end,
                from,
                to,
            } => {
                if end <= start {
                    return Err(self.error(raw.span(), "a quintic's end must come after its start"));
                }
                Trajectory::Quintic {
                    start,
                    end,
                    from,
                    to,
                }
            }
        })
    }

    fn force(
        &self,
        raw: &Spanned<RawForce>,
        coordinate: &dyn Fn(&Spanned<String>) -> Result<usize, ScenarioError>,
        duration: f64,
    ) -> Result<Force, ScenarioError> {
        let f = raw.get_ref();
        let span = raw.span();
        let three = |v: &Option<Vec<f64>>, what: &str| -> Result<Option<[f64; 3]>, ScenarioError> {
            match v {
                None => Ok(None),
                Some(v) => <[f64; 3]>::try_from(v.as_slice()).map(Some).map_err(|_| {
                    self.error(
                        span.clone(),
                        format!("`{what}` must have 3 components (x, y, z), got {}", v.len()),
                    )
                }),
            }
        };
        let (platform_force, platform_torque) = (
            three(&f.platform_force, "platform_force")?,
            three(&f.platform_torque, "platform_torque")?,
        );
        let load = match (&f.coordinate, f.value, platform_force, platform_torque) {
            (Some(name), Some(value), None, None) => {
                let index = coordinate(&Spanned::new(span.clone(), name.clone()))?;
                Load::Coordinate { index, value }
            }
            (None, None, force, torque) if force.is_some() || torque.is_some() => {
                let (force, torque) = (force.unwrap_or_default(), torque.unwrap_or_default());
                Load::Platform([
                    force[0], force[1], force[2], torque[0], torque[1], torque[2],
                ])
            }
            _ => {
                return Err(self.error(
                    span,
                    "a force is either `coordinate` and `value`, or `platform_force` and/or `platform_torque`",
                ));
            }
        };
        let (start, end) = (f.start.unwrap_or(0.0), f.end.unwrap_or(duration));
        if end <= start {
            return Err(self.error(
                span,
                format!(
                    "a force's window must end after it starts: start = {start} s, end = {end} s"
                ),
            ));
        }
        Ok(Force { start, end, load })
    }
}

/// A CSV of `t,h` rows with a header line, times strictly increasing.
fn read_table(path: &Path) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let header = text.lines().next().unwrap_or_default();
    if header.split(',').any(|f| f.trim().parse::<f64>().is_ok()) {
        return Err(format!(
            "line 1 must be a header such as `t,h`, but it holds a number (`{}`)",
            header.trim()
        ));
    }
    let mut times = Vec::new();
    let mut heights = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let mut fields = line.split(',').map(|f| f.trim().parse::<f64>());
        match (fields.next(), fields.next(), fields.next()) {
            (Some(Ok(t)), Some(Ok(h)), None) if t.is_finite() && h.is_finite() => {
                if times.last().is_some_and(|&last| t <= last) {
                    return Err(format!("line {}: times must increase", n + 1));
                }
                times.push(t);
                heights.push(h);
            }
            _ => return Err(format!("line {}: expected two numbers `t,h`", n + 1)),
        }
    }
    if times.is_empty() {
        return Err("no rows after the header".into());
    }
    Ok((times, heights))
}

/// The highest Baumgarte frequency a constraint accepts, rad/s: the drift it corrects builds up
/// over an integrator step, so far above the motion's own frequencies nothing is gained.
const MAX_STABILIZATION_FREQUENCY: f64 = 1e4;
/// The highest Baumgarte damping ratio a constraint accepts.
const MAX_DAMPING_RATIO: f64 = 100.0;

/// The smallest adaptive tolerance a run accepts: a few units of f64's rounding error.
const MIN_TOLERANCE: f64 = 1e-14;
/// The most fixed steps a run takes.
const MAX_STEPS: f64 = 1e8;
/// The most output rows a run writes (streamed to its CSV; about a gigabyte for two_puma).
const MAX_ROWS: f64 = 1e7;

fn locate(text: &str, path: &str, span: Range<usize>, message: String) -> ScenarioError {
    ScenarioError::Invalid(Box::new(SourceError::new(text, path, span, message)))
}
