//! What an emulator did: one report type for both wire formats
//! ([`SessionReport`]), with the same names for the same counters; what
//! only one wire format has is its `wire` part ([`SunriseWire`],
//! [`Fri1Wire`]). `EmulatorReport` (Sunrise) and `Fri1EmulatorReport`
//! (FRI 1.x) are its two instances.

use taskframe_core::robot::{GroundTruth, RobotState};

use crate::faults::FaultCounters;

/// The report of an emulator run: `I` the wire format's invalid-command
/// counters, `S` its session (interface) state, `W` its own part.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionReport<I, S, W> {
    /// Cycles run.
    pub cycles: u64,
    /// Datagrams sent to the client (duplicates and delayed copies
    /// included): monitoring messages (Sunrise), measurements (FRI 1.x).
    pub sent: u64,
    /// Messages dropped by fault injection (loss and outage).
    pub injected_losses: u64,
    /// What the fault injector did, by kind.
    pub injected: FaultCounters,
    /// Answers accepted.
    pub answers: u64,
    /// Answers in time (answering the current message).
    pub in_time: u64,
    /// Answers dropped: bad size, CRC, encoding or identifier.
    pub bad_answers: u64,
    /// Invalid commands while commanding (→ monitoring).
    pub invalid_commands: u64,
    /// The invalid commands by reason.
    pub invalid: I,
    /// Cycles commanding: COMMANDING_ACTIVE (Sunrise), CMD (FRI 1.x).
    pub commanding_cycles: u64,
    /// Drops from commanding to monitoring.
    pub drops_to_monitoring: u64,
    /// Session (interface) state transitions `(cycle, new state)`.
    pub transitions: Vec<(u64, S)>,
    /// The simulation's last state.
    pub final_state: Option<RobotState>,
    /// The simulation's ground truth at the end.
    pub truth: GroundTruth,
    /// F/T records sent by the emulated sensor (`[robot.emulator.ft]`).
    pub ft_records: Option<u64>,
    /// Error that ended the emulation, if any.
    pub error: Option<String>,
    /// What only this wire format reports.
    pub wire: W,
}

impl<I: Default, S, W: Default> Default for SessionReport<I, S, W> {
    fn default() -> Self {
        SessionReport {
            cycles: 0,
            sent: 0,
            injected_losses: 0,
            injected: FaultCounters::default(),
            answers: 0,
            in_time: 0,
            bad_answers: 0,
            invalid_commands: 0,
            invalid: I::default(),
            commanding_cycles: 0,
            drops_to_monitoring: 0,
            transitions: Vec::new(),
            final_state: None,
            truth: GroundTruth::default(),
            ft_records: None,
            error: None,
            wire: W::default(),
        }
    }
}

/// What only the Sunrise emulator reports: IOs and transformations.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SunriseWire {
    /// IO values at the end `(name, value)`, in declaration order.
    pub io: Vec<(String, f64)>,
    /// The last value the client provided for each requested transformation
    /// `(id, values)` (empty: never provided), in request order.
    pub transformations: Vec<(String, Vec<f64>)>,
    /// Commanded transformations received (valid ones).
    pub transformation_updates: u64,
    /// IO writes applied.
    pub io_writes: u64,
}

/// What only the FRI 1.x emulator reports.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Fri1Wire {
    /// The closing measurement in state OFF went out at the end of the run
    /// (not counted in `sent`).
    pub closed: bool,
}
