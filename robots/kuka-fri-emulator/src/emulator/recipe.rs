//! The emulator from a recipe (`taskframe fri-emulator RECIPE`): reading
//! `[robot]` and `[robot.emulator]`, choosing the Sunrise or the FRI 1.x
//! emulator, running it, and the one-line summary.

use super::*;

/// The Sunrise emulator runs an LBR iiwa / Med: a bundled LWR 4+ model
/// (the default of `sim-lwr`) is refused, naming it.
pub(super) fn check_sunrise_arm(sp: &LwrParams) -> Result<(), String> {
    if sp.urdf.is_some() {
        return Ok(());
    }
    let name = sp.model.as_deref().unwrap_or("lwr4+");
    let b = taskframe_robot_model::models::bundled_or_err(name)?;
    taskframe_robot_kuka_fri::model::check_family(b, taskframe_robot_model::Family::Sunrise)
        .map_err(|(_, m)| {
            format!("the emulated arm: {m} (set `model` of the simulation, e.g. \"iiwa14\")")
        })
}

/// A recipe read for the emulator: its text, table and build context.
struct RecipeFile {
    source: RecipeSource,
    table: toml::Table,
    ctx: BuildContext,
}

impl RecipeFile {
    fn read(recipe_path: &Path) -> Result<RecipeFile, Error> {
        let text = std::fs::read_to_string(recipe_path).map_err(|e| Error::io(recipe_path, e))?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            Error::Recipe(RecipeSource::new(recipe_path, text.as_str()).toml_error("", &e))
        })?;
        Ok(RecipeFile {
            source: RecipeSource::new(recipe_path, text.as_str()),
            table,
            ctx: BuildContext {
                recipe_dir: recipe_path
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default(),
                recipe_file: recipe_path.to_path_buf(),
            },
        })
    }

    fn params_at(&self, path: &[&str]) -> PluginParams {
        PluginParams {
            table_path: path.iter().map(|s| s.to_string()).collect(),
            source: Some(self.source.clone()),
            table: toml::Table::new(),
        }
    }

    fn robot_str(&self, key: &str) -> Option<&str> {
        self.table
            .get("robot")
            .and_then(|r| r.get(key))
            .and_then(|p| p.as_str())
    }

    /// `[robot.emulator.ft]`, parsed and checked.
    fn ft_params(&self) -> Result<crate::ft::FtParams, Error> {
        let fp = self.params_at(&["robot", "emulator", "ft"]);
        let f: crate::ft::FtParams = fp.parse()?;
        f.check().map_err(|(k, m)| Error::Recipe(fp.error(k, m)))?;
        Ok(f)
    }

    /// `[robot] plugin = "kuka-fri"` with `sdk = "fri1"`.
    fn is_fri1(&self) -> bool {
        self.robot_str("plugin") == Some("kuka-fri") && self.robot_str("sdk") == Some("fri1")
    }

    /// The simulation of `sim_params` with its period set to `period_ms`
    /// and the recipe's `[environment]`.
    fn sim(
        &self,
        sim_params: &PluginParams,
        mut sp: LwrParams,
        period_ms: u32,
    ) -> Result<SimLwr, Error> {
        sp.period_s = period_ms as f64 * 1e-3;
        let env = taskframe_robot_sim::common::environment_from_recipe(sim_params, &self.ctx)?;
        SimLwr::new(sp, env, &self.ctx).map_err(|(k, m)| Error::Recipe(sim_params.error(k, m)))
    }
}

/// The emulator a recipe selects, with its parameters and simulation.
// Built once per run and moved into the emulator: the size difference of
// the variants' parameters does not matter.
#[allow(clippy::large_enum_variant)]
pub enum RecipeEmulator {
    /// Sunrise FRI (`sdk = "1.15"` / `"2.7"`, or a `sim-lwr` recipe).
    Sunrise(EmulatorParams, SimLwr),
    /// LWR 4+ FRI 1.x (`[robot] plugin = "kuka-fri"`, `sdk = "fri1"`).
    Fri1(Fri1EmulatorParams, SimLwr),
}

