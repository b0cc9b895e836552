//! Arms from URDF: the chain between two links of a URDF file, with everything it carries, as
//! our joints and links.
//!
//! The walk starts at the base link and visits its whole subtree. Each moving joint (revolute,
//! continuous, prismatic) on the path from `base` to `tip` becomes a [`Joint`] with its own
//! coordinate; the link it moves takes the child link's inertial (rotated into the link frame).
//! A joint with a URDF `<mimic>` of a kept joint becomes a joint driven by that joint's
//! coordinate, wherever it sits (a gripper's second finger beside the chain). Fixed joints, and
//! moving joints the model locks at a value, disappear: every link they attach, on the path or
//! beside it, merges into the body before it (masses, centres of mass and inertias combined by
//! the parallel-axis theorem), as Pinocchio does, and their transforms fold into the origins of
//! the joints beyond. The remaining moving joints (a second arm on a torso, an unlocked finger)
//! are left out, with everything beyond them, and named in a warning.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

use crate::rigid::{
    Drive, IDENTITY, Joint, JointKind, Link, LinkPlacement, Mat3, Vec3, rpy, sin_cos,
};

/// What the arm's model does with the mass of the URDF base link and of the links fixed to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseMass {
    /// The platform carries it rigidly at the mount (`base_mass = "platform"`).
    Platform,
    /// It is already part of the platform's mass (`base_mass = "ignore"`).
    Ignore,
    /// The base link is a link of the platform's own URDF body (`[platform] urdf`), which holds
    /// it and everything rigid to it.
    OfPlatform,
    /// The model file does not say: ignored, with a warning.
    Unstated,
}

/// What becomes of the moving joints below the base that are on no path to a tip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Others {
    /// Left out, with everything beyond them, and named in a warning (the default).
    LeftOut,
    /// Held at zero (or at their `locked` value): their links merge rigidly into the body they
    /// hang from (`others = "locked"`), so a hand's mass is kept without its coordinates.
    Locked,
}

/// How the model file asks for a URDF chain to be read.
pub struct Options<'a> {
    /// Moving joints held at a value (rad or m), by URDF name.
    pub locked: &'a BTreeMap<String, f64>,
    /// What becomes of the base link's mass.
    pub base_mass: BaseMass,
    /// What becomes of the moving joints that are on no path to a tip.
    pub others: Others,
}

/// What the URDF chain became, with notes on what was dropped.
pub struct Chain {
    /// The moving joints, each after the joint it hangs from; named by their URDF names.
    pub joints: Vec<Joint>,
    /// Every link kept, base included, placed in the frame of the body it became part of.
    pub links: Vec<LinkPlacement>,
    /// The base link and everything fixed to it, in the base link's frame, when
    /// [`BaseMass::Platform`] asks for it and it has mass.
    pub base_body: Option<Link>,
    /// The joints held at a value by `locked`, by URDF name, with the value.
    pub locked: Vec<(String, f64)>,
    /// The moving joints held rigid because they are on no path (`others = "locked"`), or
    /// follow a locked joint, by URDF name with their value, in the file's order.
    pub held: Vec<(String, f64)>,
    /// The moving joints left out with everything beyond them. Whether that loses anything
    /// depends on the rest of the model (another arm, or the platform, may hold those links),
    /// so the model warns about them once every body is read ([`LeftOut::warning`]).
    pub left_out: LeftOut,
    /// The mass of the base link and of the links fixed to it, when the model file does not say
    /// what becomes of it (`base_mass` unstated) and it is not zero: it is ignored, with a
    /// warning unless another body of the model holds the base link.
    pub unstated_base_mass: Option<f64>,
    /// What was ignored or changed, for the user.
    pub warnings: Vec<String>,
}

/// The warning for a base link whose mass the model file does not place (`base_mass` unstated),
/// `mass` kg with the links fixed to it.
pub fn unstated_base_mass_warning(base: &str, mass: f64) -> String {
    format!(
        "the mass of the URDF base link `{base}` and of the links fixed to it ({mass} kg) is ignored: it is taken to be part of what the arm is mounted on (say `base_mass = \"platform\"` for the platform to carry it, or `base_mass = \"ignore\"`)"
    )
}

/// The moving joints of a URDF arm that are on no path to its tips and that nothing holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LeftOut {
    /// The base link, for the warning.
    pub base: String,
    /// What the paths reach (`` `tip` ``, or "every leaf"), for the warning.
    pub reach: String,
    /// Each joint left out, by URDF name, with the link it moves.
    pub joints: Vec<(String, String)>,
}

