//! Helpers shared by the workspace-level tests: golden data, random states, comparisons.

use std::path::PathBuf;

use serde::Deserialize;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace")
        .to_path_buf()
}

/// One state of the golden data and what Pinocchio computed there.
#[derive(Deserialize)]
pub struct GoldenState {
    /// Coordinates.
    pub q: Vec<f64>,
    /// Speeds.
    pub qd: Vec<f64>,
    /// Road heights per corner.
    pub road: Vec<f64>,
    /// Road rates per corner.
    pub road_rate: Vec<f64>,
    /// H.
    pub mass_matrix: Vec<Vec<f64>>,
    /// C, dampers included.
    pub velocity_terms: Vec<f64>,
    /// G, springs included.
    pub gravity_terms: Vec<f64>,
    /// J_b, 6 x N.
    pub platform_jacobian: Vec<Vec<f64>>,
    /// T.
    pub kinetic_energy: f64,
    /// U, springs included.
    pub potential_energy: f64,
    /// D.
    pub dissipation: f64,
    /// Accelerations for the inverse dynamics.
    pub qdd: Vec<f64>,
    /// `H qdd + C + G` by Pinocchio's rnea plus the suspension.
    pub inverse_dynamics: Vec<f64>,
    /// Generalized forces for the forward dynamics.
    pub tau: Vec<f64>,
    /// `H⁻¹ (tau - C - G)` by Pinocchio's aba with the suspension.
    pub forward_dynamics: Vec<f64>,
    /// The derivatives at this state, for the first states of models with `derivatives = true`.
    #[serde(default)]
    pub derivatives: Option<GoldenDerivatives>,
    /// The task space at this state, for the first states.
    #[serde(default)]
    pub task_space: Option<GoldenTaskSpace>,
    /// Pinocchio's joint torque regressor at `(q, qd, qdd)`, its columns of our bodies' inertial
    /// parameters in our order (N x 10 per body), for models with `regressor = true`.
    #[serde(default)]
    pub rigid_regressor: Option<Vec<Vec<f64>>>,
}

/// Pinocchio's task space at one state: frames (oMf, LOCAL_WORLD_ALIGNED Jacobian, classical
/// acceleration at qdd = 0), centre of mass, total mass, and the suspension's wheel loads.
#[derive(Deserialize)]
pub struct GoldenTaskSpace {
    /// The model's frames in order.
    pub frames: Vec<GoldenFrame>,
    /// Centre of mass.
    pub com: Vec<f64>,
    /// Its acceleration at `qdd = 0`.
    pub com_bias: Vec<f64>,
    /// Its Jacobian, 3 x N.
    pub com_jacobian: Vec<Vec<f64>>,
    /// Total mass.
    pub total_mass: f64,
    /// Each corner's `K δ + C δ̇`.
    pub wheel_loads: Vec<f64>,
}

/// One frame of [`GoldenTaskSpace`].
#[derive(Deserialize)]
pub struct GoldenFrame {
    /// Origin in the inertial frame.
    pub position: Vec<f64>,
    /// Axes in inertial coordinates.
    pub rotation: Vec<Vec<f64>>,
    /// 6 x N, linear rows first.
    pub jacobian: Vec<Vec<f64>>,
    /// Classical linear acceleration and angular acceleration at `qdd = 0`.
    pub bias: Vec<f64>,
}

/// Partial derivatives of the inverse dynamics (at `qdd`) and the forward dynamics (at `tau`),
/// by Pinocchio's computeRNEADerivatives and computeABADerivatives plus the suspension's.
/// Row = output, column = input.
#[derive(Deserialize)]
pub struct GoldenDerivatives {
    /// `∂tau/∂q`.
    pub dtau_dq: Vec<Vec<f64>>,
    /// `∂tau/∂qd`.
    pub dtau_dqd: Vec<Vec<f64>>,
    /// `∂tau/∂qdd = H`.
    pub dtau_dqdd: Vec<Vec<f64>>,
    /// `∂qdd/∂q`.
    pub dqdd_dq: Vec<Vec<f64>>,
    /// `∂qdd/∂qd`.
    pub dqdd_dqd: Vec<Vec<f64>>,
    /// `∂qdd/∂tau = H⁻¹`.
    pub dqdd_dtau: Vec<Vec<f64>>,
}

/// A golden data file made by tests/reference/make_golden.py.
#[derive(Deserialize)]
pub struct Golden {
    /// The model file it was made from.
    pub model: String,
    /// Which reference made it.
    pub reference: String,
    /// The states.
    pub states: Vec<GoldenState>,
}

/// Loads `tests/golden/<name>.json`.
pub fn golden(name: &str) -> Golden {
    let path = root().join("tests/golden").join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A vector as a fixed-size array; panics with the name when the length is wrong.
pub fn array<const N: usize>(v: &[f64], what: &str) -> [f64; N] {
    v.try_into()
        .unwrap_or_else(|_| panic!("{what}: expected {N} values, got {}", v.len()))
}

/// `max |a - b| / max |b|`: the normwise relative deviation of `a` from the reference `b`.
pub fn relative_deviation(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

/// A small deterministic generator of uniform numbers (xorshift64*), so tests need no crate
/// and give the same states on every run.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (bits as f64 / (1u64 << 53) as f64)
    }

    /// An array of uniform numbers.
    pub fn array<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}