/// Reads the emulator a recipe selects: FRI 1.x when `[robot] plugin =
/// "kuka-fri"` has `sdk = "fri1"` ([`fri1_emulator_from_recipe`]), else
/// the Sunrise emulator ([`emulator_from_recipe`]).
pub fn recipe_emulator(recipe_path: &Path) -> Result<RecipeEmulator, Error> {
    let rf = RecipeFile::read(recipe_path)?;
    if rf.is_fri1() {
        let (p, s) = fri1_from(&rf)?;
        Ok(RecipeEmulator::Fri1(p, s))
    } else {
        let (p, s) = sunrise_from(&rf)?;
        Ok(RecipeEmulator::Sunrise(p, s))
    }
}

/// Reads the Sunrise emulator's configuration from a recipe: with `[robot]
/// plugin = "kuka-fri"`, `[robot.emulator]` ([`EmulatorParams`]) and
/// `[robot.emulator.sim]` (`sim-lwr` parameters); with `plugin = "sim-lwr"`
/// (or no `[robot]`), the `[robot]` table is the simulation and the
/// emulator uses its defaults. The contact environment is the recipe's
/// `[environment]`. The send period is the simulation's `period_s`. A
/// recipe with `sdk = "fri1"` is an error here (see [`recipe_emulator`]).
pub fn emulator_from_recipe(recipe_path: &Path) -> Result<(EmulatorParams, SimLwr), Error> {
    let rf = RecipeFile::read(recipe_path)?;
    if rf.is_fri1() {
        return Err(Error::Recipe(rf.params_at(&["robot"]).error(
            "sdk",
            "this recipe selects the FRI 1.x emulator (sdk = \"fri1\"): use `recipe_emulator` / `run_recipe_emulator`",
        )));
    }
    sunrise_from(&rf)
}

fn sunrise_from(rf: &RecipeFile) -> Result<(EmulatorParams, SimLwr), Error> {
    let plugin = rf.robot_str("plugin").unwrap_or("sim-lwr").to_string();
    let (mut ep, sim_params) = match plugin.as_str() {
        "kuka-fri" => {
            let pp = rf.params_at(&["robot", "emulator"]);
            let mut ep: EmulatorParams = pp.parse()?;
            check_controller(&ep).map_err(|(k, m)| Error::Recipe(pp.error(k, m)))?;
            if ep.guide.is_some() {
                let gp = rf.params_at(&["robot", "emulator", "guide"]);
                let g: crate::guide::GuideParams = gp.parse()?;
                g.check().map_err(|(k, m)| Error::Recipe(gp.error(k, m)))?;
                ep.guide_params = Some(g);
            }
            if ep.ft.is_some() {
                ep.ft_params = Some(rf.ft_params()?);
            }
            (ep, rf.params_at(&["robot", "emulator", "sim"]))
        }
        "sim-lwr" => (EmulatorParams::default(), rf.params_at(&["robot"])),
        other => {
            return Err(Error::Recipe(rf.params_at(&["robot"]).error(
                "plugin",
                format!("the FRI emulator runs `kuka-fri` or `sim-lwr` recipes, not `{other}`"),
            )))
        }
    };
    let mut sp: LwrParams = sim_params.parse()?;
    if plugin == "kuka-fri" && sp.model.is_none() && sp.urdf.is_none() {
        // The emulated arm is the client's robot: `[robot] urdf` (with its
        // chain ends) or `model` (default iiwa14).
        if let Some(u) = rf.robot_str("urdf") {
            sp.urdf = Some(u.to_string());
            if let Some(b) = rf.robot_str("base_link") {
                sp.base_link = b.to_string();
            }
            if let Some(t) = rf.robot_str("tip_link") {
                sp.tip_link = t.to_string();
            }
        } else {
            let m =
                rf.robot_str("model")
                    .unwrap_or(taskframe_robot_kuka_fri::model::default_model(
                        taskframe_robot_model::Family::Sunrise,
                    ));
            sp.model = Some(m.to_string());
        }
    }
    check_sunrise_arm(&sp).map_err(|m| {
        let at = if plugin == "kuka-fri" && !sim_params_has(rf, "model") {
            rf.params_at(&["robot"])
        } else {
            sim_params.clone()
        };
        Error::Recipe(at.error("model", m))
    })?;
    if plugin == "sim-lwr" {
        let ms = (sp.period_s * 1e3).round();
        if (ms * 1e-3 - sp.period_s).abs() > 1e-9 || !(1.0..=100.0).contains(&ms) {
            return Err(Error::Recipe(sim_params.error(
                "period_s",
                "the FRI send period is a whole number of milliseconds, 1 to 100",
            )));
        }
        ep.send_period_ms = ms as u32;
    }
    let sim = rf.sim(&sim_params, sp, ep.send_period_ms)?;
    Ok((ep, sim))
}

