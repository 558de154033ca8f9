//! Tools for the LWR 4+ flange (sponge, saw, drill), each mounted on a 6-axis
//! force/torque sensor, as a table in Rust.
//!
//! Stack, along the flange z axis: flange → adapter + F/T sensor (the *mount*, mass
//! [`Tool::mount_mass`]) → sensor frame [`Tool::sensor`] (the sensor's measuring frame,
//! on its tool-side face) → tool body ([`Tool::mass`], [`Tool::com`], [`Tool::inertia`],
//! given in the sensor frame) → tool centre point [`Tool::tcp`].
//!
//! The numbers are the project's nominal values for plausible hand tools, **not** from
//! a data sheet: a sponge in a holder, a short pull saw, a small spindle with a drill
//! bit. The mount is sized like an ATI Mini45-class sensor with an adapter plate
//! (about 0.2 kg, 30 mm). Inertias are solid-box approximations
//! `I = m/12 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2)` for box sides `a, b, c` along x, y, z.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::error::ModelError;
use crate::model::Payload;

/// A tool on a 6-axis force/torque sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tool {
    /// Name (`sponge`, `saw`, `drill`).
    pub name: &'static str,
    /// What it is.
    pub summary: &'static str,
    /// Mass of adapter plate + sensor between flange and sensor frame (kg); its centre of
    /// mass is half-way between flange and sensor frame.
    pub mount_mass: f64,
    /// Sensor measuring frame in the flange frame.
    pub sensor: Isometry3<f64>,
    /// Mass of the tool beyond the sensor (what the sensor carries), kg.
    pub mass: f64,
    /// Centre of mass of the tool in the sensor frame (m).
    pub com: Vector3<f64>,
    /// Inertia of the tool about its centre of mass, sensor-frame axes (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Tool centre point (where the tool touches the work) in the flange frame.
    pub tcp: Isometry3<f64>,
}

/// Solid box inertia about its centre: `m/12 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2)`.
pub fn box_inertia(m: f64, a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b)) * (m / 12.0)
}

/// Height of the adapter + sensor stack (m).
pub const MOUNT_HEIGHT: f64 = 0.03;

fn up(z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.0, 0.0, z), UnitQuaternion::identity())
}

/// The known tools.
pub fn all() -> [Tool; 3] {
    [
        Tool {
            name: "sponge",
            summary: "sponge (100 x 70 x 40 mm) in a 60 mm holder; TCP at the centre of the sponge face, z along the tool (pressing direction -z of the surface normal)",
            mount_mass: 0.2,
            sensor: up(MOUNT_HEIGHT),
            mass: 0.25,
            com: Vector3::new(0.0, 0.0, 0.05),
            inertia: box_inertia(0.25, 0.1, 0.07, 0.1),
            tcp: up(MOUNT_HEIGHT + 0.1),
        },
        Tool {
            name: "saw",
            summary: "pull saw, 250 mm blade along tool x held 120 mm from the sensor; TCP at the middle of the cutting edge, cutting stroke along x, teeth towards +z",
            mount_mass: 0.2,
            sensor: up(MOUNT_HEIGHT),
            mass: 0.45,
            com: Vector3::new(0.0, 0.0, 0.07),
            inertia: box_inertia(0.45, 0.25, 0.02, 0.14),
            tcp: up(MOUNT_HEIGHT + 0.14),
        },
        Tool {
            name: "drill",
            summary: "spindle motor (60 mm dia., 120 mm) with a 60 mm drill bit; TCP at the bit tip, drilling along +z",
            mount_mass: 0.2,
            sensor: up(MOUNT_HEIGHT),
            mass: 1.2,
            com: Vector3::new(0.0, 0.0, 0.06),
            inertia: box_inertia(1.2, 0.06, 0.06, 0.12),
            tcp: up(MOUNT_HEIGHT + 0.18),
        },
    ]
}

/// The tool called `name`, or an error listing the known names.
pub fn tool(name: &str) -> Result<Tool, ModelError> {
    all()
        .into_iter()
        .find(|t| t.name == name)
        .ok_or_else(|| ModelError::UnknownTool {
            name: name.to_string(),
            known: all().map(|t| t.name).join(", "),
        })
}

impl Tool {
    /// The tool body beyond the sensor as a payload in the sensor frame (what the F/T
    /// sensor sees: its weight `m g` acts at `com`).
    pub fn payload_in_sensor(&self) -> Payload {
        Payload {
            mass: self.mass,
            com: self.com,
            inertia: self.inertia,
        }
    }

    /// Mount + tool as one rigid payload in the flange frame, by the parallel-axis
    /// theorem: `m = m_mount + m_tool`, `c = (m_mount c_mount + m_tool c_tool) / m`,
    /// `I_c = sum_k (R I_k R^T + m_k ([c_k - c]x^T [c_k - c]x))` (Featherstone 2008,
    /// eq. 2.63); the mount is a point mass on the axis.
    pub fn payload_in_flange(&self) -> Payload {
        let c_tool = self.sensor * nalgebra::Point3::from(self.com);
        let c_mount = Vector3::new(0.0, 0.0, self.sensor.translation.vector.z * 0.5);
        let m = self.mount_mass + self.mass;
        if m <= 0.0 {
            return Payload {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
            };
        }
        let c = (c_mount * self.mount_mass + c_tool.coords * self.mass) / m;
        let r = self.sensor.rotation.to_rotation_matrix();
        let shift = |d: Vector3<f64>, mk: f64| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mk
        };
        let inertia = r.matrix() * self.inertia * r.matrix().transpose()
            + shift(c_tool.coords - c, self.mass)
            + shift(c_mount - c, self.mount_mass);
        Payload {
            mass: m,
            com: c,
            inertia,
        }
    }
}
