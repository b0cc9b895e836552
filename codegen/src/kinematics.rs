//! Kinematics of the platform and the arms as expressions in `q` and `qd` (paper eqs 4-11).
//!
//! Velocities are built recursively along each chain, each body's in its own frame: the angular
//! velocity of a link is its parent's rotated into it plus the joint rate times the axis, and the
//! velocity of its origin is its parent's, moved by `ω × r` and rotated into it. Rotations are
//! never multiplied out into a world frame, which keeps the expressions small and shared.
//!
//! Potential energy needs only heights along fixed world directions (gravity, and the vertical
//! for the springs), so each frame carries `uᵀR` and `uᵀp` for such a direction `u` instead of
//! the full rotation and position.

use crate::expr::{Arena, Id, Symbol};
use crate::model::{Axis, FrameBody, JointKind, Model};
use crate::params::Parameters;
use crate::vector::{self, Matrix, Vector};

/// A rigid body with mass, as the Lagrangian sees it.
#[derive(Clone, Debug)]
pub struct Body {
    /// Readable name, used for the names of temporaries.
    pub name: String,
    /// Mass.
    pub mass: Id,
    /// Centre of mass in the body frame.
    pub com: Vector,
    /// Inertia about the centre of mass, body frame.
    pub inertia: Matrix,
    /// The motion of the body frame.
    pub frame: Frame,
}

/// The state of a frame: its velocities in its own axes, and projections of its pose on fixed
/// world directions.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Angular velocity, in the frame's own axes.
    pub omega: Vector,
    /// Velocity of the frame's origin, in the frame's own axes.
    pub velocity: Vector,
    /// `gᵀR`: gravity expressed in the frame's axes.
    pub gravity_row: Vector,
    /// `gᵀp`: gravity dotted with the origin's position.
    pub gravity_height: Id,
    /// `e_zᵀR`: the world's vertical in the frame's axes.
    pub vertical_row: Vector,
    /// `e_zᵀp`: the height of the origin.
    pub vertical_height: Id,
}

/// Everything the Lagrangian needs from the kinematics.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// The platform (if any), every arm's base body (if carried) and links in coordinate order,
    /// then the payloads.
    pub bodies: Vec<Body>,
    /// Height in the inertial frame of each suspension corner's upper point (paper eq. 15's z_i).
    pub corner_heights: Vec<Id>,
    /// Each corner's upper point in the platform frame, from the CM (parameters).
    pub corner_points: Vec<Vector>,
    /// `[Ṙ_b; ω_b] = J_b qd` (paper eq. 32): rows are the CM velocity and the angular velocity of
    /// the platform, both in the inertial frame; N columns. All zero on a fixed base.
    pub platform_jacobian: Vec<Vec<Id>>,
    /// The frames in tree order (parents first). The root is the inertial frame (fixed base) or
    /// the frame translated to the platform's CM, whose force components in inertial axes are
    /// the generalized forces of coordinates 0, 1, 2.
    pub tree: Vec<TreeFrame>,
    /// Whether the root is the platform's translated frame (coordinates 0, 1, 2 move it).
    pub floating: bool,
    /// The index in [`Kinematics::tree`] of each arm's mount frame.
    pub mounts: Vec<usize>,
    /// The index in [`Kinematics::tree`] of the frame of each arm's joints, by arm then joint.
    pub joint_frames: Vec<Vec<usize>>,
    /// Gravity in the inertial frame (parameters).
    pub gravity: Vector,
}

/// One frame of the kinematic tree, for the recursive (Newton–Euler) terms: how it hangs from
/// its parent, the joint that moves it, its angular velocity and the body it carries.
#[derive(Clone, Debug)]
pub struct TreeFrame {
    /// The parent frame's index in [`Kinematics::tree`]; `None` for the root.
    pub parent: Option<usize>,
    /// Rotation of this frame's axes into the parent's.
    pub rotation: Matrix,
    /// This frame's origin in the parent frame.
    pub offset: Vector,
    /// The joint between parent and this frame, if any.
    pub joint: Option<TreeJoint>,
    /// Angular velocity of this frame, in its own axes.
    pub omega: Vector,
    /// The body this frame carries, an index into [`Kinematics::bodies`].
    pub body: Option<usize>,
    /// Gravity in this frame's axes (`Rᵀ g`).
    pub gravity: Vector,
}