/// Reads the FRI 1.x emulator's configuration from a recipe with `[robot]
/// plugin = "kuka-fri"`, `sdk = "fri1"`: `[robot.emulator]`
/// ([`Fri1EmulatorParams`]: `client`, `bind`, `period_ms`, `control`,
/// `pacing`, `answer_timeout_ms`, `quality_window`, `command_after`,
/// `max_cycles`), `[robot.emulator.faults]` ([`FaultParams`]) and
/// `[robot.emulator.sim]` (`sim-lwr` parameters; `period_s` is set to
/// `period_ms`). Without `client` the emulator sends to
/// `127.0.0.1:<[robot] port>` (the client of the same recipe; default
/// 30200). The contact environment is the recipe's `[environment]`.
/// Unknown keys and bad values are errors naming the file, line and key.
pub fn fri1_emulator_from_recipe(
    recipe_path: &Path,
) -> Result<(Fri1EmulatorParams, SimLwr), Error> {
    let rf = RecipeFile::read(recipe_path)?;
    if !rf.is_fri1() {
        return Err(Error::Recipe(rf.params_at(&["robot"]).error(
            "sdk",
            "the FRI 1.x emulator needs `plugin = \"kuka-fri\"` with `sdk = \"fri1\"`",
        )));
    }
    fri1_from(&rf)
}

fn fri1_from(rf: &RecipeFile) -> Result<(Fri1EmulatorParams, SimLwr), Error> {
    let at = ["robot", "emulator"];
    let pp = rf.params_at(&at);
    let mut ep: Fri1EmulatorParams = pp.parse()?;
    if ep.guide.is_some() {
        let gp = rf.params_at(&["robot", "emulator", "guide"]);
        let g: crate::guide::GuideParams = gp.parse()?;
        g.check().map_err(|(k, m)| Error::Recipe(gp.error(k, m)))?;
        ep.guide_params = Some(g);
    }
    if ep.ft.is_some() {
        ep.ft_params = Some(rf.ft_params()?);
    }
    let bad = |k: &str, m: String| Error::Recipe(pp.error(k, m));
    ep.faults.check().map_err(|(k, m)| {
        Error::Recipe(rf.params_at(&["robot", "emulator", "faults"]).error(k, m))
    })?;
    if !(1..=100).contains(&ep.period_ms) {
        return Err(bad("period_ms", "`period_ms` must be 1 to 100".into()));
    }
    if !(2..=100_000).contains(&ep.quality_window) {
        return Err(bad(
            "quality_window",
            "`quality_window` must be 2 to 100000".into(),
        ));
    }
    let has_client = rf
        .table
        .get("robot")
        .and_then(|r| r.get("emulator"))
        .and_then(|e| e.get("client"))
        .is_some();
    if !has_client {
        let port = rf
            .table
            .get("robot")
            .and_then(|r| r.get("port"))
            .and_then(|p| p.as_integer())
            .unwrap_or(taskframe_robot_kuka_fri::fri1_client::FRI1_PORT as i64);
        ep.client = format!("127.0.0.1:{port}");
    }
    if ep.client.parse::<SocketAddr>().is_err() {
        return Err(bad(
            "client",
            format!(
                "`client` must be an address such as \"127.0.0.1:49938\", not \"{}\"",
                ep.client
            ),
        ));
    }
    let sim_params = rf.params_at(&["robot", "emulator", "sim"]);
    let mut sp: LwrParams = sim_params.parse()?;
    if sp.model.is_none() && sp.urdf.is_none() {
        sp.model = rf.robot_str("model").map(str::to_string);
    }
    crate::fri1_emulator::check_fri1_arm(&sp).map_err(|m| {
        let at = if sim_params_has(rf, "model") {
            sim_params.clone()
        } else {
            rf.params_at(&["robot"])
        };
        Error::Recipe(at.error("model", m))
    })?;
    let sim = rf.sim(&sim_params, sp, ep.period_ms)?;
    Ok((ep, sim))
}

