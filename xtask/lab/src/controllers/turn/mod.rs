//! A turn at speed with a swing of the arms outward, and a supervisor that keeps every wheel on
//! the road. Written against the generated crate's public API, as a user's controller would be:
//!
//! - The platform follows a straight-arc-straight path whose curvature ramps in and out
//!   ([`SmoothPath`]) by the carry
//!   controller's computed-force law, `F = M (a_ref + kp e + kd ė)` and
//!   `M_z = H_ψψ (ψ̈_ref + kp e_ψ + kd ė_ψ)`. The wheels' traction acts at the road, not at the
//!   platform's CM: the wrench carries the moment `r × F` of a force `road_depth` below it.
//! - The arms: the listed coordinates swing from where they start to `to` along a quintic in a
//!   progress clock; every arm coordinate is held on its reference by computed torque,
//!   `τ = ID(q, qd, qdd_ref + kp e + kd ė)` with the platform's accelerations left out.
//! - With `keep_wheels_down`, a supervisor sampled at the output rate (a 100 Hz loop for the
//!   scenarios here) predicts the motion under the nominal command with the generated forward
//!   dynamics, weighs it with `runtime::stability`, and sets the progress clock's rate from the
//!   predicted force-angle margin `β`: `(β - threshold) / threshold`, clamped to [-1, 1], so the
//!   swing goes on at full speed above twice the threshold, stops at the threshold, and is
//!   taken back below it. Without it the clock runs at 1: the task as planned.

use generated::Kinematics;
use generated::runtime::{Applied, stability};
use serde::Deserialize;

use super::{Controller, Drives, Measured, Mismatch, Moment, Task};

mod path;

pub use path::{MAX_PATH_LENGTH, PATH_STEP, SmoothPath};

/// The task of `[controller] kind = "turn"`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TurnSpec {
    /// The platform's heading coordinate (its yaw).
    pub heading: String,
    /// Length of each straight segment, m.
    pub straight: f64,
    /// Radius of the arc, m (to the left).
    pub radius: f64,
    /// Angle of the arc, degrees.
    pub arc: f64,
    /// Speed along the path, m/s.
    pub speed: f64,
    /// How far below the platform's CM the wheels' traction acts, m.
    pub road_depth: f64,
    /// Length of the curvature's ramps into and out of the arc (a clothoid), m; the arc's
    /// angle includes them.
    #[serde(default)]
    pub transition: f64,
    /// The swing of the arms.
    pub swing: Swing,
    /// Platform gains kp, 1/s², and kd, 1/s.
    #[serde(default = "default_platform_gains")]
    pub platform_gains: [f64; 2],
    /// Arm gains kp, 1/s², and kd, 1/s.
    #[serde(default = "default_arm_gains")]
    pub arm_gains: [f64; 2],
    /// The supervisor's threshold, when it is on.
    #[serde(default)]
    pub keep_wheels_down: Option<KeepWheelsDown>,
}

/// Coordinates that swing to `to` over `duration` from `start`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Swing {
    /// The coordinates that move.
    pub coordinates: Vec<String>,
    /// Where they go, rad or m.
    pub to: Vec<f64>,
    /// When the swing starts on the progress clock, s.
    pub start: f64,
    /// How long it takes at full speed, s.
    pub duration: f64,
}

/// The supervisor's setting.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KeepWheelsDown {
    /// The predicted force-angle margin, N rad, at which the swing stops.
    pub force_angle: f64,
    /// How far ahead on the swing the margin is predicted, s of progress.
    #[serde(default = "default_look_ahead")]
    pub look_ahead: f64,
}

fn default_look_ahead() -> f64 {
    0.3
}

fn default_platform_gains() -> [f64; 2] {
    [4.0, 4.0]
}

fn default_arm_gains() -> [f64; 2] {
    [400.0, 40.0]
}

impl Task for TurnSpec {
    const DRIVES: Drives = Drives::Tree;

    fn rate(&self) -> Option<f64> {
        None
    }

