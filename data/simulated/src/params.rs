//! The recipe parameters of the `simulated` data source, every one with a
//! documented default (docs/simulated-demonstrator.md lists them all with
//! units and the model each one enters).

use serde::{Deserialize, Serialize};
use taskframe_core::params::PluginParams;
use taskframe_core::RecipeError;

/// The demonstrated task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// Elliptical strokes on a plane while holding a normal force.
    #[default]
    Wiping,
    /// Strokes along the blade (x) with a cutting force into the material (z).
    Sawing,
    /// Push, hold and release along the drill axis (x), with rests.
    Drilling,
    /// One-way strokes along an edge (x), pressing sideways (y) and down
    /// (z), with friction ([`crate::oneway`]).
    Contour,
    /// Single scraping strokes along x pressing down (z), with friction
    /// ([`crate::oneway`]).
    Scrape,
    /// Wiping strokes that press on the way out and are lifted off the
    /// surface on the way back ([`crate::lift`]): z is a force offset over
    /// one part of the period and a position pattern over the other.
    #[serde(rename = "lift-wiping")]
    LiftWiping,
}

impl Task {
    /// The name used in recipes.
    pub fn name(self) -> &'static str {
        match self {
            Task::Wiping => "wiping",
            Task::Sawing => "sawing",
            Task::Drilling => "drilling",
            Task::Contour => "contour",
            Task::Scrape => "scrape",
            Task::LiftWiping => "lift-wiping",
        }
    }
}

/// `[data]` of `plugin = "simulated"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// The task (`wiping`).
    pub task: Task,
    /// Number of trials (2); trial `i` uses the `i`-th force level.
    pub trials: usize,
    /// Seed of every random process (7).
    pub seed: u64,
    /// Repetitions (strokes or pushes) per trial that are segmented (10).
    pub repetitions: usize,
    /// Recorded time before the first segmented repetition, s (1.0).
    pub lead_in_s: f64,
    /// Recorded time after the last segmented repetition, s (0.5).
    pub tail_s: f64,
    /// Motion capture rate, Hz (100).
    pub motion_rate_hz: f64,
    /// Force/torque sensor rate, Hz (500; 100 to 1000).
    pub force_rate_hz: f64,
    /// EMG rate, Hz (1000).
    pub emg_rate_hz: f64,
    /// Write EMG (true).
    pub emg: bool,
    /// The demonstrator's arm and its variability.
    pub human: HumanParams,
    /// Sensor noise.
    pub sensor: SensorParams,
    /// Muscle activity model.
    pub muscles: MuscleParams,
    /// Wiping environment and strokes (`[data.wiping]`).
    pub wiping: Option<WipingParams>,
    /// Sawing environment and strokes (`[data.sawing]`).
    pub sawing: Option<SawingParams>,
    /// Drilling environment and pushes (`[data.drilling]`).
    pub drilling: Option<DrillingParams>,
    /// Contour-following edge and strokes (`[data.contour]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contour: Option<crate::oneway::ContourParams>,
    /// Scraping surface and strokes (`[data.scrape]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scrape: Option<crate::oneway::ScrapeParams>,
    /// Lift-wiping surface and strokes (`[data.lift-wiping]`).
    #[serde(
        default,
        rename = "lift-wiping",
        skip_serializing_if = "Option::is_none"
    )]
    pub lift_wiping: Option<crate::lift::LiftWipingParams>,
    /// How the trials are recorded: tilted surfaces, sensor-frame forces,
    /// bias, tool weight, approach and retreat (`[data.realism]`,
    /// [`crate::realism`]); absent: in the task frame, as simulated.
    pub realism: Option<crate::realism::RealismParams>,
    /// Rests between strokes and duration spread (`[data.timing]`,
    /// [`crate::timing`]); absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<crate::timing::TimingParams>,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            task: Task::Wiping,
            trials: 2,
            seed: 7,
            repetitions: 10,
            lead_in_s: 1.0,
            tail_s: 0.5,
            motion_rate_hz: 100.0,
            force_rate_hz: 500.0,
            emg_rate_hz: 1000.0,
            emg: true,
            human: HumanParams::default(),
            sensor: SensorParams::default(),
            muscles: MuscleParams::default(),
            wiping: None,
            sawing: None,
            drilling: None,
            contour: None,
            scrape: None,
            lift_wiping: None,
            realism: None,
            timing: None,
        }
    }
}

