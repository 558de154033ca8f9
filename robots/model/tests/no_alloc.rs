//! The fixed-size `Chain7` never allocates in its control-loop methods (counted with
//! allocation-counter's global allocator; its own binary so nothing else interferes).

use allocation_counter::measure;
use nalgebra::{SMatrix, SVector};
use taskframe_robot_model::{lwr4plus, Chain7, DynamicsState};

#[test]
fn chain7_methods_do_not_allocate() {
    let mut c: Chain7 = lwr4plus().fixed().unwrap();
    let q = SVector::<f64, 7>::from_column_slice(&[0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2]);
    let qd = SVector::<f64, 7>::from_element(0.3);
    let mut tau = SVector::<f64, 7>::zeros();
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let mut st = DynamicsState::<7>::default();
    let mut qdd = SVector::<f64, 7>::zeros();
    // A sanity check that the counter counts.
    let counted = measure(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert!(counted.count_total >= 1);
    let info = measure(|| {
        for _ in 0..10 {
            c.forward_kinematics(&q);
            c.jacobian(&q, &mut j);
            c.rnea(&q, &qd, &qd, &mut tau);
            c.gravity(&q, &mut tau);
            c.coriolis(&q, &qd, &mut tau);
            c.mass_matrix(&q, &mut m);
            c.forward_dynamics(&q, &qd, &tau, &mut qdd).unwrap();
            c.jacobian_dot_qd(&q, &qd);
            c.dynamics(&q, &qd, &mut st).unwrap();
            // The singular pose takes the eigen-decomposition path of Lambda.
            c.dynamics(&SVector::zeros(), &qd, &mut st).unwrap();
        }
    });
    assert_eq!(
        info.count_total, 0,
        "allocations in the control-loop methods"
    );
}
