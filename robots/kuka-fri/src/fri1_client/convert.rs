//! Frames and wrenches between the client's f64 types and the FRI 1.x f32
//! arrays (protocol facts §B: frames 3×4 row-major with the translation at
//! indices 3, 7, 11; force/torque vectors ordered Fx, Fy, Fz, Tz, Ty, Tx),
//! and the finiteness checks of what goes on the wire.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector6};

use crate::fri1::Command;

/// A pose as the 3×4 row-major f32 frame of FRI 1.x (translation at 3,
/// 7, 11).
pub fn frame_to_array(p: &Isometry3<f64>) -> [f32; 12] {
    let r = p.rotation.to_rotation_matrix();
    let t = p.translation.vector;
    let mut a = [0f32; 12];
    for i in 0..3 {
        for j in 0..3 {
            a[4 * i + j] = r[(i, j)] as f32;
        }
        a[4 * i + 3] = t[i] as f32;
    }
    a
}

/// The pose of a 3×4 row-major frame (the rotation re-orthonormalised,
/// since f32 rows are not exactly orthonormal: the rotation closest to the
/// matrix, nalgebra's `Rotation3::from_matrix_eps`, started from the
/// quaternion of the raw matrix).
pub fn array_to_frame(a: &[f32; 12]) -> Isometry3<f64> {
    let m = Matrix3::from_fn(|i, j| a[4 * i + j] as f64);
    // Start from the quaternion of the raw matrix (close), then refine.
    let guess = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    let r = Rotation3::from_matrix_eps(&m, 1e-12, 100, guess.to_rotation_matrix());
    Isometry3::from_parts(
        Translation3::new(a[3] as f64, a[7] as f64, a[11] as f64),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// `[F; M]` (Fx, Fy, Fz, Mx, My, Mz) → FRI 1.x order Fx, Fy, Fz, Tz, Ty, Tx.
pub fn wrench_to_fri1(w: &Vector6<f64>) -> [f32; 6] {
    [
        w[0] as f32,
        w[1] as f32,
        w[2] as f32,
        w[5] as f32,
        w[4] as f32,
        w[3] as f32,
    ]
}

/// FRI 1.x order Fx, Fy, Fz, Tz, Ty, Tx → `[F; M]`.
pub fn wrench_from_fri1(a: &[f32; 6]) -> Vector6<f64> {
    Vector6::new(
        a[0] as f64,
        a[1] as f64,
        a[2] as f64,
        a[5] as f64,
        a[4] as f64,
        a[3] as f64,
    )
}

/// Every value finite and within ±`limit`.
pub(super) fn within(a: &[f32], limit: f32) -> bool {
    a.iter().all(|v| v.is_finite() && v.abs() <= limit)
}

pub(super) fn finite(a: &[f32]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// Every float of the command is finite (the flags say nothing about
/// validity of the others, but nothing non-finite is ever put on the wire).
pub(super) fn command_finite(c: &Command) -> bool {
    finite(&c.krl.real)
        && finite(&c.jnt_pos)
        && finite(&c.cart_pos)
        && finite(&c.add_jnt_trq)
        && finite(&c.add_tcp_ft)
        && finite(&c.jnt_stiffness)
        && finite(&c.jnt_damping)
        && finite(&c.cart_stiffness)
        && finite(&c.cart_damping)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Facts §B: force/torque vectors are ordered Fx, Fy, Fz, Tz, Ty, Tx.
    #[test]
    fn wrenches_are_ordered_fx_fy_fz_tz_ty_tx() {
        let w = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(wrench_to_fri1(&w), [1.0, 2.0, 3.0, 6.0, 5.0, 4.0]);
        assert_eq!(wrench_from_fri1(&[1.0, 2.0, 3.0, 6.0, 5.0, 4.0]), w);
    }

    /// Facts §B: frames are 3×4 row-major with the translation at 3, 7,
    /// 11. A 90° turn about z: rows (0 −1 0 x), (1 0 0 y), (0 0 1 z).
    #[test]
    fn frames_are_row_major_with_translation_at_3_7_11() {
        let p = Isometry3::new(
            nalgebra::Vector3::new(0.5, -0.25, 0.125),
            nalgebra::Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let a = frame_to_array(&p);
        let want = [
            0.0, -1.0, 0.0, 0.5, //
            1.0, 0.0, 0.0, -0.25, //
            0.0, 0.0, 1.0, 0.125,
        ];
        for i in 0..12 {
            assert!((a[i] - want[i]).abs() < 1e-7, "element {i}: {}", a[i]);
        }
        let back = array_to_frame(&a);
        assert!((back.translation.vector - p.translation.vector).norm() < 1e-7);
        assert!(back.rotation.angle_to(&p.rotation) < 1e-6);
    }

    /// The f32 rounding of a rotation (rows orthonormal to ~1e-7) gives
    /// back that rotation, a unit quaternion to f32 precision.
    #[test]
    fn array_to_frame_recovers_an_f32_rounded_rotation() {
        let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(1.0, -2.0, 0.5));
        let p = Isometry3::from_parts(
            Translation3::new(0.4, 0.0, -0.2),
            UnitQuaternion::from_axis_angle(&axis, 2.0),
        );
        let back = array_to_frame(&frame_to_array(&p));
        assert!((back.rotation.quaternion().norm() - 1.0).abs() < 1e-6);
        assert!(back.rotation.angle_to(&p.rotation) < 1e-6);
        assert!((back.translation.vector - p.translation.vector).norm() < 1e-7);
    }

    /// `within`, `finite`, `command_finite`: any non-finite value (in any
    /// field of the command) fails, bounds are inclusive.
    #[test]
    fn finiteness_checks_cover_every_field() {
        assert!(within(&[1000.0, -1000.0], 1000.0));
        assert!(!within(&[1000.5], 1000.0));
        assert!(!within(&[f32::NAN], 1000.0));
        assert!(finite(&[0.0, f32::MAX]) && !finite(&[f32::INFINITY]));
        assert!(command_finite(&Command::default()));
        type Field = fn(&mut Command);
        let fields: [Field; 9] = [
            |c| c.krl.real[3] = f32::NAN,
            |c| c.jnt_pos[6] = f32::NAN,
            |c| c.cart_pos[11] = f32::INFINITY,
            |c| c.add_jnt_trq[0] = f32::NAN,
            |c| c.add_tcp_ft[5] = f32::NEG_INFINITY,
            |c| c.jnt_stiffness[2] = f32::NAN,
            |c| c.jnt_damping[1] = f32::NAN,
            |c| c.cart_stiffness[4] = f32::NAN,
            |c| c.cart_damping[0] = f32::NAN,
        ];
        for (i, set) in fields.iter().enumerate() {
            let mut c = Command::default();
            set(&mut c);
            assert!(!command_finite(&c), "field {i}");
        }
    }
}