/// `[data.human]`: the demonstrator's arm (endpoint impedance with
/// co-contraction, internal model) and the variability of the intention.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanParams {
    /// Effective endpoint mass of hand and arm, kg (1.5).
    pub arm_mass_kg: f64,
    /// Endpoint stiffness without co-contraction, N/m (300).
    pub stiffness_n_per_m: f64,
    /// Added endpoint stiffness per unit of co-contraction, N/m (2000).
    pub cocontraction_stiffness_n_per_m: f64,
    /// Damping ratio of the endpoint impedance (0.7).
    pub damping_ratio: f64,
    /// Gain of the learned internal model (inertia and expected environment
    /// force) fed forward, 0 to 1.5 (1.0).
    pub feedforward_gain: f64,
    /// Relative standard deviation of each repetition's period (0.04).
    pub period_cv: f64,
    /// Relative standard deviation of each repetition's amplitude (0.04).
    pub amplitude_cv: f64,
    /// Relative standard deviation of each repetition's force level (0.04).
    pub force_cv: f64,
    /// AR(1) coefficient of the repetition-to-repetition variations, 0 to
    /// < 1: 0 is independent, near 1 is slow drift (0.6).
    pub drift: f64,
    /// RMS of physiological tremor force, N (0.3).
    pub tremor_n: f64,
    /// Tremor centre frequency, Hz (10).
    pub tremor_hz: f64,
    /// RMS of low-frequency motor noise force, N (0.4).
    pub motor_noise_n: f64,
    /// Correlation time of the motor noise, s (0.25).
    pub motor_noise_tau_s: f64,
}

impl Default for HumanParams {
    fn default() -> Self {
        HumanParams {
            arm_mass_kg: 1.5,
            stiffness_n_per_m: 300.0,
            cocontraction_stiffness_n_per_m: 2000.0,
            damping_ratio: 0.7,
            feedforward_gain: 1.0,
            period_cv: 0.04,
            amplitude_cv: 0.04,
            force_cv: 0.04,
            drift: 0.6,
            tremor_n: 0.3,
            tremor_hz: 10.0,
            motor_noise_n: 0.4,
            motor_noise_tau_s: 0.25,
        }
    }
}

/// `[data.sensor]`: measurement noise of the devices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Motion capture noise (white, per axis), m (0.0002).
    pub motion_noise_m: f64,
    /// Force sensor noise (white, per axis), N (0.15).
    pub force_noise_n: f64,
    /// EMG electrode noise floor, relative to the carrier RMS at full
    /// activation (0.005).
    pub emg_noise: f64,
    /// Resolution (quantisation step) of the motion capture, m (1e-5);
    /// 0 records unquantised values.
    pub motion_lsb_m: f64,
    /// Resolution of the force sensor, N (0.001).
    pub force_lsb_n: f64,
    /// Resolution of the EMG amplifier's converter, raw units (0.0001).
    pub emg_lsb: f64,
    /// Timing jitter of the motion capture's samples, s (0: an even
    /// clock): each sample is taken, and time-stamped, at its nominal time
    /// plus a Gaussian offset of this standard deviation, clipped to
    /// ±0.4 periods so the samples stay in order.
    pub motion_jitter_s: f64,
    /// Timing jitter of the force sensor's samples, s (0), as for motion.
    pub force_jitter_s: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            motion_noise_m: 0.0002,
            force_noise_n: 0.15,
            emg_noise: 0.005,
            motion_lsb_m: 1e-5,
            force_lsb_n: 1e-3,
            emg_lsb: 1e-4,
            motion_jitter_s: 0.0,
            force_jitter_s: 0.0,
        }
    }
}

/// The eight muscles of the paper, in order.
pub const MUSCLES: [&str; 8] = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"];

/// `[data.muscles]`: activation from effort, and the EMG carrier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MuscleParams {
    /// Resting activation of every muscle, 0 to 1 (0.02).
    pub rest: f64,
    /// Share of the effort each muscle carries, PM LD AD PD BB TB FC EC.
    pub weights: [f64; 8],
    /// Endpoint force that needs full activation (weight 1), N (150).
    pub force_max_n: f64,
    /// Exponent of the EMG–force relation, ≥ 1 (2.0).
    pub exponent: f64,
    /// Time constant of activation dynamics, s (0.04).
    pub activation_tau_s: f64,
    /// Raw EMG amplitude (carrier RMS) at full activation, per muscle.
    pub gain: [f64; 8],
    /// Centre of the carrier's band-pass, Hz (100).
    pub carrier_hz: f64,
    /// Quality factor of the carrier's band-pass (0.5).
    pub carrier_q: f64,
}