impl LeftOut {
    /// The warning about the joints whose links `held` says no body of the model holds (or
    /// that another warning names already), if there are any.
    pub fn warning(&self, mut held: impl FnMut(&str) -> bool) -> Option<String> {
        let lost: Vec<&str> = self
            .joints
            .iter()
            .filter(|(_, child)| !held(child))
            .map(|(joint, _)| joint.as_str())
            .collect();
        let first = lost.first()?;
        Some(format!(
            "moving joints `{}` are not on the paths from `{}` to {}: they and the links beyond them are left out (hold one at a value with `locked = {{ {} = 0.0 }}` to keep its links, or all with `others = \"locked\"`)",
            lost.join("`, `"),
            self.base,
            self.reach,
            toml_key(first)
        ))
    }
}

/// The tree of `file` from link `base` to the links `tips` (every moving joint on the paths
/// from `base` to them; with no tips, every moving joint below `base`), read as `options` say;
/// `display` names the file in errors (as the model file writes it). Coordinates come in the
/// walk's order, depth first with children in the file's order: parents before children.
pub fn chain(
    file: &Path,
    display: &str,
    base: &str,
    tips: &[String],
    options: &Options,
) -> Result<Chain, String> {
    let (text, robot) = read(file, display)?;
    let path = paths_to(&robot, base, tips)?;
    let tip = match tips {
        [] => "every leaf".to_string(),
        [one] => format!("`{one}`"),
        many => format!("`{}`", many.join("`, `")),
    };
    let source = Source {
        file: display,
        text: &text,
    };
    let mut walk = Walk::new(&robot, base, &path, options, source)?;
    let base_link = link(&robot, base)?;
    check_inertial(base_link, &source, Merged::Yes, &mut walk.warnings)?;
    let (mass, com, inertia) = inertial(base_link);
    let mut base_body = Link {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };
    merge(&mut base_body, &(IDENTITY, [0.0; 3]), mass, com, inertia);
    walk.base_body = base_body;
    walk.links.push(LinkPlacement {
        name: base.to_string(),
        joint: None,
        position: [0.0; 3],
        rotation: IDENTITY,
    });
    walk.visit(base, None, (IDENTITY, [0.0; 3]))?;
    let mut chain = walk.finish(base, &tip, options.base_mass)?;
    chain.locked = options
        .locked
        .iter()
        .map(|(name, value)| (name.clone(), *value))
        .collect();
    Ok(chain)
}

/// The text of the URDF `file` and the robot it describes, checked to be a tree.
pub(crate) fn read(file: &Path, display: &str) -> Result<(String, urdf_rs::Robot), String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("cannot read the URDF file {}: {e}", file.display()))?;
    let parsed = crate::urdf_text::dynamics_only(&text).map_err(|e| format!("{display}:{e}"))?;
    let robot = urdf_rs::read_from_string(&parsed)
        .map_err(|e| format!("{display} is not a valid URDF file: {e}"))?;
    check_tree(&robot)?;
    Ok((text, robot))
}

/// The joints on the paths from `base` to each of `tips` (every joint below `base` when there
/// are none). Two tips on one path are an error: the nearer one adds nothing, and naming it is
/// most likely a mistake for a link on another branch.
fn paths_to<'a>(
    robot: &'a urdf_rs::Robot,
    base: &str,
    tips: &[String],
) -> Result<Vec<&'a urdf_rs::Joint>, String> {
    link(robot, base)?;
    if tips.is_empty() {
        let children = children_of(robot);
        let mut below: Vec<usize> = subtree(robot, &children, base).into_iter().collect();
        below.sort_unstable();
        return Ok(below.into_iter().map(|i| &robot.joints[i]).collect());
    }
    let mut paths: Vec<Vec<&urdf_rs::Joint>> = Vec::with_capacity(tips.len());
    for (i, tip) in tips.iter().enumerate() {
        if tips[..i].contains(tip) {
            return Err(format!("`tips` names link `{tip}` twice"));
        }
        if tip == base {
            return Err(format!("tip `{tip}` is the base link itself"));
        }
        paths.push(joints_between(robot, base, tip)?);
    }
    for (a, tip_a) in tips.iter().enumerate() {
        for (b, path_b) in paths.iter().enumerate() {
            if a != b && path_b.iter().any(|j| &j.parent.link == tip_a) {
                return Err(format!(
                    "tips `{tip_a}` and `{}` are on one path (`{}` is below `{tip_a}`): name only the farther one",
                    tips[b], tips[b]
                ));
            }
        }
    }
    Ok(paths.into_iter().flatten().collect())
}

