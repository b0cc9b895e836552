//! The paper's application (its ref. [16]): the platform drives a mixed straight-circular-straight
//! path while two arms hold one object level at a fixed place relative to the platform, squeezing
//! it with a commanded internal force. Written against the generated crate's public API, as a
//! user's controller would be:
//!
//! - Path following: the platform's horizontal position and yaw track the path by a
//!   computed-force law, `F = M (a_ref + kp e + kd ė)` with `M` the total mass and
//!   `M_z = I_yaw (ψ̈_ref + kp e_ψ + kd ė_ψ)`; the wrench stands in for the wheels' traction
//!   (paper eq. 31), so it has no vertical force and no roll or pitch moment.
//! - The object, by one of two laws (`law`): `"impedance"`, the default, described here, or
//!   `"computed"`, the closed chain inverted by the model ([`computed`]).
//! - The object (impedance): an impedance on the object's frame (arm 1's tool, which carries it),
//!   `w = K e + D ė` towards the pose fixed to the platform (position) and level (orientation,
//!   following the platform's yaw), shared by the two arms, each `τ_i = J_iᵀ w_i`, on top of
//!   the gravity and velocity terms of the arms (`inverse_dynamics` at `qdd = 0`).
//! - The squeeze: equal and opposite forces along the line between the hands, `J_1ᵀ f d̂ -
//!   J_2ᵀ f d̂`, which only the constraint feels; `f` is the command plus an integral of the
//!   error of the squeeze measured from the constraint force (sampled at the output rate, as a
//!   force sensor would be).
//! - Both run at `rate` (1 kHz by default) as a real controller does: the torques of a tick are
//!   held until the next (zero-order hold), which is also what keeps a stiff law from making the
//!   integrator crawl.

use std::cell::Cell;

use generated::Kinematics;
use generated::runtime::{Applied, Constraint, rotation_vector};

pub mod computed;
mod vector3;

use computed::{ComputedError, computed};
use serde::Deserialize;

use super::{Controller, Drives, Measured, Moment, Task};
use vector3::{
    add3, cross3, mat_mul_transpose3, mat_mul3, mat_transpose_mul3, mul3, norm3, sub3,
    transpose_mul3, yaw_rotation,
};

/// The task of `[controller] kind = "carry"`: drive the path, hold the object, squeeze it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CarrySpec {
    /// A frame on the platform at its CM (`body = "platform"`): the platform's pose.
    pub platform: String,
    /// Frame of arm 1's hand (it carries the object).
    pub hand_1: String,
    /// Frame of arm 2's hand.
    pub hand_2: String,
    /// Prefix of arm 1's coordinates (`a1_`).
    pub arm_1: String,
    /// Prefix of arm 2's coordinates.
    pub arm_2: String,
    /// Length of each straight segment, m.
    pub straight: f64,
    /// Radius of the arc, m (to the left).
    pub radius: f64,
    /// Angle of the arc, degrees.
    pub arc: f64,
    /// Speed along the path, m/s.
    pub speed: f64,
    /// Squeeze command, N.
    pub squeeze: f64,
    /// Platform position gain kp, 1/s², and kd, 1/s.
    #[serde(default = "default_platform_gains")]
    pub platform_gains: [f64; 2],
    /// Object impedance: translational stiffness N/m and damping N s/m, rotational
    /// stiffness N m/rad and damping N m s/rad.
    #[serde(default = "default_object_gains")]
    pub object_gains: [f64; 4],
    /// Integral gain of the squeeze loop, 1/s.
    #[serde(default = "default_squeeze_gain")]
    pub squeeze_gain: f64,
    /// How the arms hold the object: `"impedance"` or `"computed"`.
    #[serde(default)]
    pub law: CarryLaw,
    /// The computed law's error dynamics `ë + kd ė + kp e = 0`: kp 1/s² and kd 1/s of the
    /// position, then of the orientation.
    #[serde(default = "default_tracking_gains")]
    pub tracking_gains: [f64; 4],
    /// The controller's rate, Hz: its torques are held between ticks.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// Evaluate the controller at every stage of the integrator instead (an idealized
    /// controller without a rate, as the impedance law ran before the hold).
    #[serde(default)]
    pub continuous: bool,
}

/// How the carrying controller holds the object.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CarryLaw {
    /// A spring-damper towards the target, shared by the hands, on top of the arms' own gravity
    /// and velocity terms, and a squeeze loop on the measured internal force.
    #[default]
    Impedance,
    /// The closed chain's dynamics solved for the torques that give the object the error
    /// dynamics of `tracking_gains` and the commanded internal wrench ([`computed`]).
    Computed,
}

