//! The parts of a scenario checked against its model: parameter overrides, constraints and
//! their stabilization, the run's size, roads, trajectories and forces.

use std::ops::Range;
use std::path::Path;

use generated::runtime::{ConstraintKind, Integrator, Road, Stabilization, Trajectory};
use toml::Spanned;

use super::raw::*;
use super::*;

impl Scenario {
    /// The `[parameters]` overrides, each checked as the model file's values are: by the kind
    /// of value its name says (a mass positive, a friction not negative, ...), and an inertia
    /// matrix with an overridden entry positive semi-definite with the entries it keeps
    /// (`defaults` gives the model's value of each field).
    pub(super) fn overrides(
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
    pub(super) fn constraints(
        &self,
        frames: &[&str],
    ) -> Result<Vec<ConstraintSpec>, ScenarioError> {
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
    pub(super) fn stabilization(&self, c: &RawConstraint) -> Result<Stabilization, ScenarioError> {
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
    pub(super) fn check_work(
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

    pub(super) fn roads<const R: usize>(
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

    pub(super) fn trajectory(
        &self,
        raw: &Spanned<RawTrajectory>,
    ) -> Result<Trajectory, ScenarioError> {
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

    pub(super) fn force(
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