/// A joint of the kinematic tree.
#[derive(Clone, Debug)]
pub struct TreeJoint {
    /// The generalized coordinate that drives it.
    pub coordinate: usize,
    /// The joint's rate per unit rate of the coordinate: 1 for a joint with a coordinate of its
    /// own, the `<mimic>` multiplier for one that follows another. The recursions produce the
    /// terms of the full tree and project them by this factor (`Sᵀ τ`, `Sᵀ H S`).
    pub multiplier: f64,
    /// The joint's rate, `multiplier * qd[coordinate]`.
    pub rate: Id,
    /// How it moves its link (see [`crate::joint`]).
    pub kind: JointKind,
    /// Unit axis in the child frame.
    pub axis: Vector,
    /// The slide per unit rate in the parent frame, for a joint that slides (prismatic: the
    /// axis there; helical: the pitch times it); zero for a revolute joint.
    pub slide: Vector,
    /// Armature, viscous damping and Coulomb friction of its drive (zero for the platform's).
    pub drive_train: [Id; 3],
}

/// A rigid motion from a parent frame to a child frame, with the joint's contribution to the
/// child's velocities.
struct Step {
    /// Rotation of the child's axes into the parent's.
    rotation: Matrix,
    /// The child's origin in the parent frame.
    offset: Vector,
    /// Angular velocity added by the joint, child axes.
    angular_rate: Vector,
    /// Velocity of the child's origin relative to the parent, child axes.
    linear_rate: Vector,
}

impl Frame {
    /// The frame reached by `step` (paper eqs 8-10, in each frame's own axes).
    fn child(&self, arena: &mut Arena, step: &Step) -> Frame {
        let rotated_omega = vector::transpose_mul_vector(arena, &step.rotation, &self.omega);
        let omega = vector::add(arena, &rotated_omega, &step.angular_rate);
        let swept = vector::cross(arena, &self.omega, &step.offset);
        let moved = vector::add(arena, &self.velocity, &swept);
        let rotated = vector::transpose_mul_vector(arena, &step.rotation, &moved);
        let velocity = vector::add(arena, &rotated, &step.linear_rate);
        let project = |arena: &mut Arena, row: &Vector, height: Id| {
            let new_row = vector::transpose_mul_vector(arena, &step.rotation, row);
            let along = vector::dot(arena, row, &step.offset);
            (new_row, arena.add(height, along))
        };
        let (gravity_row, gravity_height) = project(arena, &self.gravity_row, self.gravity_height);
        let (vertical_row, vertical_height) =
            project(arena, &self.vertical_row, self.vertical_height);
        Frame {
            omega,
            velocity,
            gravity_row,
            gravity_height,
            vertical_row,
            vertical_height,
        }
    }

    fn hint(&self, arena: &mut Arena, name: &str) {
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            arena.hint(self.omega[i], format!("w_{name}_{axis}"));
            arena.hint(self.velocity[i], format!("v_{name}_{axis}"));
        }
    }
}

/// Builds the kinematics of `model`, asking `params` for every numeric value.
pub fn build(model: &Model, arena: &mut Arena, params: &mut Parameters) -> Kinematics {
    let n = model.dof();
    let gravity = params.vector(
        arena,
        "gravity",
        model.gravity,
        "gravity in the inertial frame, m/s^2",
    );
    let zero = arena.zero();
    let mut tree = TreeBuilder {
        arena,
        params,
        bodies: Vec::new(),
        corner_heights: Vec::new(),
        corner_points: Vec::new(),
        platform_jacobian: vec![vec![zero; n]; 6],
        tree: Vec::new(),
        states: Vec::new(),
        mounts: Vec::with_capacity(model.arms.len()),
        joint_frames: Vec::with_capacity(model.arms.len()),
        next_coordinate: 0,
    };
    let base = tree.base(model, gravity);
    let base_index = tree.tree.len() - 1;
    tree.keep(base_index, &base);
    for arm in &model.arms {
        tree.arm(model, arm, base_index);
    }
    for payload in &model.payloads {
        tree.payload(model, payload, base_index);
    }
    Kinematics {
        bodies: tree.bodies,
        corner_heights: tree.corner_heights,
        corner_points: tree.corner_points,
        platform_jacobian: tree.platform_jacobian,
        tree: tree.tree,
        floating: model.platform.is_some(),
        mounts: tree.mounts,
        joint_frames: tree.joint_frames,
        gravity,
    }
}