impl Default for MuscleParams {
    fn default() -> Self {
        MuscleParams {
            rest: 0.02,
            weights: [0.9, 0.6, 1.1, 0.5, 0.8, 1.0, 1.2, 0.9],
            force_max_n: 150.0,
            exponent: 2.0,
            activation_tau_s: 0.04,
            gain: [0.41, 0.33, 0.52, 0.29, 0.47, 0.38, 0.26, 0.31],
            carrier_hz: 100.0,
            carrier_q: 0.5,
        }
    }
}

/// `[data.wiping]`: elliptical strokes on a plane (z = 0) while pressing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WipingParams {
    /// Mean stroke period, s (0.8).
    pub period_s: f64,
    /// Semi-axes of the ellipse along x and y, m ([0.12, 0.09]).
    pub semi_axes_m: [f64; 2],
    /// Normal force target per trial, N ([16.2, 28.0]); trials beyond the
    /// list interpolate between its first and last value.
    pub force_levels_n: Vec<f64>,
    /// Co-contraction per trial, 0 to 1 ([0.02, 0.102]); interpolated like
    /// `force_levels_n`.
    pub cocontraction: Vec<f64>,
    /// Relative modulation of the normal force over a stroke (0.05).
    pub force_modulation: f64,
    /// Mass of the tool below the force sensor, kg (1.5).
    pub tool_mass_kg: f64,
    /// Sliding (Coulomb) friction coefficient (0.1).
    pub friction: f64,
    /// Regularisation speed of friction, `tanh(v / v0)`, m/s (0.01).
    pub friction_speed_m_per_s: f64,
    /// Contact stiffness of sponge and plane, N/m (5000).
    pub surface_stiffness_n_per_m: f64,
    /// Contact damping, N·s/m (40).
    pub surface_damping_n_s_per_m: f64,
}

impl Default for WipingParams {
    fn default() -> Self {
        WipingParams {
            period_s: 0.8,
            semi_axes_m: [0.12, 0.09],
            force_levels_n: vec![16.2, 28.0],
            cocontraction: vec![0.02, 0.102],
            force_modulation: 0.05,
            tool_mass_kg: 1.5,
            friction: 0.1,
            friction_speed_m_per_s: 0.01,
            surface_stiffness_n_per_m: 5000.0,
            surface_damping_n_s_per_m: 40.0,
        }
    }
}

/// `[data.sawing]`: strokes along the blade (x) in a kerf whose bottom is
/// an arc, pressing into the material (−z), at cut locations along the beam
/// (y) that change from stroke to stroke.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SawingParams {
    /// Mean stroke period, s (1.1).
    pub period_s: f64,
    /// Stroke amplitude (half the stroke length) along x, m (0.1).
    pub amplitude_m: f64,
    /// Cutting force target per trial, N ([15.0, 25.0]).
    pub force_levels_n: Vec<f64>,
    /// Co-contraction per trial, 0 to 1 ([0.05, 0.075]).
    pub cocontraction: Vec<f64>,
    /// Mass of the saw below the force sensor, kg (0.8).
    pub tool_mass_kg: f64,
    /// Friction coefficient of the blade in the cut (0.12).
    pub friction: f64,
    /// Regularisation speed of friction, m/s (0.01).
    pub friction_speed_m_per_s: f64,
    /// Radius of the kerf bottom's arc, m (0.15).
    pub kerf_radius_m: f64,
    /// Contact stiffness of blade and kerf bottom, N/m (20000).
    pub kerf_stiffness_n_per_m: f64,
    /// Contact damping, N·s/m (100).
    pub kerf_damping_n_s_per_m: f64,
    /// Lateral stiffness with which the kerf guides the blade, N/m (3000).
    pub guide_stiffness_n_per_m: f64,
    /// Amplitude of the arm's lateral sway over a stroke, m (0.004).
    pub sway_m: f64,
    /// Lateral offset of the hand's intended path from the kerf plane, m
    /// (0.0); non-zero preloads the blade on one kerf wall.
    pub lateral_offset_m: f64,
    /// Half-width of the range of cut locations along y, m (0.03).
    pub location_spread_m: f64,
    /// Material removed per joule of friction work, m/J (0.0003).
    pub cut_rate_m_per_j: f64,
}

