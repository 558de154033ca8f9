//! Compliant contact environments: `plane` (wiping), `beam` (sawing),
//! `material` (drilling) and `free` (no contact).
//!
//! All are point contacts at the TCP (no moment about the TCP) with a linear
//! spring-damper normal force clamped at zero (the surface pushes, never
//! pulls) and regularised Coulomb friction:
//!
//! F_n = max(0, k δ + b δ̇),  F_t = −μ F_n v_t / √(|v_t|² + v_ε²)
//!
//! (the Kelvin–Voigt compliant contact with a smooth friction law, the usual
//! choice for force-control simulation; e.g. Gilardi & Sharf, "Literature
//! survey of contact dynamics modelling", Mech. Mach. Theory 37, 2002, §3.1,
//! and the regularised friction of Andersson, Söderberg & Björklund, Wear
//! 262, 2007). With |v_t| ≫ v_ε the tangential force is μ F_n within
//! ½ (v_ε/|v_t|)².

use nalgebra::{Isometry3, Matrix2, Matrix3, Matrix6, Vector2, Vector3, Vector6};
use serde::Deserialize;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::robot::ContactEnvironment;
use taskframe_core::RecipeError;

/// Regularised Coulomb friction force −μ F_n v / √(|v|² + v_ε²) for a
/// tangential velocity `v`.
pub fn regularised_coulomb(mu: f64, normal: f64, v: &Vector3<f64>, v_eps: f64) -> Vector3<f64> {
    let s = (v.norm_squared() + v_eps * v_eps).sqrt();
    if s > 0.0 {
        v * (-mu * normal / s)
    } else {
        Vector3::zeros()
    }
}

/// −∂F/∂v of the regularised Coulomb force for a tangential velocity `v`:
/// μ F_n (I/s − v vᵀ/s³), s = √(|v|² + v_ε²) (symmetric, positive
/// semi-definite).
pub fn coulomb_damping(mu: f64, normal: f64, v: &Vector2<f64>, v_eps: f64) -> Matrix2<f64> {
    let s2 = v.norm_squared() + v_eps * v_eps;
    let s = s2.sqrt();
    (Matrix2::identity() / s - v * v.transpose() / (s2 * s)) * (mu * normal)
}

fn wrench_from_force(f: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

fn check_pos(params: &PluginParams, key: &str, v: f64, zero_ok: bool) -> Result<(), RecipeError> {
    let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
    if ok {
        Ok(())
    } else {
        Err(params.error(
            key,
            format!(
                "`{key}` must be a finite number {} 0, got {v}",
                if zero_ok { "≥" } else { ">" }
            ),
        ))
    }
}

fn check_finite(params: &PluginParams, key: &str, v: &[f64]) -> Result<(), RecipeError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(params.error(key, format!("`{key}` must be finite numbers")))
    }
}

// ---------------------------------------------------------------- plane

/// Parameters of `plane`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneParams {
    /// Height of the surface along the task z axis, m (normal +z).
    pub height: f64,
    /// Normal stiffness k, N/m.
    pub stiffness: f64,
    /// Normal damping b, N·s/m.
    pub damping: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// Friction regularisation velocity v_ε, m/s.
    pub v_eps: f64,
    /// Tilt of the surface about task x, degrees (the surface rises along
    /// +y by tan θ; normal (0, −sin θ, cos θ) when flat otherwise).
    pub tilt_deg: f64,
    /// Amplitude A of a sinusoidal waviness along task x, m.
    pub waviness_amplitude: f64,
    /// Wavelength λ of the waviness, m.
    pub waviness_wavelength: f64,
}

impl Default for PlaneParams {
    fn default() -> Self {
        PlaneParams {
            height: 0.0,
            stiffness: 2.0e4,
            damping: 200.0,
            mu: 0.3,
            v_eps: 1.0e-3,
            tilt_deg: 0.0,
            waviness_amplitude: 0.0,
            waviness_wavelength: 0.2,
        }
    }
}

