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

mod mounts;

/// A 3-vector of numbers from the model file.
pub type Vec3 = [f64; 3];
/// A 3x3 matrix of numbers from the model file, row-major.
pub type Mat3 = [[f64; 3]; 3];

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

/// Where a URDF link sits once the chain is reduced to moving joints.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkPlacement {
    /// The URDF link's name.
    pub name: String,
    /// The joint (index in the arm) whose link it is part of; `None`: the mount frame.
    pub joint: Option<usize>,
    /// Its origin in that frame, m.
    pub position: Vec3,
    /// Its axes in that frame.
    pub rotation: Mat3,
}

/// How a joint moves its link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; the coordinate is an angle, rad.
    Revolute,
    /// Translation along the axis; the coordinate is a distance, m.
    Prismatic,
}

/// A joint and the link it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name of the joint, unique in its arm.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// Origin of the joint frame in the parent link's frame, m.
    pub origin: Vec3,
    /// Orientation of the joint frame (at zero coordinate) in the parent link's frame.
    pub origin_rotation: Mat3,
    /// The link the joint moves; its frame is the joint frame.
    pub link: Link,
    /// The joint whose link this one hangs from (its index in the arm, always before this
    /// one); `None`: the arm's mount. An arm of `[[arm.joint]]` tables is a chain (each joint
    /// hangs from the one before); a URDF arm can branch where a mimic joint sits beside the
    /// chain (a gripper's second finger).
    pub parent: Option<usize>,
    /// Whether the joint has a coordinate of its own or follows another (a URDF `<mimic>`).
    pub drive: Drive,
    /// The joint's name in the URDF file it came from, when it came from one: the name the
    /// generated documentation quotes beside the coordinate's.
    pub urdf_name: Option<String>,
    /// What the joint's drive adds: rotor inertia, viscous damping, Coulomb friction.
    pub drive_train: DriveTrain,
}

/// A joint's actuator and transmission: `τ_joint = a qdd + d qd + f tanh(qd / v_s)` on top of
/// the rigid bodies' (`v_s` the model's `friction_smoothing`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveTrain {
    /// Armature: the rotor's inertia reflected through the gear (`J_m G²`), kg m² or kg, added
    /// to H's diagonal.
    pub armature: f64,
    /// Viscous damping, N m s/rad or N s/m.
    pub damping: f64,
    /// Coulomb friction, N m or N.
    pub friction: f64,
}

/// What sets a joint's angle (or slide).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Its own generalized coordinate.
    Coordinate,
    /// `multiplier * q + offset` of the coordinate of another joint of the same arm (URDF
    /// `<mimic>`): the joint adds no coordinate, and the equations of motion are those of the
    /// system reduced by `q_full = S q + offset` (`H = Sᵀ H_full S`).
    Mimic {
        /// Index in the arm of the joint it follows, whose drive is [`Drive::Coordinate`].
        leader: usize,
        /// Factor on the leader's coordinate.
        multiplier: f64,
        /// Added to the product, rad or m.
        offset: f64,
    },
}

/// The inertial properties of a link, in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vec3,
    /// Inertia about the CM in the link frame, kg m^2, symmetric.
    pub inertia: Mat3,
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

/// A vector as written: any number of components, checked to be three by [`vec3`] so that a
/// fourth is an error rather than dropped.
type RawVec3 = Spanned<Vec<f64>>;
/// A matrix as written, checked to be 3 x 3 by [`mat3`].
type RawMat3 = Spanned<Vec<Vec<f64>>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: Spanned<String>,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    gravity: RawVec3,
    #[serde(default)]
    bake_parameters: bool,
    #[serde(default)]
    derivatives: bool,
    #[serde(default)]
    friction_smoothing: Option<Spanned<f64>>,
    #[serde(default)]
    regressor: bool,
    #[serde(default)]
    c_abi: bool,
    #[serde(default)]
    python: bool,
    platform: Option<RawPlatform>,
    #[serde(default, rename = "corner")]
    corners: Vec<RawCorner>,
    #[serde(default, rename = "arm")]
    arms: Vec<RawArm>,
    #[serde(default, rename = "frame")]
    frames: Vec<RawFrame>,
    #[serde(default, rename = "payload")]
    payloads: Vec<RawPayload>,
}

/// A `[[payload]]` table: a rigid body fixed to a named frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPayload {
    name: Spanned<String>,
    frame: Spanned<String>,
    mass: Spanned<f64>,
    #[serde(default)]
    com: Option<RawVec3>,
    inertia: RawMat3,
}

/// A `[[frame]]` table: a named frame on the platform (`body = "platform"`), on an arm's mount
/// (`arm` alone), on the link of one of its joints (`arm` and `joint`), or on a link of its URDF
/// file (`arm` and `link`), placed by `position` and `rpy` in that body's frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    name: Spanned<String>,
    #[serde(default)]
    body: Option<Spanned<String>>,
    #[serde(default)]
    arm: Option<Spanned<String>>,
    #[serde(default)]
    joint: Option<Spanned<String>>,
    #[serde(default)]
    link: Option<Spanned<String>>,
    #[serde(default)]
    position: Option<RawVec3>,
    #[serde(default)]
    rpy: Option<RawVec3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlatform {
    #[serde(default)]
    mass: Option<Spanned<f64>>,
    #[serde(default)]
    inertia: Option<RawMat3>,
    euler_order: Spanned<String>,
    coordinates: Option<Spanned<Vec<Spanned<String>>>>,
    /// The platform's body from a URDF link and what is rigid to it, instead of `mass` and
    /// `inertia`.
    #[serde(default)]
    urdf: Option<Spanned<RawPlatformUrdf>>,
}

