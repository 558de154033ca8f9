//! Sunrise FRI protocol-buffer messages (proto2), hand-written for `prost`
//! (no `protoc`), from the field numbers of the protocol facts
//! (`shared/reference/fri-protocol.md` §A).
//!
//! One set of structs covers SDK 1.15 and SDK 2.7: a field that exists in
//! only one version is optional and left `None` by the other (SDK 1.15
//! writes `commandedJointPosition` (monitor 3) and `endOfMessageData` (15);
//! SDK 2.7 writes `externalForce` (monitor 6) and the 2.5 Cartesian fields
//! instead). [`crate::wire`] adds each version's framing.
//!
//! Repeated doubles are written unpacked (one tag per value), as nanopb
//! does; the decoder accepts packed as well (prost does both).
//!
//! Decoding into a reused message ([`Recycle::recycle`] then
//! `Message::merge`) keeps every vector's capacity, so the steady state
//! allocates nothing: after recycling, a sub-message that is `Some` with no
//! values means "absent".
#![allow(missing_docs)] // the fields are the protocol's own, documented per struct

/// Message identifier of `FRIMonitoringMessage` (controller → client).
pub const MONITORING_ID: u32 = 0x0024_5142;
/// Message identifier of `FRICommandMessage` (client → controller).
pub const COMMAND_ID: u32 = 0x0003_4001;
/// Largest datagram either side sends or accepts, bytes.
pub const MAX_DATAGRAM: usize = 1500;

/// `FRISessionState` (ConnectionInfo 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum SessionState {
    Idle = 0,
    MonitoringWait = 1,
    MonitoringReady = 2,
    CommandingWait = 3,
    CommandingActive = 4,
}

/// `FRIConnectionQuality` (ConnectionInfo 2); `Good` or better allows
/// commanding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ConnectionQuality {
    Poor = 0,
    Fair = 1,
    Good = 2,
    Excellent = 3,
}

/// `SafetyState` (RobotInfo 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum SafetyState {
    NormalOperation = 0,
    SafetyStopLevel0 = 1,
    SafetyStopLevel1 = 2,
    SafetyStopLevel2 = 3,
}

/// `DriveState` (RobotInfo 5, one per joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum DriveState {
    Off = 0,
    Transitioning = 1,
    Active = 2,
}

/// `OperationMode` (RobotInfo 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum OperationMode {
    TestMode1 = 0,
    TestMode2 = 1,
    AutomaticMode = 2,
}

/// `ControlMode` (RobotInfo 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ControlMode {
    Position = 0,
    CartesianImpedance = 1,
    JointImpedance = 2,
    NoControlmode = 3,
}

/// `ClientCommandMode` (IpoData 10); SDK 2.5+ renames POSITION to
/// JOINT_POSITION and adds CARTESIAN_POSE 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ClientCommandMode {
    NoCommandMode = 0,
    Position = 1,
    Wrench = 2,
    Torque = 3,
    CartesianPose = 4,
}

/// `OverlayType` (IpoData 11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum OverlayType {
    NoOverlay = 0,
    Joint = 1,
    Cartesian = 2,
}

/// `FRIIOType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum FriIoType {
    Boolean = 0,
    Digital = 1,
    Analog = 2,
}

/// `FRIIODirection`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum FriIoDirection {
    Input = 0,
    Output = 1,
}

/// `RedundancyStrategy` (SDK 2.5+): E1 0, NONE 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum RedundancyStrategy {
    E1 = 0,
    None = 4,
}

/// `MessageHeader`: 1 identifier, 2 sequence counter, 3 reflected sequence
/// counter (all required).
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageHeader {
    #[prost(uint32, required, tag = "1")]
    pub message_identifier: u32,
    #[prost(uint32, required, tag = "2")]
    pub sequence_counter: u32,
    #[prost(uint32, required, tag = "3")]
    pub reflected_sequence_counter: u32,
}

/// `ConnectionInfo`: 1 session state, 2 quality (required), 3 send period
/// (ms), 4 receive multiplier.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ConnectionInfo {
    #[prost(enumeration = "SessionState", required, tag = "1")]
    pub session_state: i32,
    #[prost(enumeration = "ConnectionQuality", required, tag = "2")]
    pub quality: i32,
    #[prost(uint32, optional, tag = "3")]
    pub send_period: Option<u32>,
    #[prost(uint32, optional, tag = "4")]
    pub receive_multiplier: Option<u32>,
}

/// `RobotInfo`: 1 joints, 2 safety state, 5 drive states (repeated),
/// 6 operation mode, 7 control mode.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotInfo {
    #[prost(int32, optional, tag = "1")]
    pub number_of_joints: Option<i32>,
    #[prost(enumeration = "SafetyState", optional, tag = "2")]
    pub safety_state: Option<i32>,
    #[prost(enumeration = "DriveState", repeated, packed = "false", tag = "5")]
    pub drive_state: Vec<i32>,
    #[prost(enumeration = "OperationMode", optional, tag = "6")]
    pub operation_mode: Option<i32>,
    #[prost(enumeration = "ControlMode", optional, tag = "7")]
    pub control_mode: Option<i32>,
}

