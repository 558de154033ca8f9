//! taskframe-plugins: links every plugin crate into the binary, tests and
//! benches, so that their `inventory` registrations are kept.
//!
//! A crate nothing references is dropped by the linker and registers
//! nothing, even when it is a dependency; referencing a crate's `PLUGINS`
//! constant below keeps it linked. Add a line here when you add a plugin
//! crate.
#![forbid(unsafe_code)]

use taskframe_authority as _;
use taskframe_data_recorded as _;
use taskframe_data_rosbag2 as _;
use taskframe_data_simulated as _;
use taskframe_dmp as _;
use taskframe_dynamics as _;
use taskframe_friction as _;
use taskframe_hybrid as _;
use taskframe_robot_kuka_fri as _;
use taskframe_robot_sim as _;
use taskframe_segmenter_afo as _;
use taskframe_segmenter_dtw as _;
use taskframe_segmenter_manual as _;
use taskframe_task_frame as _;

/// Every plugin the linked crates declare, as `(stage table, name)`; a test
/// checks that each one is actually in the registry.
pub fn expected() -> Vec<(&'static str, &'static str)> {
    let mut v: Vec<(&'static str, &'static str)> = vec![("segmenter", "manual")];
    v.extend_from_slice(taskframe_data_recorded::PLUGINS);
    v.extend_from_slice(taskframe_data_simulated::PLUGINS);
    v.extend_from_slice(taskframe_task_frame::PLUGINS);
    v.extend_from_slice(taskframe_data_rosbag2::PLUGINS);
    v.extend_from_slice(taskframe_authority::PLUGINS);
    v.extend_from_slice(taskframe_dynamics::PLUGINS);
    v.extend_from_slice(taskframe_friction::PLUGINS);
    v.extend_from_slice(taskframe_segmenter_afo::PLUGINS);
    v.extend_from_slice(taskframe_segmenter_dtw::PLUGINS);
    v.extend_from_slice(taskframe_dmp::PLUGINS);
    v.extend_from_slice(taskframe_hybrid::PLUGINS);
    v.extend_from_slice(taskframe_robot_sim::PLUGINS);
    v.extend_from_slice(taskframe_robot_kuka_fri::PLUGINS);
    v
}
