//! The `taskframe` command line: a thin layer over `taskframe-core`.
//!
//! - `taskframe analyze RECIPE [--json]`: data → segmentation → derivation →
//!   stiffness; a table per axis, or exactly one JSON document on stdout;
//!   `--sweep NAME=START:STOP:STEP` re-runs the derivation over a threshold
//!   range ([`sweep`]).
//! - `taskframe simulate RECIPE --out DIR`: writes the recipe's trials (for
//!   example from the simulated demonstrator) in the recording format.
//! - `taskframe plugins [--markdown]`: every registered plugin by stage.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use taskframe_core::output::write_dir_atomically;
use taskframe_core::plugin::DataSource;
use taskframe_core::plugin::TrialFormat;
use taskframe_core::registry::{all_listings, Registry};
use taskframe_core::{pipeline, recording, report, Error, Recipe};
use taskframe_plugins as _;

use error::CliError;

mod error;
mod sweep;

#[derive(Parser)]
#[command(
    name = "taskframe",
    version,
    about = "Derive per-axis robot control strategies from human demonstrations"
)]
struct Cli {
    /// More log output on stderr (-v info, -vv debug); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// No progress bars or spinners.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run data → segmentation → derivation → stiffness and print the result.
    Analyze {
        /// The recipe (TOML).
        recipe: PathBuf,
        /// Print exactly one JSON document on stdout.
        #[arg(long)]
        json: bool,
        /// Write figures (PNG and SVG per axis), `report.json` and a
        /// self-contained `report.html` into this directory (replaced
        /// atomically).
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// Re-run the derivation for every value of one threshold and print
        /// the decision per axis: `NAME=START:STOP:STEP`, NAME one of f_th1,
        /// f_th2, w_th, q_th, s_th (e.g. `f_th1=0.5:5:0.1`); with `--plot`
        /// also `sweep_<NAME>.png`/`.svg`, with `--json` the sweep as JSON.
        #[arg(long, value_name = "NAME=START:STOP:STEP")]
        sweep: Option<String>,
    },
    /// The whole pipeline end to end: analyze, fit primitives, execute on the
    /// robot, and write report.json, timeseries.csv, figures and report.html.
    Run {
        /// The recipe (TOML).
        recipe: PathBuf,
        /// Output directory (default: the recipe's `[output] dir`, else
        /// `out/<recipe name>` next to the recipe); replaced atomically.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Write the recipe's trials in the recording format (one directory per trial).
    Simulate {
        /// The recipe (TOML).
        recipe: PathBuf,
        /// Output directory (replaced atomically).
        #[arg(long)]
        out: PathBuf,
    },
    /// Emulate a KUKA FRI controller (Sunrise FRI, or LWR 4+ FRI 1.x with
    /// `sdk = "fri1"`) with the simulated LWR of the recipe's
    /// [robot]/[environment], for a `kuka-fri` client.
    FriEmulator {
        /// The recipe (TOML); its `[robot]` table (`[robot.emulator]`,
        /// `.faults`, `.sim`) configures the emulator.
        recipe: PathBuf,
        /// Stop after this much robot time, s (default: until interrupted).
        /// At the end, and on Ctrl-C, the session is closed (IDLE).
        #[arg(long, value_name = "SECONDS")]
        duration_s: Option<f64>,
        /// The client's address (default: the recipe's, 127.0.0.1:<port>).
        #[arg(long, value_name = "HOST:PORT")]
        client: Option<String>,
        /// The emulator's local address (default: the controller's port,
        /// 0.0.0.0:30200, or 0.0.0.0:49938 for FRI 1.x; port 0 for tests).
        #[arg(long, value_name = "HOST:PORT")]
        bind: Option<String>,
    },
    /// Record demonstrations from the robot itself (kinesthetic teaching,
    /// docs/kinesthetic.md): connects like `run` with `[robot] plugin =
    /// "kuka-fri"` but only monitors (never commands motion), and writes one
    /// trial directory per demonstration plus a recipe.toml that analyses
    /// them.
    Record {
        /// The recipe (TOML): `[robot]` (kuka-fri, `[robot.record]`), the
        /// segmenter that finds the strokes (afo or dtw).
        recipe: PathBuf,
        /// Output directory: new or empty.
        #[arg(long)]
        out: PathBuf,
        /// Stop after this many demonstrations (default: `[robot.record]
        /// trials`, else until the controller ends the session or Ctrl-C).
        #[arg(long, value_name = "N")]
        trials: Option<usize>,
    },
    /// Convert one trial between recording formats (`taskframe plugins`,
    /// "format"): between a ROS 2 bag and the CSV recording format
    /// (docs/rosbag2.md), `--to csv` reads a trial whose trial.toml has a
    /// [bag] table, `--to bag` a CSV trial directory.
    Convert {
        /// The input trial directory (read by the format that recognises it).
        input: PathBuf,
        /// The output format: `csv` (the recording format) or `bag` (rosbag2).
        #[arg(long)]
        to: String,
        /// Output trial directory (replaced atomically).
        #[arg(long)]
        out: PathBuf,
    },
    /// List every registered plugin, by stage.
    Plugins {
        /// Print the plugin reference page in Markdown.
        #[arg(long)]
        markdown: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(cli.verbose);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `error: <e>`, then a `  caused by:` line per source down the
            // chain (docs/user-guide.md, "Error messages").
            for line in taskframe_core::error::chain_lines(&e) {
                eprintln!("{line}");
            }
            ExitCode::FAILURE
        }
    }
}