/// The URDF file being read, to locate what is wrong in it.
#[derive(Clone, Copy)]
pub(crate) struct Source<'a> {
    /// The file as the model file names it.
    pub(crate) file: &'a str,
    /// The file's text as it is on disk, so that lines are the file's.
    pub(crate) text: &'a str,
}

impl Source<'_> {
    /// `file:line:column` of the element `<kind name="name"`, or the file alone.
    pub(crate) fn at(&self, kind: &str, name: &str) -> String {
        match crate::urdf_text::element_position(self.text, kind, name) {
            Some(position) => format!("{}:{position}", self.file),
            None => self.file.to_string(),
        }
    }
}

/// What becomes of one URDF joint below the base.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    /// Rigid: fixed in the file, or locked by the model at this value of its coordinate.
    Rigid(f64),
    /// A coordinate of its own.
    Coordinate,
    /// Driven by the coordinate of the named kept joint (`multiplier * q + offset`).
    Follows(usize, f64, f64),
    /// Moving, but neither on the path nor following a joint that is: left out.
    LeftOut,
}

/// The state of the walk over the base's subtree.
struct Walk<'a> {
    robot: &'a urdf_rs::Robot,
    /// By link name: the indices in the file of the joints that hang from it.
    children: HashMap<&'a str, Vec<usize>>,
    /// By joint index in the file: its role.
    roles: Vec<Role>,
    joints: Vec<Joint>,
    /// By joint index in the file: its index in `joints`, once placed.
    placed: HashMap<usize, usize>,
    /// Mimic joints placed before the joint they follow: (index in `joints`, leader's file index).
    pending: Vec<(usize, usize)>,
    links: Vec<LinkPlacement>,
    base_body: Link,
    /// The moving joints left out, with the link each moves.
    left_out: Vec<(String, String)>,
    /// The moving joints held rigid that `locked` does not name, with their value.
    held: Vec<(String, f64)>,
    /// What the user should know of the links themselves.
    warnings: Vec<String>,
    source: Source<'a>,
}

