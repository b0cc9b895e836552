//! Which body of the model each URDF link belongs to, checked once for the whole model.
//!
//! A link of a URDF file is part of exactly one body: the platform (the platform link and
//! everything rigid to it), the link of an arm's joint (the link that joint moves, or one merged
//! into it by a fixed, locked or held joint), or an arm's base carried by what it is mounted on
//! (`base_mass = "platform"`). A link two bodies claim would have its mass counted twice; a
//! link no body holds is lost, which is worth a warning only when nothing else of the model
//! holds it either (several arms of one file each leave out the others' joints).
//!
//! A file can stand in a model more than once: two arms read from one file, each mounted on its
//! own, are two copies of the robot, whose links are distinct. Arms are one copy when one is
//! mounted on the other (`on = { arm }`), and an arm of the platform's own file is the
//! platform's copy, mounted or not.

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::path::PathBuf;

use toml::Spanned;

use super::mounts::{ArmPlacement, UrdfPlatform};
use super::{Arm, Located, Vec3, fail};

/// A body of the model that a URDF link can be part of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Body {
    /// The platform's body.
    Platform,
    /// An arm's base link and what is fixed to it, which `base_mass = "platform"` adds to what
    /// carries the arm.
    Base {
        /// The arm's index.
        arm: usize,
    },
    /// The link moved by a joint of an arm, with everything merged into it.
    Link {
        /// The arm's index.
        arm: usize,
        /// The joint's index in the arm.
        joint: usize,
    },
}

/// One body's claim on a link, and where the model file makes it.
struct Claim {
    body: Body,
    span: Range<usize>,
}

/// Which copy of a URDF file a link is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Copy {
    /// The copy the platform is read from.
    Platform,
    /// The copy that arm (by index) stands on its own mount, with the arms mounted on it.
    Arm(usize),
}

/// The links of one copy of a URDF file that the model's bodies hold.
struct File {
    /// The file as found on disk (canonical where it can be), so two spellings are one file.
    path: PathBuf,
    /// Which copy of the file.
    copy: Copy,
    /// The file as the model file names it.
    display: String,
    /// By link name: the body that holds its mass.
    claims: HashMap<String, Claim>,
    /// Every link some body of the model names, its mass held or not (an arm's base link whose
    /// mass is left to what carries it).
    named: HashSet<String>,
    /// The links of the joints left out that a warning names already: several arms of one file
    /// may each leave out one joint, which is lost once.
    warned: HashSet<String>,
}

/// The bodies that hold the links of every URDF file of the model.
pub(super) struct Owners {
    files: Vec<File>,
}

impl Owners {
    /// The body that holds link `link` of the platform's copy of the file at `path`, if any.
    pub(super) fn body_of(&self, path: &std::path::Path, link: &str) -> Option<Body> {
        let path = canonical(path);
        let file = self
            .files
            .iter()
            .find(|f| f.path == path && f.copy == Copy::Platform)?;
        file.claims.get(link).map(|c| c.body)
    }

    fn file(&mut self, path: &std::path::Path, copy: Copy, display: &str) -> &mut File {
        let path = canonical(path);
        let index = match self
            .files
            .iter()
            .position(|f| f.path == path && f.copy == copy)
        {
            Some(index) => index,
            None => {
                self.files.push(File {
                    path,
                    copy,
                    display: display.to_string(),
                    claims: HashMap::new(),
                    named: HashSet::new(),
                    warned: HashSet::new(),
                });
                self.files.len() - 1
            }
        };
        &mut self.files[index]
    }
}

/// Checks that no URDF link of the model is in two bodies, and warns about the moving joints
/// left out whose links no body holds and about base masses ignored that no body holds.
pub(super) fn check(
    arms: &[Arm],
    placements: &[ArmPlacement],
    platform: Option<&UrdfPlatform>,
    text: &str,
    warnings: &mut Vec<Located>,
) -> Result<Owners, Located> {
    let mut owners = Owners { files: Vec::new() };
    let describe = |body: Body| describe(body, arms, platform);
    if let Some(platform) = platform {
        let file = owners.file(&platform.path, Copy::Platform, &platform.base.file);
        for (link, _, _) in &platform.body.links {
            file.named.insert(link.clone());
            file.claims.insert(
                link.clone(),
                Claim {
                    body: Body::Platform,
                    span: platform.span.clone(),
                },
            );
        }
    }
    for (index, (arm, placement)) in arms.iter().zip(placements).enumerate() {
        let Some(source) = &placement.urdf else {
            continue;
        };
        let copy = copy_of(index, arms, placements, platform);
        let file = owners.file(&source.path, copy, &source.display);
        for link in &arm.urdf_links {
            file.named.insert(link.name.clone());
            let body = match link.joint {
                Some(joint) => Body::Link { arm: index, joint },
                None if arm.base_body.is_some() => Body::Base { arm: index },
                None => continue,
            };
            if let Some(first) = file.claims.get(&link.name) {
                let line = text[..first.span.start.min(text.len())]
                    .matches('\n')
                    .count()
                    + 1;
                return fail(
                    source.span.clone(),
                    format!(
                        "link `{}` of {} is part of two bodies, {} (line {line}) and {}: its mass would be counted twice; {}",
                        link.name,
                        file.display,
                        describe(first.body),
                        describe(body),
                        remedy(first.body, body, arms)
                    ),
                );
            }
            file.claims.insert(
                link.name.clone(),
                Claim {
                    body,
                    span: source.span.clone(),
                },
            );
        }
    }
    for (index, placement) in placements.iter().enumerate() {
        let Some(source) = &placement.urdf else {
            continue;
        };
        let copy = copy_of(index, arms, placements, platform);
        let file = owners.file(&source.path, copy, &source.display);
        let mut warn = |message: String| {
            warnings.push(Located {
                span: source.span.clone(),
                message,
            })
        };
        if let Some(mass) = source.unstated_base_mass
            && !file.claims.contains_key(&source.base)
        {
            warn(crate::urdf::unstated_base_mass_warning(&source.base, mass));
        }
        let (named, warned) = (&file.named, &mut file.warned);
        let held = |link: &str| named.contains(link) || !warned.insert(link.to_string());
        if let Some(message) = source.left_out.warning(held) {
            warn(message);
        }
    }
    Ok(owners)
}