    fn check(&self) -> Result<(), String> {
        if !(self.straight >= 0.0 && self.radius > 0.0 && self.arc >= 0.0 && self.speed > 0.0) {
            return Err("the path needs straight >= 0, radius > 0, arc >= 0 and speed > 0".into());
        }
        if !(self.transition >= 0.0 && self.transition <= self.radius * self.arc.to_radians()) {
            return Err("the transition must be >= 0 and no longer than the arc".into());
        }
        let length = self.straight + self.radius * self.arc.to_radians() + self.transition;
        if length > MAX_PATH_LENGTH {
            return Err(format!(
                "the path (`straight` {} m, then the arc of `radius` {} m over {}°) is {length:.3e} m to the end of the arc, longer than the {MAX_PATH_LENGTH} m a turn takes: its path is tabulated every {} mm before the run",
                self.straight,
                self.radius,
                self.arc,
                PATH_STEP * 1e3
            ));
        }
        if self.road_depth < 0.0 {
            return Err("road_depth is a depth below the platform's CM: not negative".into());
        }
        if self.swing.coordinates.len() != self.swing.to.len() {
            return Err(format!(
                "the swing names {} coordinates and {} targets",
                self.swing.coordinates.len(),
                self.swing.to.len()
            ));
        }
        for (i, name) in self.swing.coordinates.iter().enumerate() {
            if self.swing.coordinates[..i].contains(name) {
                return Err(format!(
                    "the swing's `coordinates` name `{name}` twice: each coordinate swings to one target"
                ));
            }
        }
        if !(self.swing.duration > 0.0 && self.swing.start >= 0.0) {
            return Err("the swing needs start >= 0 and duration > 0".into());
        }
        if self
            .platform_gains
            .iter()
            .chain(&self.arm_gains)
            .any(|g| g.is_nan() || *g < 0.0)
        {
            return Err("the controller's gains must not be negative".into());
        }
        if let Some(keep) = &self.keep_wheels_down
            && !(keep.force_angle > 0.0 && keep.look_ahead >= 0.0)
        {
            return Err(
                "keep_wheels_down needs a positive force_angle threshold and a look_ahead >= 0"
                    .into(),
            );
        }
        Ok(())
    }

    /// The turn drives a platform: its `heading` is the platform's angle about the vertical,
    /// and its swing moves arm coordinates.
    fn check_model(&self, model: &codegen::Model) -> Result<(), Mismatch> {
        let Some(platform) = &model.platform else {
            return Err(Mismatch::Refused(format!(
                "the `turn` controller drives a platform along a path, and model `{}` has none (its arms stand on the ground)",
                model.name
            )));
        };
        let angles = &platform.coordinate_names[3..];
        let axes = platform.euler_order.0;
        let about_z = axes
            .iter()
            .position(|a| *a == codegen::model::Axis::Z)
            .map(|i| angles[i].as_str())
            .unwrap_or_default();
        if self.heading != about_z {
            let what = match angles.iter().position(|a| *a == self.heading) {
                Some(i) => format!(
                    "the platform's angle about {}",
                    ["x", "y", "z"][axes[i] as usize]
                ),
                None if model.coordinate_names().contains(&self.heading) => {
                    "not one of the platform's angles".to_string()
                }
                None => "not a coordinate of the model".to_string(),
            };
            return Err(Mismatch::Refused(format!(
                "the turn's `heading = \"{}\"` is {what}: the heading is the platform's angle about the vertical, `{about_z}`",
                self.heading
            )));
        }
        let names = model.coordinate_names();
        for name in &self.swing.coordinates {
            match names.iter().position(|n| n == name) {
                Some(i) if i < 6 => {
                    return Err(Mismatch::Refused(format!(
                        "the swing's `coordinates` name `{name}`, a platform coordinate: the swing moves the arms' coordinates, and the controller drives the platform along the path"
                    )));
                }
                Some(_) => {}
                None => {
                    return Err(Mismatch::Unknown {
                        message: format!(
                            "the swing's `coordinates` name `{name}`, which the model does not have"
                        ),
                        name: name.clone(),
                        names,
                    });
                }
            }
        }
        Ok(())
    }

    fn build<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
        &self,
        params: &M::Params,
        q0: &[f64; N],
    ) -> Result<Box<dyn Controller<M, N, R, F>>, String> {
        Ok(Box::new(Turn::new::<M, R, F>(self, params, q0)?))
    }
}

/// How fast the supervisor changes the swing's rate, 1/s²: from full speed to a stop in 0.25 s.
const RATE_SLEW: f64 = 4.0;

