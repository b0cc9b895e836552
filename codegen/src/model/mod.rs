//! The model file: parsing (TOML with spans) and validation into a typed [`Model`].
//!
//! Every error names the file, the line and the column of the offending value, and what is
//! wrong. The format is documented in docs/model-file.md, with `models/two_puma.toml` as the
//! example.

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::diagnostic::SourceError;
pub use crate::naming::{is_snake_case, snake_case_of};
pub use crate::rigid::{
    Drive, DriveTrain, IDENTITY, InertiaProblem, Joint, JointKind, Link, LinkPlacement, MAX_ANGLE,
    Mat3, Vec3, inertia_problem, unit_vector,
};
pub(crate) use crate::rigid::{mat_mul, mat_vec};

mod arms;
mod frames;
mod mounts;
mod ownership;
mod platform;
mod raw;
#[cfg(test)]
mod tests;
mod urdf_arms;
mod values;

use frames::*;
use raw::*;
use urdf_arms::*;
pub use values::MIN_FRICTION_SMOOTHING;
use values::*;

/// A validated model: the platform (or a fixed base), its suspension and its arms.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Name of the model; the generated module and type are named after it.
    pub name: String,
    /// Gravity vector in the inertial frame, m/s^2 (the paper uses `(0, 0, -9.81)`).
    pub gravity: Vec3,
    /// Bake every parameter into the generated code as a constant, for the fastest code.
    pub bake_parameters: bool,
    /// Also generate the partial derivatives of the inverse and forward dynamics and the
    /// discrete-time linearization (`derivatives = true`), for model-predictive and LQR control.
    pub derivatives: bool,
    /// The floating platform; `None` for arms on a fixed base (the inertial frame).
    pub platform: Option<Platform>,
    /// Suspension corners between the platform and the road (paper eqs 15-20).
    pub corners: Vec<Corner>,
    /// The arms, each a serial chain mounted on the platform (or the fixed base).
    pub arms: Vec<Arm>,
    /// What was accepted but changed, as `path:line:column: message` (a joint axis that was
    /// not of unit length and was normalized).
    pub warnings: Vec<String>,
    /// Named frames fixed to bodies, for the task-space functions (poses, Jacobians).
    pub frames: Vec<FrameSpec>,
    /// Rigid bodies fixed to named frames (an object held, a tool): part of the body the frame
    /// is on, their values `Params` fields like every other.
    pub payloads: Vec<Payload>,
    /// The rate `v_s` of the smooth Coulomb friction `f tanh(qd / v_s)`, rad/s or m/s.
    pub friction_smoothing: f64,
    /// Also generate the inverse dynamics regressor `Y` with `tau = Y π` (`regressor = true`),
    /// for identification.
    pub regressor: bool,
    /// Also generate a C interface (`c_abi = true`): `extern "C"` functions over every
    /// generated function, a `#[repr(C)]` `Params` and a C header.
    pub c_abi: bool,
    /// Also generate a Python package (`python = true`) beside a crate of its own
    /// (`cargo xtask gen MODEL --crate DIR` writes it to `DIR/python`).
    pub python: bool,
    /// The named frames close kinematic loops (`closed_chains = true`: two hands on one
    /// object): also generate the forward dynamics and the frames' kinematics in one function
    /// (`forward_dynamics_with_frames`), sharing their subexpressions, for the constrained
    /// dynamics.
    pub closed_chains: bool,
    /// Where the model file names each coordinate (byte range), in coordinate order: for the
    /// errors that only the derived equations reveal, such as a coordinate that moves no inertia.
    pub coordinate_spans: Vec<Range<usize>>,
}

/// A named frame fixed to a body: what the task-space functions give the pose, Jacobian and
/// bias acceleration of (a tool point, a URDF link).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpec {
    /// Name of the frame, unique in the model.
    pub name: String,
    /// The body it is fixed to.
    pub body: FrameBody,
    /// Its origin in the body's frame, m.
    pub position: Vec3,
    /// Its axes in the body's frame.
    pub rotation: Mat3,
}

/// The default `friction_smoothing`, rad/s (or m/s): the Coulomb friction reaches 96% of its value
/// at 2 v_s. Small enough that the smoothing is invisible at working speeds, large enough that the
/// friction's slope `f / v_s` does not make the equations stiff for explicit integrators.
pub const DEFAULT_FRICTION_SMOOTHING: f64 = 0.01;

/// A rigid body fixed to a named frame (`[[payload]]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    /// Name of the payload, unique in the model; its parameters are `<name>_mass`, ...
    pub name: String,
    /// The index in [`Model::frames`] of the frame it is fixed to.
    pub frame: usize,
    /// The rigid body, in the frame's axes and relative to its origin.
    pub link: Link,
}

