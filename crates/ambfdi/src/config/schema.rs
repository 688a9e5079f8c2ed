//! The rig file's TOML schema. Unknown keys are errors (`deny_unknown_fields`).

use serde::Deserialize;

/// The whole rig file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    /// `[rig]`: name and description.
    pub rig: Option<RigMeta>,
    /// `[material]`: default material of the shaft.
    pub material: Option<MaterialT>,
    /// `[options]`: optional shaft terms.
    pub options: Option<OptionsT>,
    /// `[[shaft]]`: elements in order along x.
    #[serde(default)]
    pub shaft: Vec<ShaftT>,
    /// `[[disc]]`: rigid discs.
    #[serde(default)]
    pub disc: Vec<DiscT>,
    /// `[damping]`.
    pub damping: Option<DampingT>,
    /// `[[bearing]]`.
    #[serde(default)]
    pub bearing: Vec<BearingT>,
    /// `[operation]`.
    pub operation: Option<OperationT>,
    /// `[[unbalance]]`; absent: 0.1 g at 25 mm on every disc, phase 0.
    pub unbalance: Option<Vec<UnbalanceT>>,
    /// `[noise]`.
    pub noise: Option<NoiseT>,
    /// `[simulation]`.
    pub simulation: Option<SimulationT>,
    /// `[[fault]]`: faults applied to the rig.
    #[serde(default)]
    pub fault: Vec<FaultT>,
    /// `[[network]]`: user-defined networks (added to the derived ones).
    #[serde(default)]
    pub network: Vec<NetworkT>,
    /// `[detector]`: training settings.
    pub detector: Option<DetectorT>,
    /// `[measurement]`: which signals the detector reads.
    pub measurement: Option<MeasurementT>,
    /// `[injection]`: test signals for active diagnosis.
    pub injection: Option<InjectionT>,
}

/// `[injection]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InjectionT {
    /// Axes (`["z1", "z4"]`).
    pub axes: Option<Vec<String>>,
    /// `multisine`, `noise` or `prbs`.
    pub signal: Option<String>,
    /// % of the RMS unbalance vibration at each axis.
    pub level_percent: Option<f64>,
    /// Hz.
    pub spacing_hz: Option<f64>,
    /// Hz.
    pub max_hz: Option<f64>,
    /// Hz.
    pub flat_below_hz: Option<f64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Whether the injection is on (default true when the table is present).
    pub enabled: Option<bool>,
}

/// `[measurement]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementT {
    /// Displacement sensors besides the AMB axes' own (state labels such as `z3`).
    pub extra: Option<Vec<String>>,
}

/// `[rig]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigMeta {
    /// A name for reports.
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
}

/// `[material]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialT {
    /// Pa.
    pub youngs_modulus: f64,
    /// kg/m^3.
    pub density: f64,
}

/// `[options]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionsT {
    /// Shaft rotary inertia in M.
    pub shaft_rotary_inertia: Option<bool>,
    /// Shaft gyroscopics in G.
    pub shaft_gyroscopics: Option<bool>,
}

/// `[[shaft]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftT {
    /// m.
    pub length: f64,
    /// m.
    pub outer_diameter: Option<f64>,
    /// m (default 0: solid).
    pub inner_diameter: Option<f64>,
    /// m^2 (with `area_moment`, instead of diameters).
    pub area: Option<f64>,
    /// m^4.
    pub area_moment: Option<f64>,
    /// Number of identical elements (default 1).
    pub repeat: Option<i64>,
    /// Pa (overrides `[material]`).
    pub youngs_modulus: Option<f64>,
    /// kg/m^3 (overrides `[material]`).
    pub density: Option<f64>,
}

/// `[[disc]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscT {
    /// 1-based node.
    pub node: i64,
    /// kg.
    pub mass: f64,
    /// kg m^2 (default 0).
    pub diametral_inertia: Option<f64>,
    /// kg m^2 (default 0).
    pub polar_inertia: Option<f64>,
}

/// `[damping]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingT {
    /// s.
    pub structural_beta: Option<f64>,
}

/// `[[bearing]]`: fields of both kinds; those of the other kind are rejected when building.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingT {
    /// 1-based node.
    pub node: i64,
    /// `linear` or `amb`.
    pub kind: String,
    /// N/m, both directions (linear).
    pub k: Option<f64>,
    /// N/m (linear).
    pub kyy: Option<f64>,
    /// N/m (linear).
    pub kzz: Option<f64>,
    /// N s/m, both directions (linear).
    pub c: Option<f64>,
    /// N s/m (linear).
    pub cyy: Option<f64>,
    /// N s/m (linear).
    pub czz: Option<f64>,
    /// N/A (amb).
    pub ki: Option<f64>,
    /// N m^2/A^2 (amb).
    pub km: Option<f64>,
    /// A (amb).
    pub bias_current: Option<f64>,
    /// m (amb).
    pub air_gap: Option<f64>,
    /// V/m (amb).
    pub sensor_gain: Option<f64>,
    /// A/V (amb).
    pub amplifier_gain: Option<f64>,
    /// `"reference"` or a table (amb).
    pub controller: Option<toml::Value>,
}