/// The progress clock and the supervisor's last decision: set by the supervisor at samples, read
/// by the force law between them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    /// Progress time at `at`, s.
    pub progress: f64,
    /// Its rate since `at`.
    pub rate: f64,
    /// When it was last set, s.
    pub at: f64,
    /// The margin the supervisor last predicted, N rad (NaN without a supervisor).
    pub predicted: f64,
}

impl Clock {
    fn now(&self, t: f64) -> (f64, f64) {
        (self.progress + self.rate * (t - self.at), self.rate)
    }
}

/// The turn controller for a model with `N` coordinates.
#[derive(Clone, Debug)]
pub struct Turn<const N: usize> {
    path: SmoothPath,
    heading: usize,
    road_depth: f64,
    platform_gains: [f64; 2],
    arm_gains: [f64; 2],
    /// Every arm coordinate, and where it starts.
    arms: Vec<usize>,
    start: [f64; N],
    /// Where each coordinate goes (its start when it does not swing).
    target: [f64; N],
    swing_start: f64,
    swing_duration: f64,
    supervisor: Option<KeepWheelsDown>,
    total_mass: f64,
    clock: Clock,
}

impl<const N: usize> Turn<N> {
    /// The controller of `spec` for `M` starting at `q0`.
    pub fn new<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        spec: &TurnSpec,
        p: &M::Params,
        q0: &[f64; N],
    ) -> Result<Self, String> {
        let coordinate = |name: &str| {
            M::COORDINATES
                .iter()
                .position(|c| *c == name)
                .ok_or_else(|| {
                    format!("the model has no coordinate `{name}` for the turn controller")
                })
        };
        let heading = coordinate(&spec.heading)?;
        let mut target = *q0;
        for (name, to) in spec.swing.coordinates.iter().zip(&spec.swing.to) {
            let i = coordinate(name)?;
            if i < 6 {
                return Err(format!("`{name}` is a platform coordinate, not an arm's"));
            }
            target[i] = *to;
        }
        Ok(Turn {
            path: SmoothPath::new(spec),
            heading,
            road_depth: spec.road_depth,
            platform_gains: spec.platform_gains,
            arm_gains: spec.arm_gains,
            arms: (6..N).collect(),
            start: *q0,
            target,
            swing_start: spec.swing.start,
            swing_duration: spec.swing.duration,
            supervisor: spec.keep_wheels_down,
            total_mass: M::total_mass(p),
            clock: Clock {
                progress: 0.0,
                rate: 1.0,
                at: 0.0,
                predicted: f64::NAN,
            },
        })
    }

    /// The arm coordinates' reference at progress time `s` moving at `rate`: `(q, qd, qdd)`.
    fn reference(&self, (s, rate): (f64, f64)) -> ([f64; N], [f64; N], [f64; N]) {
        let u = ((s - self.swing_start) / self.swing_duration).clamp(0.0, 1.0);
        let moving = s > self.swing_start && s < self.swing_start + self.swing_duration;
        // The quintic 10u³ - 15u⁴ + 6u⁵ and its derivatives in u.
        let shape = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let slope = if moving {
            30.0 * u * u * (1.0 - u) * (1.0 - u)
        } else {
            0.0
        };
        let bend = if moving {
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
        } else {
            0.0
        };
        let du = rate / self.swing_duration;
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        let mut qdd = [0.0; N];
        for &i in &self.arms {
            let span = self.target[i] - self.start[i];
            q[i] = self.start[i] + span * shape;
            qd[i] = span * slope * du;
            qdd[i] = span * bend * du * du;
        }
        (q, qd, qdd)
    }

    /// The command at `t` with the progress clock at `(s, rate)`.
    #[allow(clippy::too_many_arguments)]
    fn command<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        &self,
        p: &M::Params,
        t: f64,
        clock: (f64, f64),
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
    ) -> Applied<N> {
        let mut applied = Applied::NONE;
        let reference = self.path.at(t);
        let [kp, kd] = self.platform_gains;
        for i in 0..2 {
            let error = reference.position[i] - q[i];
            let rate_error = reference.velocity[i] - qd[i];
            applied.wrench[i] =
                self.total_mass * (reference.acceleration[i] + kp * error + kd * rate_error);
        }
        let mut h = [[0.0; N]; N];
        M::mass_matrix(p, q, &mut h);
        let k = self.heading;
        let [psi, psi_rate, psi_acceleration] = reference.heading;
        applied.wrench[5] =
            h[k][k] * (psi_acceleration + kp * (psi - q[k]) + kd * (psi_rate - qd[k]));
        // The traction at the road: (0, 0, -d) × F.
        applied.wrench[3] = self.road_depth * applied.wrench[1];
        applied.wrench[4] = -self.road_depth * applied.wrench[0];

        let (q_ref, qd_ref, qdd_ref) = self.reference(clock);
        let [ka, kv] = self.arm_gains;
        let mut qdd = [0.0; N];
        for &i in &self.arms {
            qdd[i] = qdd_ref[i] + ka * (q_ref[i] - q[i]) + kv * (qd_ref[i] - qd[i]);
        }
        let mut tau = [0.0; N];
        M::inverse_dynamics(p, q, qd, &qdd, road, road_rate, &mut tau);
        for &i in &self.arms {
            applied.joint[i] = tau[i];
        }
        applied
    }

    /// The supervisor at an output sample: the clock moves on to `t`; then (when it is on) its
    /// rate is set from the margin predicted `look_ahead` further on the swing: the arms put
    /// where the swing would have them then, moving at full speed, the platform as it is, the
    /// accelerations from the generated forward dynamics under the planned command.
    fn supervise<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        &mut self,
        p: &M::Params,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
        road: (&[f64; R], &[f64; R]),
    ) {
        let (progress, _) = self.clock.now(t);
        let Some(supervisor) = self.supervisor else {
            self.clock = Clock {
                progress,
                rate: 1.0,
                at: t,
                predicted: f64::NAN,
            };
            return;
        };
        let ahead = (progress + supervisor.look_ahead, 1.0);
        let (q_ref, qd_ref, _) = self.reference(ahead);
        let (mut q_ahead, mut qd_ahead) = (*q, *qd);
        for &i in &self.arms {
            (q_ahead[i], qd_ahead[i]) = (q_ref[i], qd_ref[i]);
        }
        let planned = self.command::<M, R, F>(p, t, ahead, &q_ahead, &qd_ahead, road.0, road.1);
        let mut jb = [[0.0; N]; 6];
        M::platform_jacobian(p, &q_ahead, &mut jb);
        let tau = generated::generalized_forces(&jb, &planned.joint, &planned.wrench);
        let mut qdd = [0.0; N];
        M::forward_dynamics(p, &q_ahead, &qd_ahead, &tau, road.0, road.1, &mut qdd);
        let margin = stability::<M, N, R, F>(p, &q_ahead, &qd_ahead, &qdd, road.0, &[true; R])
            .map(|s| s.force_angle_min())
            .unwrap_or(f64::NAN);
        let threshold = supervisor.force_angle;
        let rate = if margin.is_nan() {
            0.0
        } else {
            ((margin - threshold) / threshold).clamp(-1.0, 1.0)
        };
        // The rate changes smoothly (a swing jerked to a stop shakes the machine) and the
        // clock does not run back past the swing's start.
        let (previous, since) = (self.clock.rate, t - self.clock.at);
        let step = RATE_SLEW * since;
        let rate = rate.clamp(previous - step, previous + step);
        let rate = if progress <= self.swing_start && rate < 0.0 {
            0.0
        } else {
            rate
        };
        self.clock = Clock {
            progress,
            rate,
            at: t,
            predicted: margin,
        };
    }
}

impl<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize> Controller<M, N, R, F>
    for Turn<N>
{
    fn rate(&self) -> Option<f64> {
        None
    }

    /// The forces at `now` with the clock as the supervisor last set it.
    fn control(&self, now: &Moment<'_, M::Params, N, R>) -> Result<Applied<N>, String> {
        let clock = self.clock.now(now.t);
        Ok(self.command::<M, R, F>(
            now.params,
            now.t,
            clock,
            now.q,
            now.qd,
            now.road,
            now.road_rate,
        ))
    }

    fn columns(&self) -> &'static [&'static str] {
        &["swing_progress", "swing_rate", "predicted_force_angle"]
    }

    /// The supervisor moves the clock on, then its columns say where it is.
    fn sample(
        &mut self,
        now: &Moment<'_, M::Params, N, R>,
        _: &Measured<'_>,
    ) -> Result<Vec<f64>, String> {
        let road = (now.road, now.road_rate);
        self.supervise::<M, R, F>(now.params, now.t, now.q, now.qd, road);
        let clock = self.clock;
        Ok(vec![clock.progress, clock.rate, clock.predicted])
    }
}
