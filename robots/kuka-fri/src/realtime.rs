//! Optional real-time setup of the control thread, `[robot] realtime =
//! { priority = 80, lock_memory = true, cpu = 1 }`: the thread that calls the
//! backend's `start` (the executor's control loop) gets the SCHED_FIFO
//! policy at `priority` (`thread-priority`, `pthread_setschedparam`), the
//! process's memory is locked (`mlockall(MCL_CURRENT | MCL_FUTURE)`, `nix`)
//! so that no page fault stalls a cycle, and the thread is pinned to CPU
//! `cpu` (`sched_setaffinity`, `nix`). Each is optional; one the system
//! does not permit (no `CAP_SYS_NICE` / `rtprio` limit, `RLIMIT_MEMLOCK`, a
//! CPU that does not exist) is an error naming it and what to change. Linux
//! only: elsewhere a `realtime` table is an error. Both crates wrap the
//! system calls in safe APIs: this crate keeps `#![forbid(unsafe_code)]`.

use serde::Deserialize;

/// `[robot] realtime`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeParams {
    /// SCHED_FIFO priority, 1–99 (none: the scheduling is left alone).
    #[serde(default)]
    pub priority: Option<u8>,
    /// Lock all current and future pages of the process in memory.
    #[serde(default)]
    pub lock_memory: bool,
    /// Pin the control thread to this CPU (0-based).
    #[serde(default)]
    pub cpu: Option<usize>,
}

impl RealtimeParams {
    /// Checks the values that need no system call: `(key, message)`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if let Some(p) = self.priority {
            if !(1..=99).contains(&p) {
                return Err((
                    "realtime",
                    format!("`realtime.priority` must be a SCHED_FIFO priority 1 to 99, not {p}"),
                ));
            }
        }
        if !cfg!(target_os = "linux") {
            return Err((
                "realtime",
                "`realtime` (SCHED_FIFO, mlockall, CPU affinity) is supported on Linux only".into(),
            ));
        }
        Ok(())
    }

    /// Applies the settings to the calling thread (and, for the memory
    /// lock, the process).
    #[cfg(target_os = "linux")]
    pub fn apply(&self) -> Result<(), String> {
        self.check().map_err(|(_, m)| m)?;
        if let Some(cpu) = self.cpu {
            let n = std::thread::available_parallelism().map_or(1, |n| n.get());
            let mut set = nix::sched::CpuSet::new();
            set.set(cpu).map_err(|e| {
                format!("`realtime.cpu` = {cpu}: not a CPU of this system ({n} CPUs): {e}")
            })?;
            nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set).map_err(|e| {
                format!("`realtime.cpu` = {cpu}: sched_setaffinity failed ({e}); this system has {n} CPUs")
            })?;
        }
        if self.lock_memory {
            use nix::sys::mman::{mlockall, MlockAllFlags};
            mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|e| {
                format!(
                    "`realtime.lock_memory`: mlockall failed ({e}); raise the memlock limit (ulimit -l unlimited, or `memlock` in /etc/security/limits.conf) or run with CAP_IPC_LOCK"
                )
            })?;
        }
        if let Some(p) = self.priority {
            use thread_priority::{
                set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
                ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
            };
            let value = ThreadPriorityValue::try_from(p)
                .map_err(|e| format!("`realtime.priority` = {p}: {e}"))?;
            set_thread_priority_and_policy(
                thread_native_id(),
                ThreadPriority::Crossplatform(value),
                ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
            )
            .map_err(|e| {
                format!(
                    "`realtime.priority` = {p}: SCHED_FIFO not permitted ({e:?}); run as root, grant CAP_SYS_NICE, or allow it with `rtprio` in /etc/security/limits.conf (containers: --cap-add SYS_NICE)"
                )
            })?;
        }
        Ok(())
    }

    /// Not supported off Linux.
    #[cfg(not(target_os = "linux"))]
    pub fn apply(&self) -> Result<(), String> {
        self.check().map_err(|(_, m)| m)
    }
}