impl<'a> Walk<'a> {
    fn new(
        robot: &'a urdf_rs::Robot,
        base: &str,
        path: &[&'a urdf_rs::Joint],
        options: &Options,
        source: Source<'a>,
    ) -> Result<Self, String> {
        let children = children_of(robot);
        for name in options.locked.keys() {
            match robot.joints.iter().find(|j| &j.name == name) {
                None => {
                    return Err(format!(
                        "`locked` names `{name}`, which the URDF file has no joint of"
                    ));
                }
                Some(j) if !is_moving(j) => {
                    return Err(format!(
                        "`locked` names `{name}`, which is not a revolute, continuous or prismatic joint"
                    ));
                }
                Some(_) => {}
            }
        }
        let on_path: HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();
        let below = subtree(robot, &children, base);
        let roles = roles(robot, &on_path, &below, options, &source)?;
        let held = robot
            .joints
            .iter()
            .zip(&roles)
            .filter(|(j, _)| is_moving(j) && !options.locked.contains_key(&j.name))
            .filter_map(|(j, role)| match role {
                Role::Rigid(value) => Some((j.name.clone(), *value)),
                _ => None,
            })
            .collect();
        Ok(Self {
            robot,
            children,
            roles,
            joints: Vec::new(),
            placed: HashMap::new(),
            pending: Vec::new(),
            links: Vec::new(),
            base_body: Link {
                mass: 0.0,
                com: [0.0; 3],
                inertia: [[0.0; 3]; 3],
            },
            left_out: Vec::new(),
            held,
            warnings: Vec::new(),
            source,
        })
    }

    /// Visits every joint below link `from`, which is part of `body` (a joint's index, or the base)
    /// at `pose` in that body's frame.
    fn visit(&mut self, from: &str, body: Option<usize>, pose: (Mat3, Vec3)) -> Result<(), String> {
        if self.links.len() > self.robot.links.len() {
            return Err("the URDF joints form a loop".into());
        }
        let below = self.children.get(from).cloned().unwrap_or_default();
        for index in below {
            let joint = &self.robot.joints[index];
            let at = compose(&pose, &joint_origin(joint)?);
            let child = link(self.robot, &joint.child.link)?;
            match self.roles[index] {
                Role::LeftOut => self
                    .left_out
                    .push((joint.name.clone(), joint.child.link.clone())),
                Role::Rigid(value) => {
                    let at = compose(&at, &motion(joint, value)?);
                    self.attach(child, body, &at)?;
                    self.visit(&child.name, body, at)?;
                }
                Role::Coordinate | Role::Follows(..) => {
                    let placed = self.place(joint, index, body, &at)?;
                    self.links.push(LinkPlacement {
                        name: child.name.clone(),
                        joint: Some(placed),
                        position: [0.0; 3],
                        rotation: IDENTITY,
                    });
                    self.visit(&child.name, Some(placed), (IDENTITY, [0.0; 3]))?;
                }
            }
        }
        Ok(())
    }

    /// Adds the moving joint `joint` hanging from `body` at `origin`, with its child's inertia.
    fn place(
        &mut self,
        joint: &urdf_rs::Joint,
        index: usize,
        body: Option<usize>,
        origin: &(Mat3, Vec3),
    ) -> Result<usize, String> {
        let child = link(self.robot, &joint.child.link)?;
        check_inertial(child, &self.source, Merged::No, &mut self.warnings)?;
        let (mass, com, inertia) = inertial(child);
        let kind = match joint.joint_type {
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            _ => JointKind::Revolute,
        };
        let dynamics = match &joint.dynamics {
            Some(d) => {
                finite(&[d.damping, d.friction], || {
                    format!(
                        "the <dynamics> damping and friction of joint `{}`",
                        joint.name
                    )
                })?;
                if d.damping < 0.0 || d.friction < 0.0 {
                    return Err(format!(
                        "the <dynamics> damping and friction of joint `{}` must not be negative",
                        joint.name
                    ));
                }
                (d.damping, d.friction)
            }
            None => (0.0, 0.0),
        };
        let here = self.joints.len();
        let drive = match self.roles[index] {
            Role::Follows(leader, multiplier, offset) => match self.placed.get(&leader) {
                Some(&l) => Drive::Mimic {
                    leader: l,
                    multiplier,
                    offset,
                },
                None => {
                    self.pending.push((here, leader));
                    Drive::Mimic {
                        leader: usize::MAX,
                        multiplier,
                        offset,
                    }
                }
            },
            _ => Drive::Coordinate,
        };
        // A massless link (a "virtual" link between the joints of a spherical hip) is fine when
        // the links beyond it carry inertia; a joint that moves none at all is found by the check
        // of the mass matrix at generation (codegen::check), at the line of the arm.
        self.joints.push(Joint {
            name: joint.name.clone(),
            kind,
            axis: normalized(joint)?,
            origin: origin.1,
            origin_rotation: origin.0,
            link: Link { mass, com, inertia },
            parent: body,
            drive,
            urdf_name: Some(joint.name.clone()),
            drive_train: crate::rigid::DriveTrain {
                damping: dynamics.0,
                friction: dynamics.1,
                armature: 0.0,
            },
        });
        self.placed.insert(index, here);
        Ok(here)
    }

    /// Merges `child` (at `at` in the frame of `body`) into that body.
    fn attach(
        &mut self,
        child: &urdf_rs::Link,
        body: Option<usize>,
        at: &(Mat3, Vec3),
    ) -> Result<(), String> {
        check_inertial(child, &self.source, Merged::Yes, &mut self.warnings)?;
        let (mass, com, inertia) = inertial(child);
        let target = match body {
            Some(j) => &mut self.joints[j].link,
            None => &mut self.base_body,
        };
        merge(target, at, mass, com, inertia);
        self.links.push(LinkPlacement {
            name: child.name.clone(),
            joint: body,
            position: at.1,
            rotation: at.0,
        });
        Ok(())
    }

    /// The chain, with the mimic joints placed before their leaders resolved and the warnings.
    fn finish(mut self, base: &str, tip: &str, base_mass: BaseMass) -> Result<Chain, String> {
        for (joint, leader) in std::mem::take(&mut self.pending) {
            let Some(&l) = self.placed.get(&leader) else {
                return Err(format!(
                    "joint `{}` follows joint `{}` (<mimic>), which is not below link `{base}`",
                    self.joints[joint].name, self.robot.joints[leader].name
                ));
            };
            if let Drive::Mimic { leader, .. } = &mut self.joints[joint].drive {
                *leader = l;
            }
        }
        for joint in &self.joints {
            check_body(
                &joint.link,
                &format!(
                    "the link of joint `{}` with the links fixed to it",
                    joint.name
                ),
            )?;
        }
        check_body(
            &self.base_body,
            &format!("the base link `{base}` with the links fixed to it"),
        )?;
        if !self.joints.iter().any(|j| j.drive == Drive::Coordinate) {
            return Err(format!(
                "the chain from `{base}` to {tip} has no moving joint"
            ));
        }
        let has_mass = self.base_body.mass > 0.0;
        let unstated_base_mass =
            (base_mass == BaseMass::Unstated && has_mass).then_some(self.base_body.mass);
        let base_body = (base_mass == BaseMass::Platform && has_mass).then_some(self.base_body);
        let left_out = LeftOut {
            base: base.to_string(),
            reach: tip.to_string(),
            joints: self.left_out,
        };
        Ok(Chain {
            joints: self.joints,
            links: self.links,
            base_body,
            locked: Vec::new(),
            held: self.held,
            left_out,
            unstated_base_mass,
            warnings: self.warnings,
        })
    }
}

/// A URDF name as a TOML key: bare when it can be, quoted otherwise.
fn toml_key(name: &str) -> String {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        name.to_string()
    } else {
        format!("{name:?}")
    }
}