/// `[platform] urdf = { file, link }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlatformUrdf {
    file: String,
    link: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCorner {
    name: Spanned<String>,
    #[serde(default)]
    point: Option<RawVec3>,
    /// A link of the platform's URDF body whose origin is the upper point, instead of `point`.
    #[serde(default)]
    link: Option<Spanned<String>>,
    stiffness: Spanned<f64>,
    damping: Spanned<f64>,
    free_length: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    name: Spanned<String>,
    #[serde(default)]
    mount: Option<RawVec3>,
    /// The link of an earlier arm this one is mounted on.
    #[serde(default)]
    on: Option<Spanned<RawCarrier>>,
    #[serde(default)]
    mount_rpy: Option<RawVec3>,
    #[serde(default, rename = "joint")]
    joints: Option<Spanned<Vec<RawJoint>>>,
    #[serde(default)]
    urdf: Option<Spanned<RawUrdf>>,
}

/// `on = { arm = "torso", joint = "lift" }`, or `link = "..."` of a URDF arm.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCarrier {
    arm: String,
    #[serde(default)]
    joint: Option<String>,
    #[serde(default)]
    link: Option<String>,
}

/// An arm taken from a URDF file: the chain from link `base` to link `tip`, or the tree from
/// `base` to the links `tips`, or (neither) everything below `base`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUrdf {
    file: String,
    base: String,
    #[serde(default)]
    tip: Option<String>,
    #[serde(default)]
    tips: Option<Vec<String>>,
    /// What becomes of the moving joints on no path to a tip: `"left_out"` (the default) or
    /// `"locked"` (held at zero, their links kept).
    #[serde(default)]
    others: Option<Spanned<String>>,
    /// Coordinate names for URDF joints whose own names are not snake_case, by URDF name.
    #[serde(default)]
    rename: std::collections::BTreeMap<String, String>,
    /// Moving joints held at a value (rad or m), by URDF name: their links merge rigidly into
    /// the link they hang from, at that configuration.
    #[serde(default)]
    locked: std::collections::BTreeMap<String, f64>,
    /// The armature (reflected rotor inertia) of moving joints, by URDF name: URDF has no
    /// element for it.
    #[serde(default)]
    armature: std::collections::BTreeMap<String, f64>,
    /// What the mass of the URDF base link (and of what is fixed to it) is: `"platform"`
    /// (carried by the platform at the mount) or `"ignore"` (already in the platform's mass).
    #[serde(default)]
    base_mass: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: Spanned<String>,
    kind: Spanned<String>,
    axis: RawVec3,
    origin: RawVec3,
    #[serde(default)]
    origin_rpy: Option<RawVec3>,
    link: RawLink,
    #[serde(default)]
    armature: Option<Spanned<f64>>,
    #[serde(default)]
    damping: Option<Spanned<f64>>,
    #[serde(default)]
    friction: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLink {
    mass: Spanned<f64>,
    com: RawVec3,
    inertia: RawMat3,
}

