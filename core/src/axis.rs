//! Task-frame axes and the names of their motion and force variables.

use serde::{Deserialize, Serialize};

/// One axis of the task frame: three translational, three rotational.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Translation along x (m), force `fx` (N).
    X,
    /// Translation along y (m), force `fy` (N).
    Y,
    /// Translation along z (m), force `fz` (N).
    Z,
    /// Rotation about x (rotation vector, rad), torque `tx` (N·m).
    Rx,
    /// Rotation about y, torque `ty`.
    Ry,
    /// Rotation about z, torque `tz`.
    Rz,
}

impl Axis {
    /// All six axes in report order.
    pub const ALL: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

    /// The motion column / variable name (`x`, …, `rz`).
    pub fn motion(self) -> &'static str {
        ["x", "y", "z", "rx", "ry", "rz"][self.index()]
    }

    /// The force column / variable name (`fx`, …, `tz`).
    pub fn force(self) -> &'static str {
        ["fx", "fy", "fz", "tx", "ty", "tz"][self.index()]
    }

    /// The axis name, equal to its motion variable.
    pub fn name(self) -> &'static str {
        self.motion()
    }

    /// Index 0..6 (x, y, z, rx, ry, rz).
    pub fn index(self) -> usize {
        self as usize
    }

    /// True for x, y, z.
    pub fn is_translational(self) -> bool {
        self.index() < 3
    }

    /// The axis of a motion name (`"x"`) or force name (`"fx"`).
    pub fn from_name(name: &str) -> Option<Axis> {
        Axis::ALL
            .into_iter()
            .find(|a| a.motion() == name || a.force() == name)
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
