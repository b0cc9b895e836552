//! The model file as written: the TOML tables with the spans of their values, before any
//! validation.

use super::*;

/// A vector as written: any number of components, checked to be three by [`vec3`] so that a
/// fourth is an error rather than dropped.
pub(super) type RawVec3 = Spanned<Vec<f64>>;

/// A matrix as written, checked to be 3 x 3 by [`mat3`].
pub(super) type RawMat3 = Spanned<Vec<Vec<f64>>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModel {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    #[allow(dead_code)]
    pub(super) description: Option<String>,
    pub(super) gravity: RawVec3,
    #[serde(default)]
    pub(super) bake_parameters: bool,
    #[serde(default)]
    pub(super) derivatives: bool,
    #[serde(default)]
    pub(super) friction_smoothing: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) regressor: bool,
    #[serde(default)]
    pub(super) c_abi: bool,
    #[serde(default)]
    pub(super) python: bool,
    #[serde(default)]
    pub(super) closed_chains: Option<Spanned<bool>>,
    pub(super) platform: Option<RawPlatform>,
    #[serde(default, rename = "corner")]
    pub(super) corners: Vec<RawCorner>,
    #[serde(default, rename = "arm")]
    pub(super) arms: Vec<RawArm>,
    #[serde(default, rename = "frame")]
    pub(super) frames: Vec<RawFrame>,
    #[serde(default, rename = "payload")]
    pub(super) payloads: Vec<RawPayload>,
}

/// A `[[payload]]` table: a rigid body fixed to a named frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPayload {
    pub(super) name: Spanned<String>,
    pub(super) frame: Spanned<String>,
    pub(super) mass: Spanned<f64>,
    #[serde(default)]
    pub(super) com: Option<RawVec3>,
    pub(super) inertia: RawMat3,
}

/// A `[[frame]]` table: a named frame on the platform (`body = "platform"`), on an arm's mount
/// (`arm` alone), on the link of one of its joints (`arm` and `joint`), or on a link of its URDF
/// file (`arm` and `link`), placed by `position` and `rpy` in that body's frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFrame {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) body: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) arm: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) joint: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) link: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) position: Option<RawVec3>,
    #[serde(default)]
    pub(super) rpy: Option<RawVec3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlatform {
    #[serde(default)]
    pub(super) mass: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) inertia: Option<RawMat3>,
    pub(super) euler_order: Spanned<String>,
    pub(super) coordinates: Option<Spanned<Vec<Spanned<String>>>>,
    /// The platform's body from a URDF link and what is rigid to it, instead of `mass` and
    /// `inertia`.
    #[serde(default)]
    pub(super) urdf: Option<Spanned<RawPlatformUrdf>>,
}

/// `[platform] urdf = { file, link }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlatformUrdf {
    pub(super) file: String,
    pub(super) link: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCorner {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) point: Option<RawVec3>,
    /// A link of the platform's URDF body whose origin is the upper point, instead of `point`.
    #[serde(default)]
    pub(super) link: Option<Spanned<String>>,
    pub(super) stiffness: Spanned<f64>,
    pub(super) damping: Spanned<f64>,
    pub(super) free_length: Spanned<f64>,
    /// `"linear"` (the paper's, the default) or `"unilateral"`.
    #[serde(default)]
    pub(super) contact: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawArm {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) mount: Option<RawVec3>,
    /// The link of an earlier arm this one is mounted on.
    #[serde(default)]
    pub(super) on: Option<Spanned<RawCarrier>>,
    #[serde(default)]
    pub(super) mount_rpy: Option<RawVec3>,
    #[serde(default, rename = "joint")]
    pub(super) joints: Option<Spanned<Vec<RawJoint>>>,
    #[serde(default)]
    pub(super) urdf: Option<Spanned<RawUrdf>>,
}

/// `on = { arm = "torso", joint = "lift" }`, or `link = "..."` of a URDF arm.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCarrier {
    pub(super) arm: String,
    #[serde(default)]
    pub(super) joint: Option<String>,
    #[serde(default)]
    pub(super) link: Option<String>,
}

/// An arm taken from a URDF file: the chain from link `base` to link `tip`, or the tree from
/// `base` to the links `tips`, or (neither) everything below `base`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawUrdf {
    pub(super) file: String,
    pub(super) base: String,
    #[serde(default)]
    pub(super) tip: Option<String>,
    #[serde(default)]
    pub(super) tips: Option<Vec<String>>,
    /// What becomes of the moving joints on no path to a tip: `"left_out"` (the default) or
    /// `"locked"` (held at zero, their links kept).
    #[serde(default)]
    pub(super) others: Option<Spanned<String>>,
    /// Coordinate names for URDF joints whose own names are not snake_case, by URDF name.
    #[serde(default)]
    pub(super) rename: std::collections::BTreeMap<String, String>,
    /// Moving joints held at a value (rad or m), by URDF name: their links merge rigidly into
    /// the link they hang from, at that configuration.
    #[serde(default)]
    pub(super) locked: std::collections::BTreeMap<String, f64>,
    /// The armature (reflected rotor inertia) of moving joints, by URDF name: URDF has no
    /// element for it.
    #[serde(default)]
    pub(super) armature: std::collections::BTreeMap<String, f64>,
    /// What the mass of the URDF base link (and of what is fixed to it) is: `"platform"`
    /// (carried by the platform at the mount) or `"ignore"` (already in the platform's mass).
    #[serde(default)]
    pub(super) base_mass: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawJoint {
    pub(super) name: Spanned<String>,
    pub(super) kind: Spanned<String>,
    /// A helical joint's translation along its axis per radian, m/rad.
    #[serde(default)]
    pub(super) pitch: Option<Spanned<f64>>,
    pub(super) axis: RawVec3,
    pub(super) origin: RawVec3,
    #[serde(default)]
    pub(super) origin_rpy: Option<RawVec3>,
    pub(super) link: RawLink,
    #[serde(default)]
    pub(super) armature: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) damping: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) friction: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLink {
    pub(super) mass: Spanned<f64>,
    pub(super) com: RawVec3,
    pub(super) inertia: RawMat3,
}