/// The kinematics being built, from the base outwards: every frame of the tree in order, with
/// the bodies on them, and the values `params` gives for every number of the model.
struct TreeBuilder<'a> {
    arena: &'a mut Arena,
    params: &'a mut Parameters,
    bodies: Vec<Body>,
    corner_heights: Vec<Id>,
    corner_points: Vec<Vector>,
    platform_jacobian: Vec<Vec<Id>>,
    tree: Vec<TreeFrame>,
    /// The motion of the frames a payload or an arm can be fixed to, by tree index.
    states: Vec<Option<Frame>>,
    mounts: Vec<usize>,
    joint_frames: Vec<Vec<usize>>,
    /// The first coordinate of the next arm.
    next_coordinate: usize,
}

impl TreeBuilder<'_> {
    /// Keeps the motion of tree frame `index`, for what is fixed to it later.
    fn keep(&mut self, index: usize, frame: &Frame) {
        if self.states.len() <= index {
            self.states.resize(index + 1, None);
        }
        self.states[index] = Some(frame.clone());
    }

    /// The platform (its six coordinates, its body and its corners) or the fixed base.
    fn base(&mut self, model: &Model, gravity: Vector) -> Frame {
        let arena = &mut *self.arena;
        let Some(platform) = &model.platform else {
            let root = fixed_frame(arena, gravity);
            self.tree.push(root_frame(arena, gravity));
            return root;
        };
        let frame = platform_frame(
            arena,
            gravity,
            platform.euler_order.0,
            &mut self.platform_jacobian,
            &mut self.tree,
        );
        let last = self.tree.len() - 1;
        self.tree[last].body = Some(0);
        frame.hint(arena, "platform");
        self.next_coordinate = 6;
        let params = &mut *self.params;
        self.bodies.push(Body {
            name: "platform".into(),
            mass: params.scalar(arena, "platform_mass", platform.mass, "platform mass, kg"),
            com: vector::zero_vector(arena),
            inertia: params.inertia(
                arena,
                "platform_inertia",
                platform.inertia,
                "platform inertia about its CM, body frame, kg m^2",
            ),
            frame: frame.clone(),
        });
        for corner in &model.corners {
            let doc = format!(
                "upper point of corner `{}` in the platform frame, m",
                corner.name
            );
            let point = params.vector(arena, &format!("{}_point", corner.name), corner.point, &doc);
            let along = vector::dot(arena, &frame.vertical_row, &point);
            let height = arena.add(frame.vertical_height, along);
            arena.hint(height, format!("z_{}", corner.name));
            self.corner_heights.push(height);
            self.corner_points.push(point);
        }
        frame
    }

    /// An arm: its mount on its carrier (the platform, or a link of an earlier arm), its base
    /// body, then each joint and its link.
    fn arm(&mut self, model: &Model, arm: &crate::model::Arm, base_index: usize) {
        // A carried arm hangs from its carrier's link, which an earlier arm built.
        let (carrier_index, on) = match arm.carrier {
            Some(c) => {
                let carrier = &model.arms[c.arm];
                let name = format!("{}_{}", carrier.name, carrier.joints[c.joint].name);
                (
                    self.joint_frames[c.arm][c.joint],
                    format!("the frame of link `{name}`"),
                )
            }
            None => (base_index, "the platform frame".to_string()),
        };
        let carrier_frame = self.states[carrier_index]
            .clone()
            .expect("a carrier link is built before the arms it carries");
        let arena = &mut *self.arena;
        let doc = format!("mount point of arm `{}` in {on}, m", arm.name);
        let mount = Step {
            rotation: vector::constant_matrix(arena, arm.mount_rotation),
            offset: self
                .params
                .vector(arena, &format!("{}_mount", arm.name), arm.mount, &doc),
            angular_rate: vector::zero_vector(arena),
            linear_rate: vector::zero_vector(arena),
        };
        let mount_frame = carrier_frame.child(arena, &mount);
        let mount_index = self.tree.len();
        self.keep(mount_index, &mount_frame);
        self.mounts.push(mount_index);
        self.tree.push(TreeFrame {
            parent: Some(carrier_index),
            rotation: mount.rotation,
            offset: mount.offset,
            joint: None,
            omega: mount_frame.omega,
            body: None,
            gravity: mount_frame.gravity_row,
        });
        if let Some(base_body) = &arm.base_body {
            self.tree[mount_index].body = Some(self.bodies.len());
            let name = format!("{}_base", arm.name);
            let frame = mount_frame.clone();
            let b = body(
                self.arena,
                self.params,
                &name,
                base_body,
                "the base link",
                frame,
            );
            self.bodies.push(b);
        }
        let first = self.next_coordinate;
        self.next_coordinate += arm.coordinate_joints().count();
        let mut frames: Vec<(Frame, usize)> = Vec::with_capacity(arm.joints.len());
        for (joint, (own, multiplier, offset)) in arm.joints.iter().zip(arm.drives()) {
            let (parent_frame, parent_index) = match joint.parent {
                Some(p) => (frames[p].0.clone(), frames[p].1),
                None => (mount_frame.clone(), mount_index),
            };
            let name = format!("{}_{}", arm.name, joint.name);
            let drive = (first + own, multiplier, offset);
            let frame = self.joint(&name, joint, drive, &parent_frame, parent_index);
            frames.push((frame, self.tree.len() - 1));
        }
        self.joint_frames.push(frames.iter().map(|f| f.1).collect());
    }

    /// A joint driven by `(coordinate, multiplier, offset)` and its link, hung from tree frame
    /// `parent_index` (moving as `parent_frame`); the link's frame.
    fn joint(
        &mut self,
        name: &str,
        joint: &crate::model::Joint,
        (coordinate, multiplier, offset): (usize, f64, f64),
        parent_frame: &Frame,
        parent_index: usize,
    ) -> Frame {
        let arena = &mut *self.arena;
        let params = &mut *self.params;
        let (q, qd) = drive(arena, coordinate, multiplier, offset);
        let origin_doc = format!("origin of joint `{name}` in its parent's frame, m");
        let origin = params.vector(arena, &format!("{name}_origin"), joint.origin, &origin_doc);
        let fixed = vector::constant_matrix(arena, joint.origin_rotation);
        let axis = vector::constant_vector(arena, joint.axis);
        let (slide, step) = joint_step(arena, joint, fixed, origin, q, qd);
        let frame = parent_frame.child(arena, &step);
        frame.hint(arena, name);
        let train = &joint.drive_train;
        let drive_train = [
            (
                train.armature,
                "armature",
                "armature (reflected rotor inertia), kg m^2 or kg",
            ),
            (
                train.damping,
                "damping",
                "viscous damping, N m s/rad or N s/m",
            ),
            (train.friction, "friction", "Coulomb friction, N m or N"),
        ]
        .map(|(value, suffix, what)| {
            let doc = format!("{what} of joint `{name}`");
            params.scalar(arena, &format!("{name}_{suffix}"), value, &doc)
        });
        self.keep(self.tree.len(), &frame);
        self.tree.push(TreeFrame {
            parent: Some(parent_index),
            rotation: step.rotation,
            offset: step.offset,
            joint: Some(TreeJoint {
                coordinate,
                multiplier,
                rate: qd,
                drive_train,
                kind: joint.kind,
                axis,
                slide,
            }),
            omega: frame.omega,
            body: Some(self.bodies.len()),
            gravity: frame.gravity_row,
        });
        let what = format!("link `{name}`");
        let link = body(
            self.arena,
            self.params,
            name,
            &joint.link,
            &what,
            frame.clone(),
        );
        self.bodies.push(link);
        frame
    }

    /// A payload: a body fixed to a named frame of the platform, a mount or a link.
    fn payload(&mut self, model: &Model, payload: &crate::model::Payload, base_index: usize) {
        let spec = &model.frames[payload.frame];
        let parent = match spec.body {
            FrameBody::Platform => base_index,
            FrameBody::Mount(arm) => self.mounts[arm],
            FrameBody::Link { arm, joint } => self.joint_frames[arm][joint],
        };
        let Some(parent_state) = self.states.get(parent).cloned().flatten() else {
            return;
        };
        let arena = &mut *self.arena;
        let doc = format!("origin of frame `{}` in its body's frame, m", spec.name);
        let step = Step {
            rotation: vector::constant_matrix(arena, spec.rotation),
            offset: self.params.vector(
                arena,
                &format!("{}_position", spec.name),
                spec.position,
                &doc,
            ),
            angular_rate: vector::zero_vector(arena),
            linear_rate: vector::zero_vector(arena),
        };
        let frame = parent_state.child(arena, &step);
        self.tree.push(TreeFrame {
            parent: Some(parent),
            rotation: step.rotation,
            offset: step.offset,
            joint: None,
            omega: frame.omega,
            body: Some(self.bodies.len()),
            gravity: frame.gravity_row,
        });
        let what = format!("payload `{}`", payload.name);
        let b = body(
            self.arena,
            self.params,
            &payload.name,
            &payload.link,
            &what,
            frame,
        );
        self.bodies.push(b);
    }
}