/// The body a named frame is fixed to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameBody {
    /// The platform's body frame (at its CM).
    Platform,
    /// An arm's mount frame (on the platform, or on the inertial frame for a fixed base);
    /// the index of the arm.
    Mount(usize),
    /// The link moved by a joint of an arm.
    Link {
        /// The arm's index.
        arm: usize,
        /// The joint's index in the arm.
        joint: usize,
    },
}

/// The platform: a rigid body with six coordinates, CM position then Euler angles (paper eq. 3).
#[derive(Clone, Debug, PartialEq)]
pub struct Platform {
    /// Mass, kg.
    pub mass: f64,
    /// Inertia about the CM in the body frame, kg m^2, symmetric.
    pub inertia: Mat3,
    /// The intrinsic Euler sequence of the orientation.
    pub euler_order: EulerOrder,
    /// Names of the six coordinates: three positions, then the three angles in Euler order.
    pub coordinate_names: [String; 6],
    /// Where the platform came from when it came from a URDF link (`urdf = { file, link }`).
    pub urdf: Option<UrdfBase>,
}

/// A platform read from a URDF link and everything rigid to it: its frame has the link's axes
/// and its origin at the CM of the whole, which is where the URDF's base frame is not.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfBase {
    /// The URDF file, as the model file names it.
    pub file: String,
    /// The platform link.
    pub link: String,
    /// The origin of the link's frame in the platform frame (relative to the CM), m.
    pub origin: Vec3,
    /// The moving joints the platform holds rigid at zero (wheels, casters), by URDF name.
    pub held: Vec<String>,
}

/// A coordinate axis of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// The unit vector along this axis.
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => [1.0, 0.0, 0.0],
            Axis::Y => [0.0, 1.0, 0.0],
            Axis::Z => [0.0, 0.0, 1.0],
        }
    }
}

/// An intrinsic Euler sequence: `R = R_a(angle 1) R_b(angle 2) R_c(angle 3)`, each rotation about
/// an axis of the frame the previous ones produced. The paper's is `[Z, X, Y]` (yaw, roll, pitch).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EulerOrder(pub [Axis; 3]);

/// One spring-damper between a platform corner and the road (paper eqs 15-18).
#[derive(Clone, Debug, PartialEq)]
pub struct Corner {
    /// Name of the corner, unique in the model.
    pub name: String,
    /// Upper connection point in the platform frame, relative to the CM, m.
    pub point: Vec3,
    /// Spring stiffness K, N/m.
    pub stiffness: f64,
    /// Damping coefficient C, N s/m.
    pub damping: f64,
    /// Free length l0 of the spring, m.
    pub free_length: f64,
    /// How the wheel touches the road.
    pub contact: Contact,
}

/// How a corner's wheel touches the road.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Contact {
    /// The paper's linear spring-damper: its force `K δ + C δ̇` acts with either sign, so the
    /// spring pulls the platform down where a wheel would leave the road.
    #[default]
    Linear,
    /// A massless wheel that leaves the road: the force is `max(0, K δ + C δ̇)`.
    Unilateral,
}

/// A serial arm mounted on the platform.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    /// Name of the arm, unique in the model; its coordinates are named `<arm>_<joint>`.
    pub name: String,
    /// Mount point in the platform frame, relative to the CM (or in the frame of the
    /// [`Carrier`] link), m.
    pub mount: Vec3,
    /// Orientation of the mount frame in the platform frame, or the carrier link's (from
    /// roll-pitch-yaw).
    pub mount_rotation: Mat3,
    /// The joints from the mount outwards.
    pub joints: Vec<Joint>,
    /// For an arm from a URDF file: where each link of its chain is, in the frame of the body
    /// it became part of (a link merged by fixed joints keeps its placement), so that it can be
    /// named as a frame. Empty for an arm of `[[arm.joint]]` tables.
    pub urdf_links: Vec<LinkPlacement>,
    /// The URDF base link and everything fixed to it, carried rigidly by the platform at the
    /// mount (`base_mass = "platform"`), in the mount frame; `None` when the arm's base adds
    /// nothing to the dynamics.
    pub base_body: Option<Link>,
    /// For an arm from a URDF file: the joints the model file holds at a value (`locked`), by
    /// URDF name, with the value (rad or m), for the banner.
    pub locked: Vec<(String, f64)>,
    /// For an arm from a URDF file: the moving joints held rigid because they are on no path
    /// to a tip (`others = "locked"`, at zero) or follow a locked joint, by URDF name with the
    /// value, for the banner.
    pub held: Vec<(String, f64)>,
    /// The link of an earlier arm this arm is mounted on (`on = { arm, joint }`), which makes
    /// the model a kinematic tree; `None`: mounted on the platform (or the fixed base). The
    /// mount point and orientation are then in that link's frame.
    pub carrier: Option<Carrier>,
}

