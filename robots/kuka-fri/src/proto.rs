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
    /// `IDLE` = 0.
    Idle = 0,
    /// `MONITORING_WAIT` = 1.
    MonitoringWait = 1,
    /// `MONITORING_READY` = 2.
    MonitoringReady = 2,
    /// `COMMANDING_WAIT` = 3.
    CommandingWait = 3,
    /// `COMMANDING_ACTIVE` = 4.
    CommandingActive = 4,
}

/// `FRIConnectionQuality` (ConnectionInfo 2); `Good` or better allows
/// commanding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ConnectionQuality {
    /// `POOR` = 0.
    Poor = 0,
    /// `FAIR` = 1.
    Fair = 1,
    /// `GOOD` = 2.
    Good = 2,
    /// `EXCELLENT` = 3.
    Excellent = 3,
}

/// `SafetyState` (RobotInfo 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum SafetyState {
    /// `NORMAL_OPERATION` = 0.
    NormalOperation = 0,
    /// `SAFETY_STOP_LEVEL0` = 1.
    SafetyStopLevel0 = 1,
    /// `SAFETY_STOP_LEVEL1` = 2.
    SafetyStopLevel1 = 2,
    /// `SAFETY_STOP_LEVEL2` = 3.
    SafetyStopLevel2 = 3,
}

/// `DriveState` (RobotInfo 5, one per joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum DriveState {
    /// `OFF` = 0.
    Off = 0,
    /// `TRANSITIONING` = 1.
    Transitioning = 1,
    /// `ACTIVE` = 2.
    Active = 2,
}

/// `OperationMode` (RobotInfo 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum OperationMode {
    /// `TEST_MODE1` = 0.
    TestMode1 = 0,
    /// `TEST_MODE2` = 1.
    TestMode2 = 1,
    /// `AUTOMATIC_MODE` = 2.
    AutomaticMode = 2,
}

/// `ControlMode` (RobotInfo 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ControlMode {
    /// `POSITION` = 0.
    Position = 0,
    /// `CARTESIAN_IMPEDANCE` = 1.
    CartesianImpedance = 1,
    /// `JOINT_IMPEDANCE` = 2.
    JointImpedance = 2,
    /// `NO_CONTROLMODE` = 3.
    NoControlmode = 3,
}

/// `ClientCommandMode` (IpoData 10); SDK 2.5+ renames POSITION to
/// JOINT_POSITION and adds CARTESIAN_POSE 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ClientCommandMode {
    /// `NO_COMMAND_MODE` = 0.
    NoCommandMode = 0,
    /// `POSITION` = 1.
    Position = 1,
    /// `WRENCH` = 2.
    Wrench = 2,
    /// `TORQUE` = 3.
    Torque = 3,
    /// `CARTESIAN_POSE` = 4.
    CartesianPose = 4,
}

/// `OverlayType` (IpoData 11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum OverlayType {
    /// `NO_OVERLAY` = 0.
    NoOverlay = 0,
    /// `JOINT` = 1.
    Joint = 1,
    /// `CARTESIAN` = 2.
    Cartesian = 2,
}

/// `FRIIOType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum FriIoType {
    /// `BOOLEAN` = 0.
    Boolean = 0,
    /// `DIGITAL` = 1.
    Digital = 1,
    /// `ANALOG` = 2.
    Analog = 2,
}

/// `FRIIODirection`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum FriIoDirection {
    /// `INPUT` = 0.
    Input = 0,
    /// `OUTPUT` = 1.
    Output = 1,
}

/// `RedundancyStrategy` (SDK 2.5+): E1 0, NONE 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum RedundancyStrategy {
    /// `E1` = 0.
    E1 = 0,
    /// `NONE` = 4.
    None = 4,
}

/// `MessageHeader`: 1 identifier, 2 sequence counter, 3 reflected sequence
/// counter (all required).
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageHeader {
    /// Field 1, `messageIdentifier`.
    #[prost(uint32, required, tag = "1")]
    pub message_identifier: u32,
    /// Field 2, `sequenceCounter`.
    #[prost(uint32, required, tag = "2")]
    pub sequence_counter: u32,
    /// Field 3, `reflectedSequenceCounter`.
    #[prost(uint32, required, tag = "3")]
    pub reflected_sequence_counter: u32,
}

/// `ConnectionInfo`: 1 session state, 2 quality (required), 3 send period
/// (ms), 4 receive multiplier.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ConnectionInfo {
    /// Field 1, `sessionState`.
    #[prost(enumeration = "SessionState", required, tag = "1")]
    pub session_state: i32,
    /// Field 2, `quality`.
    #[prost(enumeration = "ConnectionQuality", required, tag = "2")]
    pub quality: i32,
    /// Field 3, `sendPeriod`.
    #[prost(uint32, optional, tag = "3")]
    pub send_period: Option<u32>,
    /// Field 4, `receiveMultiplier`.
    #[prost(uint32, optional, tag = "4")]
    pub receive_multiplier: Option<u32>,
}