/// Logging to stderr with `tracing`: warnings by default, `-v` info, `-vv`
/// debug; `RUST_LOG` (e.g. `RUST_LOG=taskframe=debug`) overrides.
fn init_logging(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false)
        .try_init();
}

/// Runs the analysis of a recipe with its built stages, logging each
/// stage's time.
///
/// `raw_emg`: whether the trials in the result keep their raw EMG (`run`
/// hands the analysis on) or have it replaced by its activation in place
/// (`analyze` reads only the phase set, the segmentation and the motion
/// and force streams: the same output with one copy of the EMG less).
fn analyze_logged(
    recipe: &Recipe,
    stages: &pipeline::AnalysisStages,
    quiet: bool,
    raw_emg: pipeline::RawEmg,
) -> Result<pipeline::Analysis, Error> {
    let t = std::time::Instant::now();
    let sp = spinner(quiet, &format!("loading data (`{}`)", recipe.data.plugin));
    let loaded = stages.data.load_with_record();
    if let Some(sp) = sp {
        sp.finish_and_clear();
    }
    let (trials, preprocessing) = loaded?;
    let samples: usize = trials
        .iter()
        .map(|t| t.motion.len() + t.force.len() + t.emg.as_ref().map_or(0, |e| e.stream.len()))
        .sum();
    tracing::info!(
        trials = trials.len(),
        samples,
        ms = t.elapsed().as_secs_f64() * 1e3,
        "data `{}` loaded",
        recipe.data.plugin
    );
    let t = std::time::Instant::now();
    let analysis = pipeline::analyze_loaded_with(recipe, stages, trials, preprocessing, raw_emg)?;
    tracing::info!(
        segments = analysis.phase.segment_count(),
        ms = t.elapsed().as_secs_f64() * 1e3,
        "segmented (`{}`), normalised and derived (`{}`)",
        recipe.segmenter.plugin,
        recipe.derivation.plugin
    );
    Ok(analysis)
}

/// A spinner on stderr while `what` runs, when stderr is a terminal and not
/// `--quiet`.
fn spinner(quiet: bool, what: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal as _;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_message(what.to_string());
    b.enable_steady_tick(std::time::Duration::from_millis(120));
    Some(b)
}

