//! Imitators from URDF (imitgym-robot): the DB humanoid's round trip MJCF → URDF → MJCF, the
//! test robots compiled in the imitgym world and holding their rest posture, and a hand link
//! that does not exist answered by an error naming the links there are (the malformed URDFs
//! are in the bad-input corpus, `tests/bad_inputs/urdf/`).

use std::path::{Path, PathBuf};

use imitgym_robot::{Geometry, HandSpec, Imitator, ImitatorOptions, MeshContent, RobotError};
use imitgym_sim::{Hand, Scene, Simulation, hold_rest};
use imitgym_tests::{fixtures, hand, uniform};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn db_from_urdf() -> Imitator {
    let options = ImitatorOptions {
        hands: vec![HandSpec::at("r_hand_tip"), HandSpec::at("l_hand_tip")],
        ..Default::default()
    };
    Imitator::from_file(root().join("mjcf/db_humanoid.urdf"), &options).unwrap()
}

fn arm7() -> Imitator {
    let options = ImitatorOptions {
        hands: vec![hand("tool", [0.0, 0.0, 0.08])],
        ..Default::default()
    };
    Imitator::from_file(fixtures().join("robots/arm7.urdf"), &options).unwrap()
}

fn torso2() -> Imitator {
    let options = ImitatorOptions {
        hands: vec![
            hand("right_palm", [0.0, 0.0, -0.1]),
            hand("left_palm", [0.0, 0.0, -0.1]),
        ],
        packages: vec![fixtures()],
        ..Default::default()
    };
    Imitator::from_file(fixtures().join("robots/torso2.urdf"), &options).unwrap()
}

#[test]
fn db_humanoid_round_trip_keeps_names_ranges_and_hand_kinematics() {
    let imported = db_from_urdf();
    assert!(imported.warnings().is_empty(), "{:?}", imported.warnings());
    let builtin = Scene::builtin().unwrap();
    // The imitgym layout resolves on the imported robot: the same 30 SL hinges with motors
    // of the same names, the hand and shoulder sites, the arms' contact geoms.
    let scene = Scene::with_robot(imported.mjcf()).unwrap();
    let (a, b) = (builtin.layout(), scene.layout());
    for (ja, jb) in a.joints.iter().zip(&b.joints) {
        assert_eq!(ja.name, jb.name);
        assert_eq!(ja.range, jb.range, "{}", ja.name);
        assert_eq!(ja.torque_limit, jb.torque_limit, "{}", ja.name);
    }
    assert_eq!(a.hand_geoms[0].len(), b.hand_geoms[0].len());
    let mut sa = Simulation::new(&builtin);
    let mut sb = Simulation::new(&scene);
    let mut state = 7;
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let q: Vec<f64> = a
            .joints
            .iter()
            .map(|j| j.range[0] + (j.range[1] - j.range[0]) * uniform(&mut state))
            .collect();
        sa.set_joint_positions(&q).unwrap();
        sb.set_joint_positions(&q).unwrap();
        for h in Hand::BOTH {
            for (pa, pb) in [
                (sa.hand_position(h).unwrap(), sb.hand_position(h).unwrap()),
                (
                    sa.shoulder_position(h).unwrap(),
                    sb.shoulder_position(h).unwrap(),
                ),
            ] {
                let d = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
                worst = worst.max(d);
            }
        }
    }
    assert!(worst < 1e-6, "hand or shoulder sites differ by {worst} m");
}