impl Default for SawingParams {
    fn default() -> Self {
        SawingParams {
            period_s: 1.1,
            amplitude_m: 0.1,
            force_levels_n: vec![15.0, 25.0],
            cocontraction: vec![0.05, 0.075],
            tool_mass_kg: 0.8,
            friction: 0.12,
            friction_speed_m_per_s: 0.01,
            kerf_radius_m: 0.15,
            kerf_stiffness_n_per_m: 20000.0,
            kerf_damping_n_s_per_m: 100.0,
            guide_stiffness_n_per_m: 3000.0,
            sway_m: 0.004,
            lateral_offset_m: 0.0,
            location_spread_m: 0.03,
            cut_rate_m_per_j: 0.0003,
        }
    }
}

/// `[data.drilling]`: push, hold and release along the drill axis (+x),
/// with rests; the bit advances while the force exceeds the yield force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillingParams {
    /// Duration of the push (force ramp up), s (0.4).
    pub push_s: f64,
    /// Duration of the hold, s (1.2).
    pub hold_s: f64,
    /// Duration of the release (ramp down), s (0.3).
    pub release_s: f64,
    /// Rest between repetitions, s (1.6).
    pub rest_s: f64,
    /// Relative standard deviation of each phase's duration (0.08).
    pub timing_cv: f64,
    /// Hold force target per trial, N ([40.0, 62.0]).
    pub force_levels_n: Vec<f64>,
    /// Force with which the drill rests in the hole, N (2.0).
    pub rest_force_n: f64,
    /// Co-contraction per trial, 0 to 1 ([0.05, 0.08]).
    pub cocontraction: Vec<f64>,
    /// Mass of the drill below the force sensor, kg (1.8).
    pub tool_mass_kg: f64,
    /// Axial force above which the bit advances, N (25).
    pub yield_force_n: f64,
    /// Feed rate per newton above the yield force, m/(N·s) (0.0001).
    pub feed_m_per_n_s: f64,
    /// Axial contact stiffness of bit and material, N/m (50000).
    pub material_stiffness_n_per_m: f64,
    /// Axial contact damping, N·s/m (300).
    pub material_damping_n_s_per_m: f64,
    /// Lateral stiffness of the bit in its hole, N/m (5000).
    pub lateral_stiffness_n_per_m: f64,
    /// Peck drilling: between pushes the bit is drawn out of the hole to
    /// this distance before the entry (x = −retract_m), m (0: it rests in
    /// the hole with `rest_force_n`, the paper's drilling). With a
    /// retraction every repetition is approach (position), push, hold and
    /// release (force), retract (position), and the pushes ramp from 0 N.
    pub retract_m: f64,
    /// Duration of the retraction after a release, s (0.4).
    pub retract_s: f64,
    /// Duration of the approach back to the hole's bottom before a push, s
    /// (0.5).
    pub approach_s: f64,
}

impl Default for DrillingParams {
    fn default() -> Self {
        DrillingParams {
            push_s: 0.4,
            hold_s: 1.2,
            release_s: 0.3,
            rest_s: 1.6,
            timing_cv: 0.08,
            force_levels_n: vec![40.0, 62.0],
            rest_force_n: 2.0,
            cocontraction: vec![0.05, 0.08],
            tool_mass_kg: 1.8,
            yield_force_n: 25.0,
            feed_m_per_n_s: 0.0001,
            material_stiffness_n_per_m: 50000.0,
            material_damping_n_s_per_m: 300.0,
            lateral_stiffness_n_per_m: 5000.0,
            retract_m: 0.0,
            retract_s: 0.4,
            approach_s: 0.5,
        }
    }
}

/// The value for trial `i` of `n` from a per-trial list: the list itself
/// when it has `n` entries, otherwise linear interpolation from its first
/// to its last entry (`n = 1`: the first).
pub fn per_trial(list: &[f64], i: usize, n: usize) -> f64 {
    if list.len() == n || list.len() == 1 {
        return list[i.min(list.len() - 1)];
    }
    let (a, b) = (list[0], list[list.len() - 1]);
    if n <= 1 {
        a
    } else {
        a + (b - a) * i as f64 / (n - 1) as f64
    }
}

