//! Where everything of a model is at a configuration, in numbers: the platform and its corners,
//! each joint's origin and axis, each body's centre of mass and each named frame, in the
//! inertial frame. `cargo xtask view` draws it; it is computed from the model file alone, with
//! no generated code, so that a picture can check a mount, an axis sign or a URDF import before
//! anything is generated.
//!
//! The poses are composed frame by frame, numerically, by the same conventions as
//! `kinematics` (a joint frame's rotation is its fixed placement times the joint's turn;
//! the platform's orientation is its intrinsic Euler sequence): an independent second reading of
//! the model, which the tests compare with the generated `frame_poses`.

use crate::model::{Drive, FrameBody, JointKind, Mat3, Model, Vec3, mat_mul as mul, mat_vec};

/// A pose: origin and axes (column `k` is axis `k`) in the inertial frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The origin, m.
    pub origin: Vec3,
    /// The axes, row-major: `rotation[i][k]` is component `i` of axis `k`.
    pub rotation: Mat3,
}

/// A body's centre of mass.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The body's name.
    pub name: String,
    /// Where, inertial frame, m.
    pub at: Vec3,
    /// The origin of the body's frame (its joint's), which the picture joins it to: the last
    /// link of a chain has no other point to show where it reaches.
    pub body_origin: Vec3,
}

/// One joint of an arm.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMark {
    /// `<arm>_<joint>`, the coordinate's name for a joint of its own.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame's origin.
    pub origin: Vec3,
    /// The joint's unit axis in the inertial frame.
    pub axis: Vec3,
    /// Where the link it hangs from starts: its parent joint's origin, or the arm's mount.
    pub parent_origin: Vec3,
    /// Whether it follows another joint (a URDF `<mimic>`) instead of a coordinate of its own.
    pub mimic: bool,
}

/// A named frame and the body it is fixed to.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameMark {
    /// The frame's name.
    pub name: String,
    /// Its pose.
    pub pose: Pose,
    /// The origin of its body's frame (a tool frame is drawn joined to its link's joint).
    pub body_origin: Vec3,
}

/// One suspension corner: its spring-damper from the platform to the road.
#[derive(Clone, Debug, PartialEq)]
pub struct Spring {
    /// The corner's name.
    pub name: String,
    /// The upper point, on the platform.
    pub top: Vec3,
    /// The point of the road straight below it (the spring acts along the vertical).
    pub bottom: Vec3,
}

/// Everything of a model at one configuration, inertial frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// The platform's body frame (at its CM); `None` on a fixed base.
    pub platform: Option<Pose>,
    /// The eight corners of the platform's box: spanned by its suspension corners and its CM,
    /// in the platform's axes; empty on a fixed base.
    pub platform_box: Vec<Vec3>,
    /// The suspension's spring-dampers.
    pub springs: Vec<Spring>,
    /// Each arm's mount frame, named after the arm.
    pub mounts: Vec<(String, Pose)>,
    /// For each mount, the origin of the body it is fixed to: the platform's, or the carrying
    /// link's for an arm mounted on another; `None` on a fixed base.
    pub mount_carriers: Vec<Option<Vec3>>,
    /// The URDF link a platform was read from, at its frame (which is not the platform's: that
    /// one is at the CM).
    pub urdf_base: Option<FrameMark>,
    /// Every joint of every arm, by arm then joint.
    pub joints: Vec<JointMark>,
    /// The centre of mass of every body with mass: the platform, carried arm bases, links,
    /// payloads.
    pub centers_of_mass: Vec<Point>,
    /// The named frames, in the model's order.
    pub frames: Vec<FrameMark>,
}

/// The platform's pose at `q` (its position, then its Euler angles in the model's order), or
/// the inertial frame for a fixed base.
fn base_pose(model: &Model, q: &[f64]) -> Pose {
    let Some(platform) = &model.platform else {
        return Pose {
            origin: [0.0; 3],
            rotation: IDENTITY,
        };
    };
    let mut rotation = IDENTITY;
    for (k, axis) in platform.euler_order.0.iter().enumerate() {
        rotation = mul(&rotation, &turn(axis.unit(), q[3 + k]));
    }
    Pose {
        origin: [q[0], q[1], q[2]],
        rotation,
    }
}