impl RawModel {
    fn validate(
        self,
        text: &str,
        warnings: &mut Vec<Located>,
        dir: &Path,
    ) -> Result<Model, Located> {
        let name = check_model_name(&self.name)?;
        let gravity = finite_vec(&self.gravity, "gravity")?;
        // Arms first: a platform read from URDF stops where the arms' joints begin.
        let has_platform = self.platform.is_some();
        let mut arms = Vec::with_capacity(self.arms.len());
        let mut arm_names: Vec<String> = Vec::new();
        let mut arm_spans = Vec::new();
        let mut placements = Vec::with_capacity(self.arms.len());
        for raw in self.arms {
            let span = raw.name.span();
            let (arm, joint_spans, placement) = raw.validate(warnings, dir, has_platform)?;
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
        mounts::place_arms(&mut arms, placements, urdf_platform)?;
        let mut corners = Vec::with_capacity(self.corners.len());
        let mut corner_names: Vec<String> = Vec::new();
        let mut corner_spans = Vec::new();
        for raw in self.corners {
            if platform.is_none() {
                return fail(
                    raw.name.span(),
                    "a suspension corner needs a [platform] to attach to",
                );
            }
            let span = raw.name.span();
            let corner = raw.validate(urdf_platform)?;
            if corner_names.contains(&corner.name) {
                return fail(span, format!("corner name `{}` is used twice", corner.name));
            }
            corner_names.push(corner.name.clone());
            corner_spans.push(span);
            corners.push(corner);
        }
        // A corner's `<corner>_damping` and a joint's `<arm>_<joint>_damping` are both Params
        // fields: a corner may not be named as a joint's coordinate.
        for (corner, span) in corners.iter().zip(&corner_spans) {
            let taken = arms.iter().any(|a| {
                a.joints
                    .iter()
                    .any(|j| corner.name == format!("{}_{}", a.name, j.name))
            });
            if taken {
                return fail(
                    span.clone(),
                    format!(
                        "corner name `{}` is the name of an arm joint's coordinate, whose parameters (`{}_damping`) it would share; choose another",
                        corner.name, corner.name
                    ),
                );
            }
        }
        let frames = validate_frames(self.frames, platform.is_some(), &arms)?;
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

/// The `[[frame]]` tables, each on a body the model has, names unique.
fn validate_frames(
    raw: Vec<RawFrame>,
    has_platform: bool,
    arms: &[Arm],
) -> Result<Vec<FrameSpec>, Located> {
    let mut frames: Vec<FrameSpec> = Vec::with_capacity(raw.len());
    for f in raw {
        let name = identifier(&f.name, "frame name")?;
        if frames.iter().any(|g| g.name == name) {
            return fail(f.name.span(), format!("frame name `{name}` is used twice"));
        }
        let (body, placement) = frame_body(&f, has_platform, arms)?;
        let position = match &f.position {
            Some(p) => finite_vec(p, "frame position")?,
            None => [0.0; 3],
        };
        let rotation = rotation(f.rpy.as_ref())?;
        // The placement given is relative to the named link, itself placed in its body.
        let (link_rotation, link_position) = placement;
        let moved = mat_vec(&link_rotation, &position);
        frames.push(FrameSpec {
            name,
            body,
            position: std::array::from_fn(|i| link_position[i] + moved[i]),
            rotation: mat_mul(&link_rotation, &rotation),
        });
    }
    Ok(frames)
}

/// The `[[payload]]` tables, each on a frame the model has, names unique and apart from the
/// names whose parameters theirs would share (`platform`, an arm's `<arm>_<joint>` and
/// `<arm>_base`).
fn validate_payloads(
    raw: Vec<RawPayload>,
    frames: &[FrameSpec],
    arms: &[Arm],
    warnings: &mut Vec<Located>,
) -> Result<Vec<Payload>, Located> {
    let mut payloads: Vec<Payload> = Vec::with_capacity(raw.len());
    for p in raw {
        let name = identifier(&p.name, "payload name")?;
        if payloads.iter().any(|q| q.name == name) {
            return fail(
                p.name.span(),
                format!("payload name `{name}` is used twice"),
            );
        }
        let taken = name == "platform"
            || arms.iter().any(|a| {
                name == format!("{}_base", a.name)
                    || a.joints
                        .iter()
                        .any(|j| name == format!("{}_{}", a.name, j.name))
            });
        if taken {
            return fail(
                p.name.span(),
                format!(
                    "payload name `{name}` would share its parameters (`{name}_mass`, ...) with a body of the model; choose another"
                ),
            );
        }
        let Some(frame) = frames.iter().position(|f| &f.name == p.frame.get_ref()) else {
            let known: Vec<&str> = frames.iter().map(|f| f.name.as_str()).collect();
            return fail(
                p.frame.span(),
                format!(
                    "payload `{name}` names the frame `{}`, and the model has no such [[frame]]{}",
                    p.frame.get_ref(),
                    if known.is_empty() {
                        String::new()
                    } else {
                        format!("; it has {}", known.join(", "))
                    }
                ),
            );
        };
        let com = match &p.com {
            Some(c) => finite_vec(c, "payload centre of mass")?,
            None => [0.0; 3],
        };
        payloads.push(Payload {
            name,
            frame,
            link: Link {
                mass: positive(&p.mass, "payload mass")?,
                com,
                inertia: inertia(&p.inertia, warnings)?,
            },
        });
    }
    Ok(payloads)
}

/// The body a `[[frame]]` names, and the placement in it of the URDF link it names (identity
/// when it names none).
fn frame_body(
    f: &RawFrame,
    has_platform: bool,
    arms: &[Arm],
) -> Result<(FrameBody, (Mat3, Vec3)), Located> {
    let here = (IDENTITY, [0.0; 3]);
    match (&f.body, &f.arm) {
        (Some(body), None)
            if body.get_ref() == "platform" && f.joint.is_none() && f.link.is_none() =>
        {
            if !has_platform {
                return fail(body.span(), "the model has no platform to fix the frame to");
            }
            Ok((FrameBody::Platform, here))
        }
        (Some(body), None) => fail(
            body.span(),
            format!(
                "unknown frame body `{}`: a frame is on `body = \"platform\"`, or on `arm = ...` with `joint = ...` or `link = ...`",
                body.get_ref()
            ),
        ),
        (None, Some(arm_name)) => {
            let Some(index) = arms.iter().position(|a| &a.name == arm_name.get_ref()) else {
                let known: Vec<&str> = arms.iter().map(|a| a.name.as_str()).collect();
                return fail(
                    arm_name.span(),
                    format!(
                        "the model has no arm `{}`; it has {}",
                        arm_name.get_ref(),
                        known.join(", ")
                    ),
                );
            };
            let arm = &arms[index];
            match (&f.joint, &f.link) {
                (None, None) => Ok((FrameBody::Mount(index), here)),
                (Some(joint), None) => {
                    let Some(j) = arm.joints.iter().position(|j| &j.name == joint.get_ref()) else {
                        let known: Vec<&str> = arm.joints.iter().map(|j| j.name.as_str()).collect();
                        return fail(
                            joint.span(),
                            format!(
                                "arm `{}` has no joint `{}`; it has {}",
                                arm.name,
                                joint.get_ref(),
                                known.join(", ")
                            ),
                        );
                    };
                    Ok((
                        FrameBody::Link {
                            arm: index,
                            joint: j,
                        },
                        here,
                    ))
                }
                (None, Some(link)) => {
                    let Some(placement) = arm.urdf_links.iter().find(|l| &l.name == link.get_ref())
                    else {
                        let message = if arm.urdf_links.is_empty() {
                            format!(
                                "arm `{}` is not from a URDF file, so it has no link `{}`: name a `joint`",
                                arm.name,
                                link.get_ref()
                            )
                        } else {
                            let known: Vec<&str> =
                                arm.urdf_links.iter().map(|l| l.name.as_str()).collect();
                            format!(
                                "the URDF chain of arm `{}` has no link `{}`; it has {}",
                                arm.name,
                                link.get_ref(),
                                known.join(", ")
                            )
                        };
                        return fail(link.span(), message);
                    };
                    let body = match placement.joint {
                        None => FrameBody::Mount(index),
                        Some(j) => FrameBody::Link {
                            arm: index,
                            joint: j,
                        },
                    };
                    Ok((body, (placement.rotation, placement.position)))
                }
                (Some(joint), Some(_)) => fail(
                    joint.span(),
                    "a frame names a `joint` or a `link`, not both",
                ),
            }
        }
        (Some(body), Some(_)) => fail(
            body.span(),
            "a frame is on `body = \"platform\"` or on an `arm`, not both",
        ),
        (None, None) => fail(
            f.name.span(),
            "a frame needs the body it is fixed to: `body = \"platform\"`, or `arm = ...` (with `joint = ...` or `link = ...`)",
        ),
    }
}

/// `m v`.
pub(crate) fn mat_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| (0..3).map(|k| m[i][k] * v[k]).sum())
}

/// `a b`.
pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// A platform, the spans of its coordinates' names, and its URDF body when it has one.
type ReadPlatform = (Platform, [Range<usize>; 6], Option<mounts::UrdfPlatform>);

impl RawPlatform {
    /// The platform, with the source span of each coordinate's name (for errors about them),
    /// and its URDF body when it is read from one.
    fn validate(
        self,
        warnings: &mut Vec<Located>,
        dir: &Path,
        arms: &[Arm],
        placements: &[mounts::ArmPlacement],
    ) -> Result<ReadPlatform, Located> {
        let (mass, inertia, urdf) = match (self.urdf, &self.mass, &self.inertia) {
            (Some(raw), None, None) => {
                let read = mounts::urdf_platform(raw, dir, arms, placements, warnings)?;
                (read.body.body.mass, read.body.body.inertia, Some(read))
            }
            (None, Some(mass), Some(matrix)) => (
                positive(mass, "platform mass")?,
                inertia(matrix, warnings)?,
                None,
            ),
            (Some(raw), _, _) => {
                return fail(
                    raw.span(),
                    "the platform's mass and inertia come from `urdf` or from `mass` and `inertia`, not both",
                );
            }
            (None, mass, _) => {
                let span = mass.as_ref().map_or(self.euler_order.span(), |m| m.span());
                return fail(
                    span,
                    "the [platform] needs `mass` and `inertia`, or `urdf = { file, link }` to read them from a URDF link",
                );
            }
        };
        let euler_order = euler_order(&self.euler_order)?;
        let (coordinate_names, spans) = match self.coordinates {
            Some(names) => {
                let list = names.get_ref();
                if list.len() != 6 {
                    return fail(
                        names.span(),
                        format!(
                            "the platform has 6 coordinates (3 positions, then the 3 Euler angles); `coordinates` names {}",
                            list.len()
                        ),
                    );
                }
                for n in list {
                    check_identifier(n.get_ref(), n.span(), "coordinate name")?;
                }
                (
                    std::array::from_fn(|i| list[i].get_ref().clone()),
                    std::array::from_fn(|i| list[i].span()),
                )
            }
            None => {
                let angle = |a: Axis| match a {
                    Axis::X => "roll",
                    Axis::Y => "pitch",
                    Axis::Z => "yaw",
                };
                let [a, b, c] = euler_order.0;
                (
                    ["x", "y", "z", angle(a), angle(b), angle(c)].map(String::from),
                    std::array::from_fn(|_| self.euler_order.span()),
                )
            }
        };
        let platform = Platform {
            mass,
            inertia,
            euler_order,
            coordinate_names,
            urdf: urdf.as_ref().map(|u| u.base.clone()),
        };
        Ok((platform, spans, urdf))
    }
}

impl RawCorner {
    fn validate(self, urdf_platform: Option<&mounts::UrdfPlatform>) -> Result<Corner, Located> {
        let point = match (&self.point, &self.link) {
            (Some(point), None) => finite_vec(point, "corner point")?,
            (None, Some(link)) => mounts::corner_point(link, urdf_platform)?,
            (Some(point), Some(_)) => {
                return fail(
                    point.span(),
                    "a corner's upper point is its `point` or the origin of its URDF `link`, not both",
                );
            }
            (None, None) => {
                return fail(
                    self.name.span(),
                    "a corner needs its upper `point` on the platform, or the URDF `link` whose origin it is",
                );
            }
        };
        Ok(Corner {
            name: identifier(&self.name, "corner name")?,
            point,
            stiffness: positive(&self.stiffness, "stiffness")?,
            damping: non_negative(&self.damping, "damping")?,
            free_length: positive(&self.free_length, "free length")?,
        })
    }
}

impl RawArm {
    /// The arm, with the source span that names each of its joints and what [`mounts`] needs to
    /// place it (its mount comes from the platform's URDF body or a carrying arm's link).
    fn validate(
        self,
        warnings: &mut Vec<Located>,
        dir: &Path,
        has_platform: bool,
    ) -> Result<(Arm, Vec<Range<usize>>, mounts::ArmPlacement), Located> {
        let name = identifier(&self.name, "arm name")?;
        let mount = match &self.mount {
            Some(mount) => finite_vec(mount, "mount point")?,
            None => [0.0; 3],
        };
        if let (None, None, Some(rpy)) = (&self.mount, &self.on, &self.mount_rpy) {
            return fail(
                rpy.span(),
                "`mount_rpy` without a `mount`: an arm mounted where the platform's URDF file places its base link takes that link's orientation",
            );
        }
        let mount_rotation = rotation(self.mount_rpy.as_ref())?;
        // Neither a mount nor a carrier: the base link is part of the platform's URDF body.
        let of_platform = self.mount.is_none() && self.on.is_none();
        let mut placement = mounts::ArmPlacement {
            name_span: self.name.span(),
            mount_given: self.mount.is_some(),
            on: self.on,
            urdf: None,
        };
        let mut urdf_links = Vec::new();
        let mut base_body = None;
        let mut locked = Vec::new();
        let mut held = Vec::new();
        let (joints, spans) = match (self.joints, self.urdf) {
            (Some(joints), None) => toml_joints(&name, joints, warnings)?,
            (None, Some(urdf)) => {
                let span = urdf.span();
                placement.urdf = Some(mounts::UrdfArm {
                    path: dir.join(&urdf.get_ref().file),
                    base: urdf.get_ref().base.clone(),
                    span: span.clone(),
                    locked: urdf.get_ref().locked.clone(),
                });
                let chain = urdf_joints(urdf, dir, warnings, has_platform, of_platform)?;
                urdf_links = chain.links;
                locked = chain.locked;
                held = chain.held;
                base_body = chain.base_body;
                let coordinates = chain
                    .joints
                    .iter()
                    .filter(|j| j.drive == Drive::Coordinate)
                    .count();
                (chain.joints, vec![span; coordinates])
            }
            (Some(joints), Some(_)) => {
                return fail(
                    joints.span(),
                    format!(
                        "arm `{name}` has both [[arm.joint]] tables and a `urdf` key; give one"
                    ),
                );
            }
            (None, None) => {
                return fail(
                    self.name.span(),
                    format!("arm `{name}` has no joints: add [[arm.joint]] tables or a `urdf` key"),
                );
            }
        };
        let arm = Arm {
            name,
            mount,
            mount_rotation,
            joints,
            urdf_links,
            base_body,
            locked,
            held,
            carrier: None,
        };
        Ok((arm, spans, placement))
    }
}

/// The joints an arm lists in the model file, with the spans of their names.
fn toml_joints(
    arm: &str,
    joints: Spanned<Vec<RawJoint>>,
    warnings: &mut Vec<Located>,
) -> Result<(Vec<Joint>, Vec<Range<usize>>), Located> {
    let span = joints.span();
    let raw_joints = joints.into_inner();
    if raw_joints.is_empty() {
        return fail(span, format!("arm `{arm}` has no joints"));
    }
    let mut out: Vec<Joint> = Vec::with_capacity(raw_joints.len());
    let mut spans = Vec::with_capacity(raw_joints.len());
    for raw in raw_joints {
        let span = raw.name.span();
        let mut joint = raw.validate(warnings)?;
        joint.parent = out.len().checked_sub(1);
        if out.iter().any(|j| j.name == joint.name) {
            return fail(
                span,
                format!("joint name `{}` is used twice in arm `{arm}`", joint.name),
            );
        }
        out.push(joint);
        spans.push(span);
    }
    Ok((out, spans))
}

/// The URDF chain an arm names, its joints validated like the model file's own.
fn urdf_joints(
    urdf: Spanned<RawUrdf>,
    dir: &Path,
    warnings: &mut Vec<Located>,
    has_platform: bool,
    of_platform: bool,
) -> Result<crate::urdf::Chain, Located> {
    let span = urdf.span();
    let RawUrdf {
        file,
        base,
        tip,
        tips,
        others,
        rename,
        locked,
        armature,
        base_mass,
    } = urdf.into_inner();
    let base_mass = match (of_platform, &base_mass) {
        (true, Some(value)) => {
            return fail(
                value.span(),
                "an arm without a `mount` stands on the platform's URDF body, which already holds its base link: `base_mass` has nothing to say (give a `mount` to place the arm yourself)",
            );
        }
        (true, None) => crate::urdf::BaseMass::OfPlatform,
        (false, _) => base_mass_of(base_mass.as_ref(), has_platform)?,
    };
    let tips = match (tip, tips) {
        (Some(tip), None) => vec![tip],
        (None, Some(tips)) if tips.is_empty() => {
            return fail(
                span,
                "`tips` is empty: name the links the tree reaches, or leave `tips` out for everything below `base`",
            );
        }
        (None, Some(tips)) => tips,
        (None, None) => Vec::new(),
        (Some(_), Some(_)) => {
            return fail(
                span,
                "a URDF arm names one `tip` or a list of `tips`, not both",
            );
        }
    };
    let others = match others.as_ref().map(|o| (o.get_ref().as_str(), o.span())) {
        None | Some(("left_out", _)) => crate::urdf::Others::LeftOut,
        Some(("locked", _)) => crate::urdf::Others::Locked,
        Some((other, span)) => {
            return fail(
                span,
                format!("unknown `others` `{other}`, expected \"left_out\" or \"locked\""),
            );
        }
    };
    let options = crate::urdf::Options {
        locked: &locked,
        base_mass,
        others,
    };
    let mut chain = crate::urdf::chain(&dir.join(&file), &file, &base, &tips, &options)
        .or_else(|message| fail(span.clone(), message))?;
    warnings.extend(chain.warnings.drain(..).map(|message| Located {
        span: span.clone(),
        message,
    }));
    for (joint, value) in &armature {
        let Some(j) = chain.joints.iter_mut().find(|j| &j.name == joint) else {
            return fail(
                span,
                format!(
                    "`armature` names `{joint}`, which is not a moving joint of the URDF chain"
                ),
            );
        };
        if !(value.is_finite() && *value >= 0.0) {
            return fail(
                span,
                format!(
                    "the armature of joint `{joint}` must be finite and not negative, got {value}"
                ),
            );
        }
        j.drive_train.armature = *value;
    }
    for (from, to) in &rename {
        if !chain.joints.iter().any(|j| &j.name == from) {
            return fail(
                span,
                format!("`rename` names `{from}`, which is not a moving joint of the URDF chain"),
            );
        }
        check_identifier(to, span.clone(), "renamed URDF joint")?;
    }
    // Vendors name joints as they like (`FR_hip_joint`, `J1`, `joint_8.0`): a name that is not
    // snake_case becomes one, unless the model file renames it.
    // Only the names the tool chose are worth a warning: a `rename` is the user's own choice.
    let mut mapped = Vec::new();
    for joint in &mut chain.joints {
        let name = match rename.get(&joint.name) {
            Some(to) => to.clone(),
            None if is_snake_case(&joint.name) && !RUST_KEYWORDS.contains(&joint.name.as_str()) => {
                continue;
            }
            None => {
                let name = snake_case_of(&joint.name);
                mapped.push(format!("`{}` as `{name}`", joint.name));
                name
            }
        };
        joint.name = name;
    }
    if !mapped.is_empty() {
        warnings.push(Located {
            span: span.clone(),
            message: format!(
                "URDF joints named as coordinates: {} (choose other names with `rename = {{ \"URDF name\" = \"name\" }}`)",
                mapped.join(", ")
            ),
        });
    }
    let mut names: Vec<&str> = Vec::new();
    for joint in &chain.joints {
        check_identifier(&joint.name, span.clone(), "URDF joint name")?;
        if names.contains(&joint.name.as_str()) {
            return fail(
                span,
                format!(
                    "joint name `{}` is used twice in the URDF chain (two URDF names map to it: give one another with `rename`)",
                    joint.name
                ),
            );
        }
        // The base body's parameters are `<arm>_base_mass`, ...: a joint of that name would
        // share them.
        if chain.base_body.is_some() && joint.name == "base" {
            return fail(
                span,
                "a joint named `base` would share its parameters with the base link that `base_mass = \"platform\"` adds: give it another name with `rename`",
            );
        }
        names.push(&joint.name);
    }
    // Each URDF link's inertia was checked on import (codegen::urdf), where the link can be
    // named; what merging them gives is the inertia of bodies that have them.
    Ok(chain)
}

/// The `base_mass` of a URDF arm; `"platform"` needs a platform to carry it.
fn base_mass_of(
    value: Option<&Spanned<String>>,
    has_platform: bool,
) -> Result<crate::urdf::BaseMass, Located> {
    use crate::urdf::BaseMass;
    let Some(value) = value else {
        return Ok(BaseMass::Unstated);
    };
    match value.get_ref().as_str() {
        "platform" if has_platform => Ok(BaseMass::Platform),
        "platform" => fail(
            value.span(),
            "`base_mass = \"platform\"` needs a [platform] to carry the base link; on a fixed base the base link does not move (say `\"ignore\"`)",
        ),
        "ignore" => Ok(BaseMass::Ignore),
        other => fail(
            value.span(),
            format!("unknown `base_mass` `{other}`, expected \"platform\" or \"ignore\""),
        ),
    }
}

/// A snake_case name for a vendor's joint name: lower case, every other character an
/// underscore, no doubled, leading or trailing underscore, a leading digit prefixed by `j`, a
/// keyword suffixed by `_joint` (`FR_hip_joint` -> `fr_hip_joint`, `J1` -> `j1`,
/// `joint_8.0` -> `joint_8_0`, `2nd` -> `j2nd`).
pub fn snake_case_of(name: &str) -> String {
    let lowered: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let words: Vec<&str> = lowered.split('_').filter(|w| !w.is_empty()).collect();
    let mut out = words.join("_");
    if out.is_empty() {
        out = "joint".into();
    }
    if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'j');
    }
    if RUST_KEYWORDS.contains(&out.as_str()) {
        out.push_str("_joint");
    }
    out
}