/// `JointValues`: 1 value (repeated double).
#[derive(Clone, PartialEq, prost::Message)]
pub struct JointValues {
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub value: Vec<f64>,
}

/// `CartesianVector`: 1 element (repeated double, 6).
#[derive(Clone, PartialEq, prost::Message)]
pub struct CartesianVector {
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub element: Vec<f64>,
}

/// `TimeStamp`: 1 sec, 2 nanosec (required).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct TimeStamp {
    #[prost(uint32, required, tag = "1")]
    pub sec: u32,
    #[prost(uint32, required, tag = "2")]
    pub nanosec: u32,
}

/// `Transformation`: 1 name (≤ 64), 2 matrix (SDK 1.x: 12 values, 3 × 4
/// row-major; SDK 2.5+: `element`, 7 values tx, ty, tz in mm, qw, qx, qy,
/// qz), 3 timestamp.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Transformation {
    #[prost(string, required, tag = "1")]
    pub name: String,
    #[prost(double, repeated, packed = "false", tag = "2")]
    pub matrix: Vec<f64>,
    #[prost(message, optional, tag = "3")]
    pub timestamp: Option<TimeStamp>,
}

/// `FriIOValue`: 1 name, 2 type, 3 direction (required), 4 digital value,
/// 5 analog value.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriIoValue {
    #[prost(string, required, tag = "1")]
    pub name: String,
    #[prost(enumeration = "FriIoType", required, tag = "2")]
    pub r#type: i32,
    #[prost(enumeration = "FriIoDirection", required, tag = "3")]
    pub direction: i32,
    #[prost(uint64, optional, tag = "4")]
    pub digital_value: Option<u64>,
    #[prost(double, optional, tag = "5")]
    pub analog_value: Option<f64>,
}

/// `RedundancyInformation` (SDK 2.5+): 1 strategy, 2 value.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct RedundancyInformation {
    #[prost(enumeration = "RedundancyStrategy", required, tag = "1")]
    pub strategy: i32,
    #[prost(double, required, tag = "2")]
    pub value: f64,
}

/// `MessageMonitorData`: 1 measured joint position, 2 measured torque,
/// 3 commanded joint position (1.x only), 4 commanded torque, 5 external
/// torque, 6 external force (2.7), 8 read IO (≤ 10), 9 measured Cartesian
/// pose (2.5+), 10 measured redundancy (2.5+), 15 timestamp.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageMonitorData {
    #[prost(message, optional, tag = "1")]
    pub measured_joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "2")]
    pub measured_torque: Option<JointValues>,
    #[prost(message, optional, tag = "3")]
    pub commanded_joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "4")]
    pub commanded_torque: Option<JointValues>,
    #[prost(message, optional, tag = "5")]
    pub external_torque: Option<JointValues>,
    #[prost(message, optional, tag = "6")]
    pub external_force: Option<CartesianVector>,
    #[prost(message, repeated, tag = "8")]
    pub read_io_request: Vec<FriIoValue>,
    #[prost(message, optional, tag = "9")]
    pub measured_cartesian_pose: Option<Transformation>,
    #[prost(message, optional, tag = "10")]
    pub measured_redundancy_information: Option<RedundancyInformation>,
    #[prost(message, optional, tag = "15")]
    pub timestamp: Option<TimeStamp>,
}

/// `MessageIpoData`: 1 joint position, 2 Cartesian pose (2.5+),
/// 3 redundancy (2.5+), 10 client command mode, 11 overlay type,
/// 12 tracking performance.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageIpoData {
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "2")]
    pub cartesian_pose: Option<Transformation>,
    #[prost(message, optional, tag = "3")]
    pub redundancy_information: Option<RedundancyInformation>,
    #[prost(enumeration = "ClientCommandMode", optional, tag = "10")]
    pub client_command_mode: Option<i32>,
    #[prost(enumeration = "OverlayType", optional, tag = "11")]
    pub overlay_type: Option<i32>,
    #[prost(double, optional, tag = "12")]
    pub tracking_performance: Option<f64>,
}

/// `MessageCommandData`: 1 joint position, 2 Cartesian wrench feed-forward,
/// 3 joint torque, 4 commanded transformations (≤ 5), 5 write IO (≤ 10),
/// 6 Cartesian pose (2.5+), 7 redundancy (2.5+).
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageCommandData {
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "2")]
    pub cartesian_wrench_feed_forward: Option<CartesianVector>,
    #[prost(message, optional, tag = "3")]
    pub joint_torque: Option<JointValues>,
    #[prost(message, repeated, tag = "4")]
    pub commanded_transformations: Vec<Transformation>,
    #[prost(message, repeated, tag = "5")]
    pub write_io_request: Vec<FriIoValue>,
    #[prost(message, optional, tag = "6")]
    pub cartesian_pose: Option<Transformation>,
    #[prost(message, optional, tag = "7")]
    pub redundancy_information: Option<RedundancyInformation>,
}