pub(crate) fn is_moving(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

/// The role of every joint of the file (by index): coordinates are the moving joints on the
/// path that are neither locked nor mimic joints, and the joints that the path's mimic joints
/// follow; a mimic joint of a coordinate follows it, of a locked joint is locked with it.
fn roles(
    robot: &urdf_rs::Robot,
    on_path: &HashSet<&str>,
    below: &HashSet<usize>,
    options: &Options,
    source: &Source,
) -> Result<Vec<Role>, String> {
    let locked = options.locked;
    // A joint on no path: left out, or held at zero with its links kept.
    let other = |value: f64| match options.others {
        Others::LeftOut => Role::LeftOut,
        Others::Locked => Role::Rigid(value),
    };
    let index_of = |name: &str| robot.joints.iter().position(|j| j.name == name);
    // Each mimic joint resolved to the joint at the end of its chain of <mimic>s, with the
    // combined multiplier and offset.
    let resolve = |start: usize| -> Result<(usize, f64, f64), String> {
        let (mut at, mut multiplier, mut offset) = (start, 1.0, 0.0);
        for _ in 0..=robot.joints.len() {
            let joint = &robot.joints[at];
            let Some(mimic) = joint
                .mimic
                .as_ref()
                .filter(|_| !locked.contains_key(&joint.name))
            else {
                return Ok((at, multiplier, offset));
            };
            let m = mimic.multiplier.unwrap_or(1.0);
            let o = mimic.offset.unwrap_or(0.0);
            finite(&[m, o], || {
                format!(
                    "the <mimic> multiplier and offset of joint `{}`",
                    joint.name
                )
            })?;
            let Some(next) = index_of(&mimic.joint) else {
                return Err(format!(
                    "{}: joint `{}` follows joint `{}` (<mimic>), which the URDF file does not have",
                    source.at("joint", &joint.name),
                    joint.name,
                    mimic.joint
                ));
            };
            if !is_moving(&robot.joints[next]) {
                return Err(format!(
                    "{}: joint `{}` follows joint `{}` (<mimic>), which is {}: a mimic joint follows a revolute, continuous or prismatic joint",
                    source.at("joint", &joint.name),
                    joint.name,
                    mimic.joint,
                    format!("{:?}", robot.joints[next].joint_type).to_lowercase()
                ));
            }
            // q_at = m q_next + o, and q_start = multiplier q_at + offset.
            offset += multiplier * o;
            multiplier *= m;
            at = next;
        }
        Err(format!(
            "the <mimic> tags from joint `{}` form a loop",
            robot.joints[start].name
        ))
    };
    let mut coordinates: HashSet<usize> = HashSet::new();
    for (i, joint) in robot.joints.iter().enumerate() {
        if on_path.contains(joint.name.as_str()) && is_moving(joint) {
            let (leader, _, _) = resolve(i)?;
            if !locked.contains_key(&robot.joints[leader].name) && is_moving(&robot.joints[leader])
            {
                coordinates.insert(leader);
            }
        }
    }
    let mut out = Vec::with_capacity(robot.joints.len());
    for (i, joint) in robot.joints.iter().enumerate() {
        // What lies outside the subtree is never visited: a broken tag there is not this
        // chain's concern (another chain of the file may not reach it either).
        let role = if !below.contains(&i) {
            Role::LeftOut
        } else if !is_moving(joint) {
            match joint.joint_type {
                urdf_rs::JointType::Fixed => Role::Rigid(0.0),
                ref other if on_path.contains(joint.name.as_str()) => {
                    return Err(format!(
                        "joint `{}` is {other:?}; only revolute, continuous, prismatic and fixed joints are supported",
                        joint.name
                    ));
                }
                _ => Role::LeftOut,
            }
        } else if let Some(&value) = locked.get(&joint.name) {
            finite(&[value], || {
                format!("the value `locked` gives joint `{}`", joint.name)
            })?;
            Role::Rigid(value)
        } else {
            let (leader, multiplier, offset) = resolve(i)?;
            let leader_joint = &robot.joints[leader];
            if leader == i {
                if coordinates.contains(&i) {
                    Role::Coordinate
                } else {
                    other(0.0)
                }
            } else if let Some(&value) = locked.get(&leader_joint.name) {
                Role::Rigid(multiplier * value + offset)
            } else if coordinates.contains(&leader) {
                Role::Follows(leader, multiplier, offset)
            } else {
                other(offset)
            }
        };
        out.push(role);
    }
    Ok(out)
}

/// By link name: the indices in the file of the joints that hang from it, in the file's order.
fn children_of(robot: &urdf_rs::Robot) -> HashMap<&str, Vec<usize>> {
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (index, joint) in robot.joints.iter().enumerate() {
        children
            .entry(joint.parent.link.as_str())
            .or_default()
            .push(index);
    }
    children
}

/// The indices of the joints in the subtree below link `root`.
fn subtree(
    robot: &urdf_rs::Robot,
    children: &HashMap<&str, Vec<usize>>,
    root: &str,
) -> HashSet<usize> {
    let mut found = HashSet::new();
    let mut stack = vec![root];
    while let Some(link) = stack.pop() {
        for &j in children.get(link).into_iter().flatten() {
            // A loop of joints is reported by the walk; here each joint is taken once.
            if found.insert(j) {
                stack.push(robot.joints[j].child.link.as_str());
            }
        }
    }
    found
}

/// The motion of a moving joint held at `value`: a turn about its axis, or a slide along it.
pub(crate) fn motion(joint: &urdf_rs::Joint, value: f64) -> Result<(Mat3, Vec3), String> {
    if value == 0.0 || !is_moving(joint) {
        return Ok((IDENTITY, [0.0; 3]));
    }
    let axis = normalized(joint)?;
    Ok(match joint.joint_type {
        urdf_rs::JointType::Prismatic => (IDENTITY, axis.map(|a| a * value)),
        _ => (axis_rotation(&axis, value), [0.0; 3]),
    })
}

/// The rotation by `angle` about the unit `axis` (Rodrigues' formula).
fn axis_rotation(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = sin_cos(angle);
    let [x, y, z] = *axis;
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

pub(crate) fn link<'a>(robot: &'a urdf_rs::Robot, name: &str) -> Result<&'a urdf_rs::Link, String> {
    robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| format!("the URDF file has no link `{name}`"))
}