fn run(cli: Cli) -> Result<(), Error> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Analyze {
            recipe,
            json,
            plot,
            sweep,
        } => {
            let sweep = sweep
                .map(|s| sweep::parse(&s))
                .transpose()
                .map_err(CliError::Sweep)?;
            let recipe = Recipe::load(&recipe)?;
            let stages = pipeline::AnalysisStages::build(&recipe)?;
            let analysis = analyze_logged(
                &recipe,
                &stages,
                quiet,
                pipeline::RawEmg::ReplaceByActivation,
            )?;
            if let Some(spec) = sweep {
                return sweep::output(&recipe, &analysis, spec, json, plot.as_deref());
            }
            if let Some(dir) = &plot {
                write_dir_atomically(dir, |tmp| {
                    let figs = taskframe_figures::analysis_figures(&analysis, tmp)?;
                    let doc = report::analysis_json(&analysis);
                    let p = tmp.join("report.json");
                    std::fs::write(
                        &p,
                        serde_json::to_string_pretty(&doc).expect("JSON values serialise"),
                    )
                    .map_err(|e| Error::io(&p, e))?;
                    let html =
                        taskframe_figures::html_report(&analysis, &recipe.source.text, &figs, "")?;
                    let p = tmp.join("report.html");
                    std::fs::write(&p, html).map_err(|e| Error::io(&p, e))
                })?;
                eprintln!("wrote figures and report.html to {}", dir.display());
            }
            if json {
                let doc = report::analysis_json(&analysis);
                println!(
                    "{}",
                    serde_json::to_string_pretty(&doc).expect("JSON values serialise")
                );
            } else {
                print!("{}", report::analysis_table(&analysis));
            }
            Ok(())
        }
        Command::Run { recipe, out } => run_recipe(&recipe, out, quiet),
        Command::Simulate { recipe, out } => {
            let recipe = Recipe::load(&recipe)?;
            let data = recipe.data.build::<dyn DataSource>(&recipe.context)?;
            let sp = spinner(quiet, &format!("simulating (`{}`)", recipe.data.plugin));
            // As a lab's files hold them, with the trial.toml tables that
            // read them back (`[frames]`, `[bias]` of `[data.realism]`).
            let recordings = data.recordings();
            if let Some(sp) = sp {
                sp.finish_and_clear();
            }
            let recordings = recordings?;
            let trials: Vec<&taskframe_core::Trial> = recordings.iter().map(|(t, _)| t).collect();
            write_dir_atomically(&out, |tmp| {
                for (t, extra) in &recordings {
                    let dir = tmp.join(&t.name);
                    recording::write_trial(&dir, t)?;
                    if !extra.is_empty() {
                        let p = dir.join("trial.toml");
                        let text = recording::manifest_toml(t) + extra;
                        std::fs::write(&p, text).map_err(|e| Error::io(&p, e))?;
                    }
                }
                let list: Vec<String> = trials.iter().map(|t| format!("{:?}", t.name)).collect();
                let mut recipe_text = format!(
                    "# Trials written by `taskframe simulate` from {}\nname = {:?}\n\n[data]\nplugin = \"recorded\"\ntrials = [{}]\n\n[segmenter]\nplugin = \"manual\"\n",
                    display_name(&recipe.source.path),
                    recipe.name,
                    list.join(", ")
                );
                if let Some(tf) = &recipe.task_frame {
                    recipe_text.push_str(&format!("\n[task_frame]\nplugin = {:?}\n", tf.plugin));
                }
                let p = tmp.join("recipe.toml");
                std::fs::write(&p, recipe_text).map_err(|e| Error::io(&p, e))
            })?;
            eprintln!("wrote {} trial(s) to {}", trials.len(), out.display());
            Ok(())
        }
        Command::Convert { input, to, out } => {
            let name = input
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "trial".into());
            // Both formats come from the registry: the binary names no
            // format crate.
            let writer = taskframe_core::registry::build_format(&to).map_err(|e| {
                CliError::UnknownFormat(
                    e.problems
                        .first()
                        .map(|p| p.message.clone())
                        .unwrap_or_default(),
                )
            })?;
            let others: Vec<&str> = Registry::<dyn TrialFormat>::get()
                .names()
                .into_iter()
                .filter(|n| *n != to)
                .collect();
            let mut reader = None;
            for n in &others {
                let f = taskframe_core::registry::build_format(n)?;
                if f.recognises(&input) {
                    reader = Some(f);
                    break;
                }
            }
            let Some(reader) = reader else {
                return Err(CliError::UnknownInput {
                    input,
                    to,
                    tried: others.join(", "),
                }
                .into());
            };
            let trial = reader.read(&input, &name)?;
            write_dir_atomically(&out, |tmp| writer.write(&trial, tmp))?;
            eprintln!("wrote {} ({})", out.display(), to);
            Ok(())
        }
        Command::FriEmulator {
            recipe,
            duration_s,
            client,
            bind,
        } => {
            // Ctrl-C ends the run: the emulator closes the session with a
            // message in IDLE (or FRI 1.x OFF) and prints its summary.
            static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
            let _ = ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst));
            let r = taskframe_robot_kuka_fri_emulator::emulator::run_recipe_emulator_with(
                &recipe,
                &taskframe_robot_kuka_fri_emulator::emulator::RunOptions {
                    duration_s,
                    client,
                    bind,
                    stop: Some(&STOP),
                },
            )?;
            println!("{}", r.summary());
            Ok(())
        }
        Command::Record {
            recipe,
            out,
            trials,
        } => {
            static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
            let _ = ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst));
            let keys = std::sync::Arc::new(std::sync::atomic::AtomicU32::new(0));
            let k2 = keys.clone();
            // Key presses (Enter) for `split = "key"`: counted off the cycle thread.
            let _ = std::thread::Builder::new()
                .name("record-keys".into())
                .spawn(move || {
                    let mut line = String::new();
                    while std::io::stdin().read_line(&mut line).is_ok_and(|n| n > 0) {
                        k2.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        line.clear();
                    }
                });
            let recorder = recorder_of(&recipe)?;
            let r = recorder.record(
                &recipe,
                &out,
                &taskframe_core::recorder::RecordOptions {
                    trials,
                    quiet,
                    stop: &STOP,
                    keys,
                },
            )?;
            print!("{}", r.text);
            match r.lost {
                Some(why) => Err(CliError::ConnectionLost(why).into()),
                None => Ok(()),
            }
        }
        Command::Plugins { markdown } => {
            let listings = all_listings();
            for l in &listings {
                if !l.duplicates.is_empty() {
                    return Err(CliError::DuplicatePlugins {
                        table: l.table.to_string(),
                        names: l.duplicates.join(", "),
                    }
                    .into());
                }
            }
            if markdown {
                print!("{}", plugins_markdown(&listings));
            } else {
                for l in &listings {
                    if l.table == taskframe_core::plugin::FORMAT_TABLE {
                        println!("format (taskframe convert --to)");
                    } else if l.table == taskframe_core::recorder::RECORDER_TABLE {
                        println!("recorder (taskframe record, by [robot] plugin)");
                    } else {
                        println!("[{}]", l.table);
                    }
                    for (name, summary, _) in &l.plugins {
                        println!("  {name:<26} {summary}");
                    }
                }
            }
            Ok(())
        }
    }
}