/// The link an arm is mounted on: the one moved by joint `joint` of arm `arm`, which comes
/// before it in the model (so coordinates stay numbered parents first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Carrier {
    /// The carrying arm's index, less than the carried arm's.
    pub arm: usize,
    /// The index of the joint in the carrying arm whose link carries the mount.
    pub joint: usize,
}

impl Arm {
    /// For each joint: the index among the arm's coordinates of the coordinate that drives it,
    /// with the multiplier and offset that give the joint's angle (1 and 0 for its own).
    pub fn drives(&self) -> Vec<(usize, f64, f64)> {
        let own: Vec<usize> = self
            .joints
            .iter()
            .scan(0, |next, j| {
                let index = *next;
                if j.drive == Drive::Coordinate {
                    *next += 1;
                }
                Some(index)
            })
            .collect();
        self.joints
            .iter()
            .enumerate()
            .map(|(i, j)| match j.drive {
                Drive::Coordinate => (own[i], 1.0, 0.0),
                Drive::Mimic {
                    leader,
                    multiplier,
                    offset,
                } => (own[leader], multiplier, offset),
            })
            .collect()
    }

    /// The joints that have a coordinate of their own, in order.
    pub fn coordinate_joints(&self) -> impl Iterator<Item = &Joint> {
        self.joints.iter().filter(|j| j.drive == Drive::Coordinate)
    }
}

impl Model {
    /// Names of the generalized coordinates in order: platform (if any), then every arm's joints.
    pub fn coordinate_names(&self) -> Vec<String> {
        let mut names: Vec<String> = match &self.platform {
            Some(p) => p.coordinate_names.to_vec(),
            None => Vec::new(),
        };
        for arm in &self.arms {
            names.extend(
                arm.coordinate_joints()
                    .map(|j| format!("{}_{}", arm.name, j.name)),
            );
        }
        names
    }

    /// Number of generalized coordinates N.
    pub fn dof(&self) -> usize {
        self.coordinate_names().len()
    }
}

/// An error in a model file, located where it can be located.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{path}: cannot read the model file: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a valid model: where, and what is wrong.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Invalid(Box<SourceError>),
}

/// Reads and validates a model file.
pub fn load(path: &Path) -> Result<Model, ModelError> {
    let display = path.display().to_string();
    let text = read_source(path, &display)?;
    parse_in(&text, &display, path.parent().unwrap_or(Path::new(".")))
}