fn default_tracking_gains() -> [f64; 4] {
    [2500.0, 100.0, 2500.0, 100.0]
}

fn default_rate() -> f64 {
    1000.0
}

fn default_platform_gains() -> [f64; 2] {
    [4.0, 4.0]
}

fn default_object_gains() -> [f64; 4] {
    [4000.0, 400.0, 400.0, 40.0]
}

fn default_squeeze_gain() -> f64 {
    20.0
}

impl Task for CarrySpec {
    const DRIVES: Drives = Drives::ClosedChain;

    fn rate(&self) -> Option<f64> {
        (!self.continuous).then_some(self.rate)
    }

    /// The values are usable: positive lengths and speed, gains not negative.
    fn check(&self) -> Result<(), String> {
        let CarrySpec {
            straight,
            radius,
            arc,
            speed,
            platform_gains,
            object_gains,
            squeeze_gain,
            tracking_gains,
            rate,
            ..
        } = self;
        if !(*straight >= 0.0 && *radius > 0.0 && *arc >= 0.0 && *speed > 0.0) {
            return Err("the path needs straight >= 0, radius > 0, arc >= 0 and speed > 0".into());
        }
        if !(rate.is_finite() && *rate > 0.0) {
            return Err("the controller's rate must be a positive number of Hz".into());
        }
        if platform_gains
            .iter()
            .chain(object_gains)
            .chain(tracking_gains)
            .chain([squeeze_gain])
            .any(|g| g.is_nan() || *g < 0.0)
        {
            return Err("the controller's gains must not be negative".into());
        }
        Ok(())
    }

    fn build<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
        &self,
        params: &M::Params,
        q0: &[f64; N],
    ) -> Result<Box<dyn Controller<M, N, R, F>>, String> {
        Ok(Box::new(Carry::new::<M, R, F>(self, params, q0)?))
    }
}

/// The reference of the path at time `t`: position, velocity and acceleration in the plane,
/// and the heading with its rate and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Position (x, y), m.
    pub position: [f64; 2],
    /// Velocity, m/s.
    pub velocity: [f64; 2],
    /// Acceleration, m/s².
    pub acceleration: [f64; 2],
    /// Heading, rad; its rate, rad/s; its acceleration, rad/s².
    pub heading: [f64; 3],
}

/// A straight segment along x, an arc to the left, a straight segment, at constant speed from
/// the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Path {
    /// Length of each straight, m.
    pub straight: f64,
    /// Arc radius, m.
    pub radius: f64,
    /// Arc angle, rad.
    pub arc: f64,
    /// Speed, m/s.
    pub speed: f64,
}

impl Path {
    /// The reference at time `t` (the end of the path is held straight on).
    pub fn at(&self, t: f64) -> PathPoint {
        let s = self.speed * t;
        let v = self.speed;
        let arc_length = self.radius * self.arc;
        if s <= self.straight {
            return PathPoint {
                position: [s, 0.0],
                velocity: [v, 0.0],
                acceleration: [0.0, 0.0],
                heading: [0.0; 3],
            };
        }
        if s <= self.straight + arc_length {
            let angle = (s - self.straight) / self.radius;
            let rate = v / self.radius;
            return PathPoint {
                position: [
                    self.straight + self.radius * angle.sin(),
                    self.radius * (1.0 - angle.cos()),
                ],
                velocity: [v * angle.cos(), v * angle.sin()],
                acceleration: [-v * rate * angle.sin(), v * rate * angle.cos()],
                heading: [angle, rate, 0.0],
            };
        }
        let beyond = s - self.straight - arc_length;
        let (sin, cos) = self.arc.sin_cos();
        PathPoint {
            position: [
                self.straight + self.radius * sin + beyond * cos,
                self.radius * (1.0 - cos) + beyond * sin,
            ],
            velocity: [v * cos, v * sin],
            acceleration: [0.0, 0.0],
            heading: [self.arc, 0.0, 0.0],
        }
    }

    /// Time to drive it all, s.
    pub fn duration(&self) -> f64 {
        (2.0 * self.straight + self.radius * self.arc) / self.speed
    }
}