fn display_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The recorder of the recipe's robot plugin (`taskframe record`): a
/// recipe without `[robot]`, or with a robot that registers no recorder, is
/// an error naming the robots that have one.
fn recorder_of(path: &Path) -> Result<Box<dyn taskframe_core::recorder::Recorder>, Error> {
    use taskframe_core::recorder::Recorder;
    let recipe = Recipe::load(path)?;
    let reg = Registry::<dyn Recorder>::get();
    let names = reg
        .names()
        .iter()
        .map(|n| format!("plugin = {n:?}"))
        .collect::<Vec<_>>()
        .join(" or ");
    let Some(robot) = &recipe.robot else {
        return Err(CliError::NoRobot {
            recipe: path.to_path_buf(),
            names,
        }
        .into());
    };
    if !reg.names().contains(&robot.plugin.as_str()) {
        let mut e = robot.params.error(
            "plugin",
            format!(
                "`taskframe record` records from a robot with a recorder: [robot] {names}, not \"{}\"",
                robot.plugin
            ),
        );
        if let (Some(l), Some(p)) = (robot.line, e.problems.first_mut()) {
            p.location = p.location.clone().line(l);
        }
        return Err(Error::Recipe(e));
    }
    Ok(reg.build(&robot.plugin, &robot.params, &recipe.context)?)
}

