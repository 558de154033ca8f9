//! Simulated trials written in the recording format read back through the
//! `recorded` data source bit for bit (numbers are written in Rust's
//! shortest round-trip form).

use taskframe_core::recording::write_trial;
use taskframe_data_simulated::{simulate, SimParams, Task};

#[test]
fn write_then_read_back_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    // The drilling case with jittered device clocks (uneven timestamps).
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        let mut p = SimParams {
            task,
            seed: 21,
            repetitions: 3,
            ..SimParams::default()
        };
        if task == Task::Drilling {
            p.sensor.motion_jitter_s = 0.001;
            p.sensor.force_jitter_s = 0.0002;
        }
        for t in simulate(&p) {
            let d = dir.path().join(task.name()).join(&t.name);
            write_trial(&d, &t).unwrap();
            let r = taskframe_data_recorded::read_trial(&d, &t.name).unwrap();
            assert_eq!(r.name, t.name);
            assert_eq!(r.title, t.title);
            for (a, b) in [(&r.motion, &t.motion), (&r.force, &t.force)] {
                assert_eq!(a.names, b.names);
                assert_eq!(a.t.len(), b.t.len());
                assert!(a
                    .t
                    .iter()
                    .zip(&b.t)
                    .all(|(x, y)| x.to_bits() == y.to_bits()));
                for (ca, cb) in a.columns.iter().zip(&b.columns) {
                    assert!(ca.iter().zip(cb).all(|(x, y)| x.to_bits() == y.to_bits()));
                }
            }
            let (ea, eb) = (r.emg.as_ref().unwrap(), t.emg.as_ref().unwrap());
            assert_eq!(ea.kind, eb.kind);
            assert_eq!(ea.stream.names, eb.stream.names);
            for (ca, cb) in ea
                .stream
                .columns
                .iter()
                .chain([&ea.stream.t])
                .zip(eb.stream.columns.iter().chain([&eb.stream.t]))
            {
                assert_eq!(ca.len(), cb.len());
                assert!(ca.iter().zip(cb).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            assert!(ea
                .mvc
                .iter()
                .zip(&eb.mvc)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(r.bounds, t.bounds);
        }
    }
}