/// The carry controller for a model `M` with `N` coordinates, `R` corners, `F` frames.
#[derive(Clone, Debug)]
pub struct Carry<const N: usize> {
    path: Path,
    /// The platform's frame and the two hands', indices in the model's frames.
    pub(super) deck: usize,
    pub(super) hands: [usize; 2],
    /// Coordinate indices of each arm's joints.
    pub(super) arms: [Vec<usize>; 2],
    platform_gains: [f64; 2],
    object_gains: [f64; 4],
    pub(super) law: CarryLaw,
    pub(super) tracking_gains: [f64; 4],
    rate: f64,
    continuous: bool,
    pub(super) squeeze_command: f64,
    squeeze_gain: f64,
    /// The object's place in the platform frame, and its axes at level (yaw removed).
    pub(super) target_position: [f64; 3],
    pub(super) target_level: [[f64; 3]; 3],
    total_mass: f64,
    yaw_inertia: f64,
    /// Integral of the squeeze error, N s, and the last measured squeeze, N.
    integral: f64,
    measured: f64,
    /// The law's last evaluation: where, and its report (a sample at a tick asks again).
    last: Cell<Option<Evaluated<N>>>,
}

/// Where the law was evaluated and what it reported there.
#[derive(Clone, Copy, Debug)]
struct Evaluated<const N: usize> {
    t: f64,
    q: [f64; N],
    qd: [f64; N],
    report: CarryReport,
}

/// What the controller reports at a sample, for the CSV.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CarryReport {
    /// Object position error (target minus actual), m, inertial axes.
    pub object_error: [f64; 3],
    /// Object orientation error, rad (rotation vector).
    pub object_rotation_error: [f64; 3],
    /// Platform position error in the plane, m.
    pub path_error: [f64; 2],
    /// Squeeze command, N.
    pub squeeze_command: f64,
    /// The reference path point (x, y), m.
    pub reference: [f64; 2],
}

