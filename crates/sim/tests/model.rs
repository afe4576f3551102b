//! The shipped scene compiles in MuJoCo 3.17 and has the robot `docs/ARCHITECTURE.md` describes.

use imitgym_sim::{BOX_NAMES, JOINT_NAMES, N_JOINTS, Scene, SimError};

#[test]
fn builtin_scene_has_30_sl_joints_30_motors_and_3_free_boxes() {
    let scene = Scene::builtin().expect("the shipped scene compiles");
    let layout = scene.layout();
    assert_eq!(layout.joints.len(), N_JOINTS);
    let names: Vec<_> = layout.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, JOINT_NAMES.to_vec());
    // 30 hinges + 3 free joints and nothing else; one actuator per joint.
    let (nq, nv, nu) = layout.dims;
    assert_eq!(nu, 30);
    assert_eq!(nq, 30 + 3 * 7);
    assert_eq!(nv, 30 + 3 * 6);
    assert_eq!(layout.boxes.len(), BOX_NAMES.len());
    // Every actuator drives its own joint (Layout::resolve checks it) and is distinct.
    let mut actuators: Vec<_> = layout.joints.iter().map(|j| j.actuator).collect();
    actuators.sort_unstable();
    actuators.dedup();
    assert_eq!(actuators.len(), 30);
}

#[test]
fn robot_mass_is_80_kg_within_5() {
    let scene = Scene::builtin().unwrap();
    let m = scene.robot_mass();
    assert!((75.0..=85.0).contains(&m), "robot mass {m} kg");
}

#[test]
fn joint_ranges_and_torque_limits_follow_design() {
    let scene = Scene::builtin().unwrap();
    let layout = scene.layout();
    let j = |n: &str| &layout.joints[layout.joint_index(n).unwrap()];
    assert_eq!(j("R_SFE").range, [-0.35, 1.75]);
    assert_eq!(j("L_EB").range, [0.0, 2.09]);
    assert_eq!(j("B_TFE").range, [-0.17, 0.61]);
    assert_eq!(j("R_KFE").range, [0.0, 2.09]);
    assert_eq!(j("R_SFE").torque_limit, 100.0);
    assert_eq!(j("B_TR").torque_limit, 500.0);
    assert_eq!(j("L_HFE").torque_limit, 300.0);
    assert_eq!(j("R_AFE").torque_limit, 100.0);
    assert_eq!(j("B_HN").torque_limit, 100.0);
    assert_eq!(j("R_EP").torque_limit, 5.0);
    assert!(layout.table_height > 0.8 && layout.table_height < 1.1);
    assert!(
        layout.hand_geoms.iter().all(|g| g.len() == 2),
        "palm and forearm collide, per arm"
    );
}

#[test]
fn the_shipped_files_load_from_disk_too() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../mjcf/scene.xml");
    let scene = Scene::from_file(path).expect("mjcf/scene.xml loads");
    assert_eq!(scene.layout(), Scene::builtin().unwrap().layout());
}

#[test]
fn missing_file_is_a_typed_error_naming_it() {
    let err = Scene::from_file("/nonexistent/scene.xml").unwrap_err();
    assert!(matches!(err, SimError::ModelFile { .. }), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/scene.xml"));
}

#[test]
fn malformed_mjcf_is_a_typed_error_with_mujocos_message() {
    let err = Scene::from_xml_string(
        "<mujoco><worldbody><body><geom type=\"sphere\"</body></worldbody></mujoco>",
    )
    .unwrap_err();
    assert!(matches!(err, SimError::ModelCompile { .. }), "{err:?}");
    let err = Scene::from_xml_string(
        "<mujoco><worldbody><geom type=\"nosuchtype\" size=\"1\"/></worldbody></mujoco>",
    )
    .unwrap_err();
    assert!(matches!(err, SimError::ModelCompile { .. }), "{err:?}");
    assert!(!err.to_string().is_empty());
}

#[test]
fn scene_without_a_required_name_is_a_typed_error_naming_it() {
    // A valid MuJoCo model that is not an imitgym scene.
    let err = Scene::from_xml_string(
        "<mujoco><worldbody><body name=\"b\"><joint name=\"B_TR\"/><geom size=\"0.1\"/></body></worldbody></mujoco>",
    )
    .unwrap_err();
    match err {
        SimError::MissingName { kind, name } => {
            assert_eq!((kind, name.as_str()), ("actuator", "B_TR"))
        }
        other => panic!("unexpected {other:?}"),
    }
    // The real scene with one box renamed.
    let xml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../mjcf/scene.xml"))
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../mjcf/db_humanoid.xml"),
        dir.path().join("db_humanoid.xml"),
    )
    .unwrap();
    let path = dir.path().join("scene.xml");
    std::fs::write(&path, xml.replace("box_blue", "box_cyan")).unwrap();
    match Scene::from_file(&path).unwrap_err() {
        SimError::MissingName { kind, name } => {
            assert_eq!((kind, name.as_str()), ("body", "box_blue"))
        }
        other => panic!("unexpected {other:?}"),
    }
}