fn plugins_markdown(listings: &[taskframe_core::registry::StageListing]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "# Plugin reference\n");
    let _ = writeln!(
        s,
        "Generated by `taskframe plugins --markdown`; a test keeps this page equal to the registry.\n"
    );
    for l in listings {
        if l.table == taskframe_core::plugin::FORMAT_TABLE {
            // Not a recipe table: the formats of `taskframe convert --to`.
            let _ = writeln!(s, "## `taskframe convert --to` formats\n");
        } else if l.table == taskframe_core::recorder::RECORDER_TABLE {
            // Not a recipe table: `taskframe record`, by `[robot] plugin`.
            let _ = writeln!(s, "## `taskframe record` recorders, by `[robot] plugin`\n");
        } else {
            let _ = writeln!(s, "## `[{}]`\n", l.table);
        }
        for (name, summary, params) in &l.plugins {
            let _ = writeln!(s, "### `{name}`\n\n{summary}\n");
            if params.is_empty() {
                let _ = writeln!(s, "No parameters.\n");
            } else {
                let _ = writeln!(s, "| key | type | default | meaning |\n|---|---|---|---|");
                let cell = |t: &str| t.replace('|', "\\|");
                for p in params.iter() {
                    let _ = writeln!(
                        s,
                        "| `{}` | {} | `{}` | {} |",
                        cell(p.name),
                        cell(p.ty),
                        cell(p.default),
                        cell(p.doc)
                    );
                }
                let _ = writeln!(s);
            }
        }
    }
    s
}