/// `[robot.emulator.sim]` has `key`.
fn sim_params_has(rf: &RecipeFile, key: &str) -> bool {
    rf.table
        .get("robot")
        .and_then(|r| r.get("emulator"))
        .and_then(|e| e.get("sim"))
        .and_then(|s| s.get(key))
        .is_some()
}

/// Options of an emulator run from a recipe (`taskframe fri-emulator`).
#[derive(Debug, Default)]
pub struct RunOptions<'a> {
    /// Stop after this much robot time, s (none: until `stop`).
    pub duration_s: Option<f64>,
    /// The client's address instead of the recipe's.
    pub client: Option<String>,
    /// The emulator's local address instead of the recipe's (port 0:
    /// ephemeral, for tests).
    pub bind: Option<String>,
    /// Set to end the run (Ctrl-C): the session is closed with IDLE.
    pub stop: Option<&'a AtomicBool>,
}

/// What an emulator run of [`run_recipe_emulator`] reports.
#[derive(Debug, Clone, PartialEq)]
pub enum EmulatorRun {
    /// The Sunrise emulator's report.
    Sunrise(EmulatorReport),
    /// The FRI 1.x emulator's report.
    Fri1(Fri1EmulatorReport),
}

impl EmulatorRun {
    /// One line for `taskframe fri-emulator`.
    pub fn summary(&self) -> String {
        match self {
            EmulatorRun::Sunrise(r) => {
                let i = &r.invalid;
                let mut line = format!(
                    "emulator: {} cycles, {} monitoring messages sent ({} lost by injection), {} answers ({} in time, {} bad), {} cycles commanding, {} drops to monitoring, {} invalid commands",
                    r.cycles, r.sent, r.injected_losses, r.answers, r.in_time, r.bad_answers, r.commanding_cycles, r.drops_to_monitoring, r.invalid_commands
                );
                if r.invalid_commands > 0 {
                    line += &format!(
                        " ({} joint positions, {} non-finite, {} torques, {} wrench, {} transformations, {} IO)",
                        i.joint_position, i.non_finite, i.torque, i.wrench, i.transformation, i.io
                    );
                }
                if let Some(n) = r.ft_records {
                    line += &format!(", {n} F/T records sent");
                }
                line += ", session closed (IDLE)";
                line
            }
            EmulatorRun::Fri1(r) => {
                let i = &r.invalid;
                let mut line = format!(
                    "FRI 1.x emulator: {} cycles, {} measurements sent ({} lost by injection), {} answers ({} in time, {} bad), {} cycles in command mode, {} drops to monitor mode, {} invalid commands",
                    r.cycles, r.sent, r.injected_losses, r.answers, r.in_time, r.bad_answers, r.commanding_cycles, r.drops_to_monitoring, r.invalid_commands
                );
                if r.invalid_commands > 0 {
                    line += &format!(
                        " ({} missing, {} non-finite, {} out of range, {} not in the strategy)",
                        i.missing, i.non_finite, i.out_of_range, i.not_in_strategy
                    );
                }
                if let Some(n) = r.ft_records {
                    line += &format!(", {n} F/T records sent");
                }
                if r.wire.closed {
                    line += ", closed (OFF)";
                }
                line
            }
        }
    }
}