/// The skeleton of `model` at the coordinates `q` (in the generated code's order), with the
/// road at height `road[i]` under corner `i` (zero for corners beyond `road`'s length).
///
/// # Panics
/// When `q` has fewer entries than the model has coordinates.
pub fn at(model: &Model, q: &[f64], road: &[f64]) -> Skeleton {
    assert!(
        q.len() >= model.dof(),
        "{} coordinates given, the model has {}",
        q.len(),
        model.dof()
    );
    let base = base_pose(model, q);
    let mut skeleton = Skeleton {
        platform: model.platform.as_ref().map(|_| base),
        platform_box: Vec::new(),
        springs: Vec::new(),
        mounts: Vec::new(),
        mount_carriers: Vec::new(),
        urdf_base: None,
        joints: Vec::new(),
        centers_of_mass: Vec::new(),
        frames: Vec::new(),
    };
    if let Some(platform) = &model.platform {
        skeleton.platform_box = platform_box(model, &base);
        skeleton.urdf_base = platform.urdf.as_ref().map(|urdf| FrameMark {
            name: urdf.link.clone(),
            pose: base.then(&Pose {
                origin: urdf.origin,
                rotation: IDENTITY,
            }),
            body_origin: base.origin,
        });
        if platform.mass > 0.0 {
            skeleton.centers_of_mass.push(Point {
                name: "platform".into(),
                at: base.origin,
                body_origin: base.origin,
            });
        }
    }
    for (i, corner) in model.corners.iter().enumerate() {
        let top = base.apply(corner.point);
        let height = road.get(i).copied().unwrap_or(0.0);
        skeleton.springs.push(Spring {
            name: corner.name.clone(),
            top,
            bottom: [top[0], top[1], height],
        });
    }
    let mut next_coordinate = if model.platform.is_some() { 6 } else { 0 };
    let mut link_poses: Vec<Vec<Pose>> = Vec::with_capacity(model.arms.len());
    for arm in &model.arms {
        let carrier = match arm.carrier {
            Some(c) => link_poses[c.arm][c.joint],
            None => base,
        };
        let mount = carrier.then(&Pose {
            origin: arm.mount,
            rotation: arm.mount_rotation,
        });
        skeleton.mounts.push((arm.name.clone(), mount));
        let fixed_base = model.platform.is_none() && arm.carrier.is_none();
        skeleton
            .mount_carriers
            .push((!fixed_base).then_some(carrier.origin));
        if let Some(body) = arm.base_body.as_ref().filter(|b| b.mass > 0.0) {
            skeleton.centers_of_mass.push(Point {
                name: format!("{}_base", arm.name),
                at: mount.apply(body.com),
                body_origin: mount.origin,
            });
        }
        let mut poses: Vec<Pose> = Vec::with_capacity(arm.joints.len());
        for (joint, (own, multiplier, offset)) in arm.joints.iter().zip(arm.drives()) {
            let angle = multiplier * q[next_coordinate + own] + offset;
            let parent = joint.parent.map_or(mount, |p| poses[p]);
            let placed = Pose {
                origin: joint.origin,
                rotation: joint.origin_rotation,
            };
            // The turn about the axis, then the slide along it (see crate::joint).
            let moved = Pose {
                origin: match joint.kind.slide() {
                    Some(by) => joint.axis.map(|a| a * by * angle),
                    None => [0.0; 3],
                },
                rotation: if joint.kind.turns() {
                    turn(joint.axis, angle)
                } else {
                    IDENTITY
                },
            };
            let pose = parent.then(&placed).then(&moved);
            let name = format!("{}_{}", arm.name, joint.name);
            skeleton.joints.push(JointMark {
                name: name.clone(),
                kind: joint.kind,
                origin: pose.origin,
                axis: pose.rotate(joint.axis),
                parent_origin: parent.origin,
                mimic: !matches!(joint.drive, Drive::Coordinate),
            });
            if joint.link.mass > 0.0 {
                skeleton.centers_of_mass.push(Point {
                    name,
                    at: pose.apply(joint.link.com),
                    body_origin: pose.origin,
                });
            }
            poses.push(pose);
        }
        next_coordinate += arm.coordinate_joints().count();
        link_poses.push(poses);
    }
    for frame in &model.frames {
        let body = match frame.body {
            FrameBody::Platform => base,
            FrameBody::Mount(arm) => skeleton.mounts[arm].1,
            FrameBody::Link { arm, joint } => link_poses[arm][joint],
        };
        let pose = body.then(&Pose {
            origin: frame.position,
            rotation: frame.rotation,
        });
        skeleton.frames.push(FrameMark {
            name: frame.name.clone(),
            pose,
            body_origin: body.origin,
        });
    }
    for payload in &model.payloads {
        if payload.link.mass > 0.0 {
            let pose = skeleton.frames[payload.frame].pose;
            skeleton.centers_of_mass.push(Point {
                name: payload.name.clone(),
                at: pose.apply(payload.link.com),
                body_origin: pose.origin,
            });
        }
    }
    skeleton
}

impl Pose {
    /// A point given in this frame, in the inertial frame.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        let r = self.rotate(p);
        [0, 1, 2].map(|i| self.origin[i] + r[i])
    }

    /// A direction given in this frame's axes, in the inertial frame's.
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        mat_vec(&self.rotation, &v)
    }

    /// The pose of a frame placed at `child` in this one.
    pub fn then(&self, child: &Pose) -> Pose {
        Pose {
            origin: self.apply(child.origin),
            rotation: mul(&self.rotation, &child.rotation),
        }
    }
}