fn run_recipe(path: &Path, out: Option<PathBuf>, quiet: bool) -> Result<(), Error> {
    use std::io::IsTerminal as _;
    let recipe = Recipe::load(path)?;
    // Build every stage first, so a broken recipe does not start.
    let analysis_stages = pipeline::AnalysisStages::build(&recipe);
    let exec_stages = taskframe_exec::ExecutionStages::build(&recipe);
    let (analysis_stages, mut exec_stages) = match (analysis_stages, exec_stages) {
        (Ok(a), Ok(e)) => (a, e),
        (a, e) => {
            let errs = [a.err(), e.err()]
                .into_iter()
                .flatten()
                .filter_map(|e| match e {
                    Error::Recipe(r) => Some(r),
                    _ => None,
                });
            return Err(Error::Recipe(
                taskframe_core::recipe::merge_errors(errs).unwrap_or_else(|| {
                    taskframe_core::RecipeError::one(
                        taskframe_core::Location::file(path),
                        "the recipe could not be built",
                    )
                }),
            ));
        }
    };
    let analysis = analyze_logged(&recipe, &analysis_stages, quiet, pipeline::RawEmg::Keep)?;
    let duration = exec_stages.params.duration_s.unwrap_or(20.0);
    let show = !quiet && std::io::stderr().is_terminal() && duration > 2.0;
    let bar = if show {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} running {msg} [{bar:40}] {percent}% ({elapsed})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_message(recipe.name.clone());
        Some(b)
    } else {
        None
    };
    let mut progress = |f: f64| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    };
    let execution = taskframe_exec::execute(&analysis, &mut exec_stages, &mut progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let dir = out.unwrap_or_else(|| recipe.output_dir());
    write_dir_atomically(&dir, |tmp| {
        let mut doc = report::analysis_json(&analysis);
        doc["primitives"] =
            serde_json::to_value(&execution.primitives).expect("primitives serialise");
        doc["execution"] = taskframe_exec::execution_json(&execution);
        let p = tmp.join("report.json");
        std::fs::write(
            &p,
            serde_json::to_string_pretty(&doc).expect("JSON values serialise"),
        )
        .map_err(|e| Error::io(&p, e))?;
        let p = tmp.join("timeseries.csv");
        std::fs::write(&p, taskframe_exec::execution_csv(&execution))
            .map_err(|e| Error::io(&p, e))?;
        // The same samples for Foxglove / PlotJuggler (docs/user-guide.md).
        taskframe_run_mcap::write_run_mcap(&tmp.join("run.mcap"), &execution)?;
        let mut figs = taskframe_figures::analysis_figures(&analysis, tmp)?;
        figs.push(execution_figure(tmp, &recipe.name, &execution, &analysis)?);
        let extra = execution_html(&execution);
        let html = taskframe_figures::html_report(&analysis, &recipe.source.text, &figs, &extra)?;
        let p = tmp.join("report.html");
        std::fs::write(&p, html).map_err(|e| Error::io(&p, e))
    })?;
    print!("{}", report::analysis_table(&analysis));
    println!();
    println!("execution on {} ({} s):", execution.robot, duration);
    for (a, x) in &execution.axes {
        let mut parts = vec![format!("{:<13}", x.controller.as_str())];
        if let Some(r) = x.position_rmse {
            parts.push(format!("position RMSE {:.2} mm", r * 1e3));
        }
        if let Some(r) = x.force_rmse {
            parts.push(format!("force RMSE {r:.3} N"));
        }
        println!("  {:<4} {}", a.name(), parts.join("  "));
    }
    println!(
        "  stable: {}; {} event(s)",
        execution.stable,
        execution.events.len()
    );
    eprintln!("wrote {}", dir.display());
    // A safe stop or a robot fault fails the run (output kept for diagnosis).
    if let Some(why) = taskframe_exec::failure(&execution) {
        return Err(CliError::RunFailed(why.to_string()).into());
    }
    Ok(())
}

