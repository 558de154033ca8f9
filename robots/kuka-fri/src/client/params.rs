//! The `[robot]` table of `kuka-fri` ([`FriParams`], shared by the Sunrise
//! and FRI 1.x clients), its documentation and its checks.

use std::time::{Duration, Instant};

use serde::Deserialize;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::ParamDoc;
use taskframe_core::RecipeError;

/// What the client sends as the overlay in COMMANDING_ACTIVE.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum OverlayMode {
    /// Joint torque overlay (ClientCommandMode TORQUE).
    #[default]
    Torque,
    /// Cartesian wrench overlay (ClientCommandMode WRENCH).
    Wrench,
}

/// What to do after an outage (missed cycles or a drop to monitoring).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum OutagePolicy {
    /// Hold, then resume commanding after `recover_cycles` good cycles.
    #[default]
    Recover,
    /// Hold for the rest of the session and report a fault.
    Stop,
}

/// Parameters of `kuka-fri` (table `[robot]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FriParams {
    /// Local address to bind.
    pub bind: String,
    /// Local UDP port (the controller sends to it).
    pub port: u16,
    /// Wire format: `"1.15"` or `"2.7"`.
    pub sdk: String,
    /// Overlay: `torque` or `wrench`.
    pub overlay: OverlayMode,
    /// Expected send period of the controller, ms (checked on connect).
    pub send_period_ms: u32,
    /// Expected receive multiplier (checked on connect).
    pub receive_multiplier: u32,
    /// Longest wait for one monitoring message before counting missed
    /// cycles, ms.
    pub receive_timeout_ms: u32,
    /// Longest time without any valid message before the run fails, ms.
    pub connection_timeout_ms: u32,
    /// Longest wait in `start` for COMMANDING_ACTIVE, s.
    pub connect_timeout_s: f64,
    /// Consecutive missed cycles that engage the hold.
    pub max_missed: u32,
    /// After an outage: `recover` or `stop`.
    pub on_outage: OutagePolicy,
    /// Good cycles in COMMANDING_ACTIVE before resuming after an outage.
    pub recover_cycles: u32,
    /// Robot model (bundled, by name): `iiwa7`, `iiwa14` (default), `med7`,
    /// `med14` for Sunrise FRI; `lwr4+` (default) for `sdk = "fri1"`.
    pub model: Option<String>,
    /// URDF file of a 7-joint arm instead of `model` (relative to the
    /// recipe), with `base_link` and `tip_link`.
    pub urdf: Option<String>,
    /// Base link of the chain (with `urdf`).
    pub base_link: Option<String>,
    /// Tip (flange) link of the chain (with `urdf`).
    pub tip_link: Option<String>,
    /// Tool on the flange (model): `sponge`, `saw`, `drill` or `none`.
    pub tool: String,
    /// Task frame in the robot base frame: translation, m.
    pub task_frame_xyz: [f64; 3],
    /// Task frame in the robot base frame: roll, pitch, yaw, rad.
    pub task_frame_rpy: [f64; 3],
    /// Largest commanded force per axis, N (clamped).
    pub max_force_n: f64,
    /// Largest commanded moment per axis, N·m (clamped).
    pub max_moment_nm: f64,
    /// Execution duration, s (read by `taskframe run`).
    pub duration_s: f64,
    /// Real-time setup of the control thread at `start` (SCHED_FIFO
    /// priority, memory lock, CPU), see [`crate::realtime`].
    pub realtime: Option<crate::realtime::RealtimeParams>,
    /// Configuration of the controller emulator (`taskframe fri-emulator`;
    /// ignored by the client), see docs/fri.md.
    pub emulator: Option<toml::Table>,
    /// Configuration of `taskframe record` (`[robot.record]`, ignored by
    /// the client), see [`crate::record::RecordParams`].
    pub record: Option<toml::Table>,
}

impl Default for FriParams {
    fn default() -> Self {
        FriParams {
            bind: "0.0.0.0".into(),
            port: 30200,
            sdk: "1.15".into(),
            overlay: OverlayMode::Torque,
            send_period_ms: 1,
            receive_multiplier: 1,
            receive_timeout_ms: 20,
            connection_timeout_ms: 2000,
            connect_timeout_s: 30.0,
            max_missed: 10,
            on_outage: OutagePolicy::Recover,
            recover_cycles: 50,
            model: None,
            urdf: None,
            base_link: None,
            tip_link: None,
            tool: "sponge".into(),
            task_frame_xyz: [0.59, 0.0, 0.25],
            task_frame_rpy: [0.0, 0.0, 0.0],
            max_force_n: 150.0,
            max_moment_nm: 20.0,
            duration_s: 20.0,
            realtime: None,
            emulator: None,
            record: None,
        }
    }
}