/// `RobotInfo`: 1 joints, 2 safety state, 5 drive states (repeated),
/// 6 operation mode, 7 control mode.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotInfo {
    /// Field 1, `numberOfJoints`.
    #[prost(int32, optional, tag = "1")]
    pub number_of_joints: Option<i32>,
    /// Field 2, `safetyState`.
    #[prost(enumeration = "SafetyState", optional, tag = "2")]
    pub safety_state: Option<i32>,
    /// Field 5, `driveState`.
    #[prost(enumeration = "DriveState", repeated, packed = "false", tag = "5")]
    pub drive_state: Vec<i32>,
    /// Field 6, `operationMode`.
    #[prost(enumeration = "OperationMode", optional, tag = "6")]
    pub operation_mode: Option<i32>,
    /// Field 7, `controlMode`.
    #[prost(enumeration = "ControlMode", optional, tag = "7")]
    pub control_mode: Option<i32>,
}

/// `JointValues`: 1 value (repeated double).
#[derive(Clone, PartialEq, prost::Message)]
pub struct JointValues {
    /// Field 1, `value`.
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub value: Vec<f64>,
}

/// `CartesianVector`: 1 element (repeated double, 6).
#[derive(Clone, PartialEq, prost::Message)]
pub struct CartesianVector {
    /// Field 1, `element`.
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub element: Vec<f64>,
}

/// `TimeStamp`: 1 sec, 2 nanosec (required).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct TimeStamp {
    /// Field 1, `sec`.
    #[prost(uint32, required, tag = "1")]
    pub sec: u32,
    /// Field 2, `nanosec`.
    #[prost(uint32, required, tag = "2")]
    pub nanosec: u32,
}

/// `Transformation`: 1 name (≤ 64), 2 matrix (SDK 1.x: 12 values, 3 × 4
/// row-major; SDK 2.5+: `element`, 7 values tx, ty, tz in mm, qw, qx, qy,
/// qz), 3 timestamp.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Transformation {
    /// Field 1, `name`.
    #[prost(string, required, tag = "1")]
    pub name: String,
    /// Field 2, `matrix`.
    #[prost(double, repeated, packed = "false", tag = "2")]
    pub matrix: Vec<f64>,
    /// Field 3, `timestamp`.
    #[prost(message, optional, tag = "3")]
    pub timestamp: Option<TimeStamp>,
}

/// `FriIOValue`: 1 name, 2 type, 3 direction (required), 4 digital value,
/// 5 analog value.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriIoValue {
    /// Field 1, `name`.
    #[prost(string, required, tag = "1")]
    pub name: String,
    /// Field 2, `type`.
    #[prost(enumeration = "FriIoType", required, tag = "2")]
    pub r#type: i32,
    /// Field 3, `direction`.
    #[prost(enumeration = "FriIoDirection", required, tag = "3")]
    pub direction: i32,
    /// Field 4, `digitalValue`.
    #[prost(uint64, optional, tag = "4")]
    pub digital_value: Option<u64>,
    /// Field 5, `analogValue`.
    #[prost(double, optional, tag = "5")]
    pub analog_value: Option<f64>,
}

/// `RedundancyInformation` (SDK 2.5+): 1 strategy, 2 value.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct RedundancyInformation {
    /// Field 1, `strategy`.
    #[prost(enumeration = "RedundancyStrategy", required, tag = "1")]
    pub strategy: i32,
    /// Field 2, `value`.
    #[prost(double, required, tag = "2")]
    pub value: f64,
}

/// `MessageMonitorData`: 1 measured joint position, 2 measured torque,
/// 3 commanded joint position (1.x only), 4 commanded torque, 5 external
/// torque, 6 external force (2.7), 8 read IO (≤ 10), 9 measured Cartesian
/// pose (2.5+), 10 measured redundancy (2.5+), 15 timestamp.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageMonitorData {
    /// Field 1, `measuredJointPosition`.
    #[prost(message, optional, tag = "1")]
    pub measured_joint_position: Option<JointValues>,
    /// Field 2, `measuredTorque`.
    #[prost(message, optional, tag = "2")]
    pub measured_torque: Option<JointValues>,
    /// Field 3, `commandedJointPosition`.
    #[prost(message, optional, tag = "3")]
    pub commanded_joint_position: Option<JointValues>,
    /// Field 4, `commandedTorque`.
    #[prost(message, optional, tag = "4")]
    pub commanded_torque: Option<JointValues>,
    /// Field 5, `externalTorque`.
    #[prost(message, optional, tag = "5")]
    pub external_torque: Option<JointValues>,
    /// Field 6, `externalForce`.
    #[prost(message, optional, tag = "6")]
    pub external_force: Option<CartesianVector>,
    /// Field 8, `readIoRequest`.
    #[prost(message, repeated, tag = "8")]
    pub read_io_request: Vec<FriIoValue>,
    /// Field 9, `measuredCartesianPose`.
    #[prost(message, optional, tag = "9")]
    pub measured_cartesian_pose: Option<Transformation>,
    /// Field 10, `measuredRedundancyInformation`.
    #[prost(message, optional, tag = "10")]
    pub measured_redundancy_information: Option<RedundancyInformation>,
    /// Field 15, `timestamp`.
    #[prost(message, optional, tag = "15")]
    pub timestamp: Option<TimeStamp>,
}