/// One execution panel: caption, y label, reference, measured, and the
/// measured series' name.
type ExecPanel = (String, String, Vec<f64>, Vec<f64>, &'static str);

fn execution_figure(
    dir: &Path,
    name: &str,
    e: &taskframe_exec::Execution,
    analysis: &pipeline::Analysis,
) -> Result<taskframe_figures::FigureFiles, Error> {
    use taskframe_core::strategy::ControllerKind;
    let t: Vec<f64> = e.samples.iter().map(|s| s.t).collect();
    let mut cols: Vec<ExecPanel> = Vec::new();
    let mut k_axes = Vec::new();
    for (a, d) in &analysis.strategy.axes {
        let i = a.index();
        // Sections within the period: the axis is position- and
        // force-controlled in turn (both panels; its force spans shaded).
        let controllers: &[ControllerKind] = if d.sections.is_empty() {
            std::slice::from_ref(&d.controller)
        } else {
            &[ControllerKind::Position, ControllerKind::Force]
        };
        for c in controllers {
            match c {
                ControllerKind::Position => {
                    cols.push((
                        format!("position {}", a.name()),
                        format!("{} (m)", a.motion()),
                        e.samples.iter().map(|s| s.x_ref[i]).collect(),
                        e.samples.iter().map(|s| s.x[i]).collect(),
                        "actual",
                    ));
                    k_axes.push(*a);
                }
                ControllerKind::Force | ControllerKind::ForceOffset => cols.push((
                    format!("force {}", a.force()),
                    format!("{} (N)", a.force()),
                    e.samples.iter().map(|s| s.f_ref[i]).collect(),
                    e.samples.iter().map(|s| s.f[i]).collect(),
                    "measured",
                )),
                ControllerKind::Free => {}
            }
        }
    }
    let ks: Vec<(String, Vec<f64>)> = k_axes
        .iter()
        .map(|a| {
            (
                format!("K_{}", a.name()),
                e.samples.iter().map(|s| s.k[a.index()]).collect(),
            )
        })
        .collect();
    let mut panels: Vec<taskframe_figures::Panel<'_>> = cols
        .iter()
        .map(|(cap, yl, r, m, mname)| taskframe_figures::Panel {
            caption: cap.clone(),
            ylabel: yl.clone(),
            series: vec![
                ("reference".into(), &t[..], &r[..]),
                (mname.to_string(), &t[..], &m[..]),
            ],
        })
        .collect();
    if !ks.is_empty() {
        panels.push(taskframe_figures::Panel {
            caption: "stiffness".into(),
            ylabel: "K (N/m)".into(),
            series: ks
                .iter()
                .map(|(n, v)| (n.clone(), &t[..], &v[..]))
                .collect(),
        });
    }
    let spans = section_spans(e);
    taskframe_figures::time_series_figure_with_spans(
        dir,
        "execution",
        &format!("{name}: execution on {}", e.robot),
        &panels,
        &spans,
    )
}

/// Sections within the period: the spans in which each sectioned axis was
/// force-controlled (shaded in the execution figure, ends = switch times).
fn section_spans(e: &taskframe_exec::Execution) -> Vec<taskframe_figures::Span> {
    use taskframe_exec::sections::SectionState;
    let mut out = Vec::new();
    for plan in &e.section_plans {
        let i = plan.axis.index();
        let label = format!("{}: force control (section)", plan.axis.name());
        let mut start = None;
        for s in &e.samples {
            match (start, s.section[i] == SectionState::Force) {
                (None, true) => start = Some(s.t),
                (Some(t0), false) => {
                    out.push(taskframe_figures::Span {
                        t0,
                        t1: s.t,
                        label: label.clone(),
                    });
                    start = None;
                }
                _ => {}
            }
        }
        if let (Some(t0), Some(last)) = (start, e.samples.last()) {
            out.push(taskframe_figures::Span {
                t0,
                t1: last.t,
                label,
            });
        }
    }
    out
}

fn execution_html(e: &taskframe_exec::Execution) -> String {
    use std::fmt::Write as _;
    let mut h = String::new();
    let _ = writeln!(h, "<h2>Execution on {}</h2>", e.robot);
    let _ = writeln!(
        h,
        "<p>stable: {}; contact at {}; execution from {:.3} s; metrics after {} s settling.</p>",
        e.stable,
        e.contact_at_s.map_or("-".into(), |t| format!("{t:.3} s")),
        e.execute_from_s,
        e.params.settling_s
    );
    let _ = writeln!(
        h,
        "<table><tr><th>axis</th><th>controller</th><th>position RMSE</th><th>force RMSE</th></tr>"
    );
    for (a, x) in &e.axes {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>",
            a.name(),
            x.controller.as_str(),
            x.position_rmse
                .map_or("-".into(), |r| format!("{:.3} mm", r * 1e3)),
            x.force_rmse.map_or("-".into(), |r| format!("{r:.3} N"))
        );
    }
    let _ = writeln!(h, "</table>");
    if !e.events.is_empty() {
        let _ = writeln!(h, "<ul>");
        for ev in &e.events {
            let _ = writeln!(
                h,
                "<li>{:.3} s: {}{}</li>",
                ev.t,
                ev.what,
                ev.detail
                    .as_deref()
                    .map_or(String::new(), |d| format!(" ({d})"))
            );
        }
        let _ = writeln!(h, "</ul>");
    }
    h
}
