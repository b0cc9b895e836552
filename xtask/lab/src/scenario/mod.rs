//! The scenario file: what to simulate on a model (TOML, beside the model in `models/`).
//!
//! Parsing gives a [`Scenario`] that still names coordinates, corners and parameters as text;
//! [`Scenario::resolve`] checks those names against a compiled model and builds the runtime's
//! types. Every error names the file, line and column.

use std::ops::Range;
use std::path::Path;

use codegen::diagnostic::SourceError;
use generated::runtime::{ConstraintKind, Integrator, Road, Stabilization, Trajectory};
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
    pub controller: Option<crate::controllers::ControllerSpec>,
    /// Every corner's contact when the scenario overrides the model file's.
    pub contact: Option<generated::Contact>,
    /// When to warn about the stability margin.
    pub stability: Option<StabilityWarning>,
}

/// A scenario's `[stability]` table: warn when `measure`'s minimum over the support polygon's
/// edges falls below `threshold`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityWarning {
    /// Which measure.
    pub measure: Measure,
    /// Its threshold, in the measure's unit.
    pub threshold: f64,
}

/// A stability measure (see `generated::runtime::stability`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Force-angle, N rad.
    ForceAngle,
    /// Moment-height, rad/s².
    MomentHeight,
    /// The zero-moment point's distance to the nearest edge, m.
    ZmpMargin,
}

impl Measure {
    /// Its name in a scenario and in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Measure::ForceAngle => "force_angle",
            Measure::MomentHeight => "moment_height",
            Measure::ZmpMargin => "zmp_margin",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Measure::ForceAngle => "N rad",
            Measure::MomentHeight => "rad/s²",
            Measure::ZmpMargin => "m",
        }
    }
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

pub mod files;
mod parts;
mod raw;

use raw::*;