/// Height and unit normal of an imperfect surface
/// `z_s(x, y) = h + y tan θ + A sin(2π x / λ)`: `(z_s, n)` with
/// `n = (−∂z_s/∂x, −∂z_s/∂y, 1) / ‖·‖`.
fn wavy_surface(h: f64, tan_t: f64, a: f64, lambda: f64, x: f64, y: f64) -> (f64, Vector3<f64>) {
    let k = 2.0 * std::f64::consts::PI / lambda;
    let z = h + y * tan_t + a * (k * x).sin();
    let dzdx = a * k * (k * x).cos();
    let n = Vector3::new(-dzdx, -tan_t, 1.0).normalize();
    (z, n)
}

/// `plane`: a rigid table with compliant contact and friction (wiping).
///
/// Penetration δ = h − z of the TCP below the surface z = h;
/// F_z = max(0, k δ − b ż) for δ > 0; F_xy = regularised Coulomb on
/// (ẋ, ẏ) with μ F_z.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// Parameters.
    pub p: PlaneParams,
}

impl Plane {
    /// A plane from parameters.
    pub fn new(p: PlaneParams) -> Self {
        Plane { p }
    }

    fn imperfect(&self) -> bool {
        self.p.tilt_deg != 0.0 || self.p.waviness_amplitude != 0.0
    }

    /// Surface height under (x, y) and the normal there.
    pub fn surface(&self, x: f64, y: f64) -> (f64, Vector3<f64>) {
        wavy_surface(
            self.p.height,
            self.p.tilt_deg.to_radians().tan(),
            self.p.waviness_amplitude,
            self.p.waviness_wavelength,
            x,
            y,
        )
    }

    /// Penetration along the normal, normal force, normal and tangential
    /// velocity of an imperfect surface; `None` out of contact.
    fn contact(
        &self,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        let p = pose.translation.vector;
        let (zs, n) = self.surface(p.x, p.y);
        let delta = (zs - p.z) * n.z;
        if delta <= 0.0 {
            return None;
        }
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let vn = v.dot(&n);
        let fn_ = (self.p.stiffness * delta - self.p.damping * vn).max(0.0);
        Some((fn_, n, v - n * vn))
    }
}