/// The angle (or slide) and rate of a joint driven by `coordinate`: `multiplier * q + offset`
/// and its derivative; exactly the coordinate's symbols for a joint of its own.
fn drive(arena: &mut Arena, coordinate: usize, multiplier: f64, offset: f64) -> (Id, Id) {
    let q = arena.symbol(Symbol::Coordinate(coordinate));
    let qd = arena.symbol(Symbol::Speed(coordinate));
    if multiplier == 1.0 && offset == 0.0 {
        return (q, qd);
    }
    let scaled = arena.scale(q, multiplier);
    let shift = arena.constant(offset);
    let angle = arena.add(scaled, shift);
    (angle, arena.scale(qd, multiplier))
}

/// The body `name` of `link`'s inertia, carried by `frame`; `what` names it in the parameters'
/// documentation.
fn body(
    arena: &mut Arena,
    params: &mut Parameters,
    name: &str,
    link: &crate::model::Link,
    what: &str,
    frame: Frame,
) -> Body {
    Body {
        name: name.to_string(),
        mass: params.scalar(
            arena,
            &format!("{name}_mass"),
            link.mass,
            &format!("mass of {what}, kg"),
        ),
        com: params.vector(
            arena,
            &format!("{name}_com"),
            link.com,
            &format!("centre of mass of {what} in its frame, m"),
        ),
        inertia: params.inertia(
            arena,
            &format!("{name}_inertia"),
            link.inertia,
            &format!("inertia of {what} about its CM, kg m^2"),
        ),
        frame,
    }
}

