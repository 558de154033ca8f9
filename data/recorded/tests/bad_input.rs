//! Every bad input of recording-format.md: one test each, asserting the
//! error names the file and the line or key.

use crate::common::*;

// ---- missing file or column ----------------------------------------------

#[test]
fn missing_manifest() {
    let d = Dir::base();
    d.rm("trial.toml");
    assert_at(&d.err(), "trial.toml", None, None, "missing file");
}

#[test]
fn missing_trial_directory() {
    let e = taskframe_data_recorded::read_trial(std::path::Path::new("/nonexistent/tr1"), "tr1")
        .unwrap_err();
    let e = data_err(e);
    assert_at(&e, "trial.toml", None, None, "does not exist");
}

#[test]
fn missing_motion_file() {
    let d = Dir::base();
    d.rm("motion.csv");
    assert_at(&d.err(), "motion.csv", None, None, "missing file");
}

#[test]
fn missing_force_file() {
    let d = Dir::base();
    d.rm("force.csv");
    assert_at(&d.err(), "force.csv", None, None, "missing file");
}

#[test]
fn missing_emg_file_with_emg_table() {
    let d = Dir::base();
    d.rm("emg.csv");
    assert_at(&d.err(), "emg.csv", None, None, "missing file");
}

#[test]
fn missing_column() {
    let d = Dir::base();
    d.put("motion.csv", "t,x,z\n0,0,0\n1,1,1\n");
    assert_at(
        &d.err(),
        "motion.csv",
        Some(1),
        Some("y"),
        "missing column `y`",
    );
    let d = Dir::base();
    d.put("force.csv", "time,fx,fy,fz\n0,0,0,0\n1,1,1,1\n");
    assert_at(
        &d.err(),
        "force.csv",
        Some(1),
        Some("t"),
        "missing column `t`",
    );
}

#[test]
fn missing_emg_time_column() {
    let d = Dir::base();
    d.put("emg.csv", "PM,LD\n0.1,0.2\n0.3,0.4\n");
    assert_at(
        &d.err(),
        "emg.csv",
        Some(1),
        Some("t"),
        "missing column `t`",
    );
}

// ---- cells that are not numbers ------------------------------------------

fn bad_cell(cell: &str, what: &str) {
    let d = Dir::base();
    d.put(
        "force.csv",
        &format!("t,fx,fy,fz\n0,0,0,-1\n0.5,0,{cell},-2\n1,0,0,-3\n"),
    );
    assert_at(&d.err(), "force.csv", Some(3), Some("fy"), what);
}

#[test]
fn nan_cell() {
    bad_cell("NaN", "`NaN` is not a finite number");
    bad_cell("nan", "`nan` is not a finite number");
}

#[test]
fn inf_cell() {
    bad_cell("inf", "`inf` is not a finite number");
    bad_cell("-Infinity", "not a finite number");
    bad_cell("1e400", "`1e400` is not a finite number");
}

#[test]
fn empty_cell() {
    bad_cell("", "empty cell in column `fy`");
    bad_cell("  ", "empty cell");
}

#[test]
fn text_cell() {
    bad_cell("abc", "`abc` is not a number");
    bad_cell("1.2.3", "`1.2.3` is not a number");
    bad_cell("0x10", "`0x10` is not a number");
}

#[test]
fn bad_time_cell() {
    let d = Dir::base();
    d.put("motion.csv", "t,x,y,z\n0,0,0,0\nnow,1,0,0\n1,4,0,0\n");
    assert_at(
        &d.err(),
        "motion.csv",
        Some(3),
        Some("t"),
        "`now` is not a number",
    );
}

// ---- rows with too few cells ---------------------------------------------

#[test]
fn row_with_too_few_cells() {
    let d = Dir::base();
    d.put(
        "motion.csv",
        "t,x,y,z\n0,0,0,0\n0.25,1,0,0\n0.5,2,0\n1,4,0,0\n",
    );
    assert_at(
        &d.err(),
        "motion.csv",
        Some(4),
        None,
        "3 cells, fewer than the header's 4",
    );
}

#[test]
fn row_with_too_many_cells() {
    let d = Dir::base();
    d.put("emg.csv", "t,PM,LD\n0,0.1,0.2\n0.5,0.3,0.4,9\n1,0.5,0.6\n");
    assert_at(
        &d.err(),
        "emg.csv",
        Some(3),
        None,
        "4 cells, more than the header's 3",
    );
}

#[test]
fn blank_line_inside_data() {
    let d = Dir::base();
    d.put("motion.csv", "t,x,y,z\n0,0,0,0\n\n0.5,2,0,0\n1,4,0,0\n");
    assert_at(&d.err(), "motion.csv", Some(3), None, "empty row");
}

// ---- time ----------------------------------------------------------------

#[test]
fn time_not_strictly_increasing() {
    let d = Dir::base();
    d.put(
        "force.csv",
        "t,fx,fy,fz\n0,0,0,-1\n0.5,0,0,-2\n0.5,0,0,-2\n1,0,0,-3\n",
    );
    assert_at(
        &d.err(),
        "force.csv",
        Some(4),
        Some("t"),
        "strictly increasing",
    );
    let d = Dir::base();
    d.put(
        "emg.csv",
        "t,PM,LD\n0,0.1,0.2\n0.5,0.3,0.4\n0.4,0.3,0.4\n1,0.5,0.6\n",
    );
    assert_at(
        &d.err(),
        "emg.csv",
        Some(4),
        Some("t"),
        "time 0.4 is not after",
    );
}