impl ContactEnvironment for Plane {
    fn wrench(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Vector6<f64> {
        if self.imperfect() {
            let Some((fn_, n, vt)) = self.contact(pose, twist) else {
                return Vector6::zeros();
            };
            let ft = regularised_coulomb(self.p.mu, fn_, &vt, self.p.v_eps);
            return wrench_from_force(n * fn_ + ft);
        }
        let z = pose.translation.vector.z;
        let delta = self.p.height - z;
        if delta <= 0.0 {
            return Vector6::zeros();
        }
        let fn_ = (self.p.stiffness * delta - self.p.damping * twist[2]).max(0.0);
        let vt = Vector3::new(twist[0], twist[1], 0.0);
        let ft = regularised_coulomb(self.p.mu, fn_, &vt, self.p.v_eps);
        wrench_from_force(Vector3::new(ft.x, ft.y, fn_))
    }

    fn in_contact(&self, pose: &Isometry3<f64>) -> bool {
        if self.imperfect() {
            let p = pose.translation.vector;
            return p.z < self.surface(p.x, p.y).0;
        }
        pose.translation.vector.z < self.p.height
    }

    fn max_stiffness(&self) -> f64 {
        self.p.stiffness
    }

    fn damping(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Matrix6<f64> {
        let mut d = Matrix6::zeros();
        if self.imperfect() {
            // b n nᵀ + μ F_n (P/s − v_t v_tᵀ/s³), P = I − n nᵀ.
            let Some((fn_, n, vt)) = self.contact(pose, twist) else {
                return d;
            };
            let nn = n * n.transpose();
            let mut c = nn * self.p.damping;
            if fn_ > 0.0 {
                let s2 = vt.norm_squared() + self.p.v_eps * self.p.v_eps;
                let s = s2.sqrt();
                c += ((Matrix3::identity() - nn) / s - vt * vt.transpose() / (s2 * s))
                    * (self.p.mu * fn_);
            }
            d.fixed_view_mut::<3, 3>(0, 0).copy_from(&c);
            return d;
        }
        let delta = self.p.height - pose.translation.vector.z;
        if delta <= 0.0 {
            return d;
        }
        let fn_ = self.p.stiffness * delta - self.p.damping * twist[2];
        if fn_ <= 0.0 {
            return d;
        }
        let c = coulomb_damping(
            self.p.mu,
            fn_,
            &Vector2::new(twist[0], twist[1]),
            self.p.v_eps,
        );
        d.fixed_view_mut::<2, 2>(0, 0).copy_from(&c);
        d[(2, 2)] = self.p.damping;
        d
    }

    fn potential_energy(&self, pose: &Isometry3<f64>) -> f64 {
        if self.imperfect() {
            let p = pose.translation.vector;
            let (zs, n) = self.surface(p.x, p.y);
            let d = ((zs - p.z) * n.z).max(0.0);
            return 0.5 * self.p.stiffness * d * d;
        }
        let d = (self.p.height - pose.translation.vector.z).max(0.0);
        0.5 * self.p.stiffness * d * d
    }
}

/// Checks the imperfection parameters shared by `plane` and `beam`.
fn check_imperfections(
    params: &PluginParams,
    tilt_deg: f64,
    amplitude: f64,
    wavelength: f64,
) -> Result<(), RecipeError> {
    if !(tilt_deg.is_finite() && tilt_deg.abs() <= 45.0) {
        return Err(params.error(
            "tilt_deg",
            format!("`tilt_deg` must be within ±45 degrees, got {tilt_deg}"),
        ));
    }
    check_pos(params, "waviness_amplitude", amplitude, true)?;
    check_pos(params, "waviness_wavelength", wavelength, false)?;
    if amplitude > 0.0 && 2.0 * std::f64::consts::PI * amplitude / wavelength > 1.0 {
        return Err(params.error(
            "waviness_amplitude",
            format!(
                "waviness slope 2π A/λ = {:.3} above 1 (45°): the point contact would catch on the ridges",
                2.0 * std::f64::consts::PI * amplitude / wavelength
            ),
        ));
    }
    Ok(())
}

fn build_plane(
    params: &PluginParams,
    _: &BuildContext,
) -> Result<Box<dyn ContactEnvironment>, RecipeError> {
    let p: PlaneParams = params.parse()?;
    check_finite(params, "height", &[p.height])?;
    check_pos(params, "stiffness", p.stiffness, false)?;
    check_pos(params, "damping", p.damping, true)?;
    check_pos(params, "mu", p.mu, true)?;
    check_pos(params, "v_eps", p.v_eps, false)?;
    check_imperfections(
        params,
        p.tilt_deg,
        p.waviness_amplitude,
        p.waviness_wavelength,
    )?;
    Ok(Box::new(Plane::new(p)))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn ContactEnvironment> {
        name: "plane",
        summary: "compliant table, normal +z of the task frame, with regularised Coulomb friction (wiping)",
        params: &[
            ParamDoc { name: "height", ty: "float", default: "0.0", doc: "surface height along task z, m" },
            ParamDoc { name: "stiffness", ty: "float", default: "20000.0", doc: "normal stiffness k, N/m" },
            ParamDoc { name: "damping", ty: "float", default: "200.0", doc: "normal damping b, N·s/m" },
            ParamDoc { name: "mu", ty: "float", default: "0.3", doc: "Coulomb friction coefficient" },
            ParamDoc { name: "v_eps", ty: "float", default: "0.001", doc: "friction regularisation velocity, m/s" },
            ParamDoc { name: "tilt_deg", ty: "float", default: "0.0", doc: "tilt of the surface about task x, degrees (rises along +y)" },
            ParamDoc { name: "waviness_amplitude", ty: "float", default: "0.0", doc: "amplitude of a sinusoidal waviness along task x, m" },
            ParamDoc { name: "waviness_wavelength", ty: "float", default: "0.2", doc: "wavelength of the waviness, m" },
        ],
        build: build_plane,
    }
}

// ---------------------------------------------------------------- beam

/// Parameters of `beam`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamParams {
    /// Height of the beam's top face along task z, m.
    pub top: f64,
    /// Position of the kerf along task y, m (the cut runs along x).
    pub kerf_y: f64,
    /// Stiffness of the kerf bottom (cutting direction, z), N/m.
    pub stiffness: f64,
    /// Damping of the kerf bottom, N·s/m.
    pub damping: f64,
    /// Stiffness of the kerf walls across the cut (y), N/m.
    pub lateral_stiffness: f64,
    /// Damping of the kerf walls, N·s/m.
    pub lateral_damping: f64,
    /// Coulomb friction coefficient along the cut.
    pub mu: f64,
    /// Viscous cutting resistance along the cut, N·s/m.
    pub cut_damping: f64,
    /// Friction regularisation velocity, m/s.
    pub v_eps: f64,
    /// Cutting rate κ: kerf deepening per newton of normal force per metre
    /// of blade travel, m/(N·m).
    pub cut_rate: f64,
    /// Initial kerf depth, m.
    pub initial_depth: f64,
    /// Slope of the beam (top face and kerf bottom) along the cut (task x),
    /// degrees: the heights rise by x tan θ.
    pub tilt_deg: f64,
    /// Amplitude A of a waviness of the kerf bottom along the cut, m.
    pub waviness_amplitude: f64,
    /// Wavelength λ of that waviness, m.
    pub waviness_wavelength: f64,
}

impl Default for BeamParams {
    fn default() -> Self {
        BeamParams {
            top: 0.0,
            kerf_y: 0.0,
            stiffness: 2.0e4,
            damping: 200.0,
            lateral_stiffness: 5.0e3,
            lateral_damping: 50.0,
            mu: 0.4,
            cut_damping: 20.0,
            v_eps: 1.0e-3,
            cut_rate: 1.0e-5,
            initial_depth: 0.0,
            tilt_deg: 0.0,
            waviness_amplitude: 0.0,
            waviness_wavelength: 0.2,
        }
    }
}

/// `beam`: a saw kerf along task x in a beam whose top face is z = top.
///
/// With the blade edge (TCP) at p and the kerf bottom at z_b = top − d:
/// - cutting direction (z): δ = z_b − z, F_z = max(0, k δ − b ż) for δ > 0;
/// - inside the beam (z < top), across the cut (y): the kerf walls,
///   F_y = −k_l (y − y_k) − b_l ẏ;
/// - along the cut (x): F_x = −μ F_z ẋ/√(ẋ² + v_ε²) − c ẋ;
/// - the kerf deepens with the blade's travel under load (Archard-type
///   removal): ḋ = κ F_z |ẋ| (in [`ContactEnvironment::advance`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Beam {
    /// Parameters.
    pub p: BeamParams,
    /// Current kerf depth d, m.
    pub depth: f64,
}

