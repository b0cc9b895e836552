//! The scenario file as written: its TOML tables with the spans of their values.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) model: Spanned<String>,
    #[serde(default)]
    #[allow(dead_code)]
    pub(super) description: Option<String>,
    pub(super) duration: Spanned<f64>,
    pub(super) output_interval: Spanned<f64>,
    pub(super) integrator: Spanned<RawIntegrator>,
    pub(super) initial: RawInitial,
    #[serde(default)]
    pub(super) parameters: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    pub(super) road: BTreeMap<Spanned<String>, Spanned<RawRoad>>,
    #[serde(default)]
    pub(super) prescribed: BTreeMap<Spanned<String>, Spanned<RawTrajectory>>,
    #[serde(default, rename = "force")]
    pub(super) forces: Vec<Spanned<RawForce>>,
    #[serde(default, rename = "constraint")]
    pub(super) constraints: Vec<RawConstraint>,
    #[serde(default)]
    pub(super) controller: Option<Spanned<crate::controllers::ControllerSpec>>,
    /// Every corner's contact, overriding the model file's: `"linear"` or `"unilateral"`.
    #[serde(default)]
    pub(super) contact: Option<Spanned<String>>,
    /// The stability measures' warning threshold.
    #[serde(default)]
    pub(super) stability: Option<Spanned<RawStability>>,
}

/// A `[[constraint]]` table: frames `a` and `b` held together from the initial state on.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawConstraint {
    pub(super) name: Spanned<String>,
    pub(super) kind: Spanned<String>,
    pub(super) a: Spanned<String>,
    pub(super) b: Spanned<String>,
    #[serde(default)]
    pub(super) stabilization: Option<Spanned<RawStabilization>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStabilization {
    pub(super) frequency: f64,
    pub(super) damping_ratio: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub(super) enum RawIntegrator {
    Rk4 { step: f64 },
    Adaptive { tolerance: f64, max_step: f64 },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInitial {
    pub(super) kind: Spanned<String>,
    #[serde(default)]
    pub(super) road: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) q: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    pub(super) rates: BTreeMap<Spanned<String>, Spanned<f64>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub(super) enum RawRoad {
    Flat,
    Sinusoid {
        amplitude: f64,
        wavelength: f64,
        speed: f64,
        #[serde(default)]
        offset: f64,
    },
    Step {
        time: f64,
        height: f64,
    },
    Bump {
        start: f64,
        duration: f64,
        height: f64,
    },
    Table {
        file: String,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub(super) enum RawTrajectory {
    Constant {
        value: f64,
    },
    Sinusoid {
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        offset: f64,
        #[serde(default)]
        phase: f64,
    },
    Quintic {
        start: f64,
        end: f64,
        from: f64,
        to: f64,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawForce {
    #[serde(default)]
    pub(super) coordinate: Option<String>,
    #[serde(default)]
    pub(super) value: Option<f64>,
    #[serde(default)]
    pub(super) platform_force: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) platform_torque: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) start: Option<f64>,
    #[serde(default)]
    pub(super) end: Option<f64>,
}

/// The `[stability]` table: warn when a measure's minimum over the edges falls below `threshold`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStability {
    #[serde(default)]
    pub(super) measure: Option<String>,
    pub(super) threshold: Spanned<f64>,
}