#[test]
fn test_robots_compile_in_the_world_and_hold_their_rest_posture() {
    for (name, robot) in [
        ("db", db_from_urdf()),
        ("arm7", arm7()),
        ("torso2", torso2()),
    ] {
        let report = hold_rest(robot.mjcf(), 5.0).unwrap();
        assert!(!report.diverged, "{name} diverged");
        assert_eq!(report.joints.len(), robot.actuated_joints().len(), "{name}");
        for (j, e) in report.joints.iter().zip(&report.max_error) {
            assert!(
                *e < 0.01,
                "{name}: joint {} strays {e} from its rest",
                j.name
            );
        }
    }
    // The check can fail: with the rest posture bent, a 0.5 N m shoulder cannot hold the arm.
    let weak = arm7()
        .mjcf()
        .replace(
            r#"joint="joint2" gear="1" ctrllimited="true" ctrlrange="-80 80""#,
            r#"joint="joint2" gear="1" ctrllimited="true" ctrlrange="-0.5 0.5""#,
        )
        .replace(
            r#"name="joint2" type="hinge" axis="0 1 0" range="-1.7 1.7""#,
            r#"name="joint2" type="hinge" axis="0 1 0" range="0.8 1.7""#,
        );
    let report = hold_rest(&weak, 5.0).unwrap();
    assert!(report.max_error[1] > 0.01, "{:?}", report.max_error);
}