impl<const N: usize> Carry<N> {
    /// The controller of `spec` for `M` at the initial state `q0`: the object's target is where
    /// arm 1's hand is at `q0`, relative to the platform; `coordinates` and `frames` are the
    /// model's names.
    pub fn new<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        spec: &CarrySpec,
        p: &M::Params,
        q0: &[f64; N],
    ) -> Result<Self, String> {
        let CarrySpec {
            platform: deck,
            hand_1,
            hand_2,
            arm_1,
            arm_2,
            straight,
            radius,
            arc,
            speed,
            squeeze,
            platform_gains,
            object_gains,
            squeeze_gain,
            law,
            tracking_gains,
            rate,
            continuous,
        } = spec;
        let frame = |name: &str| {
            M::FRAME_NAMES
                .iter()
                .position(|f| *f == name)
                .ok_or_else(|| format!("the model has no frame `{name}` for the carry controller"))
        };
        let hands = [frame(hand_1)?, frame(hand_2)?];
        let deck = frame(deck)?;
        let arm = |prefix: &str| -> Result<Vec<usize>, String> {
            let joints: Vec<usize> = (6..N)
                .filter(|&i| M::COORDINATES[i].starts_with(prefix))
                .collect();
            if joints.is_empty() {
                Err(format!(
                    "the model has no coordinate starting with `{prefix}`"
                ))
            } else {
                Ok(joints)
            }
        };
        let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
        M::frame_poses(p, q0, &mut position, &mut rotation);
        let platform = rotation[deck];
        let offset = sub3(&position[hands[0]], &position[deck]);
        let yaw = yaw_rotation(q0[3]);
        let mut h = [[0.0; N]; N];
        M::mass_matrix(p, q0, &mut h);
        Ok(Carry {
            path: Path {
                straight: *straight,
                radius: *radius,
                arc: arc.to_radians(),
                speed: *speed,
            },
            deck,
            hands,
            arms: [arm(arm_1)?, arm(arm_2)?],
            platform_gains: *platform_gains,
            object_gains: *object_gains,
            law: *law,
            tracking_gains: *tracking_gains,
            rate: *rate,
            continuous: *continuous,
            squeeze_command: *squeeze,
            squeeze_gain: *squeeze_gain,
            target_position: transpose_mul3(&platform, &offset),
            target_level: mat_transpose_mul3(&yaw, &rotation[hands[0]]),
            total_mass: M::total_mass(p),
            yaw_inertia: h[3][3],
            integral: 0.0,
            measured: *squeeze,
            last: Cell::new(None),
        })
    }

    /// The path the platform follows.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The platform's wrench at `(t, q, qd)` (the path's computed-force law; no vertical force,
    /// no roll or pitch moment), with the path error and the reference point.
    pub(super) fn platform_wrench(
        &self,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
    ) -> ([f64; 6], [f64; 2], PathPoint) {
        let mut wrench = [0.0; 6];
        let reference = self.path.at(t);
        let [kp, kd] = self.platform_gains;
        let mut path_error = [0.0; 2];
        for i in 0..2 {
            path_error[i] = reference.position[i] - q[i];
            let rate_error = reference.velocity[i] - qd[i];
            wrench[i] = self.total_mass
                * (reference.acceleration[i] + kp * path_error[i] + kd * rate_error);
        }
        // The yaw is the platform's first Euler angle (coordinate 3) for the orders that start
        // with z, as the paper's `zxy` does.
        let [psi, psi_rate, psi_acceleration] = reference.heading;
        wrench[5] =
            self.yaw_inertia * (psi_acceleration + kp * (psi - q[3]) + kd * (psi_rate - qd[3]));
        (wrench, path_error, reference)
    }

    /// The object's target at `q`: its position (fixed in the platform frame), the lever from
    /// the platform frame's origin to it, and its axes (level, turning with the platform's yaw).
    pub(super) fn target(
        &self,
        position: &[[f64; 3]],
        rotation: &[[[f64; 3]; 3]],
        q: &[f64; N],
    ) -> ([f64; 3], [f64; 3], [[f64; 3]; 3]) {
        let lever = mul3(&rotation[self.deck], &self.target_position);
        let target = add3(&position[self.deck], &lever);
        (
            target,
            lever,
            mat_mul3(&yaw_rotation(q[3]), &self.target_level),
        )
    }

    /// Takes the squeeze measured at an output sample (`dt` after the previous one) into the
    /// integral of its error.
    fn measure(&mut self, squeeze: f64, dt: f64) {
        self.measured = squeeze;
        self.integral += (self.squeeze_command - squeeze) * dt;
    }

    /// The applied forces at `(t, q, qd)`: the platform wrench and every arm joint's torque, by
    /// the controller's law; `constraints` are the loop's (the computed law inverts them).
    #[allow(clippy::too_many_arguments)]
    fn control_and_report<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        &self,
        p: &M::Params,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        constraints: &[Constraint],
    ) -> Result<(Applied<N>, CarryReport), ComputedError> {
        match self.law {
            CarryLaw::Impedance => Ok(self.impedance::<M, R, F>(p, t, q, qd, road, road_rate)),
            CarryLaw::Computed => {
                computed::<M, N, R, F>(self, p, t, q, qd, road, road_rate, constraints)
            }
        }
    }

    /// The impedance law (see the module documentation).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn impedance<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        &self,
        p: &M::Params,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
    ) -> (Applied<N>, CarryReport) {
        let mut applied = Applied::NONE;
        let (wrench, path_error, reference) = self.platform_wrench(t, q, qd);
        applied.wrench = wrench;

        // The arms' own gravity and velocity terms, the platform's motion included.
        let mut compensation = [0.0; N];
        M::inverse_dynamics(p, q, qd, &[0.0; N], road, road_rate, &mut compensation);
        let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
        let mut jacobian = [[[0.0; N]; 6]; F];
        M::frame_poses(p, q, &mut position, &mut rotation);
        M::frame_jacobians(p, q, &mut jacobian);
        let [h1, h2] = self.hands;
        let velocity = |f: usize| -> [f64; 6] {
            std::array::from_fn(|r| (0..N).map(|k| jacobian[f][r][k] * qd[k]).sum())
        };
        let v1 = velocity(h1);

        // The object's target: fixed in the platform frame, level, turning with the yaw.
        let deck = velocity(self.deck);
        let (target, lever, wanted) = self.target(&position, &rotation, q);
        let omega_platform = [deck[3], deck[4], deck[5]];
        let target_velocity = add3(
            &[deck[0], deck[1], deck[2]],
            &cross3(&omega_platform, &lever),
        );
        let object_error = sub3(&target, &position[h1]);
        let rotation_error = rotation_vector(&mat_mul_transpose3(&wanted, &rotation[h1]));
        let [k, d, kr, dr] = self.object_gains;
        let force: [f64; 3] =
            std::array::from_fn(|i| k * object_error[i] + d * (target_velocity[i] - v1[i]));
        let torque: [f64; 3] = std::array::from_fn(|i| {
            let wanted_rate = if i == 2 { qd[3] } else { 0.0 };
            kr * rotation_error[i] + dr * (wanted_rate - v1[3 + i])
        });

        // Shared by the two hands; arm 2's half moved to its hand's origin.
        let half_force = force.map(|f| 0.5 * f);
        let half_torque = torque.map(|x| 0.5 * x);
        let between = sub3(&position[h2], &position[h1]);
        let moved = add3(
            &half_torque,
            &cross3(&sub3(&position[h1], &position[h2]), &half_force),
        );
        let distance = norm3(&between).max(1e-9);
        let squeeze = self.squeeze_command + self.squeeze_gain * self.integral;
        let along = between.map(|x| squeeze * x / distance);
        let wrenches = [
            [
                half_force[0] + along[0],
                half_force[1] + along[1],
                half_force[2] + along[2],
                half_torque[0],
                half_torque[1],
                half_torque[2],
            ],
            [
                half_force[0] - along[0],
                half_force[1] - along[1],
                half_force[2] - along[2],
                moved[0],
                moved[1],
                moved[2],
            ],
        ];
        for (arm, (frame, wrench)) in self.arms.iter().zip([h1, h2].iter().zip(wrenches)) {
            for &i in arm {
                let mapped: f64 = (0..6).map(|r| jacobian[*frame][r][i] * wrench[r]).sum();
                applied.joint[i] = compensation[i] + mapped;
            }
        }
        (
            applied,
            CarryReport {
                object_error,
                object_rotation_error: rotation_error,
                path_error,
                squeeze_command: self.squeeze_command,
                reference: reference.position,
            },
        )
    }
}