/// The copy of its URDF file that arm `index` is part of: the platform's for an arm of the
/// platform's file, the carrying arm's for an arm mounted on an arm of the same file, else its
/// own.
fn copy_of(
    index: usize,
    arms: &[Arm],
    placements: &[ArmPlacement],
    platform: Option<&UrdfPlatform>,
) -> Copy {
    let mut current = index;
    // A chain of carriers longer than the arms is a cycle, which placing the arms reports.
    for _ in 0..=arms.len() {
        let Some(source) = &placements[current].urdf else {
            return Copy::Arm(current);
        };
        if platform.is_some_and(|p| super::mounts::same_file(&p.path, &source.path)) {
            return Copy::Platform;
        }
        let carrier = placements[current].on.as_ref().and_then(|on| {
            let name = &on.get_ref().arm;
            arms.iter().position(|a| &a.name == name)
        });
        let same_file = |c: usize| {
            placements[c]
                .urdf
                .as_ref()
                .is_some_and(|u| super::mounts::same_file(&u.path, &source.path))
        };
        match carrier {
            Some(carrier) if carrier != current && same_file(carrier) => current = carrier,
            _ => return Copy::Arm(current),
        }
    }
    Copy::Arm(index)
}

/// A body, as an error names it.
fn describe(body: Body, arms: &[Arm], platform: Option<&UrdfPlatform>) -> String {
    match body {
        Body::Platform => format!(
            "the platform's body at link `{}`",
            platform.map_or("", |p| p.base.link.as_str())
        ),
        Body::Base { arm } => format!(
            "the base of arm `{}` (`base_mass = \"platform\"`)",
            arms[arm].name
        ),
        Body::Link { arm, joint } => format!(
            "the link of joint `{}` of arm `{}`",
            urdf_name(&arms[arm], joint),
            arms[arm].name
        ),
    }
}

/// A joint of an arm by the name its URDF file gives it.
pub(super) fn urdf_name(arm: &Arm, joint: usize) -> &str {
    let joint = &arm.joints[joint];
    joint.urdf_name.as_deref().unwrap_or(&joint.name)
}

/// What to change when `second` claims a link that `first` holds.
fn remedy(first: Body, second: Body, arms: &[Arm]) -> String {
    match (first, second) {
        (Body::Platform, Body::Base { arm }) => format!(
            "the platform holds the base link of arm `{}` already: say `base_mass = \"ignore\"`, or leave out its `mount` to stand it where the file places its base link",
            arms[arm].name
        ),
        (_, Body::Base { arm }) | (Body::Base { arm }, _) => format!(
            "`base_mass = \"platform\"` on arm `{}` adds its base link, which the other body holds already: say `base_mass = \"ignore\"`",
            arms[arm].name
        ),
        _ => "a link is part of one body: let one arm's tree reach it (`others = \"locked\"` holds every moving joint that is on no path to the arm's tips, another arm's joints too: hold only the joints meant with `locked = { joint = 0.0 }`)".to_string(),
    }
}

/// The path as found on disk, or as given when it cannot be found (the error of reading it
/// comes first).
fn canonical(path: &std::path::Path) -> PathBuf {
    path.canonicalize().unwrap_or_else(|_| path.to_path_buf())
}

/// A corner's upper point from the URDF link `link` of the platform's body; `owners` says which
/// body holds a link that is not the platform's.
pub(super) fn corner_point(
    link: &Spanned<String>,
    platform: Option<&UrdfPlatform>,
    owners: &Owners,
    arms: &[Arm],
) -> Result<Vec3, Located> {
    let Some(platform) = platform else {
        return fail(
            link.span(),
            "a corner names a URDF `link` only on a platform read from a URDF file (`[platform] urdf = { file, link }`); give its `point`",
        );
    };
    let name = link.get_ref();
    if let Some((_, point)) = platform.placement(name) {
        return Ok(point);
    }
    let file = &platform.base.file;
    let known = &platform.body.file_links;
    if !known.contains(name) {
        let nearest = crate::diagnostic::nearest(name, known.iter().map(String::as_str))
            .map(|n| format!(" (did you mean `{n}`?)"))
            .unwrap_or_default();
        return fail(link.span(), format!("{file} has no link `{name}`{nearest}"));
    }
    let why = match owners.body_of(&platform.path, name) {
        Some(Body::Link { arm, joint }) => format!(
            "it is part of the link of joint `{}` of arm `{}`, which moves on the platform",
            urdf_name(&arms[arm], joint),
            arms[arm].name
        ),
        _ => format!(
            "it is not rigid to the platform link `{}`: a joint that moves on the platform is between them",
            platform.base.link
        ),
    };
    fail(
        link.span(),
        format!(
            "link `{name}` of {file} is not on the platform's body: {why}; a corner's upper point is on the platform"
        ),
    )
}