impl RawJoint {
    fn validate(self, warnings: &mut Vec<Located>) -> Result<Joint, Located> {
        let kind = match self.kind.get_ref().as_str() {
            "revolute" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                return fail(
                    self.kind.span(),
                    format!("unknown joint kind `{other}`, expected `revolute` or `prismatic`"),
                );
            }
        };
        let axis = finite_vec(&self.axis, "joint axis")?;
        let Some((unit, length)) = unit_vector(axis) else {
            return fail(
                self.axis.span(),
                "the joint axis must not be the zero vector",
            );
        };
        if (length - 1.0).abs() > 1e-12 {
            warnings.push(Located {
                span: self.axis.span(),
                message: format!(
                    "the joint axis {axis:?} is not of unit length; normalized to {unit:?}"
                ),
            });
        }
        Ok(Joint {
            name: identifier(&self.name, "joint name")?,
            kind,
            axis: unit,
            origin: finite_vec(&self.origin, "joint origin")?,
            origin_rotation: rotation(self.origin_rpy.as_ref())?,
            link: Link {
                mass: non_negative(&self.link.mass, "link mass")?,
                com: finite_vec(&self.link.com, "link centre of mass")?,
                inertia: inertia(&self.link.inertia, warnings)?,
            },
            parent: None,
            drive: Drive::Coordinate,
            urdf_name: None,
            drive_train: DriveTrain {
                armature: optional_non_negative(self.armature.as_ref(), "armature")?,
                damping: optional_non_negative(self.damping.as_ref(), "joint damping")?,
                friction: optional_non_negative(self.friction.as_ref(), "joint friction")?,
            },
        })
    }
}