impl<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize> Controller<M, N, R, F>
    for Carry<N>
{
    fn rate(&self) -> Option<f64> {
        (!self.continuous).then_some(self.rate)
    }

    fn control(&self, now: &Moment<'_, M::Params, N, R>) -> Result<Applied<N>, String> {
        let (applied, report) = self.control_at::<M, R, F>(now)?;
        self.last.set(Some(Evaluated {
            t: now.t,
            q: *now.q,
            qd: *now.qd,
            report,
        }));
        Ok(applied)
    }

    fn columns(&self) -> &'static [&'static str] {
        &[
            "object_error_x",
            "object_error_y",
            "object_error_z",
            "object_error_angle",
            "path_error",
            "squeeze_command",
            "path_x",
            "path_y",
        ]
    }

    /// The report of the law at `now` (its tick's when it ticked there), then the squeeze
    /// measured on the loop's (last) constraint into the integral of its error.
    fn sample(
        &mut self,
        now: &Moment<'_, M::Params, N, R>,
        measured: &Measured<'_>,
    ) -> Result<Vec<f64>, String> {
        let report = match self.last.get() {
            Some(last) if last.t == now.t && last.q == *now.q && last.qd == *now.qd => last.report,
            _ => self.control_at::<M, R, F>(now)?.1,
        };
        if measured.dt > 0.0
            && let Some(squeeze) = measured.squeezes.last()
        {
            self.measure(*squeeze, measured.dt);
        }
        let (e, r) = (&report.object_error, &report.object_rotation_error);
        let mut values = e.to_vec();
        values.push((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt());
        values.push((report.path_error[0].powi(2) + report.path_error[1].powi(2)).sqrt());
        values.push(report.squeeze_command);
        values.extend(report.reference);
        Ok(values)
    }
}

impl<const N: usize> Carry<N> {
    /// The law at `now`: its forces and its report.
    fn control_at<M: Kinematics<N, R, F>, const R: usize, const F: usize>(
        &self,
        now: &Moment<'_, M::Params, N, R>,
    ) -> Result<(Applied<N>, CarryReport), String> {
        let Moment {
            params,
            t,
            q,
            qd,
            road,
            road_rate,
            constraints,
        } = *now;
        self.control_and_report::<M, R, F>(params, t, q, qd, road, road_rate, constraints)
            .map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_is_continuous_and_drives_at_its_speed() {
        let path = Path {
            straight: 3.0,
            radius: 5.0,
            arc: std::f64::consts::FRAC_PI_2,
            speed: 1.5,
        };
        let dt = 1e-6;
        let mut t = 0.0;
        while t < path.duration() + 1.0 {
            let (a, b) = (path.at(t), path.at(t + dt));
            for i in 0..2 {
                let rate = (b.position[i] - a.position[i]) / dt;
                assert!((rate - a.velocity[i]).abs() < 1e-4, "t = {t}");
            }
            let speed = (a.velocity[0].powi(2) + a.velocity[1].powi(2)).sqrt();
            assert!((speed - 1.5).abs() < 1e-12);
            t += 0.37;
        }
        let end = path.at(path.duration());
        assert!((end.position[0] - 8.0).abs() < 1e-9 && (end.position[1] - 8.0).abs() < 1e-9);
        assert!((end.heading[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
