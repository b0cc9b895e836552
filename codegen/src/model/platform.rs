//! The `[platform]` and `[[corner]]` tables, the platform written in the model file or read
//! from a URDF link.

use super::*;

/// A platform, the spans of its coordinates' names, and its URDF body when it has one.
pub(super) type ReadPlatform = (Platform, [Range<usize>; 6], Option<mounts::UrdfPlatform>);

impl RawPlatform {
    /// The platform, with the source span of each coordinate's name (for errors about them),
    /// and its URDF body when it is read from one.
    pub(super) fn validate(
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
                // A proper Euler order turns about one axis twice (`zxz`): the axes' names
                // would collide, so its angles take the classical names of proper Euler angles.
                let angles = if a == c {
                    ["precession", "nutation", "spin"]
                } else {
                    [angle(a), angle(b), angle(c)]
                };
                (
                    ["x", "y", "z", angles[0], angles[1], angles[2]].map(String::from),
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

/// The corners of the model: each validated, their names unique and none the name of an arm
/// joint's coordinate (a corner's `<corner>_damping` and a joint's `<arm>_<joint>_damping` are
/// both parameters).
pub(super) fn validate_corners(
    raw_corners: Vec<RawCorner>,
    has_platform: bool,
    urdf_platform: Option<&mounts::UrdfPlatform>,
    owners: &ownership::Owners,
    arms: &[Arm],
) -> Result<Vec<Corner>, Located> {
    let mut corners: Vec<Corner> = Vec::with_capacity(raw_corners.len());
    for raw in raw_corners {
        let span = raw.name.span();
        if !has_platform {
            return fail(span, "a suspension corner needs a [platform] to attach to");
        }
        let corner = raw.validate(urdf_platform, owners, arms)?;
        if corners.iter().any(|c| c.name == corner.name) {
            return fail(span, format!("corner name `{}` is used twice", corner.name));
        }
        let taken = arms.iter().any(|a| {
            a.joints
                .iter()
                .any(|j| corner.name == format!("{}_{}", a.name, j.name))
        });
        if taken {
            return fail(
                span,
                format!(
                    "corner name `{}` is the name of an arm joint's coordinate, whose parameters (`{}_damping`) it would share; choose another",
                    corner.name, corner.name
                ),
            );
        }
        corners.push(corner);
    }
    Ok(corners)
}

impl RawCorner {
    pub(super) fn validate(
        self,
        urdf_platform: Option<&mounts::UrdfPlatform>,
        owners: &ownership::Owners,
        arms: &[Arm],
    ) -> Result<Corner, Located> {
        let point = match (&self.point, &self.link) {
            (Some(point), None) => finite_vec(point, "corner point")?,
            (None, Some(link)) => ownership::corner_point(link, urdf_platform, owners, arms)?,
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
            contact: contact(self.contact.as_ref())?,
        })
    }
}

/// A corner's `contact`: `"linear"` when absent.
fn contact(value: Option<&Spanned<String>>) -> Result<Contact, Located> {
    let Some(value) = value else {
        return Ok(Contact::Linear);
    };
    match value.get_ref().as_str() {
        "linear" => Ok(Contact::Linear),
        "unilateral" => Ok(Contact::Unilateral),
        other => fail(
            value.span(),
            format!(
                "unknown contact `{other}`: a corner's contact is \"linear\" (the paper's spring-damper, which also pulls) or \"unilateral\" (the wheel leaves the road when the spring-damper would pull)"
            ),
        ),
    }
}
