//! Bad URDFs and bad inputs give clear errors, never panics.

use taskframe_robot_model::{ModelError, RobotModel};

const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

fn robot(body: &str) -> String {
    format!(
        r#"<robot name="bad"><link name="base"/><link name="a">{LINK}</link><link name="b">{LINK}</link>{body}</robot>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn err(urdf: &str, base: &str, tip: &str) -> (ModelError, String) {
    let e = RobotModel::from_urdf_str(urdf, base, tip).unwrap_err();
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn missing_link_names_it_and_lists_the_known_ones() {
    let u = robot(&(joint("j1", "revolute", "base", "a") + &joint("j2", "revolute", "a", "b")));
    let (e, msg) = err(&u, "base", "flange");
    assert!(
        matches!(e, ModelError::MissingLink { role: "tip", .. }),
        "{e:?}"
    );
    assert!(
        msg.contains("`flange`") && msg.contains("base, a, b"),
        "{msg}"
    );
    let (e, _) = err(&u, "world", "b");
    assert!(matches!(e, ModelError::MissingLink { role: "base", .. }));
}

#[test]
fn joint_to_undefined_link() {
    let u = robot(&joint("j1", "revolute", "base", "ghost"));
    let (e, msg) = err(&u, "base", "a");
    assert!(matches!(e, ModelError::DanglingJoint { .. }), "{e:?}");
    assert!(msg.contains("`j1`") && msg.contains("`ghost`"), "{msg}");
}

#[test]
fn moving_branch_between_base_and_tip() {
    // base -j1-> a -j2-> b, and a second moving joint a -side-> c: the chain branches at a.
    let u = format!(
        r#"<robot name="bad"><link name="base"/><link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link><link name="d">{LINK}</link>{}{}{}{}</robot>"#,
        joint("j1", "revolute", "base", "a"),
        joint("j2", "revolute", "a", "b"),
        joint("side", "revolute", "a", "c"),
        joint("j3", "revolute", "b", "d"),
    );
    let (e, msg) = err(&u, "base", "d");
    assert!(matches!(e, ModelError::BranchingChain { .. }), "{e:?}");
    assert!(msg.contains("`a`") && msg.contains("`side`"), "{msg}");
    // A moving branch on the end body (like gripper fingers) is locked at 0 and its
    // mass merged, not an error.
    let u2 = format!(
        r#"<robot name="ok"><link name="base"/><link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{LINK}</link>{}{}{}</robot>"#,
        joint("j1", "revolute", "base", "a"),
        joint("j2", "revolute", "a", "b"),
        joint("finger", "prismatic", "b", "c"),
    );
    let m = RobotModel::from_urdf_str(&u2, "base", "b").unwrap();
    assert_eq!(m.dof(), 2);
    assert!((m.moving_mass() - 3.0).abs() < 1e-12, "finger mass merged");
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar"] {
        let u = robot(&(joint("j1", kind, "base", "a") + &joint("j2", "revolute", "a", "b")));
        let (e, msg) = err(&u, "base", "b");
        assert!(matches!(e, ModelError::UnsupportedJoint { .. }), "{e:?}");
        assert!(msg.contains("`j1`") && msg.contains(kind), "{msg}");
    }
}

#[test]
fn tip_not_below_base_and_not_a_tree() {
    let u = robot(&(joint("j1", "revolute", "base", "a") + &joint("j2", "revolute", "a", "b")));
    let (e, msg) = err(&u, "b", "base");
    assert!(matches!(e, ModelError::NoChain { .. }), "{e:?}");
    assert!(msg.contains("`base` is not a descendant of `b`"), "{msg}");
    let u = robot(&(joint("j1", "revolute", "base", "b") + &joint("j2", "revolute", "a", "b")));
    let (e, msg) = err(&u, "base", "b");
    assert!(matches!(e, ModelError::NotATree { .. }), "{e:?}");
    assert!(msg.contains("`b`"), "{msg}");
}

#[test]
fn bad_numbers_and_axis() {
    let u = robot(&joint("j1", "revolute", "base", "a"))
        .replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(matches!(err(&u, "base", "a").0, ModelError::BadAxis { .. }));
    let u = robot(&joint("j1", "revolute", "base", "a")).replacen(
        r#"<mass value="1"/>"#,
        r#"<mass value="-2"/>"#,
        1,
    );
    let (e, msg) = err(&u, "base", "a");
    assert!(
        matches!(e, ModelError::BadNumber { .. }) && msg.contains("`a`") && msg.contains("-2"),
        "{msg}"
    );
    let u = robot(&joint("j1", "revolute", "base", "a"))
        .replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#);
    assert!(matches!(
        err(&u, "base", "a").0,
        ModelError::BadNumber { .. }
    ));
    let u = robot(&joint("j1", "revolute", "base", "a")).replace(
        r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        "",
    );
    let (e, msg) = err(&u, "base", "a");
    assert!(
        matches!(e, ModelError::BadNumber { .. }) && msg.contains("`j1`") && msg.contains("<limit"),
        "{msg}"
    );
}

#[test]
fn not_xml_and_missing_file() {
    let (e, msg) = err("<robot name=", "a", "b");
    assert!(matches!(e, ModelError::Parse { .. }), "{e:?}");
    assert!(msg.contains("<string>"), "{msg}");
    let e = RobotModel::from_urdf_file("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(
        matches!(e, ModelError::Io { .. }) && e.to_string().contains("/nonexistent/robot.urdf")
    );
}

#[test]
fn bad_inputs_to_the_model() {
    let m = taskframe_robot_model::lwr4plus();
    let e = m.forward_kinematics(&[0.0; 6]).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::WrongLength {
                found: 6,
                expected: 7,
                ..
            }
        ),
        "{e}"
    );
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert!(matches!(
        m.mass_matrix(&q).unwrap_err(),
        ModelError::NonFinite { what: "q" }
    ));
    assert!(matches!(
        m.rnea(&[0.0; 7], &[0.0; 7], &[0.0; 3]).unwrap_err(),
        ModelError::WrongLength { what: "qdd", .. }
    ));
    let e = m.link_pose(&[0.0; 7], "nope").unwrap_err();
    assert!(matches!(e, ModelError::MissingLink { role: "target", .. }));
    assert!(
        e.to_string()
            .contains("the chain `lwr_base_link` -> `lwr_flange`"),
        "{e}"
    );
    assert!(e.to_string().contains("lwr_link_4"), "{e}");
    assert!(matches!(
        m.fixed::<6>().unwrap_err(),
        ModelError::DofMismatch {
            requested: 6,
            dof: 7
        }
    ));
    assert!(matches!(
        taskframe_robot_model::tools::tool("hammer").unwrap_err(),
        ModelError::UnknownTool { .. }
    ));
}