/// An optional value of the model file that must not be negative; zero when absent.
fn optional_non_negative(value: Option<&Spanned<f64>>, what: &str) -> Result<f64, Located> {
    value.map_or(Ok(0.0), |v| non_negative(v, what))
}

/// `v / |v|` and `|v|`, `None` for a vector too short to give a direction. The length is taken
/// of `v` scaled by its largest component, so that neither huge components (whose squares
/// overflow) nor tiny ones (whose squares underflow) lose the direction.
pub fn unit_vector(v: Vec3) -> Option<(Vec3, f64)> {
    let largest = v.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    let scaled = v.map(|c| c / largest);
    let norm = scaled.iter().map(|c| c * c).sum::<f64>().sqrt();
    let length = largest * norm;
    if length < 1e-9 {
        return None;
    }
    Some((scaled.map(|c| c / norm), length))
}

fn identifier(value: &Spanned<String>, what: &str) -> Result<String, Located> {
    check_identifier(value.get_ref(), value.span(), what)?;
    Ok(value.get_ref().clone())
}

/// Whether `name` is a name of the model file: lower-case words of letters and digits joined
/// by single underscores, the first starting with a letter (`front_left`, `a1_q2`). No leading,
/// trailing or doubled underscore: those are not snake_case to rustc (a warning in every
/// generated file) and `__` would make the model's type name empty.
pub fn is_snake_case(name: &str) -> bool {
    let mut words = name.split('_');
    let first_starts_with_letter = words
        .next()
        .and_then(|w| w.chars().next())
        .is_some_and(|c| c.is_ascii_lowercase());
    first_starts_with_letter
        && name.split('_').all(|w| {
            !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())
        })
}