impl Skeleton {
    /// Every point that is drawn: for the extent of a picture.
    pub fn points(&self) -> Vec<Vec3> {
        let mut points = self.platform_box.clone();
        for s in &self.springs {
            points.extend([s.top, s.bottom]);
        }
        points.extend(self.mounts.iter().map(|m| m.1.origin));
        points.extend(self.joints.iter().map(|j| j.origin));
        points.extend(self.centers_of_mass.iter().map(|c| c.at));
        points.extend(self.frames.iter().map(|f| f.pose.origin));
        points
    }
}

/// The platform's box in the inertial frame: the smallest box in the platform's axes that holds
/// its CM and its suspension corners, given some thickness where they are all at one height.
fn platform_box(model: &Model, base: &Pose) -> Vec<Vec3> {
    let mut lo = [0.0f64; 3];
    let mut hi = [0.0f64; 3];
    for corner in &model.corners {
        for i in 0..3 {
            lo[i] = lo[i].min(corner.point[i]);
            hi[i] = hi[i].max(corner.point[i]);
        }
    }
    let size = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max).max(0.2);
    for i in 0..3 {
        if hi[i] - lo[i] < 0.05 * size {
            let middle = 0.5 * (hi[i] + lo[i]);
            lo[i] = middle - 0.05 * size;
            hi[i] = middle + 0.05 * size;
        }
    }
    let mut corners = Vec::with_capacity(8);
    for k in 0..8 {
        let pick = |i: usize| if k >> i & 1 == 0 { lo[i] } else { hi[i] };
        corners.push(base.apply([pick(0), pick(1), pick(2)]));
    }
    corners
}

/// The box corners joined by its twelve edges, as index pairs into [`Skeleton::platform_box`]
/// (corner `k` has `x` from bit 0 of `k`, `y` from bit 1, `z` from bit 2).
pub const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

const IDENTITY: Mat3 = crate::model::IDENTITY;

/// The rotation by `angle` about the unit vector `axis` (Rodrigues).
fn turn(axis: Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let skew = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let delta = if i == j { 1.0 } else { 0.0 };
            r[i][j] = c * delta + s * skew[i][j] + (1.0 - c) * axis[i] * axis[j];
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"
name = "pendulum"
gravity = [0.0, 0.0, -9.81]

[[arm]]
name = "arm"
mount = [0.0, 0.0, 1.0]

[[arm.joint]]
name = "q1"
kind = "revolute"
axis = [0.0, 1.0, 0.0]
origin = [0.0, 0.0, 0.0]
link = { mass = 1.0, com = [0.0, 0.0, -0.5], inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] }

[[arm.joint]]
name = "q2"
kind = "prismatic"
axis = [0.0, 0.0, -1.0]
origin = [0.0, 0.0, -1.0]
link = { mass = 1.0, com = [0.0, 0.0, 0.0], inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] }
"#;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn a_pendulum_swings_as_drawn_by_hand() {
        let model = crate::model::parse(ARM, "pendulum.toml").unwrap();
        // Turned by +90° about y, the link that hung along -z points along -x; the slider
        // then moves 0.5 m further along the link.
        let s = at(&model, &[std::f64::consts::FRAC_PI_2, 0.5], &[]);
        assert!(close(s.joints[0].origin, [0.0, 0.0, 1.0]));
        assert!(close(s.joints[0].axis, [0.0, 1.0, 0.0]));
        assert!(close(s.joints[1].origin, [-1.5, 0.0, 1.0]));
        assert!(close(s.joints[1].axis, [-1.0, 0.0, 0.0]));
        assert!(close(s.joints[1].parent_origin, [0.0, 0.0, 1.0]));
        assert!(close(s.centers_of_mass[0].at, [-0.5, 0.0, 1.0]));
        assert!(close(s.centers_of_mass[1].at, [-1.5, 0.0, 1.0]));
        // Each centre of mass is joined to its own joint's origin.
        assert!(close(s.centers_of_mass[0].body_origin, s.joints[0].origin));
        assert!(close(s.centers_of_mass[1].body_origin, s.joints[1].origin));
        assert!(s.platform.is_none() && s.springs.is_empty() && s.platform_box.is_empty());
    }

    #[test]
    fn rotations_stay_rotations() {
        let r = turn([0.6, 0.0, 0.8], 0.7);
        let rrt = mul(&r, &[0, 1, 2].map(|i| [0, 1, 2].map(|j| r[j][i])));
        for (i, row) in rrt.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                let delta = if i == j { 1.0 } else { 0.0 };
                assert!((x - delta).abs() < 1e-15);
            }
        }
    }
}