/// The joints from `base` to `tip`, in order, found by walking up from the tip.
fn joints_between<'a>(
    robot: &'a urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<Vec<&'a urdf_rs::Joint>, String> {
    link(robot, base)?;
    link(robot, tip)?;
    let mut path = Vec::new();
    let mut current = tip;
    while current != base {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.child.link == current)
            .ok_or_else(|| format!("link `{tip}` is not below link `{base}` in the URDF tree"))?;
        if path.len() > robot.joints.len() {
            return Err("the URDF joints form a loop".into());
        }
        path.push(joint);
        current = &joint.parent.link;
    }
    path.reverse();
    Ok(path)
}

/// Mass, centre of mass and inertia about it, in the link's frame.
pub(crate) fn inertial(link: &urdf_rs::Link) -> (f64, Vec3, Mat3) {
    let i = &link.inertial;
    let m = &i.inertia;
    let principal = [
        [m.ixx, m.ixy, m.ixz],
        [m.ixy, m.iyy, m.iyz],
        [m.ixz, m.iyz, m.izz],
    ];
    let r = rpy(&i.origin.rpy.0);
    (i.mass.value, i.origin.xyz.0, rotate_inertia(&r, &principal))
}

/// Adds a body of `mass` at `com` with `inertia` (both in the frame `pending` maps into the
/// link's frame) to `link`.
pub(crate) fn merge(link: &mut Link, pending: &(Mat3, Vec3), mass: f64, com: Vec3, inertia: Mat3) {
    let (r, p) = pending;
    if mass == 0.0 {
        // No mass, so no parallel-axis terms; a rotational inertia of its own still counts (a
        // foot of zero mass and a small inertia, as Pinocchio merges it).
        if inertia != [[0.0; 3]; 3] {
            let i2 = rotate_inertia(r, &inertia);
            link.inertia =
                std::array::from_fn(|i| std::array::from_fn(|j| link.inertia[i][j] + i2[i][j]));
        }
        return;
    }
    let c2 = add(p, &mul(r, &com));
    let i2 = rotate_inertia(r, &inertia);
    let total = link.mass + mass;
    let c: Vec3 = std::array::from_fn(|k| (link.mass * link.com[k] + mass * c2[k]) / total);
    let shift = |m: f64, d: Vec3| -> Mat3 {
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        std::array::from_fn(|i| {
            std::array::from_fn(|j| m * (if i == j { dd } else { 0.0 } - d[i] * d[j]))
        })
    };
    let d1 = std::array::from_fn(|k| link.com[k] - c[k]);
    let d2 = std::array::from_fn(|k| c2[k] - c[k]);
    let (s1, s2) = (shift(link.mass, d1), shift(mass, d2));
    link.inertia = std::array::from_fn(|i| {
        std::array::from_fn(|j| link.inertia[i][j] + s1[i][j] + i2[i][j] + s2[i][j])
    });
    link.mass = total;
    link.com = c;
}