/// `[bearing.controller]` as a table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerT {
    /// `reference`, `pid`, `state-space` or `transfer-function` (inferred from the keys if absent).
    pub kind: Option<String>,
    /// PID: N/m.
    pub kp: Option<f64>,
    /// PID: N s/m.
    pub kd: Option<f64>,
    /// PID: N/(m s).
    pub ki: Option<f64>,
    /// PID: Hz.
    pub derivative_filter_hz: Option<f64>,
    /// PID: Hz.
    pub lead_zero_hz: Option<f64>,
    /// PID: Hz.
    pub lead_pole_hz: Option<f64>,
    /// PID.
    pub lead_zero_damping: Option<f64>,
    /// PID.
    pub lead_pole_damping: Option<f64>,
    /// PID: Hz.
    pub lowpass_hz: Option<f64>,
    /// PID.
    pub lowpass_damping: Option<f64>,
    /// PID: N/V (default ki |kp| ks of the bearing).
    pub design_gain: Option<f64>,
    /// State space: Ac rows.
    pub a: Option<Vec<Vec<f64>>>,
    /// State space: Bc.
    pub b: Option<Vec<f64>>,
    /// State space: Cc.
    pub c: Option<Vec<f64>>,
    /// State space: Dc.
    pub d: Option<f64>,
    /// Transfer function numerator (descending powers of s).
    pub num: Option<Vec<f64>>,
    /// Transfer function denominator.
    pub den: Option<Vec<f64>>,
}

/// `[operation]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationT {
    /// rpm.
    pub speed_rpm: f64,
}

/// `[[unbalance]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnbalanceT {
    /// 1-based node.
    pub node: i64,
    /// kg.
    pub mass: f64,
    /// m (default 0.025).
    pub radius: Option<f64>,
    /// degrees (default 0).
    pub phase_deg: Option<f64>,
}

/// `[noise]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseT {
    /// %.
    pub level_percent: Option<f64>,
    /// N.
    pub reference_force_rms: Option<f64>,
    /// s.
    pub correlation_time: Option<f64>,
    /// N^2 s.
    pub intensity: Option<f64>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationT {
    /// Hz (default 10000).
    pub rate_hz: Option<f64>,
    /// s (default 4).
    pub duration_s: Option<f64>,
    /// Seed (default 1).
    pub seed: Option<u64>,
}

/// `[[fault]]`: `kind` and a location with a value, as in the fault grammar.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultT {
    /// `sensor-gain`, `bias-current`, `amplifier-gain`, `shaft-stiffness`, `unbalance`.
    pub kind: String,
    /// Axis label (`z1`) for electrical faults.
    pub axis: Option<String>,
    /// 1-based element for `shaft-stiffness`.
    pub element: Option<i64>,
    /// 1-based node for `unbalance`.
    pub node: Option<i64>,
    /// The new value (V/m, A, A/V, or factor on EI).
    pub value: Option<f64>,
    /// kg, for `unbalance`.
    pub mass: Option<f64>,
    /// degrees, for `unbalance` (default 0).
    pub phase_deg: Option<f64>,
}

/// `[[network]]`: a user-defined network.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkT {
    /// Name (unique).
    pub name: String,
    /// Input correlations, e.g. `"R(xc1_z1,z1)"`.
    pub inputs: Vec<String>,
    /// Output correlation, e.g. `"R(z1,z1)"`.
    pub output: String,
}

/// `[detector]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorT {
    /// Training samples (default 400).
    pub samples: Option<i64>,
    /// Hidden neurons (default 10).
    pub hidden: Option<i64>,
    /// Seed (default 1).
    pub seed: Option<u64>,
    /// Whether to derive the paper's networks (default true).
    pub paper_networks: Option<bool>,
    /// Levenberg–Marquardt error goal on the normalised MSE (default 1e-7; the paper's 1e-6).
    pub error_goal: Option<f64>,
    /// Unbalance mass range per disc (kg), `[low, high]`.
    pub unbalance_mass: Option<[f64; 2]>,
    /// Speed range (rpm), `[low, high]`.
    pub speed_rpm: Option<[f64; 2]>,
    /// Noise range (%), `[low, high]`.
    pub noise_percent: Option<[f64; 2]>,
    /// Train on the paper's single noise-free operating point (collinear inputs; an option only).
    pub single_point: Option<bool>,
    /// Include active diagnosis when an `[injection]` table is present (default true).
    pub active: Option<bool>,
}