/// Prints the emulated F/T sensor's address at start, one line on stdout
/// (flushed: a test reads it to point the recorder's `[robot.record.ft]
/// address` at it).
pub(crate) fn announce_ft(a: SocketAddr) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "F/T sensor (Net F/T RDT over UDP) on {a}");
    let _ = out.flush();
}

fn max_cycles(duration_s: Option<f64>, period_ms: u32) -> Result<Option<u64>, Error> {
    match duration_s {
        None => Ok(None),
        Some(d) if d.is_finite() && d > 0.0 => {
            Ok(Some((d / (period_ms as f64 * 1e-3)).round() as u64))
        }
        Some(_) => Err(EmulatorError::Duration.into()),
    }
}

/// Runs the emulator a recipe selects ([`recipe_emulator`]: Sunrise or
/// FRI 1.x) in this thread, for `duration_s` seconds of robot time if
/// given (else until the process ends or `max_cycles`), and returns its
/// report. This is what `taskframe fri-emulator RECIPE` calls.
pub fn run_recipe_emulator(
    recipe_path: &Path,
    duration_s: Option<f64>,
) -> Result<EmulatorRun, Error> {
    run_recipe_emulator_with(
        recipe_path,
        &RunOptions {
            duration_s,
            ..RunOptions::default()
        },
    )
}

/// [`run_recipe_emulator`] with the options of `taskframe fri-emulator`
/// (`--client`, `--bind`, Ctrl-C).
pub fn run_recipe_emulator_with(
    recipe_path: &Path,
    o: &RunOptions<'_>,
) -> Result<EmulatorRun, Error> {
    let never = AtomicBool::new(false);
    let stop = o.stop.unwrap_or(&never);
    let duration_s = o.duration_s;
    match recipe_emulator(recipe_path)? {
        RecipeEmulator::Sunrise(mut ep, sim) => {
            if let Some(c) = &o.client {
                ep.client = c.clone();
            }
            if let Some(b) = &o.bind {
                ep.bind = b.clone();
            }
            run_sunrise(ep, sim, duration_s, stop).map(EmulatorRun::Sunrise)
        }
        RecipeEmulator::Fri1(mut ep, sim) => {
            if let Some(c) = &o.client {
                ep.client = c.clone();
            }
            if let Some(b) = &o.bind {
                ep.bind = b.clone();
            }
            if let Some(m) = max_cycles(duration_s, ep.period_ms)? {
                ep.max_cycles = Some(m);
            }
            let mut e = Fri1Emulator::new(ep, sim).map_err(EmulatorError::Setup)?;
            if let Some(a) = e.ft_addr() {
                announce_ft(a);
            }
            let r = e.run(stop);
            match &r.error {
                Some(m) => Err(EmulatorError::Session(m.clone()).into()),
                None => Ok(EmulatorRun::Fri1(r)),
            }
        }
    }
}

/// Runs the Sunrise emulator of `recipe_path` (see [`emulator_from_recipe`];
/// a `sdk = "fri1"` recipe is an error here, [`run_recipe_emulator`] runs
/// both) in this thread, for `duration_s` seconds of robot time if given
/// (else until the process ends or `max_cycles`), and returns its report.
pub fn run_emulator(recipe_path: &Path, duration_s: Option<f64>) -> Result<EmulatorReport, Error> {
    let (ep, sim) = emulator_from_recipe(recipe_path)?;
    run_sunrise(ep, sim, duration_s, &AtomicBool::new(false))
}