/// `MessageIpoData`: 1 joint position, 2 Cartesian pose (2.5+),
/// 3 redundancy (2.5+), 10 client command mode, 11 overlay type,
/// 12 tracking performance.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageIpoData {
    /// Field 1, `jointPosition`.
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    /// Field 2, `cartesianPose`.
    #[prost(message, optional, tag = "2")]
    pub cartesian_pose: Option<Transformation>,
    /// Field 3, `redundancyInformation`.
    #[prost(message, optional, tag = "3")]
    pub redundancy_information: Option<RedundancyInformation>,
    /// Field 10, `clientCommandMode`.
    #[prost(enumeration = "ClientCommandMode", optional, tag = "10")]
    pub client_command_mode: Option<i32>,
    /// Field 11, `overlayType`.
    #[prost(enumeration = "OverlayType", optional, tag = "11")]
    pub overlay_type: Option<i32>,
    /// Field 12, `trackingPerformance`.
    #[prost(double, optional, tag = "12")]
    pub tracking_performance: Option<f64>,
}

/// `MessageCommandData`: 1 joint position, 2 Cartesian wrench feed-forward,
/// 3 joint torque, 4 commanded transformations (≤ 5), 5 write IO (≤ 10),
/// 6 Cartesian pose (2.5+), 7 redundancy (2.5+).
#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageCommandData {
    /// Field 1, `jointPosition`.
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    /// Field 2, `cartesianWrenchFeedForward`.
    #[prost(message, optional, tag = "2")]
    pub cartesian_wrench_feed_forward: Option<CartesianVector>,
    /// Field 3, `jointTorque`.
    #[prost(message, optional, tag = "3")]
    pub joint_torque: Option<JointValues>,
    /// Field 4, `commandedTransformations`.
    #[prost(message, repeated, tag = "4")]
    pub commanded_transformations: Vec<Transformation>,
    /// Field 5, `writeIoRequest`.
    #[prost(message, repeated, tag = "5")]
    pub write_io_request: Vec<FriIoValue>,
    /// Field 6, `cartesianPose`.
    #[prost(message, optional, tag = "6")]
    pub cartesian_pose: Option<Transformation>,
    /// Field 7, `redundancyInformation`.
    #[prost(message, optional, tag = "7")]
    pub redundancy_information: Option<RedundancyInformation>,
}

/// `Checksum`: 1 crc32.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Checksum {
    /// Field 1, `crc32`.
    #[prost(int32, optional, tag = "1")]
    pub crc32: Option<i32>,
}

/// `MessageEndOf` (SDK 1.x): 1 message length, 2 checksum.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct MessageEndOf {
    /// Field 1, `messageLength`.
    #[prost(int32, optional, tag = "1")]
    pub message_length: Option<i32>,
    /// Field 2, `messageChecksum`.
    #[prost(message, optional, tag = "2")]
    pub message_checksum: Option<Checksum>,
}

/// `FRIMonitoringMessage`: 1 header (required), 2 robot info, 3 monitor
/// data, 4 connection info, 5 ipo data, 6 requested transformations (≤ 5),
/// 15 end of message (1.x).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriMonitoringMessage {
    /// Field 1, `header`.
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    /// Field 2, `robotInfo`.
    #[prost(message, optional, tag = "2")]
    pub robot_info: Option<RobotInfo>,
    /// Field 3, `monitorData`.
    #[prost(message, optional, tag = "3")]
    pub monitor_data: Option<MessageMonitorData>,
    /// Field 4, `connectionInfo`.
    #[prost(message, optional, tag = "4")]
    pub connection_info: Option<ConnectionInfo>,
    /// Field 5, `ipoData`.
    #[prost(message, optional, tag = "5")]
    pub ipo_data: Option<MessageIpoData>,
    /// Field 6, `requestedTransformations`.
    #[prost(message, repeated, tag = "6")]
    pub requested_transformations: Vec<Transformation>,
    /// Field 15, `endOfMessageData`.
    #[prost(message, optional, tag = "15")]
    pub end_of_message_data: Option<MessageEndOf>,
}

/// `FRICommandMessage`: 1 header (required), 2 command data, 15 end of
/// message (1.x).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriCommandMessage {
    /// Field 1, `header`.
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    /// Field 2, `commandData`.
    #[prost(message, optional, tag = "2")]
    pub command_data: Option<MessageCommandData>,
    /// Field 15, `endOfMessageData`.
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