/// The root of the tree: no parent, no motion of its own, inertial axes.
fn root_frame(arena: &mut Arena, gravity: Vector) -> TreeFrame {
    TreeFrame {
        parent: None,
        rotation: vector::constant_matrix(arena, crate::model::IDENTITY),
        offset: vector::zero_vector(arena),
        joint: None,
        omega: vector::zero_vector(arena),
        body: None,
        gravity,
    }
}

/// The inertial frame, for arms on a fixed base.
fn fixed_frame(arena: &mut Arena, gravity: Vector) -> Frame {
    let zero = arena.zero();
    Frame {
        omega: vector::zero_vector(arena),
        velocity: vector::zero_vector(arena),
        gravity_row: gravity,
        gravity_height: zero,
        vertical_row: vector::constant_vector(arena, [0.0, 0.0, 1.0]),
        vertical_height: zero,
    }
}

/// The platform's body frame: a translation by `(q0, q1, q2)` then three Euler rotations
/// (paper eqs 2-3). Fills the platform columns of the Jacobian `J_b` (paper eq. 32).
fn platform_frame(
    arena: &mut Arena,
    gravity: Vector,
    order: [Axis; 3],
    jacobian: &mut [Vec<Id>],
    tree: &mut Vec<TreeFrame>,
) -> Frame {
    tree.push(root_frame(arena, gravity));
    let position: Vector = [0, 1, 2].map(|i| arena.symbol(Symbol::Coordinate(i)));
    let rates: Vector = [0, 1, 2].map(|i| arena.symbol(Symbol::Speed(i)));
    let one = arena.one();
    for (i, row) in jacobian.iter_mut().enumerate().take(3) {
        row[i] = one;
    }
    let mut frame = Frame {
        omega: vector::zero_vector(arena),
        velocity: rates,
        gravity_row: gravity,
        gravity_height: vector::dot(arena, &gravity, &position),
        vertical_row: vector::constant_vector(arena, [0.0, 0.0, 1.0]),
        vertical_height: position[2],
    };
    let mut to_world = vector::constant_matrix(arena, crate::model::IDENTITY);
    for (k, axis) in order.into_iter().enumerate() {
        let angle = arena.symbol(Symbol::Coordinate(3 + k));
        let rate = arena.symbol(Symbol::Speed(3 + k));
        let unit = vector::constant_vector(arena, axis.unit());
        let world_axis = vector::mul_vector(arena, &to_world, &unit);
        for i in 0..3 {
            jacobian[3 + i][3 + k] = world_axis[i];
        }
        let rotation = vector::axis_rotation(arena, axis.unit(), angle);
        to_world = vector::mul_matrix(arena, &to_world, &rotation);
        let step = Step {
            rotation,
            offset: vector::zero_vector(arena),
            angular_rate: vector::scale(arena, rate, &unit),
            linear_rate: vector::zero_vector(arena),
        };
        frame = frame.child(arena, &step);
        tree.push(TreeFrame {
            parent: Some(tree.len() - 1),
            rotation: step.rotation,
            offset: step.offset,
            joint: Some(TreeJoint {
                coordinate: 3 + k,
                multiplier: 1.0,
                rate,
                drive_train: [arena.zero(); 3],
                kind: JointKind::Revolute,
                axis: unit,
                slide: vector::zero_vector(arena),
            }),
            omega: frame.omega,
            body: None,
            gravity: frame.gravity_row,
        });
    }
    frame
}