/// `Checksum`: 1 crc32.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Checksum {
    #[prost(int32, optional, tag = "1")]
    pub crc32: Option<i32>,
}

/// `MessageEndOf` (SDK 1.x): 1 message length, 2 checksum.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct MessageEndOf {
    #[prost(int32, optional, tag = "1")]
    pub message_length: Option<i32>,
    #[prost(message, optional, tag = "2")]
    pub message_checksum: Option<Checksum>,
}

/// `FRIMonitoringMessage`: 1 header (required), 2 robot info, 3 monitor
/// data, 4 connection info, 5 ipo data, 6 requested transformations (≤ 5),
/// 15 end of message (1.x).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriMonitoringMessage {
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    #[prost(message, optional, tag = "2")]
    pub robot_info: Option<RobotInfo>,
    #[prost(message, optional, tag = "3")]
    pub monitor_data: Option<MessageMonitorData>,
    #[prost(message, optional, tag = "4")]
    pub connection_info: Option<ConnectionInfo>,
    #[prost(message, optional, tag = "5")]
    pub ipo_data: Option<MessageIpoData>,
    #[prost(message, repeated, tag = "6")]
    pub requested_transformations: Vec<Transformation>,
    #[prost(message, optional, tag = "15")]
    pub end_of_message_data: Option<MessageEndOf>,
}

/// `FRICommandMessage`: 1 header (required), 2 command data, 15 end of
/// message (1.x).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriCommandMessage {
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    #[prost(message, optional, tag = "2")]
    pub command_data: Option<MessageCommandData>,
    #[prost(message, optional, tag = "15")]
    pub end_of_message_data: Option<MessageEndOf>,
}

/// Clearing a message for reuse while keeping the capacity of its vectors
/// (see the module docs).
pub trait Recycle {
    /// Clears every value; `Some` sub-messages stay `Some` with empty
    /// vectors, optional scalars become `None`.
    fn recycle(&mut self);
}

fn rc_jv(v: &mut Option<JointValues>) {
    if let Some(j) = v {
        j.value.clear();
    }
}

impl Recycle for FriMonitoringMessage {
    fn recycle(&mut self) {
        self.header = MessageHeader::default();
        if let Some(r) = &mut self.robot_info {
            r.number_of_joints = None;
            r.safety_state = None;
            r.drive_state.clear();
            r.operation_mode = None;
            r.control_mode = None;
        }
        if let Some(m) = &mut self.monitor_data {
            rc_jv(&mut m.measured_joint_position);
            rc_jv(&mut m.measured_torque);
            rc_jv(&mut m.commanded_joint_position);
            rc_jv(&mut m.commanded_torque);
            rc_jv(&mut m.external_torque);
            if let Some(f) = &mut m.external_force {
                f.element.clear();
            }
            m.read_io_request.clear();
            m.measured_cartesian_pose = None;
            m.measured_redundancy_information = None;
            m.timestamp = None;
        }
        self.connection_info = None;
        if let Some(i) = &mut self.ipo_data {
            rc_jv(&mut i.joint_position);
            i.cartesian_pose = None;
            i.redundancy_information = None;
            i.client_command_mode = None;
            i.overlay_type = None;
            i.tracking_performance = None;
        }
        self.requested_transformations.clear();
        self.end_of_message_data = None;
    }
}

impl Recycle for FriCommandMessage {
    fn recycle(&mut self) {
        self.header = MessageHeader::default();
        if let Some(c) = &mut self.command_data {
            rc_jv(&mut c.joint_position);
            if let Some(w) = &mut c.cartesian_wrench_feed_forward {
                w.element.clear();
            }
            rc_jv(&mut c.joint_torque);
            c.commanded_transformations.clear();
            c.write_io_request.clear();
            c.cartesian_pose = None;
            c.redundancy_information = None;
        }
        self.end_of_message_data = None;
    }
}

/// The values of an optional joint vector, empty when absent.
pub fn values(v: &Option<JointValues>) -> &[f64] {
    v.as_ref().map(|j| j.value.as_slice()).unwrap_or(&[])
}

/// The elements of an optional Cartesian vector, empty when absent.
pub fn elements(v: &Option<CartesianVector>) -> &[f64] {
    v.as_ref().map(|j| j.element.as_slice()).unwrap_or(&[])
}

/// Writes `vals` into the optional joint vector `slot` (present), reusing
/// its capacity.
pub fn set_values(slot: &mut Option<JointValues>, vals: &[f64]) {
    let j = slot.get_or_insert_with(JointValues::default);
    j.value.clear();
    j.value.extend_from_slice(vals);
}

/// Writes `vals` into the optional Cartesian vector `slot`.
pub fn set_elements(slot: &mut Option<CartesianVector>, vals: &[f64]) {
    let j = slot.get_or_insert_with(CartesianVector::default);
    j.element.clear();
    j.element.extend_from_slice(vals);
}