/// Parameter documentation of `kuka-fri`.
pub const FRI_DOCS: &[ParamDoc] = &[
    ParamDoc { name: "bind", ty: "string", default: "\"0.0.0.0\"", doc: "local address to bind" },
    ParamDoc { name: "port", ty: "integer", default: "30200", doc: "local UDP port; the controller sends to it, the client answers to the sender (default 49938 with sdk = \"fri1\", the KRC2lr remote's port)" },
    ParamDoc { name: "sdk", ty: "string", default: "\"1.15\"", doc: "wire format: \"1.15\" (one message per datagram), \"2.7\" (length + message + CRC-32) or \"fri1\" (LWR 4+ FRI 1.x fixed structs, docs/fri.md)" },
    ParamDoc { name: "overlay", ty: "string", default: "\"torque\"", doc: "overlay on joint impedance: \"torque\" (τ + Jᵀ W) or \"wrench\" (W at the TCP)" },
    ParamDoc { name: "send_period_ms", ty: "integer", default: "1", doc: "expected controller send period, ms (1–100; checked on connect)" },
    ParamDoc { name: "receive_multiplier", ty: "integer", default: "1", doc: "answer every n-th monitoring message (checked on connect; must be 1 with sdk = \"fri1\")" },
    ParamDoc { name: "receive_timeout_ms", ty: "integer", default: "20", doc: "wait per slice for the next message before counting missed cycles, ms" },
    ParamDoc { name: "connection_timeout_ms", ty: "integer", default: "2000", doc: "time without any valid message before the run fails, ms" },
    ParamDoc { name: "connect_timeout_s", ty: "float", default: "30.0", doc: "longest wait in start for COMMANDING_ACTIVE, s" },
    ParamDoc { name: "max_missed", ty: "integer", default: "10", doc: "consecutive missed cycles that engage the safe hold" },
    ParamDoc { name: "on_outage", ty: "string", default: "\"recover\"", doc: "after an outage: \"recover\" (resume after recover_cycles good cycles) or \"stop\" (hold, fault)" },
    ParamDoc { name: "recover_cycles", ty: "integer", default: "50", doc: "good COMMANDING_ACTIVE cycles before resuming after an outage" },
    ParamDoc { name: "model", ty: "string", default: "\"iiwa14\" (\"lwr4+\" with sdk = \"fri1\")", doc: "robot model: iiwa7, iiwa14, med7, med14 (Sunrise FRI) or lwr4+ (FRI 1.x); the other family's models are refused" },
    ParamDoc { name: "urdf", ty: "string", default: "none", doc: "URDF of a 7-joint arm instead of `model` (relative to the recipe; with base_link, tip_link)" },
    ParamDoc { name: "base_link", ty: "string", default: "none", doc: "base link of the chain (with urdf)" },
    ParamDoc { name: "tip_link", ty: "string", default: "none", doc: "tip (flange) link of the chain (with urdf)" },
    ParamDoc { name: "tool", ty: "string", default: "\"sponge\"", doc: "tool of the client-side model: sponge, saw, drill or none" },
    ParamDoc { name: "task_frame_xyz", ty: "[float; 3]", default: "[0.59, 0.0, 0.25]", doc: "task frame in the base frame, m (as sim-lwr)" },
    ParamDoc { name: "task_frame_rpy", ty: "[float; 3]", default: "[0.0, 0.0, 0.0]", doc: "task frame roll, pitch, yaw, rad" },
    ParamDoc { name: "max_force_n", ty: "float", default: "150.0", doc: "commanded force limit per axis, N (clamped)" },
    ParamDoc { name: "max_moment_nm", ty: "float", default: "20.0", doc: "commanded moment limit per axis, N·m (clamped)" },
    ParamDoc { name: "duration_s", ty: "float", default: "20.0", doc: "execution duration, s (read by taskframe run)" },
    ParamDoc { name: "realtime", ty: "table", default: "none", doc: "{ priority = 1–99 (SCHED_FIFO), lock_memory = bool (mlockall), cpu = n (affinity) } for the control thread at start (Linux; an error when not permitted)" },
    ParamDoc { name: "emulator", ty: "table", default: "none", doc: "configuration of `taskframe fri-emulator` (ignored by the client; docs/fri.md)" },
    ParamDoc { name: "record", ty: "table", default: "none", doc: "configuration of `taskframe record` (kinesthetic teaching; ignored by the client; docs/kinesthetic.md)" },
];

/// `urdf` resolved against the recipe's directory.
pub(crate) fn resolve_urdf(p: &mut FriParams, ctx: &BuildContext) {
    if let Some(f) = &p.urdf {
        p.urdf = Some(ctx.resolve(f).display().to_string());
    }
}