fn check_identifier(name: &str, span: Range<usize>, what: &str) -> Result<(), Located> {
    if !is_snake_case(name) {
        return fail(
            span,
            format!(
                "{what} `{name}` must be snake_case: lower-case letters and digits in words joined by single underscores, starting with a letter (like `front_left`)"
            ),
        );
    }
    if RUST_KEYWORDS.contains(&name) {
        return fail(
            span,
            format!("{what} `{name}` is a Rust keyword; choose another name"),
        );
    }
    Ok(())
}

/// The model name names a module of the generated crate and, in CamelCase, the model's type
/// in that module, which must not be a type the module also uses.
fn check_model_name(value: &Spanned<String>) -> Result<String, Located> {
    let name = identifier(value, "model name")?;
    if RESERVED_MODEL_NAMES.contains(&name.as_str()) {
        let type_name = crate::emit::camel_case(&name);
        return fail(
            value.span(),
            format!(
                "model name `{name}` would name the model's type `{type_name}`, which the generated code already uses; choose another name"
            ),
        );
    }
    Ok(name)
}

/// Model names whose CamelCase is a type or trait the generated code names (`Params`, the
/// derives, `Option`, the traits a crate of its own re-exports beside the model's items), or
/// whose module would hide a crate of the standard library.
const RESERVED_MODEL_NAMES: &[&str] = &[
    "params",
    // The traits a crate of its own re-exports at its root beside the model's items.
    "dynamics",
    "kinematics",
    "linearization",
    "parameters",
    "model_visitor",
    "default",
    "clone",
    "copy",
    "debug",
    "partial_eq",
    "eq",
    "option",
    "some",
    "none",
    "std",
    "core",
    "alloc",
];