#[test]
fn fewer_than_two_samples() {
    let d = Dir::base();
    d.put("force.csv", "t,fx,fy,fz\n0,0,0,-1\n");
    assert_at(
        &d.err(),
        "force.csv",
        Some(2),
        Some("t"),
        "1 sample; a stream needs at least 2",
    );
    let d = Dir::base();
    d.put("motion.csv", "t,x,y,z\n");
    assert_at(&d.err(), "motion.csv", Some(1), Some("t"), "0 samples");
}

#[test]
fn empty_file() {
    let d = Dir::base();
    d.put("motion.csv", "");
    assert_at(&d.err(), "motion.csv", Some(1), None, "expected a header");
}

// ---- segments -------------------------------------------------------------

#[test]
fn segment_bound_outside_recording() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace(
            "[[0.1, 0.5], [0.5, 0.9]]",
            "[\n  [0.1, 0.5],\n  [0.5, 1.2],\n]",
        ),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(10),
        Some("segments.bounds[1]"),
        "outside the recording",
    );
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace("[[0.1, 0.5]", "[[-0.1, 0.5]"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[0]"),
        "outside the recording",
    );
}

#[test]
fn segment_bound_outside_common_span() {
    // EMG ends at 0.8 s: a bound up to 0.9 is outside what all streams cover.
    let d = Dir::base();
    d.put("emg.csv", "t,PM,LD\n0,0.1,0.2\n0.5,0.3,0.4\n0.8,0.5,0.6\n");
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[1]"),
        "[0, 0.8]",
    );
}

#[test]
fn segment_end_not_after_start() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("[0.5, 0.9]", "[0.5, 0.5]"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[1]"),
        "end must be greater than start",
    );
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("[0.5, 0.9]", "[0.9, 0.5]"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[1]"),
        "end must be greater",
    );
}

#[test]
fn segment_bound_not_finite_or_malformed() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("[0.5, 0.9]", "[nan, 0.9]"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[1]"),
        "finite",
    );
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace("[0.5, 0.9]", "[0.5, 0.7, 0.9]"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(8),
        Some("segments.bounds[1]"),
        "has 3 values",
    );
}

// ---- EMG ------------------------------------------------------------------

#[test]
fn emg_column_without_mvc() {
    let d = Dir::base();
    d.put(
        "emg.csv",
        "t,PM,LD,AD\n0,0.1,0.2,1\n0.5,0.3,0.4,1\n1,0.5,0.6,1\n",
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(5),
        Some("emg.mvc"),
        "`AD` has no MVC",
    );
}

#[test]
fn mvc_not_positive() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("LD = 0.25", "LD = 0.0"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(5),
        Some("emg.mvc.LD"),
        "expected a finite number > 0",
    );
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("PM = 0.5", "PM = -1"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(5),
        Some("emg.mvc.PM"),
        "MVC of `PM` is -1",
    );
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("PM = 0.5", "PM = nan"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(5),
        Some("emg.mvc.PM"),
        "finite",
    );
}

#[test]
fn mvc_for_unknown_column() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace("LD = 0.25", "LD = 0.25, XX = 1"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(5),
        Some("emg.mvc.XX"),
        "no such column",
    );
}

#[test]
fn unknown_emg_kind() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace("kind = \"raw\"", "kind = \"rectified\""),
    );
    assert_at(&d.err(), "trial.toml", Some(4), None, "rectified");
    let (_, msg) = d.err();
    assert!(msg.contains("raw") && msg.contains("envelope"), "{msg}");
    // It names the key and the value (issue #13).
    assert!(
        msg.contains("[emg] kind = \"rectified\" is unknown"),
        "{msg}"
    );
}

#[test]
fn emg_table_missing_with_emg_file() {
    let d = Dir::base();
    d.put("trial.toml", "name = \"x\"\n");
    assert_at(&d.err(), "trial.toml", None, Some("emg"), "no [emg] table");
}

#[test]
fn emg_table_without_kind() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("kind = \"raw\"\n", ""));
    let e = d.err();
    assert_at(&e, "trial.toml", Some(3), None, "kind");
}

// ---- manifest keys --------------------------------------------------------

#[test]
fn unknown_manifest_key() {
    let d = Dir::base();
    d.put("trial.toml", &format!("{MANIFEST}\n[segments2]\nx = 1\n"));
    assert_at(&d.err(), "trial.toml", Some(10), None, "segments2");
    let d = Dir::base();
    d.put(
        "trial.toml",
        &MANIFEST.replace("kind = \"raw\"", "kind = \"raw\"\nrate = 1000"),
    );
    assert_at(&d.err(), "trial.toml", Some(5), None, "rate");
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("name =", "title ="));
    assert_at(&d.err(), "trial.toml", Some(1), None, "title");
}

#[test]
fn manifest_syntax_error() {
    let d = Dir::base();
    d.put("trial.toml", "name = \"x\"\n[emg\n");
    assert_at(&d.err(), "trial.toml", Some(2), None, "");
}

#[test]
fn wrong_type_in_manifest() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("PM = 0.5", "PM = \"high\""));
    assert_at(&d.err(), "trial.toml", Some(5), None, "");
}

#[test]
fn manifest_not_utf8() {
    let d = Dir::base();
    std::fs::write(d.file("trial.toml"), b"name = \"\xff\"\n").unwrap();
    assert_at(&d.err(), "trial.toml", None, None, "not valid UTF-8");
}

#[test]
fn cell_not_utf8() {
    let d = Dir::base();
    std::fs::write(d.file("force.csv"), b"t,fx,fy,fz\n0,0,0,0\n1,\xff,0,0\n").unwrap();
    assert_at(
        &d.err(),
        "force.csv",
        Some(3),
        Some("fx"),
        "is not a number",
    );
}