fn normalized(joint: &urdf_rs::Joint) -> Result<Vec3, String> {
    let axis = joint.axis.xyz.0;
    finite(&axis, || format!("the axis of joint `{}`", joint.name))?;
    crate::rigid::unit_vector(axis)
        .map(|(unit, _)| unit)
        .ok_or_else(|| format!("the axis of joint `{}` is the zero vector", joint.name))
}

/// The placement of `joint`'s frame in its parent link's (its origin's rotation and position),
/// once its numbers are checked: finite, of a physical size, angles within range.
pub(crate) fn joint_origin(joint: &urdf_rs::Joint) -> Result<(Mat3, Vec3), String> {
    finite(&joint.origin.xyz.0, || {
        format!("the origin xyz of joint `{}`", joint.name)
    })?;
    angles(&joint.origin.rpy.0, || {
        format!("the origin rpy of joint `{}`", joint.name)
    })?;
    Ok((rpy(&joint.origin.rpy.0), joint.origin.xyz.0))
}

/// Every number of `values` finite and of a physical size (as every number of a model file,
/// [`crate::diagnostic::out_of_range`]); `what` names them for the error.
pub(crate) fn finite(values: &[f64], what: impl Fn() -> String) -> Result<(), String> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(format!("{} must be finite, got {v}", what()));
    }
    match values.iter().find(|v| crate::diagnostic::out_of_range(**v)) {
        Some(v) => Err(format!(
            "{}: {}",
            what(),
            crate::diagnostic::out_of_range_message(&format!("{v:e}"))
        )),
        None => Ok(()),
    }
}

/// Roll, pitch and yaw finite and within [`crate::rigid::MAX_ANGLE`].
pub(crate) fn angles(rpy: &[f64; 3], what: impl Fn() -> String) -> Result<(), String> {
    finite(rpy, &what)?;
    match rpy.iter().find(|a| a.abs() > crate::rigid::MAX_ANGLE) {
        Some(a) => Err(format!(
            "{}: the angle {a} rad is out of range: angles must lie within ±{:.4} rad (±4π)",
            what(),
            crate::rigid::MAX_ANGLE
        )),
        None => Ok(()),
    }
}

/// Whether a link's inertia is merged into a body before it (by a fixed or locked joint), so
/// that the body's, not the link's, is what the dynamics see.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Merged {
    /// Merged into the body before it.
    Yes,
    /// A body of its own, moved by a joint.
    No,
}