/// `now + s` seconds; a negative, non-finite or overflowing `s` (the
/// library API does not run [`check_params`]) gives a day, never a panic.
pub(crate) fn deadline_after(s: f64) -> Instant {
    let now = Instant::now();
    Duration::try_from_secs_f64(s)
        .ok()
        .and_then(|d| now.checked_add(d))
        .unwrap_or_else(|| now + Duration::from_secs(86_400))
}

/// The checks of a `kuka-fri` `[robot]` table shared by the Sunrise and
/// FRI 1.x clients (`fri1`: `receive_multiplier` must be 1): each bad value
/// is an error naming its key and line.
pub(crate) fn check_params(
    p: &FriParams,
    params: &PluginParams,
    fri1: bool,
) -> Result<(), RecipeError> {
    if p.bind.parse::<std::net::IpAddr>().is_err() {
        return Err(params.error("bind", "`bind` must be an IP address such as \"0.0.0.0\""));
    }
    if p.send_period_ms == 0 || p.send_period_ms > 100 {
        return Err(params.error("send_period_ms", "`send_period_ms` must be 1 to 100"));
    }
    if fri1 && p.receive_multiplier != 1 {
        return Err(params.error(
            "receive_multiplier",
            "FRI 1.x (`sdk = \"fri1\"`) answers every measurement: `receive_multiplier` must be 1",
        ));
    }
    if p.receive_multiplier == 0 || p.receive_multiplier > 100 {
        return Err(params.error(
            "receive_multiplier",
            "`receive_multiplier` must be 1 to 100",
        ));
    }
    if p.receive_timeout_ms < p.send_period_ms {
        return Err(params.error(
            "receive_timeout_ms",
            "`receive_timeout_ms` must be at least `send_period_ms` (a timeout counts the periods it spans as missed)",
        ));
    }
    if p.connection_timeout_ms < p.receive_timeout_ms {
        return Err(params.error(
            "connection_timeout_ms",
            "`connection_timeout_ms` must be at least `receive_timeout_ms`",
        ));
    }
    if !(p.connect_timeout_s.is_finite()
        && p.connect_timeout_s > 0.0
        && p.connect_timeout_s <= 86_400.0)
    {
        return Err(params.error(
            "connect_timeout_s",
            "`connect_timeout_s` must be a positive number of seconds, at most 86400",
        ));
    }
    if p.max_missed == 0 {
        return Err(params.error("max_missed", "`max_missed` must be at least 1"));
    }
    if let Some(rt) = &p.realtime {
        rt.check().map_err(|(k, m)| params.error(k, m))?;
    }
    for (k, v) in [
        ("task_frame_xyz", p.task_frame_xyz),
        ("task_frame_rpy", p.task_frame_rpy),
    ] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(params.error(k, format!("`{k}` must be finite numbers")));
        }
    }
    for (k, v) in [
        ("max_force_n", p.max_force_n),
        ("max_moment_nm", p.max_moment_nm),
        ("duration_s", p.duration_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(params.error(k, format!("`{k}` must be a positive number")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskframe_core::params::RecipeSource;

    /// A `[robot]` table of `kuka-fri` with `body` on the lines after the
    /// header (line 1 `[robot]`, line 2 `plugin`, `body` from line 3).
    fn table(body: &str) -> PluginParams {
        PluginParams {
            table_path: vec!["robot".into()],
            source: Some(RecipeSource::new(
                "r.toml",
                format!("[robot]\nplugin = \"kuka-fri\"\n{body}\n"),
            )),
            table: toml::Table::new(),
        }
    }

    /// The key and line of the one problem `check_params` reports.
    fn problem(body: &str, fri1: bool) -> Option<(String, Option<usize>)> {
        let params = table(body);
        let p: FriParams = params.parse().expect("parses");
        check_params(&p, &params, fri1).err().map(|e| {
            let l = &e.problems[0].location;
            (l.key.clone().unwrap_or_default(), l.line)
        })
    }

    /// Facts §A: the client binds port 30200, answers every message
    /// (multiplier 1) of a 1 ms controller, SDK 1.15 framing.
    #[test]
    fn defaults_follow_the_protocol_facts() {
        let p: FriParams = table("").parse().expect("defaults parse");
        assert_eq!(p, FriParams::default());
        assert_eq!(p.port, 30200);
        assert_eq!(p.sdk, "1.15");
        assert_eq!(p.send_period_ms, 1);
        assert_eq!(p.receive_multiplier, 1);
        assert_eq!(p.overlay, OverlayMode::Torque);
        assert_eq!(p.on_outage, OutagePolicy::Recover);
        assert!(check_params(&p, &table(""), false).is_ok());
        assert!(check_params(&p, &table(""), true).is_ok());
        let p: FriParams = table("overlay = \"wrench\"\non_outage = \"stop\"")
            .parse()
            .expect("kebab-case values parse");
        assert_eq!(
            (p.overlay, p.on_outage),
            (OverlayMode::Wrench, OutagePolicy::Stop)
        );
    }

    /// Every key of the table is documented once, and nothing else.
    #[test]
    fn every_key_is_documented_once() {
        let keys = [
            "bind",
            "port",
            "sdk",
            "overlay",
            "send_period_ms",
            "receive_multiplier",
            "receive_timeout_ms",
            "connection_timeout_ms",
            "connect_timeout_s",
            "max_missed",
            "on_outage",
            "recover_cycles",
            "model",
            "urdf",
            "base_link",
            "tip_link",
            "tool",
            "task_frame_xyz",
            "task_frame_rpy",
            "max_force_n",
            "max_moment_nm",
            "duration_s",
            "realtime",
            "emulator",
            "record",
        ];
        let mut doc: Vec<&str> = FRI_DOCS.iter().map(|d| d.name).collect();
        doc.sort_unstable();
        let mut want = keys.to_vec();
        want.sort_unstable();
        assert_eq!(doc, want);
        // An unknown key is refused (deny_unknown_fields), with its line.
        let e = table("sned_period_ms = 2")
            .parse::<FriParams>()
            .unwrap_err();
        assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    }

    /// Each bad value names its key (`robot.<key>`) and its line.
    #[test]
    fn bad_values_name_key_and_line() {
        let cases: &[(&str, bool, &str)] = &[
            ("bind = \"localhost\"", false, "bind"),
            ("send_period_ms = 0", false, "send_period_ms"),
            ("send_period_ms = 101", false, "send_period_ms"),
            ("receive_multiplier = 0", false, "receive_multiplier"),
            ("receive_multiplier = 101", false, "receive_multiplier"),
            // FRI 1.x answers every measurement (facts §B).
            ("receive_multiplier = 2", true, "receive_multiplier"),
            (
                "send_period_ms = 10\nreceive_timeout_ms = 5",
                false,
                "receive_timeout_ms",
            ),
            (
                "receive_timeout_ms = 50\nconnection_timeout_ms = 40",
                false,
                "connection_timeout_ms",
            ),
            ("connect_timeout_s = 0.0", false, "connect_timeout_s"),
            ("connect_timeout_s = nan", false, "connect_timeout_s"),
            ("connect_timeout_s = 86401.0", false, "connect_timeout_s"),
            ("max_missed = 0", false, "max_missed"),
            ("task_frame_xyz = [0.0, inf, 0.0]", false, "task_frame_xyz"),
            ("task_frame_rpy = [nan, 0.0, 0.0]", false, "task_frame_rpy"),
            ("max_force_n = 0.0", false, "max_force_n"),
            ("max_moment_nm = -1.0", false, "max_moment_nm"),
            ("duration_s = inf", false, "duration_s"),
        ];
        for &(body, fri1, key) in cases {
            let line = 3 + body.lines().position(|l| l.starts_with(key)).unwrap_or(0);
            assert_eq!(
                problem(body, fri1),
                Some((format!("robot.{key}"), Some(line))),
                "{body}"
            );
        }
        // The same multiplier is fine for Sunrise FRI; bounds are inclusive.
        assert_eq!(problem("receive_multiplier = 2", false), None);
        assert_eq!(
            problem(
                "send_period_ms = 100\nreceive_timeout_ms = 100\nconnection_timeout_ms = 100",
                false
            ),
            None
        );
        assert_eq!(problem("connect_timeout_s = 86400.0", false), None);
    }

    /// `deadline_after` is `now + s`, and a day for anything it cannot
    /// add (never a panic).
    #[test]
    fn deadline_after_never_panics() {
        let day = Duration::from_secs(86_400);
        for s in [f64::NAN, -1.0, f64::INFINITY, 1e300] {
            let before = Instant::now();
            let d = deadline_after(s);
            let after = Instant::now();
            assert!(d >= before + day && d <= after + day, "{s}");
        }
        let before = Instant::now();
        let d = deadline_after(0.25);
        assert!(d >= before + Duration::from_millis(250));
        assert!(d <= Instant::now() + Duration::from_millis(250));
    }

    /// `urdf` is resolved against the recipe's directory.
    #[test]
    fn urdf_is_resolved_against_the_recipe() {
        let mut p = FriParams {
            urdf: Some("arm.urdf".into()),
            ..FriParams::default()
        };
        let ctx = BuildContext {
            recipe_dir: "/recipes/wipe".into(),
            recipe_file: "/recipes/wipe/r.toml".into(),
        };
        resolve_urdf(&mut p, &ctx);
        assert_eq!(p.urdf.as_deref(), Some("/recipes/wipe/arm.urdf"));
        let mut p = FriParams::default();
        resolve_urdf(&mut p, &ctx);
        assert_eq!(p.urdf, None);
    }
}