fn finite(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = *value.get_ref();
    if !v.is_finite() {
        return fail(
            value.span(),
            format!("{what} must be a finite number, got {v}"),
        );
    }
    Ok(v)
}

fn positive(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = finite(value, what)?;
    if v <= 0.0 {
        return fail(value.span(), format!("{what} must be positive, got {v}"));
    }
    Ok(v)
}

/// The smallest `friction_smoothing`, rad/s or m/s: the slope of `f tanh(qd / v_s)` at rest is
/// `f / v_s`, and below this the friction is a step that no integrator resolves and whose
/// derivatives overflow.
pub const MIN_FRICTION_SMOOTHING: f64 = 1e-6;

fn friction_smoothing(value: &Spanned<f64>) -> Result<f64, Located> {
    let v = positive(value, "friction_smoothing")?;
    if v < MIN_FRICTION_SMOOTHING {
        return fail(
            value.span(),
            format!(
                "friction_smoothing must be at least {MIN_FRICTION_SMOOTHING:e} rad/s (or m/s), got {v:e}: below it the friction's slope f / v_s is too steep to integrate or differentiate"
            ),
        );
    }
    Ok(v)
}

fn non_negative(value: &Spanned<f64>, what: &str) -> Result<f64, Located> {
    let v = finite(value, what)?;
    if v < 0.0 {
        return fail(
            value.span(),
            format!("{what} must not be negative, got {v}"),
        );
    }
    Ok(v)
}

/// Three finite components, as a vector of the model must have.
fn finite_vec(value: &RawVec3, what: &str) -> Result<Vec3, Located> {
    let components = value.get_ref();
    let Ok(v) = <Vec3>::try_from(components.as_slice()) else {
        return fail(
            value.span(),
            format!(
                "the {what} must have 3 components (x, y, z), got {}",
                components.len()
            ),
        );
    };
    if v.iter().any(|c| !c.is_finite()) {
        return fail(
            value.span(),
            format!("every component of the {what} must be a finite number"),
        );
    }
    Ok(v)
}

/// A 3 x 3 matrix, row by row.
fn mat3(value: &RawMat3, what: &str) -> Result<Mat3, Located> {
    let rows = value.get_ref();
    let shape_error = || {
        let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
        fail(
            value.span(),
            format!(
                "the {what} must be a 3 x 3 matrix (three rows of three numbers), got {} rows of [{}] numbers",
                rows.len(),
                shape.join(", ")
            ),
        )
    };
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return shape_error();
    }
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| rows[i][j])))
}

/// An inertia of the model file: finite, symmetric, positive semi-definite. One whose principal
/// moments break the triangle inequality (a lumped value, such as a published arm's link that
/// gives only the moment about its axis) is taken with a warning: no rigid body has it, but the
/// equations are as well defined as with any other.
fn inertia(value: &RawMat3, warnings: &mut Vec<Located>) -> Result<Mat3, Located> {
    let m = mat3(value, "inertia")?;
    match inertia_problem(&m) {
        Some(problem @ InertiaProblem::Triangle(_)) => warnings.push(Located {
            span: value.span(),
            message: format!("{problem}; used as given"),
        }),
        Some(problem) => return fail(value.span(), problem.to_string()),
        None => {}
    }
    Ok(m)
}

/// What makes a matrix not the inertia of a rigid body.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InertiaProblem {
    /// A component is NaN or infinite.
    #[error("every inertia component must be a finite number")]
    NotFinite,
    /// `[i][j]` differs from `[j][i]`.
    #[error("the inertia matrix must be symmetric: entry [{i}][{j}] is {a} but [{j}][{i}] is {b}")]
    Asymmetric {
        /// Row of the upper entry.
        i: usize,
        /// Column of the upper entry.
        j: usize,
        /// The upper entry.
        a: f64,
        /// The lower entry.
        b: f64,
    },
    /// A principal moment is negative.
    #[error("the inertia matrix is not positive semi-definite: its principal moments are {0:?}")]
    NotPositive(Vec<f64>),
    /// The largest principal moment exceeds the sum of the other two.
    #[error("the principal moments {all:?} break the triangle inequality ({a} + {b} < {c}): no rigid body has this inertia", all = .0, a = .0[0], b = .0[1], c = .0[2])]
    Triangle(Vec<f64>),
}

/// Why `m` is not the inertia of a rigid body, if it is not: principal moments not negative,
/// and each at most the sum of the other two (a rigid body's mass sits at distances that make
/// `I_a + I_b >= I_c`).
pub fn inertia_problem(m: &Mat3) -> Option<InertiaProblem> {
    let m = *m;
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Some(InertiaProblem::NotFinite);
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if m[i][j] != m[j][i] {
            return Some(InertiaProblem::Asymmetric {
                i,
                j,
                a: m[i][j],
                b: m[j][i],
            });
        }
    }
    let matrix = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let mut moments: Vec<f64> = matrix.symmetric_eigenvalues().iter().copied().collect();
    moments.sort_by(f64::total_cmp);
    let tolerance = 1e-9 * moments.iter().map(|x| x.abs()).sum::<f64>();
    if moments[0] < -tolerance {
        return Some(InertiaProblem::NotPositive(moments));
    }
    if moments[0] + moments[1] < moments[2] - tolerance {
        return Some(InertiaProblem::Triangle(moments));
    }
    None
}