/// Collects range errors as recipe errors located at the offending key.
struct Check<'a> {
    params: &'a PluginParams,
    errors: Vec<RecipeError>,
}

impl Check<'_> {
    /// A recipe error at `key`, which may be nested (`human.tremor_n` is
    /// key `tremor_n` of table `[data.human]`), so that its line is found.
    fn error(&self, key: &str, message: String) -> RecipeError {
        match key.rsplit_once('.') {
            Some((table, leaf)) => {
                let mut nested = self.params.clone();
                nested
                    .table_path
                    .extend(table.split('.').map(str::to_string));
                let mut e = nested.error(leaf, message);
                for p in &mut e.problems {
                    p.location.key = Some(format!("{}.{key}", self.params.key_path()));
                }
                e
            }
            None => self.params.error(key, message),
        }
    }
    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, what: &str) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            let e = self.error(
                key,
                format!("`{key}` = {v}: must be {what} (between {lo} and {hi})"),
            );
            self.errors.push(e);
        }
    }
    fn positive(&mut self, key: &str, v: f64, hi: f64) {
        if !(v.is_finite() && v > 0.0 && v <= hi) {
            let e = self.error(key, format!("`{key}` = {v}: must be > 0 and ≤ {hi}"));
            self.errors.push(e);
        }
    }
    fn list(&mut self, key: &str, v: &[f64], lo: f64, hi: f64) {
        if v.is_empty() {
            let e = self.error(key, format!("`{key}` must list at least one value"));
            self.errors.push(e);
        }
        for x in v {
            self.range(key, *x, lo, hi, "a list of numbers");
        }
    }
}

impl SimParams {
    /// Parses `[data]` and checks every range; problems name the key and
    /// its line.
    pub fn from_recipe(params: &PluginParams) -> Result<SimParams, RecipeError> {
        let p: SimParams = params.parse()?;
        p.validate(params)?;
        Ok(p)
    }

    /// The wiping parameters (defaults when the table is absent).
    pub fn wiping(&self) -> WipingParams {
        self.wiping.clone().unwrap_or_default()
    }
    /// The sawing parameters (defaults when the table is absent).
    pub fn sawing(&self) -> SawingParams {
        self.sawing.clone().unwrap_or_default()
    }
    /// The drilling parameters (defaults when the table is absent).
    pub fn drilling(&self) -> DrillingParams {
        self.drilling.clone().unwrap_or_default()
    }
    /// The lift-wiping parameters (defaults when the table is absent).
    pub fn lift_wiping(&self) -> crate::lift::LiftWipingParams {
        self.lift_wiping.clone().unwrap_or_default()
    }