/// The text of a model (or scenario) file; a byte that is not UTF-8 is an error at its line
/// and column. `display` names the file in errors.
pub fn read_source(path: &Path, display: &str) -> Result<String, ModelError> {
    let bytes = std::fs::read(path).map_err(|source| ModelError::Read {
        path: display.to_string(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.into_bytes();
        // Everything before the bad byte is valid text, so its line and column are exact.
        let before = String::from_utf8_lossy(&bytes[..at]).into_owned();
        let text = format!("{before}{}", String::from_utf8_lossy(&bytes[at..]));
        let message = format!(
            "byte 0x{:02x} is not UTF-8; the file must be UTF-8 text",
            bytes[at]
        );
        ModelError::Invalid(Box::new(SourceError::new(
            &text,
            display,
            before.len()..before.len() + 1,
            message,
        )))
    })
}

/// Parses and validates model text; `path` only labels the errors, and URDF files are looked
/// up relative to the current directory.
pub fn parse(text: &str, path: &str) -> Result<Model, ModelError> {
    parse_in(text, path, Path::new("."))
}

/// Parses and validates model text, looking up the URDF files it names relative to `dir` (the
/// model file's folder).
pub fn parse_in(text: &str, path: &str, dir: &Path) -> Result<Model, ModelError> {
    let located = |span: Range<usize>, message: String| {
        ModelError::Invalid(Box::new(SourceError::new(text, path, span, message)))
    };
    let raw: RawModel = toml::from_str(text)
        .map_err(|e| located(e.span().unwrap_or(0..0), e.message().trim_end().to_string()))?;
    // A value far outside physical sizes would overflow once multiplied by others and be
    // reported as whatever check it breaks first; name it instead.
    if let Some((span, message)) = crate::diagnostic::first_out_of_range(text) {
        return Err(located(span, message));
    }
    let mut notes = Vec::new();
    let mut model = raw
        .validate(text, &mut notes, dir)
        .map_err(|Located { span, message }| located(span, message))?;
    model.warnings = notes
        .into_iter()
        .map(|Located { span, message }| SourceError::new(text, path, span, message).to_string())
        .collect();
    Ok(model)
}

/// An error located at the first line of `text` that starts with `key =` (or at the start).
pub fn located_at_key(text: &str, path: &str, key: &str, message: String) -> ModelError {
    let offset = text
        .lines()
        .scan(0, |pos, line| {
            let start = *pos;
            *pos += line.len() + 1;
            Some((start, line))
        })
        .find(|(_, line)| {
            line.trim_start()
                .strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='))
        })
        .map_or(0, |(start, _)| start);
    let end = text[offset..].find('\n').map_or(text.len(), |n| offset + n);
    ModelError::Invalid(Box::new(SourceError::new(text, path, offset..end, message)))
}

/// A validation failure at a byte span of the source.
struct Located {
    span: Range<usize>,
    message: String,
}

fn fail<T>(span: Range<usize>, message: impl Into<String>) -> Result<T, Located> {
    Err(Located {
        span,
        message: message.into(),
    })
}

impl RawModel {
    pub(super) fn validate(
        self,
        text: &str,
        warnings: &mut Vec<Located>,
        dir: &Path,
    ) -> Result<Model, Located> {
        let name = check_model_name(&self.name)?;
        if let Some(problem) = crate::foreign_names::model_name_problem(&name, self.python) {
            return fail(self.name.span(), problem);
        }
        let gravity = finite_vec(&self.gravity, "gravity")?;
        // Arms first: a platform read from URDF stops where the arms' joints begin.
        let has_platform = self.platform.is_some();
        let platform_file = self
            .platform
            .as_ref()
            .and_then(|p| p.urdf.as_ref())
            .map(|u| dir.join(&u.get_ref().file));
        let mut arms = Vec::with_capacity(self.arms.len());
        let mut arm_names: Vec<String> = Vec::new();
        let mut arm_spans = Vec::new();
        let mut placements = Vec::with_capacity(self.arms.len());
        for raw in self.arms {
            let span = raw.name.span();
            let (arm, joint_spans, placement) =
                raw.validate(warnings, dir, has_platform, platform_file.as_deref())?;
            arm_spans.extend(joint_spans);
            if arm_names.contains(&arm.name) {
                return fail(span, format!("arm name `{}` is used twice", arm.name));
            }
            arm_names.push(arm.name.clone());
            arms.push(arm);
            placements.push(placement);
        }
        let (platform, mut coordinate_spans, platform_body) = match self.platform {
            Some(raw) => {
                let (platform, spans, body) = raw.validate(warnings, dir, &arms, &placements)?;
                (Some(platform), spans.to_vec(), body)
            }
            None => (None, Vec::new(), None),
        };
        coordinate_spans.extend(arm_spans);
        let urdf_platform = platform_body.as_ref();
        let owners = ownership::check(&arms, &placements, urdf_platform, text, warnings)?;
        mounts::place_arms(&mut arms, placements, urdf_platform, has_platform)?;
        let corners = platform::validate_corners(
            self.corners,
            platform.is_some(),
            urdf_platform,
            &owners,
            &arms,
        )?;
        let frames = validate_frames(self.frames, platform.is_some(), &arms)?;
        let closed_chains = closed_chains(self.closed_chains.as_ref(), &frames)?;
        let payloads = validate_payloads(self.payloads, &frames, &arms, warnings)?;
        let model = Model {
            name,
            gravity,
            bake_parameters: self.bake_parameters,
            derivatives: self.derivatives,
            platform,
            corners,
            arms,
            frames,
            payloads,
            regressor: self.regressor,
            c_abi: self.c_abi,
            python: self.python,
            closed_chains,
            friction_smoothing: match &self.friction_smoothing {
                Some(v) => friction_smoothing(v)?,
                None => DEFAULT_FRICTION_SMOOTHING,
            },
            warnings: Vec::new(),
            coordinate_spans,
        };
        let names = model.coordinate_names();
        if names.is_empty() {
            return fail(
                self.name.span(),
                "the model has no coordinates: add a [platform] or an [[arm]]",
            );
        }
        for (i, n) in names.iter().enumerate() {
            if let Some(first) = names[..i].iter().position(|m| m == n) {
                let first_line = text[..model.coordinate_spans[first].start]
                    .matches('\n')
                    .count()
                    + 1;
                return fail(
                    model.coordinate_spans[i].clone(),
                    format!(
                        "coordinate name `{n}` is used twice (arm coordinates are `<arm>_<joint>`; the first is named on line {first_line})"
                    ),
                );
            }
        }
        Ok(model)
    }
}