use crate::controllers::{ControllerSpec, Drives, Mismatch, kinds_driving};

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
    /// the model's value of each parameter, `corner_contact` each corner's contact as the model
    /// file has it, `base` is the folder relative table files are read from.
    #[allow(clippy::too_many_arguments)]
    pub fn resolve<const N: usize, const R: usize>(
        &self,
        coordinates: &[&str; N],
        corners: &[&str; R],
        corner_contact: &[generated::Contact; R],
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
        let controller = match &raw.controller {
            Some(c) => Some(self.controller(c, duration, &constraints)?),
            None => None,
        };
        let contact = self.contact()?;
        self.refuse_unilateral_constraints(contact, corners, corner_contact, &constraints)?;
        let stability = self.stability(corners.len())?;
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
            contact,
            stability,
        })
    }

    /// The `[controller]` table, checked: its values, its rate against the run's length, and
    /// what it drives against the scenario's constraints.
    fn controller(
        &self,
        table: &Spanned<ControllerSpec>,
        duration: f64,
        constraints: &[ConstraintSpec],
    ) -> Result<ControllerSpec, ScenarioError> {
        let (controller, span) = (table.get_ref(), table.span());
        let kind = controller.kind();
        controller
            .check()
            .map_err(|message| self.error(span.clone(), message))?;
        if let Some(rate) = controller.rate() {
            let ticks = duration * rate;
            if ticks > MAX_TICKS {
                return Err(self.error(
                    span,
                    format!(
                        "the controller's `rate` of {rate} Hz over {duration} s is {ticks:.1e} ticks, more than a run takes ({MAX_TICKS:e}): every tick stops the integrator; lower the rate"
                    ),
                ));
            }
        }
        let closed = !constraints.is_empty();
        match controller.drives() {
            Drives::ClosedChain if !closed => Err(self.error(
                span,
                format!(
                    "the `{kind}` controller drives {}: it needs the [[constraint]] tables that close its loops (the controllers that drive {}: {})",
                    Drives::ClosedChain.words(),
                    Drives::Tree.words(),
                    kinds_driving(Drives::Tree)
                ),
            )),
            Drives::Tree if closed => Err(self.error(
                span,
                format!(
                    "the `{kind}` controller drives {}: a scenario with [[constraint]] tables takes a controller that drives {}: {}",
                    Drives::Tree.words(),
                    Drives::ClosedChain.words(),
                    kinds_driving(Drives::ClosedChain)
                ),
            )),
            _ => Ok(controller.clone()),
        }
    }

    /// Refuses unilateral corners, the scenario's or the model file's, in a run with
    /// constraints: the constrained run has no event location, so they would run as linear.
    fn refuse_unilateral_constraints<const R: usize>(
        &self,
        contact: Option<generated::Contact>,
        corners: &[&str; R],
        corner_contact: &[generated::Contact; R],
        constraints: &[ConstraintSpec],
    ) -> Result<(), ScenarioError> {
        let Some(first) = constraints.first() else {
            return Ok(());
        };
        let unsupported = "are not supported yet: the constrained run has no event location";
        match (contact, &self.raw.contact) {
            (Some(generated::Contact::Unilateral), Some(written)) => Err(self.error(
                written.span(),
                format!(
                    "unilateral corners in a run with constraints (`{}`, {}) {unsupported}",
                    first.name, first.location
                ),
            )),
            (None, _) => {
                let unilateral: Vec<String> = corners
                    .iter()
                    .zip(corner_contact)
                    .filter(|(_, c)| **c == generated::Contact::Unilateral)
                    .map(|(name, _)| format!("`{name}`"))
                    .collect();
                if unilateral.is_empty() {
                    return Ok(());
                }
                Err(self.error(
                    self.raw.constraints[0].name.span(),
                    format!(
                        "the model file makes corners {} unilateral, and unilateral corners in a run with constraints (`{}`) {unsupported}; say `contact = \"linear\"` in the scenario to run every corner as the paper's spring-damper",
                        unilateral.join(", "),
                        first.name
                    ),
                ))
            }
            _ => Ok(()),
        }
    }

    /// The scenario's `contact`, when it overrides the model file's.
    fn contact(&self) -> Result<Option<generated::Contact>, ScenarioError> {
        let Some(value) = &self.raw.contact else {
            return Ok(None);
        };
        match value.get_ref().as_str() {
            "linear" => Ok(Some(generated::Contact::Linear)),
            "unilateral" => Ok(Some(generated::Contact::Unilateral)),
            other => Err(self.error(
                value.span(),
                format!(
                    "unknown contact `{other}`: every corner's contact is \"linear\" (the paper's spring-damper, which also pulls) or \"unilateral\" (the wheel leaves the road)"
                ),
            )),
        }
    }

    /// The `[stability]` table, on a model with `corners` corners.
    fn stability(&self, corners: usize) -> Result<Option<StabilityWarning>, ScenarioError> {
        let Some(table) = &self.raw.stability else {
            return Ok(None);
        };
        if corners < 3 {
            return Err(self.error(
                table.span(),
                format!(
                    "the model has {corners} suspension corners: with fewer than three there is no support polygon, and no stability measure"
                ),
            ));
        }
        let raw = table.get_ref();
        let measure = match raw.measure.as_deref() {
            None | Some("force_angle") => Measure::ForceAngle,
            Some("moment_height") => Measure::MomentHeight,
            Some("zmp_margin") => Measure::ZmpMargin,
            Some(other) => {
                return Err(self.error(
                    table.span(),
                    format!(
                        "unknown stability measure `{other}`: expected \"force_angle\", \"moment_height\" or \"zmp_margin\""
                    ),
                ));
            }
        };
        let threshold = *raw.threshold.get_ref();
        if threshold < 0.0 {
            return Err(self.error(
                raw.threshold.span(),
                format!(
                    "the stability `threshold` must not be negative, got {threshold}: a margin below zero means the machine is tipping already, so a warning there comes too late"
                ),
            ));
        }
        Ok(Some(StabilityWarning { measure, threshold }))
    }

    /// Checks the scenario against what the model is beyond its names: the controller's task
    /// ([`ControllerSpec::check_model`]), and the constraints against the bodies of the model's frames (a constraint
    /// between two frames of one rigid body, the platform and the arms' mounts on it or one link
    /// with everything fixed to it, holds nothing, and its rows are zero). Frame names the model
    /// does not have are left to [`Scenario::resolve`].
    pub fn check_against(&self, model: &codegen::Model) -> Result<(), ScenarioError> {
        if let Some(controller) = &self.raw.controller {
            let span = controller.span();
            controller
                .get_ref()
                .check_model(model)
                .map_err(|mismatch| match mismatch {
                    Mismatch::Refused(message) => self.error(span, message),
                    Mismatch::Unknown {
                        message,
                        name,
                        names,
                    } => self.unknown(
                        span,
                        message,
                        &name,
                        &names.iter().map(String::as_str).collect::<Vec<_>>(),
                    ),
                })?;
        }
        self.check_constraint_bodies(model)
    }

    fn check_constraint_bodies(&self, model: &codegen::Model) -> Result<(), ScenarioError> {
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
/// The most ticks of a controller a run takes (each stops the integrator).
const MAX_TICKS: f64 = 1e7;

fn locate(text: &str, path: &str, span: Range<usize>, message: String) -> ScenarioError {
    ScenarioError::Invalid(Box::new(SourceError::new(text, path, span, message)))
}