/// The inertial element of `link` holds finite numbers, a mass that is not negative and an
/// inertia with no negative principal moment: anything else is no body at all, and would make
/// `H` indefinite; the error names the link's line in the URDF file. An inertia whose principal
/// moments break the triangle inequality (as vendors' files have from rounding noise in tiny
/// links or a CAD export, and lumped published values) is a warning, pushed to `warnings`:
/// Pinocchio takes it as it is, and so do we. So is a negative principal moment of a link that
/// is merged into another body (TIAGo's antennas: 1e-6 kg, moments of 1e-8 with rounding's
/// signs), whose merged inertia is then checked whole by [`check_body`].
pub(crate) fn check_inertial(
    link: &urdf_rs::Link,
    source: &Source,
    merged: Merged,
    warnings: &mut Vec<String>,
) -> Result<(), String> {
    let i = &link.inertial;
    let m = &i.inertia;
    let name = &link.name;
    let at = || source.at("link", name);
    finite(&[i.mass.value], || format!("the mass of link `{name}`"))?;
    if i.mass.value < 0.0 {
        return Err(format!(
            "{}: the mass of link `{name}` is negative ({})",
            at(),
            i.mass.value
        ));
    }
    finite(&i.origin.xyz.0, || {
        format!("the inertial origin xyz of link `{name}`")
    })?;
    angles(&i.origin.rpy.0, || {
        format!("the inertial origin rpy of link `{name}`")
    })?;
    finite(&[m.ixx, m.ixy, m.ixz, m.iyy, m.iyz, m.izz], || {
        format!("the inertia of link `{name}`")
    })?;
    let (_, _, inertia) = inertial(link);
    match crate::rigid::inertia_problem(&inertia) {
        Some(problem @ crate::rigid::InertiaProblem::Triangle(_)) => warnings.push(format!(
            "link `{name}`: {problem}; used as the URDF file gives it"
        )),
        Some(problem @ crate::rigid::InertiaProblem::NotPositive(_)) if merged == Merged::Yes => {
            warnings.push(format!(
                "{}: link `{name}`: {problem}; merged as the URDF file gives it into the body it is fixed to, whose inertia is checked whole",
                at()
            ));
        }
        Some(problem) => return Err(format!("{}: link `{name}`: {problem}", at())),
        None => {}
    }
    Ok(())
}

/// A body made of merged links has an inertia with no negative principal moment (the triangle
/// inequality, which rounding in tiny links breaks, stays a warning of the links'); `what`
/// names the body.
pub(crate) fn check_body(body: &Link, what: &str) -> Result<(), String> {
    match crate::rigid::inertia_problem(&body.inertia) {
        Some(crate::rigid::InertiaProblem::Triangle(_)) | None => Ok(()),
        Some(problem) => Err(format!("{what}: {problem}")),
    }
}

/// Each link is the child of at most one joint: a URDF file is a tree.
fn check_tree(robot: &urdf_rs::Robot) -> Result<(), String> {
    for link in &robot.links {
        let parents: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.child.link == link.name)
            .map(|j| j.name.as_str())
            .collect();
        if parents.len() > 1 {
            return Err(format!(
                "link `{}` is the child of {} joints (`{}`); in a URDF tree every link has one parent joint",
                link.name,
                parents.len(),
                parents.join("`, `")
            ));
        }
    }
    Ok(())
}

fn mul(r: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

fn add(a: &Vec3, b: &Vec3) -> Vec3 {
    std::array::from_fn(|i| a[i] + b[i])
}

/// `(R1, p1) ∘ (R2, p2) = (R1 R2, p1 + R1 p2)`, exact when either rotation is the identity.
pub(crate) fn compose(a: &(Mat3, Vec3), b: &(Mat3, Vec3)) -> (Mat3, Vec3) {
    let r = if a.0 == IDENTITY {
        b.0
    } else if b.0 == IDENTITY {
        a.0
    } else {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| a.0[i][k] * b.0[k][j]).sum())
        })
    };
    let p = if a.0 == IDENTITY {
        add(&a.1, &b.1)
    } else {
        add(&a.1, &mul(&a.0, &b.1))
    };
    (r, p)
}

/// `R I Rᵀ`, exactly `I` for the identity.
fn rotate_inertia(r: &Mat3, i: &Mat3) -> Mat3 {
    if *r == IDENTITY {
        return *i;
    }
    // Each entry once, mirrored: summed in the other order, `[b][a]` could differ from `[a][b]`
    // in the last bit, and the model's inertia check insists on symmetry.
    let entry = |a: usize, b: usize| -> f64 {
        (0..3)
            .map(|k| (0..3).map(|l| r[a][k] * i[k][l] * r[b][l]).sum::<f64>())
            .sum()
    };
    std::array::from_fn(|a| std::array::from_fn(|b| entry(a.min(b), a.max(b))))
}