fn euler_order(value: &Spanned<String>) -> Result<EulerOrder, Located> {
    let text = value.get_ref();
    let axes: Option<Vec<Axis>> = text
        .chars()
        .map(|c| match c {
            'x' => Some(Axis::X),
            'y' => Some(Axis::Y),
            'z' => Some(Axis::Z),
            _ => None,
        })
        .collect();
    match axes.as_deref() {
        Some(&[a, b, c]) if a != b && b != c => Ok(EulerOrder([a, b, c])),
        _ => fail(
            value.span(),
            format!(
                "unsupported Euler order `{text}`: expected three of x, y, z with no axis twice in a row, such as \"zxy\""
            ),
        ),
    }
}

/// The largest magnitude of an orientation angle (roll, pitch, yaw), rad: any orientation is
/// reached within ±π, and vendors' files write up to 2π; beyond a few turns a number is a
/// mistake (a value in degrees, a pasted length).
pub const MAX_ANGLE: f64 = 4.0 * std::f64::consts::PI;

/// The rotation `Rz(yaw) Ry(pitch) Rx(roll)` of URDF's roll-pitch-yaw, identity when absent.
fn rotation(rpy: Option<&RawVec3>) -> Result<Mat3, Located> {
    let Some(rpy) = rpy else { return Ok(IDENTITY) };
    let [r, p, y] = finite_vec(rpy, "roll-pitch-yaw")?;
    if let Some(a) = [r, p, y].into_iter().find(|a| a.abs() > MAX_ANGLE) {
        return fail(
            rpy.span(),
            format!(
                "the roll-pitch-yaw angle {a} rad is out of range: angles must lie within ±{MAX_ANGLE:.4} rad (±4π)"
            ),
        );
    }
    let (sr, cr, sp, cp, sy, cy) = (r.sin(), r.cos(), p.sin(), p.cos(), y.sin(), y.cos());
    Ok([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])
}

/// Names that cannot be identifiers in the generated code.
const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "box", "break", "const", "continue", "crate", "do", "dyn", "else",
    "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl", "in", "let", "loop",
    "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref", "return", "self",
    "static", "struct", "super", "trait", "true", "try", "type", "typeof", "unsafe", "unsized",
    "use", "virtual", "where", "while", "yield", "abstract", "become",
];

/// The 3x3 identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

#[cfg(test)]
mod tests {
    use super::*;

    const PENDULUM: &str = r#"
name = "pendulum"
gravity = [0.0, 0.0, -9.81]

[[arm]]
name = "arm"
mount = [0.0, 0.0, 0.0]

[[arm.joint]]
name = "q"
kind = "revolute"
axis = [0.0, 1.0, 0.0]
origin = [0.0, 0.0, 0.0]
link = { mass = 2.0, com = [0.5, 0.0, 0.0], inertia = [[0.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] }
"#;

    fn error_of(text: &str) -> String {
        parse(text, "m.toml").unwrap_err().to_string()
    }

    #[test]
    fn a_valid_model_parses() {
        let m = parse(PENDULUM, "m.toml").unwrap();
        assert_eq!(m.coordinate_names(), ["arm_q"]);
        assert!(m.platform.is_none());
        assert_eq!(m.arms[0].joints[0].kind, JointKind::Revolute);
    }

    #[test]
    fn a_negative_mass_is_located() {
        let text = PENDULUM.replace("mass = 2.0", "mass = -2.0");
        let e = error_of(&text);
        assert!(e.starts_with("m.toml:14:17:"), "{e}");
        assert!(e.contains("link mass must not be negative"), "{e}");
    }

    #[test]
    fn an_unknown_key_is_an_error() {
        let text = PENDULUM.replace("kind = \"revolute\"", "kind = \"revolute\"\ndampng = 1.0");
        let e = error_of(&text);
        assert!(e.starts_with("m.toml:12:1:"), "{e}");
        assert!(e.contains("unknown field `dampng`"), "{e}");
    }

    #[test]
    fn a_bad_joint_kind_is_named() {
        let e = error_of(&PENDULUM.replace("\"revolute\"", "\"spherical\""));
        assert!(
            e.contains("m.toml:11:8: unknown joint kind `spherical`"),
            "{e}"
        );
    }

    #[test]
    fn infinity_is_rejected() {
        let e = error_of(&PENDULUM.replace("-9.81", "-inf"));
        assert!(
            e.contains("m.toml:3:11: every component of the gravity"),
            "{e}"
        );
    }

    #[test]
    fn a_huge_axis_keeps_its_direction() {
        for scale in [1e200, 1e-3, 1.0] {
            let (unit, _) = unit_vector([scale, scale, 0.0]).unwrap();
            let half = std::f64::consts::FRAC_1_SQRT_2;
            assert!(
                (unit[0] - half).abs() < 1e-15 && (unit[1] - half).abs() < 1e-15,
                "{unit:?}"
            );
        }
        assert!(unit_vector([0.0; 3]).is_none());
        let m = parse(
            &PENDULUM.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1e11, 1e11]"),
            "m.toml",
        )
        .unwrap();
        assert!((m.arms[0].joints[0].axis[1] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        // Beyond the range of every model value, an axis is refused like any other number.
        let e = error_of(&PENDULUM.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1e200, 1e200]"));
        assert!(e.contains("`1e200` is out of range"), "{e}");
    }

    #[test]
    fn vendor_joint_names_become_snake_case() {
        for (vendor, ours) in [
            ("FR_hip_joint", "fr_hip_joint"),
            ("J1", "j1"),
            ("jointGripper", "jointgripper"),
            ("joint_8.0", "joint_8_0"),
            ("a__b_", "a_b"),
            ("2nd", "j2nd"),
            ("fn", "fn_joint"),
            ("__", "joint"),
        ] {
            let name = snake_case_of(vendor);
            assert_eq!(name, ours);
            assert!(is_snake_case(&name), "{name}");
        }
    }

    #[test]
    fn an_asymmetric_inertia_is_rejected() {
        let e = error_of(&PENDULUM.replace(
            "[0.0, 0.1, 0.0], [0.0, 0.0, 0.1]",
            "[0.0, 0.1, 0.3], [0.0, 0.0, 0.1]",
        ));
        assert!(e.contains("must be symmetric"), "{e}");
    }
}