impl Beam {
    /// A beam from parameters.
    pub fn new(p: BeamParams) -> Self {
        Beam {
            depth: p.initial_depth,
            p,
        }
    }
    /// Height offset of the beam at x along the cut: x tan θ + A sin(2π x/λ)
    /// for the kerf bottom, x tan θ for the top face (0 when perfect).
    fn offsets(&self, x: f64) -> (f64, f64) {
        if self.p.tilt_deg == 0.0 && self.p.waviness_amplitude == 0.0 {
            return (0.0, 0.0);
        }
        let slope = x * self.p.tilt_deg.to_radians().tan();
        let k = 2.0 * std::f64::consts::PI / self.p.waviness_wavelength;
        (slope + self.p.waviness_amplitude * (k * x).sin(), slope)
    }
    fn top_at(&self, x: f64) -> f64 {
        self.p.top + self.offsets(x).1
    }
    fn normal(&self, x: f64, z: f64, zd: f64) -> f64 {
        let delta = self.p.top + self.offsets(x).0 - self.depth - z;
        if delta <= 0.0 {
            0.0
        } else {
            (self.p.stiffness * delta - self.p.damping * zd).max(0.0)
        }
    }
}

impl ContactEnvironment for Beam {
    fn wrench(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Vector6<f64> {
        let p = pose.translation.vector;
        if p.z >= self.top_at(p.x) {
            return Vector6::zeros();
        }
        let fz = self.normal(p.x, p.z, twist[2]);
        let fy =
            -self.p.lateral_stiffness * (p.y - self.p.kerf_y) - self.p.lateral_damping * twist[1];
        let vx = twist[0];
        let fx = -self.p.mu * fz * vx / (vx * vx + self.p.v_eps * self.p.v_eps).sqrt()
            - self.p.cut_damping * vx;
        wrench_from_force(Vector3::new(fx, fy, fz))
    }

    fn advance(&mut self, pose: &Isometry3<f64>, twist: &Vector6<f64>, dt: f64) {
        let p = pose.translation.vector;
        if p.z < self.top_at(p.x) {
            let fz = self.normal(p.x, p.z, twist[2]);
            self.depth += self.p.cut_rate * fz * twist[0].abs() * dt;
        }
    }

    fn reset(&mut self) {
        self.depth = self.p.initial_depth;
    }

    fn damping(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Matrix6<f64> {
        let mut d = Matrix6::zeros();
        let p = pose.translation.vector;
        if p.z >= self.top_at(p.x) {
            return d;
        }
        let fz = self.normal(p.x, p.z, twist[2]);
        let vx = twist[0];
        let e2 = self.p.v_eps * self.p.v_eps;
        let s2 = vx * vx + e2;
        d[(0, 0)] = self.p.mu * fz * e2 / (s2 * s2.sqrt()) + self.p.cut_damping;
        d[(1, 1)] = self.p.lateral_damping;
        if fz > 0.0 {
            d[(2, 2)] = self.p.damping;
        }
        d
    }

    fn in_contact(&self, pose: &Isometry3<f64>) -> bool {
        let p = pose.translation.vector;
        p.z < self.top_at(p.x)
    }

    fn max_stiffness(&self) -> f64 {
        self.p.stiffness.max(self.p.lateral_stiffness)
    }

    fn potential_energy(&self, pose: &Isometry3<f64>) -> f64 {
        let p = pose.translation.vector;
        if p.z >= self.top_at(p.x) {
            return 0.0;
        }
        let d = (self.p.top + self.offsets(p.x).0 - self.depth - p.z).max(0.0);
        let y = p.y - self.p.kerf_y;
        0.5 * self.p.stiffness * d * d + 0.5 * self.p.lateral_stiffness * y * y
    }

    fn progress(&self) -> f64 {
        self.depth
    }
}

fn build_beam(
    params: &PluginParams,
    _: &BuildContext,
) -> Result<Box<dyn ContactEnvironment>, RecipeError> {
    let p: BeamParams = params.parse()?;
    check_finite(params, "top", &[p.top])?;
    check_finite(params, "kerf_y", &[p.kerf_y])?;
    check_pos(params, "stiffness", p.stiffness, false)?;
    check_pos(params, "damping", p.damping, true)?;
    check_pos(params, "lateral_stiffness", p.lateral_stiffness, true)?;
    check_pos(params, "lateral_damping", p.lateral_damping, true)?;
    check_pos(params, "mu", p.mu, true)?;
    check_pos(params, "cut_damping", p.cut_damping, true)?;
    check_pos(params, "v_eps", p.v_eps, false)?;
    check_pos(params, "cut_rate", p.cut_rate, true)?;
    check_pos(params, "initial_depth", p.initial_depth, true)?;
    check_imperfections(
        params,
        p.tilt_deg,
        p.waviness_amplitude,
        p.waviness_wavelength,
    )?;
    Ok(Box::new(Beam::new(p)))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn ContactEnvironment> {
        name: "beam",
        summary: "saw kerf along task x: resists the blade along (friction, cutting) and across (walls) the cut, deepens along -z (sawing)",
        params: &[
            ParamDoc { name: "top", ty: "float", default: "0.0", doc: "height of the beam's top face along task z, m" },
            ParamDoc { name: "kerf_y", ty: "float", default: "0.0", doc: "position of the kerf along task y, m" },
            ParamDoc { name: "stiffness", ty: "float", default: "20000.0", doc: "stiffness of the kerf bottom (z), N/m" },
            ParamDoc { name: "damping", ty: "float", default: "200.0", doc: "damping of the kerf bottom, N·s/m" },
            ParamDoc { name: "lateral_stiffness", ty: "float", default: "5000.0", doc: "stiffness of the kerf walls across the cut (y), N/m" },
            ParamDoc { name: "lateral_damping", ty: "float", default: "50.0", doc: "damping of the kerf walls, N·s/m" },
            ParamDoc { name: "mu", ty: "float", default: "0.4", doc: "Coulomb friction coefficient along the cut" },
            ParamDoc { name: "cut_damping", ty: "float", default: "20.0", doc: "viscous cutting resistance along the cut, N·s/m" },
            ParamDoc { name: "v_eps", ty: "float", default: "0.001", doc: "friction regularisation velocity, m/s" },
            ParamDoc { name: "cut_rate", ty: "float", default: "1e-5", doc: "kerf deepening per newton per metre of travel, m/(N·m)" },
            ParamDoc { name: "initial_depth", ty: "float", default: "0.0", doc: "kerf depth at the start, m" },
            ParamDoc { name: "tilt_deg", ty: "float", default: "0.0", doc: "slope of the beam along the cut (task x), degrees" },
            ParamDoc { name: "waviness_amplitude", ty: "float", default: "0.0", doc: "amplitude of a waviness of the kerf bottom along x, m" },
            ParamDoc { name: "waviness_wavelength", ty: "float", default: "0.2", doc: "wavelength of that waviness, m" },
        ],
        build: build_beam,
    }
}

// ---------------------------------------------------------------- material

/// Parameters of `material`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialParams {
    /// Point of the material's surface where the hole starts (task frame), m.
    pub entry: [f64; 3],
    /// Drilling direction into the material (task frame; normalised).
    pub direction: [f64; 3],
    /// Contact stiffness of the hole bottom, N/m.
    pub stiffness: f64,
    /// Contact damping of the hole bottom, N·s/m.
    pub damping: f64,
    /// Yield threshold force, N: below it the bit does not advance.
    pub threshold: f64,
    /// Yield (cutting) damping c, N·s/m: advance rate (F − F_th)/c.
    pub yield_damping: f64,
    /// Stiffness of the hole's wall across the axis, N/m.
    pub lateral_stiffness: f64,
    /// Damping of the hole's wall, N·s/m.
    pub lateral_damping: f64,
    /// Relative variation a of the yield threshold with depth (layers of
    /// harder and softer material): F_th(d) = F_th (1 + a sin(2π d/λ)).
    pub threshold_variation: f64,
    /// Wavelength λ of that variation along the depth, m.
    pub variation_wavelength: f64,
}

impl Default for MaterialParams {
    fn default() -> Self {
        MaterialParams {
            entry: [0.0, 0.0, 0.0],
            direction: [1.0, 0.0, 0.0],
            stiffness: 2.0e4,
            damping: 200.0,
            threshold: 15.0,
            yield_damping: 2.0e3,
            lateral_stiffness: 5.0e3,
            lateral_damping: 50.0,
            threshold_variation: 0.0,
            variation_wavelength: 0.01,
        }
    }
}

/// `material`: a block that yields under the bit beyond a threshold force
/// (drilling), a rigid-viscoplastic (Bingham) removal law.
///
/// With the bit tip at p, entry point e, direction n and hole depth d:
/// s = (p − e)·n, δ = s − d, F_n = max(0, k δ + b ṡ) for δ > 0, force on the
/// tool −F_n n; inside (s > 0) the wall pushes the bit back to the axis,
/// F_⊥ = −k_l r_⊥ − b_l v_⊥; the hole deepens at ḋ = max(0, F_n − F_th)/c
/// (in [`ContactEnvironment::advance`]), so it never advances below F_th.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Parameters (direction normalised).
    pub p: MaterialParams,
    n: Vector3<f64>,
    e: Vector3<f64>,
    /// Current hole depth d, m.
    pub depth: f64,
}