    /// Checks every value; all problems are reported together.
    pub fn validate(&self, params: &PluginParams) -> Result<(), RecipeError> {
        let mut c = Check {
            params,
            errors: Vec::new(),
        };
        if self.trials == 0 || self.trials > 100 {
            c.errors.push(params.error(
                "trials",
                format!("`trials` = {}: must be 1 to 100", self.trials),
            ));
        }
        if self.repetitions == 0 || self.repetitions > 100_000 {
            c.errors.push(params.error(
                "repetitions",
                format!("`repetitions` = {}: must be 1 to 100000", self.repetitions),
            ));
        }
        if self.trials * self.repetitions < 2 {
            c.errors.push(params.error(
                "repetitions",
                "trials × repetitions must be at least 2 (the analysis needs two segments)",
            ));
        }
        c.range("lead_in_s", self.lead_in_s, 0.0, 60.0, "a duration in s");
        c.range("tail_s", self.tail_s, 0.0, 60.0, "a duration in s");
        c.range(
            "motion_rate_hz",
            self.motion_rate_hz,
            10.0,
            1000.0,
            "a rate in Hz",
        );
        c.range(
            "force_rate_hz",
            self.force_rate_hz,
            100.0,
            1000.0,
            "a rate in Hz",
        );
        c.range(
            "emg_rate_hz",
            self.emg_rate_hz,
            500.0,
            4000.0,
            "a rate in Hz",
        );
        let h = &self.human;
        c.positive("human.arm_mass_kg", h.arm_mass_kg, 20.0);
        c.positive("human.stiffness_n_per_m", h.stiffness_n_per_m, 20000.0);
        c.range(
            "human.cocontraction_stiffness_n_per_m",
            h.cocontraction_stiffness_n_per_m,
            0.0,
            50000.0,
            "a stiffness in N/m",
        );
        c.range(
            "human.damping_ratio",
            h.damping_ratio,
            0.05,
            5.0,
            "a damping ratio",
        );
        c.range(
            "human.feedforward_gain",
            h.feedforward_gain,
            0.0,
            1.5,
            "a gain",
        );
        c.range(
            "human.period_cv",
            h.period_cv,
            0.0,
            0.3,
            "a relative deviation",
        );
        c.range(
            "human.amplitude_cv",
            h.amplitude_cv,
            0.0,
            0.5,
            "a relative deviation",
        );
        c.range(
            "human.force_cv",
            h.force_cv,
            0.0,
            0.5,
            "a relative deviation",
        );
        c.range("human.drift", h.drift, 0.0, 0.99, "an AR(1) coefficient");
        c.range("human.tremor_n", h.tremor_n, 0.0, 50.0, "a force in N");
        c.range(
            "human.tremor_hz",
            h.tremor_hz,
            1.0,
            40.0,
            "a frequency in Hz",
        );
        c.range(
            "human.motor_noise_n",
            h.motor_noise_n,
            0.0,
            50.0,
            "a force in N",
        );
        c.range(
            "human.motor_noise_tau_s",
            h.motor_noise_tau_s,
            0.005,
            10.0,
            "a time in s",
        );
        let s = &self.sensor;
        c.range(
            "sensor.motion_noise_m",
            s.motion_noise_m,
            0.0,
            0.1,
            "a length in m",
        );
        c.range(
            "sensor.force_noise_n",
            s.force_noise_n,
            0.0,
            100.0,
            "a force in N",
        );
        c.range(
            "sensor.emg_noise",
            s.emg_noise,
            0.0,
            10.0,
            "a relative amplitude",
        );
        c.range(
            "sensor.motion_lsb_m",
            s.motion_lsb_m,
            0.0,
            0.01,
            "a resolution in m",
        );
        c.range(
            "sensor.force_lsb_n",
            s.force_lsb_n,
            0.0,
            1.0,
            "a resolution in N",
        );
        c.range(
            "sensor.emg_lsb",
            s.emg_lsb,
            0.0,
            0.1,
            "a resolution in raw EMG units",
        );
        c.range(
            "sensor.motion_jitter_s",
            s.motion_jitter_s,
            0.0,
            0.25 / self.motion_rate_hz.max(1e-9),
            "a time in s, at most a quarter of the motion sample period",
        );
        c.range(
            "sensor.force_jitter_s",
            s.force_jitter_s,
            0.0,
            0.25 / self.force_rate_hz.max(1e-9),
            "a time in s, at most a quarter of the force sample period",
        );
        let m = &self.muscles;
        c.range("muscles.rest", m.rest, 0.0, 1.0, "an activation");
        for w in m.weights {
            c.range("muscles.weights", w, 0.0, 10.0, "non-negative weights");
        }
        for g in m.gain {
            c.positive("muscles.gain", g, 1e6);
        }
        c.positive("muscles.force_max_n", m.force_max_n, 1e5);
        c.range("muscles.exponent", m.exponent, 1.0, 4.0, "an exponent");
        c.range(
            "muscles.activation_tau_s",
            m.activation_tau_s,
            0.001,
            1.0,
            "a time in s",
        );
        c.range(
            "muscles.carrier_hz",
            m.carrier_hz,
            20.0,
            0.45 * self.emg_rate_hz.max(500.0),
            "a frequency below the EMG Nyquist rate",
        );
        c.range(
            "muscles.carrier_q",
            m.carrier_q,
            0.1,
            10.0,
            "a quality factor",
        );

        // Keep a trial's length bounded (memory and time): at most 4 hours.
        let rep_s = match self.task {
            Task::Wiping => self.wiping().period_s,
            Task::Sawing => self.sawing().period_s,
            Task::Drilling => {
                let d = self.drilling();
                d.push_s + d.hold_s + d.release_s + d.rest_s
            }
            Task::Contour => self.contour.clone().unwrap_or_default().repetition_s(),
            Task::Scrape => self.scrape.clone().unwrap_or_default().repetition_s(),
            Task::LiftWiping => self.lift_wiping().period_s,
        };
        let length = self.repetitions as f64 * rep_s + self.lead_in_s + self.tail_s;
        if length.is_finite() && length > 4.0 * 3600.0 {
            c.errors.push(params.error(
                "repetitions",
                format!(
                    "{} repetitions of about {rep_s} s make a {length:.0} s trial; at most 4 hours (14400 s) per trial",
                    self.repetitions
                ),
            ));
        }
        let given = |t: Task| match t {
            Task::Wiping => self.wiping.is_some(),
            Task::Sawing => self.sawing.is_some(),
            Task::Drilling => self.drilling.is_some(),
            Task::Contour => self.contour.is_some(),
            Task::Scrape => self.scrape.is_some(),
            Task::LiftWiping => self.lift_wiping.is_some(),
        };
        for t in [
            Task::Wiping,
            Task::Sawing,
            Task::Drilling,
            Task::Contour,
            Task::Scrape,
            Task::LiftWiping,
        ] {
            if t != self.task && given(t) {
                c.errors.push(params.error(
                    t.name(),
                    format!(
                        "table `[data.{}]` is given but `task` = \"{}\"; remove it or set `task = \"{}\"`",
                        t.name(),
                        self.task.name(),
                        t.name()
                    ),
                ));
            }
        }
        match self.task {
            Task::Wiping => {
                let w = self.wiping();
                c.range("wiping.period_s", w.period_s, 0.2, 10.0, "a period in s");
                for a in w.semi_axes_m {
                    c.range("wiping.semi_axes_m", a, 0.0, 1.0, "lengths in m");
                }
                c.list("wiping.force_levels_n", &w.force_levels_n, 0.0, 500.0);
                c.list("wiping.cocontraction", &w.cocontraction, 0.0, 1.0);
                c.range(
                    "wiping.force_modulation",
                    w.force_modulation,
                    0.0,
                    0.9,
                    "a relative modulation",
                );
                c.positive("wiping.tool_mass_kg", w.tool_mass_kg, 50.0);
                c.range(
                    "wiping.friction",
                    w.friction,
                    0.0,
                    2.0,
                    "a friction coefficient",
                );
                c.positive(
                    "wiping.friction_speed_m_per_s",
                    w.friction_speed_m_per_s,
                    1.0,
                );
                c.range(
                    "wiping.surface_stiffness_n_per_m",
                    w.surface_stiffness_n_per_m,
                    100.0,
                    200000.0,
                    "a stiffness in N/m",
                );
                c.range(
                    "wiping.surface_damping_n_s_per_m",
                    w.surface_damping_n_s_per_m,
                    0.0,
                    2000.0,
                    "a damping in N·s/m",
                );
            }
            Task::Sawing => {
                let w = self.sawing();
                c.range("sawing.period_s", w.period_s, 0.2, 10.0, "a period in s");
                c.range(
                    "sawing.amplitude_m",
                    w.amplitude_m,
                    0.0,
                    1.0,
                    "a length in m",
                );
                c.list("sawing.force_levels_n", &w.force_levels_n, 0.0, 500.0);
                c.list("sawing.cocontraction", &w.cocontraction, 0.0, 1.0);
                c.positive("sawing.tool_mass_kg", w.tool_mass_kg, 50.0);
                c.range(
                    "sawing.friction",
                    w.friction,
                    0.0,
                    2.0,
                    "a friction coefficient",
                );
                c.positive(
                    "sawing.friction_speed_m_per_s",
                    w.friction_speed_m_per_s,
                    1.0,
                );
                c.range(
                    "sawing.kerf_radius_m",
                    w.kerf_radius_m,
                    0.02,
                    1e6,
                    "a radius in m",
                );
                c.range(
                    "sawing.kerf_stiffness_n_per_m",
                    w.kerf_stiffness_n_per_m,
                    100.0,
                    200000.0,
                    "a stiffness in N/m",
                );
                c.range(
                    "sawing.kerf_damping_n_s_per_m",
                    w.kerf_damping_n_s_per_m,
                    0.0,
                    2000.0,
                    "a damping in N·s/m",
                );
                c.range(
                    "sawing.guide_stiffness_n_per_m",
                    w.guide_stiffness_n_per_m,
                    0.0,
                    200000.0,
                    "a stiffness in N/m",
                );
                c.range("sawing.sway_m", w.sway_m, 0.0, 0.1, "a length in m");
                c.range(
                    "sawing.lateral_offset_m",
                    w.lateral_offset_m,
                    -0.1,
                    0.1,
                    "a length in m",
                );
                c.range(
                    "sawing.location_spread_m",
                    w.location_spread_m,
                    0.0,
                    1.0,
                    "a length in m",
                );
                c.range(
                    "sawing.cut_rate_m_per_j",
                    w.cut_rate_m_per_j,
                    0.0,
                    0.1,
                    "a rate in m/J",
                );
            }
            Task::Drilling => {
                let w = self.drilling();
                c.positive("drilling.push_s", w.push_s, 60.0);
                c.range("drilling.hold_s", w.hold_s, 0.0, 60.0, "a duration in s");
                c.positive("drilling.release_s", w.release_s, 60.0);
                c.range("drilling.rest_s", w.rest_s, 0.0, 60.0, "a duration in s");
                c.range(
                    "drilling.timing_cv",
                    w.timing_cv,
                    0.0,
                    0.3,
                    "a relative deviation",
                );
                c.list("drilling.force_levels_n", &w.force_levels_n, 0.0, 1000.0);
                c.range(
                    "drilling.rest_force_n",
                    w.rest_force_n,
                    0.0,
                    100.0,
                    "a force in N",
                );
                c.list("drilling.cocontraction", &w.cocontraction, 0.0, 1.0);
                c.positive("drilling.tool_mass_kg", w.tool_mass_kg, 50.0);
                c.range(
                    "drilling.yield_force_n",
                    w.yield_force_n,
                    0.0,
                    1000.0,
                    "a force in N",
                );
                c.range(
                    "drilling.feed_m_per_n_s",
                    w.feed_m_per_n_s,
                    0.0,
                    0.01,
                    "a feed in m/(N·s)",
                );
                c.range(
                    "drilling.material_stiffness_n_per_m",
                    w.material_stiffness_n_per_m,
                    100.0,
                    200000.0,
                    "a stiffness in N/m",
                );
                c.range(
                    "drilling.material_damping_n_s_per_m",
                    w.material_damping_n_s_per_m,
                    0.0,
                    5000.0,
                    "a damping in N·s/m",
                );
                c.range(
                    "drilling.lateral_stiffness_n_per_m",
                    w.lateral_stiffness_n_per_m,
                    0.0,
                    200000.0,
                    "a stiffness in N/m",
                );
                c.range("drilling.retract_m", w.retract_m, 0.0, 0.5, "a length in m");
                c.positive("drilling.retract_s", w.retract_s, 60.0);
                c.positive("drilling.approach_s", w.approach_s, 60.0);
                if w.retract_m > 0.0 && w.retract_s + w.approach_s > w.rest_s {
                    let e = c.error(
                        "drilling.retract_s",
                        format!(
                            "`drilling.retract_s` + `drilling.approach_s` = {} s: retraction and approach must fit in the rest between pushes (`drilling.rest_s` = {} s)",
                            w.retract_s + w.approach_s,
                            w.rest_s
                        ),
                    );
                    c.errors.push(e);
                }
            }
            Task::LiftWiping => {
                for (key, msg) in self.lift_wiping().problems() {
                    let e = c.error(&key, msg);
                    c.errors.push(e);
                }
            }
            Task::Contour | Task::Scrape => {
                let problems = match self.task {
                    Task::Contour => self.contour.clone().unwrap_or_default().problems(),
                    _ => self.scrape.clone().unwrap_or_default().problems(),
                };
                for (key, msg) in problems {
                    let e = c.error(&key, msg);
                    c.errors.push(e);
                }
            }
        }
        if let Some(t) = &self.timing {
            c.range("timing.rest_s", t.rest_s, 0.0, 600.0, "a duration in s");
            c.range(
                "timing.duration_spread",
                t.duration_spread,
                0.0,
                0.5,
                "a relative spread",
            );
            if t.rest_every == 0 {
                let e = c.error(
                    "timing.rest_every",
                    "`timing.rest_every` = 0: must be at least 1 stroke".to_string(),
                );
                c.errors.push(e);
            }
        }
        if let Some(r) = &self.realism {
            for (key, msg) in r.problems(self.trials) {
                let e = c.error(&key, msg);
                c.errors.push(e);
            }
        }
        match taskframe_core::recipe::merge_errors(c.errors) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
