//! A worked example of a taskframe plugin crate: the dynamics model
//! `coulomb-friction` for condition 3 of Peternel et al. 2017.
//!
//! A tool sliding on a surface under Coulomb friction exerts, along the
//! sliding direction, `F = μ N sign(ẋ)`: a force pattern that is a side
//! effect of the motion but is explained by none of the mass, spring or
//! damper terms of eq. (7) when the velocity is not sinusoidal. This model
//! compares the normalised force with the normalised, regularised sign of
//! the velocity:
//!
//! `q_c = mean |F* − s*|`, `s = tanh(ẋ / v_ε)`,
//!
//! with `v*` the amplitude normalisation of method.md §3
//! ([`taskframe_dynamics::normalise_into`]) and `v_ε` a fraction of the
//! peak speed (`velocity_fraction`, default 0.05). `q_c < q_th` means the
//! force is friction from the motion: the axis is position-controlled.
//!
//! To use it, a recipe lists it with the default model:
//!
//! ```toml
//! [derivation]
//! plugin = "peternel2017"
//! dynamics = ["mass-spring-damper", "coulomb-friction"]
//! ```
//!
//! and the binary links this crate (one `use taskframe_example_coulomb as
//! _;` line in `taskframe-plugins`). See `docs/user-guide.md`, "Adding a
//! plugin".
#![forbid(unsafe_code)]

use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DynamicsModel, DynamicsSignals};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::RecipeError;

/// Plugins this crate registers, as `(stage table, name)`.
pub const PLUGINS: &[(&str, &str)] = &[("dynamics", "coulomb-friction")];

/// Parameters of `coulomb-friction`: the recipe table
/// `[derivation.model.coulomb-friction]` (the model listed by name in
/// `[derivation] dynamics`); without it, these defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoulombParams {
    /// Regularisation speed as a fraction of the peak |ẋ| (0.05).
    pub velocity_fraction: f64,
}

impl Default for CoulombParams {
    fn default() -> Self {
        CoulombParams {
            velocity_fraction: 0.05,
        }
    }
}

/// The Coulomb-friction model: residual `q_c` (see the crate docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoulombFriction {
    params: CoulombParams,
}

impl CoulombFriction {
    /// A model with the given parameters.
    pub fn new(params: CoulombParams) -> Self {
        CoulombFriction { params }
    }

    /// `q_c = mean |F* − tanh(ẋ / v_ε)*|`; 0 when force and velocity are
    /// both constant, never NaN.
    pub fn q(&self, s: &DynamicsSignals<'_>) -> f64 {
        let n = s.force.len();
        let peak = taskframe_dynamics::max_abs(s.xd);
        let v_eps = (self.params.velocity_fraction * peak).max(f64::MIN_POSITIVE);
        let sign: Vec<f64> = s.xd.iter().map(|v| (v / v_eps).tanh()).collect();
        let mut f = vec![0.0; n];
        let mut c = vec![0.0; n];
        taskframe_dynamics::normalise_into(s.force, 0.0, &mut f);
        taskframe_dynamics::normalise_into(&sign, 0.0, &mut c);
        taskframe_dynamics::mean_abs_difference(&f, &c)
    }
}

impl DynamicsModel for CoulombFriction {
    fn residuals(&self, signals: &DynamicsSignals<'_>) -> Vec<(String, f64)> {
        vec![("q_c".into(), self.q(signals))]
    }
}

fn build(params: &PluginParams, _: &BuildContext) -> Result<Box<dyn DynamicsModel>, RecipeError> {
    let p: CoulombParams = params.parse()?;
    if !(p.velocity_fraction > 0.0 && p.velocity_fraction.is_finite()) {
        return Err(params.error(
            "velocity_fraction",
            "velocity_fraction must be a finite value > 0",
        ));
    }
    Ok(Box::new(CoulombFriction::new(p)))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DynamicsModel> {
        name: "coulomb-friction",
        summary: "example plugin: F = mu N sign(x'), residual q_c of the normalised force and regularised velocity sign",
        params: &[ParamDoc {
            name: "velocity_fraction",
            ty: "float",
            default: "0.05",
            doc: "regularisation speed of sign(x') as a fraction of the peak speed",
        }],
        build,
    }
}