fn run_sunrise(
    mut ep: EmulatorParams,
    sim: SimLwr,
    duration_s: Option<f64>,
    stop: &AtomicBool,
) -> Result<EmulatorReport, Error> {
    if let Some(m) = max_cycles(duration_s, ep.send_period_ms)? {
        ep.max_cycles = Some(m);
    }
    let mut e = Emulator::new(ep, sim).map_err(EmulatorError::Setup)?;
    if let Some(a) = e.ft_addr() {
        announce_ft(a);
    }
    let r = e.run(stop);
    match &r.error {
        Some(m) => Err(EmulatorError::Session(m.clone()).into()),
        None => Ok(r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error of `r` (the Ok side has no `Debug`).
    fn err<T>(r: Result<T, Error>) -> String {
        match r {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    fn recipe(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("r.toml");
        std::fs::write(&p, text).unwrap();
        (d, p)
    }

    #[test]
    fn max_cycles_is_the_duration_over_the_period() {
        assert_eq!(max_cycles(None, 1).unwrap(), None);
        assert_eq!(max_cycles(Some(2.0), 1).unwrap(), Some(2000));
        assert_eq!(max_cycles(Some(0.5), 4).unwrap(), Some(125));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = max_cycles(Some(bad), 1).unwrap_err();
            assert_eq!(
                e.to_string(),
                "fri-emulator: the duration must be a positive number of seconds"
            );
        }
    }

    #[test]
    fn sdk_fri1_selects_the_fri1_emulator_with_its_period() {
        let (_d, p) = recipe(
            "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\n\n[robot.emulator]\nperiod_ms = 2\n",
        );
        match recipe_emulator(&p).unwrap() {
            RecipeEmulator::Fri1(ep, sim) => {
                assert_eq!(ep.period_ms, 2);
                assert_eq!(sim.params().period_s, 0.002);
            }
            RecipeEmulator::Sunrise(..) => panic!("expected the FRI 1.x emulator"),
        }
        // The Sunrise-only entry point names the key that selects FRI 1.x.
        let e = err(emulator_from_recipe(&p));
        assert!(e.contains("sdk") && e.contains("FRI 1.x"), "{e}");
    }

    #[test]
    fn sunrise_runs_an_iiwa_and_refuses_the_lwr_and_unknown_keys() {
        let (_d, p) = recipe(
            "[robot]\nplugin = \"kuka-fri\"\n\n[robot.emulator]\nsend_period_ms = 2\n\n[robot.emulator.sim]\nmodel = \"iiwa7\"\n",
        );
        match recipe_emulator(&p).unwrap() {
            RecipeEmulator::Sunrise(ep, sim) => {
                assert_eq!(ep.send_period_ms, 2);
                assert_eq!(sim.params().period_s, 0.002);
            }
            RecipeEmulator::Fri1(..) => panic!("expected the Sunrise emulator"),
        }
        // The LWR 4+ is a KRC2 arm, not a Sunrise one: refused, naming the
        // simulation's `model`.
        let (_d, p) =
            recipe("[robot]\nplugin = \"kuka-fri\"\n\n[robot.emulator.sim]\nmodel = \"lwr4+\"\n");
        let e = err(recipe_emulator(&p));
        assert!(
            e.contains("robot.emulator.sim.model") && e.contains("iiwa14"),
            "{e}"
        );
        // FRI 1.x's key in a Sunrise table.
        let (_d, p) = recipe(
            "[robot]\nplugin = \"kuka-fri\"\n\n[robot.emulator]\nperiod_ms = 2\n\n[robot.emulator.sim]\nmodel = \"iiwa7\"\n",
        );
        let e = err(recipe_emulator(&p));
        assert!(e.contains("period_ms") && e.contains("r.toml"), "{e}");
    }

    #[test]
    fn the_summary_names_every_counter() {
        let r = EmulatorReport {
            cycles: 1000,
            sent: 999,
            injected_losses: 1,
            answers: 990,
            in_time: 980,
            bad_answers: 2,
            commanding_cycles: 900,
            drops_to_monitoring: 1,
            ft_records: Some(1000),
            ..EmulatorReport::default()
        };
        assert_eq!(
            EmulatorRun::Sunrise(r).summary(),
            "emulator: 1000 cycles, 999 monitoring messages sent (1 lost by injection), 990 answers (980 in time, 2 bad), 900 cycles commanding, 1 drops to monitoring, 0 invalid commands, 1000 F/T records sent, session closed (IDLE)"
        );
    }
}