/// Where a joint puts its link, and how fast, as a function of its coordinate `q` (rate `qd`):
/// the fixed placement (`origin`, `fixed`), then the turn about the axis by `q` where the joint
/// turns, and the slide along it where it slides (see [`crate::joint`]). Also the slide per
/// unit rate in the parent's axes (zero for a joint that does not slide), which the Coriolis
/// term of Newton–Euler needs.
fn joint_step(
    arena: &mut Arena,
    joint: &crate::model::Joint,
    fixed: Matrix,
    origin: Vector,
    q: Id,
    qd: Id,
) -> (Vector, Step) {
    let zero = vector::zero_vector(arena);
    let mut step = Step {
        rotation: fixed,
        offset: origin,
        angular_rate: zero,
        linear_rate: zero,
    };
    if joint.kind.turns() {
        let axis = vector::constant_vector(arena, joint.axis);
        let turn = vector::axis_rotation(arena, joint.axis, q);
        step.rotation = vector::mul_matrix(arena, &fixed, &turn);
        step.angular_rate = vector::scale(arena, qd, &axis);
    }
    let mut slide = zero;
    if let Some(by) = joint.kind.slide() {
        // The rotation is about the axis, so the axis is the same in the turned frame.
        let along = vector::constant_vector(arena, joint.axis.map(|a| a * by));
        slide = vector::mul_vector(arena, &fixed, &along);
        let moved = vector::scale(arena, q, &slide);
        step.offset = vector::add(arena, &origin, &moved);
        step.linear_rate = vector::scale(arena, qd, &along);
    }
    (slide, step)
}