#[test]
fn test_robots_chains_mimics_and_replaced_meshes() {
    let arm = arm7();
    let joints: Vec<String> = (1..=7).map(|k| format!("joint{k}")).collect();
    assert_eq!(arm.hands()[0].joints, joints);
    assert_eq!(arm.hands()[0].site, "r_hand");
    let torso = torso2();
    let right = &torso.hands()[0].joints;
    assert_eq!(right.first().map(String::as_str), Some("torso_lift"));
    assert_eq!(right.last().map(String::as_str), Some("right_wrist"));
    assert!(!right.iter().any(|j| j.contains("finger")));
    // The mimic fingers: the second has no motor, and follows the first.
    assert!(
        !torso
            .actuated_joints()
            .iter()
            .any(|j| j.name == "right_finger_b")
    );
    assert!(torso.mjcf().contains(
        r#"<joint name="mimic_right_finger_b" joint1="right_finger_b" joint2="right_finger_a""#
    ));
    // The COLLADA chest cover, converted: a .msh in metres (the file is in centimetres, its
    // node moved 1 cm up by a matrix) drawn in the material's colour.
    assert!(torso.warnings().is_empty(), "{:?}", torso.warnings());
    let chest = torso.model().link("chest").unwrap();
    let Geometry::Mesh { file, .. } = &chest.visuals[0].geometry else {
        panic!("{:?}", chest.visuals)
    };
    let MeshContent::Parts { parts, triangles } = &file.content else {
        panic!("{:?}", file.content)
    };
    assert_eq!((parts.len(), *triangles), (1, 12));
    assert_eq!(parts[0].rgba, Some([0.2, 0.3, 0.8, 1.0]));
    let msh = std::fs::read(&parts[0].path).unwrap();
    let int = |k: usize| i32::from_le_bytes(msh[4 * k..4 * k + 4].try_into().unwrap()) as usize;
    let float = |k: usize| f32::from_le_bytes(msh[16 + 4 * k..20 + 4 * k].try_into().unwrap());
    assert_eq!(int(3), 12, "12 faces");
    let mut lo = [f32::MAX; 3];
    let mut hi = [f32::MIN; 3];
    for v in 0..int(0) {
        for a in 0..3 {
            lo[a] = lo[a].min(float(3 * v + a));
            hi[a] = hi[a].max(float(3 * v + a));
        }
    }
    for (a, (l, h)) in [(-0.1, 0.1), (-0.18, 0.18), (-0.19, 0.21)]
        .into_iter()
        .enumerate()
    {
        assert!(
            (lo[a] - l).abs() < 1e-6 && (hi[a] - h).abs() < 1e-6,
            "{lo:?} {hi:?}"
        );
    }
    let path = parts[0].path.display().to_string();
    assert!(torso.mjcf().contains(&format!("file=\"{path}\"")));
    assert!(torso.mjcf().contains("rgba=\"0.2 0.3 0.8 1\""));
    // Continuous joints are unlimited hinges; the lift is a slide.
    assert!(
        torso
            .mjcf()
            .contains(r#"<joint name="head_pan" type="hinge" axis="0 0 1""#)
    );
    assert!(
        torso
            .mjcf()
            .contains(r#"<joint name="torso_lift" type="slide""#)
    );
}

/// The malformed URDFs of `tests/bad_inputs/urdf/` are run by the bad-input corpus tests
/// (`tests/tests/bad_inputs.rs`); a hand link that does not exist is not a file of its own.
#[test]
fn an_unknown_hand_link_names_the_links_there_are() {
    let options = ImitatorOptions {
        hands: vec![HandSpec::at("gripper")],
        ..Default::default()
    };
    match Imitator::from_file(fixtures().join("robots/arm7.urdf"), &options) {
        Err(e @ RobotError::UnknownHandLink { .. }) => {
            assert!(
                e.to_string().contains("gripper") && e.to_string().contains("tool"),
                "{e}"
            )
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_checked_in_db_humanoid_files_are_what_the_generator_writes() {
    let dir = tempfile::tempdir().unwrap();
    let status = std::process::Command::new("python3")
        .arg(root().join("mjcf/generate_db_humanoid.py"))
        .arg(dir.path())
        .output()
        .expect("python3 runs the generator");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    for file in ["db_humanoid.xml", "db_humanoid.urdf"] {
        let fresh = std::fs::read_to_string(dir.path().join(file)).unwrap();
        let checked_in = std::fs::read_to_string(root().join("mjcf").join(file)).unwrap();
        assert!(
            fresh == checked_in,
            "mjcf/{file} is not what mjcf/generate_db_humanoid.py writes: run it and commit"
        );
    }
}

/// The one-armed arm with its hand point `offset` from its tool link, mounted at `xyz`.
fn arm7_at(offset: [f64; 3], xyz: [f64; 3]) -> Scene {
    let options = ImitatorOptions {
        hands: vec![hand("tool", offset)],
        base: imitgym_robot::Pose { xyz, rpy: [0.0; 3] },
        ..Default::default()
    };
    let arm = Imitator::from_file(fixtures().join("robots/arm7.urdf"), &options).unwrap();
    Scene::imitator(arm.mjcf()).unwrap()
}

/// A base welded to the world never collides with the table (MuJoCo skips pairs of static
/// bodies), so a robot mounted with its stand through the table top is seen by the boxes
/// around their geoms: the arm's stand (16 cm square, 1.1 m tall) at the table's middle is in
/// it, beside the table's front edge (15 cm in front of the origin) it is not.
#[test]
fn a_base_standing_in_the_table_is_seen() {
    let inside = Simulation::new(&arm7_at([0.0, 0.0, 0.08], [0.45, 0.0, 0.0]));
    assert!(inside.mounted_into_table());
    assert_eq!(inside.table_contacts(), 0, "static bodies do not collide");
    let beside = Simulation::new(&arm7_at([0.0, 0.0, 0.08], [0.0, 0.0, 0.0]));
    assert!(!beside.mounted_into_table());
    // Under the table top (a leg's height below it) it is not in it either.
    let under = Simulation::new(&arm7_at([0.0, 0.0, 0.08], [0.45, 0.0, -1.2]));
    assert!(!under.mounted_into_table());
}

/// How far a hand's geometry reaches past its hand point along the tool axis: the arm's tool
/// (a box 8 cm long from the tool link's origin, along its z) reaches 8 cm past a point at
/// the link's origin (tool axis z) and nothing past its tip (tool axis the offset's
/// direction); a point 3 cm short of the tip along the offset leaves those 3 cm.
#[test]
fn a_hands_overhang_is_what_reaches_past_its_point() {
    let overhang =
        |offset| imitgym_env::tool_overhangs(&arm7_at(offset, [0.0; 3])).unwrap()[0].overhang;
    let at_origin = overhang([0.0, 0.0, 0.0]);
    assert!((at_origin - 0.08).abs() < 1e-6, "{at_origin}");
    let at_tip = overhang([0.0, 0.0, 0.08]);
    assert!(at_tip.abs() < 1e-6, "{at_tip}");
    let short = overhang([0.0, 0.0, 0.05]);
    assert!((short - 0.03).abs() < 1e-6, "{short}");
}