impl Material {
    /// A material from parameters; `None` if `direction` is zero.
    pub fn new(p: MaterialParams) -> Option<Self> {
        let n = Vector3::from(p.direction);
        let norm = n.norm();
        if !(norm > 1e-12 && norm.is_finite()) {
            return None;
        }
        Some(Material {
            n: n / norm,
            e: Vector3::from(p.entry),
            p,
            depth: 0.0,
        })
    }
    /// Yield threshold at depth d.
    pub fn threshold_at(&self, d: f64) -> f64 {
        if self.p.threshold_variation == 0.0 {
            return self.p.threshold;
        }
        let k = 2.0 * std::f64::consts::PI / self.p.variation_wavelength;
        self.p.threshold * (1.0 + self.p.threshold_variation * (k * d).sin())
    }
    fn normal(&self, s: f64, sd: f64) -> f64 {
        let delta = s - self.depth;
        if delta <= 0.0 {
            0.0
        } else {
            (self.p.stiffness * delta + self.p.damping * sd).max(0.0)
        }
    }
}

impl ContactEnvironment for Material {
    fn wrench(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Vector6<f64> {
        let r = pose.translation.vector - self.e;
        let s = r.dot(&self.n);
        if s <= 0.0 {
            return Vector6::zeros();
        }
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let sd = v.dot(&self.n);
        let fn_ = self.normal(s, sd);
        let r_perp = r - self.n * s;
        let v_perp = v - self.n * sd;
        let f = -self.n * fn_ - r_perp * self.p.lateral_stiffness - v_perp * self.p.lateral_damping;
        wrench_from_force(f)
    }

    fn advance(&mut self, pose: &Isometry3<f64>, twist: &Vector6<f64>, dt: f64) {
        let r = pose.translation.vector - self.e;
        let s = r.dot(&self.n);
        if s <= 0.0 {
            return;
        }
        let sd = Vector3::new(twist[0], twist[1], twist[2]).dot(&self.n);
        let fn_ = self.normal(s, sd);
        let th = self.threshold_at(self.depth);
        if fn_ > th {
            self.depth += (fn_ - th) / self.p.yield_damping * dt;
        }
    }

    fn reset(&mut self) {
        self.depth = 0.0;
    }

    fn damping(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Matrix6<f64> {
        let mut d = Matrix6::zeros();
        let r = pose.translation.vector - self.e;
        let s = r.dot(&self.n);
        if s <= 0.0 {
            return d;
        }
        let sd = Vector3::new(twist[0], twist[1], twist[2]).dot(&self.n);
        let nn = self.n * self.n.transpose();
        let mut c: Matrix3<f64> = (Matrix3::identity() - nn) * self.p.lateral_damping;
        if self.normal(s, sd) > 0.0 {
            c += nn * self.p.damping;
        }
        d.fixed_view_mut::<3, 3>(0, 0).copy_from(&c);
        d
    }

    fn in_contact(&self, pose: &Isometry3<f64>) -> bool {
        let s = (pose.translation.vector - self.e).dot(&self.n);
        s > self.depth
    }

    fn max_stiffness(&self) -> f64 {
        self.p.stiffness.max(self.p.lateral_stiffness)
    }

    fn potential_energy(&self, pose: &Isometry3<f64>) -> f64 {
        let r = pose.translation.vector - self.e;
        let s = r.dot(&self.n);
        if s <= 0.0 {
            return 0.0;
        }
        let d = (s - self.depth).max(0.0);
        let r_perp = r - self.n * s;
        0.5 * self.p.stiffness * d * d + 0.5 * self.p.lateral_stiffness * r_perp.norm_squared()
    }

    fn progress(&self) -> f64 {
        self.depth
    }
}

fn build_material(
    params: &PluginParams,
    _: &BuildContext,
) -> Result<Box<dyn ContactEnvironment>, RecipeError> {
    let p: MaterialParams = params.parse()?;
    check_finite(params, "entry", &p.entry)?;
    check_finite(params, "direction", &p.direction)?;
    check_pos(params, "stiffness", p.stiffness, false)?;
    check_pos(params, "damping", p.damping, true)?;
    check_pos(params, "threshold", p.threshold, true)?;
    check_pos(params, "yield_damping", p.yield_damping, false)?;
    check_pos(params, "lateral_stiffness", p.lateral_stiffness, true)?;
    check_pos(params, "lateral_damping", p.lateral_damping, true)?;
    if !(p.threshold_variation.is_finite() && (0.0..1.0).contains(&p.threshold_variation)) {
        return Err(params.error(
            "threshold_variation",
            format!(
                "`threshold_variation` must be in [0, 1), got {}",
                p.threshold_variation
            ),
        ));
    }
    check_pos(
        params,
        "variation_wavelength",
        p.variation_wavelength,
        false,
    )?;
    match Material::new(p) {
        Some(m) => Ok(Box::new(m)),
        None => Err(params.error(
            "direction",
            "`direction` must be a non-zero vector [x, y, z]",
        )),
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn ContactEnvironment> {
        name: "material",
        summary: "block that yields and lets the bit advance when pushed beyond a threshold force (drilling)",
        params: &[
            ParamDoc { name: "entry", ty: "[float; 3]", default: "[0.0, 0.0, 0.0]", doc: "surface point where the hole starts, task frame, m" },
            ParamDoc { name: "direction", ty: "[float; 3]", default: "[1.0, 0.0, 0.0]", doc: "drilling direction into the material (normalised)" },
            ParamDoc { name: "stiffness", ty: "float", default: "20000.0", doc: "contact stiffness of the hole bottom, N/m" },
            ParamDoc { name: "damping", ty: "float", default: "200.0", doc: "contact damping of the hole bottom, N·s/m" },
            ParamDoc { name: "threshold", ty: "float", default: "15.0", doc: "yield force: below it the bit does not advance, N" },
            ParamDoc { name: "yield_damping", ty: "float", default: "2000.0", doc: "advance rate = (F − threshold) / yield_damping, N·s/m" },
            ParamDoc { name: "lateral_stiffness", ty: "float", default: "5000.0", doc: "stiffness of the hole wall across the axis, N/m" },
            ParamDoc { name: "lateral_damping", ty: "float", default: "50.0", doc: "damping of the hole wall, N·s/m" },
            ParamDoc { name: "threshold_variation", ty: "float", default: "0.0", doc: "relative variation of the threshold with depth, F_th (1 + a sin(2π d/λ)), 0 ≤ a < 1" },
            ParamDoc { name: "variation_wavelength", ty: "float", default: "0.01", doc: "wavelength of that variation along the depth, m" },
        ],
        build: build_material,
    }
}

// ---------------------------------------------------------------- free

/// Parameters of `free` (none).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeParams {}

/// `free`: no contact anywhere (free-space motion).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Free;

impl ContactEnvironment for Free {
    fn wrench(&self, _: &Isometry3<f64>, _: &Vector6<f64>) -> Vector6<f64> {
        Vector6::zeros()
    }
    fn in_contact(&self, _: &Isometry3<f64>) -> bool {
        false
    }
}

fn build_free(
    params: &PluginParams,
    _: &BuildContext,
) -> Result<Box<dyn ContactEnvironment>, RecipeError> {
    let _: FreeParams = params.parse()?;
    Ok(Box::new(Free))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn ContactEnvironment> {
        name: "free",
        summary: "no contact: free-space motion",
        params: &[] as &[ParamDoc],
        build: build_free,
    }
}
