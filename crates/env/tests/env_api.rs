//! The Env API: determinism, typed errors for bad input, action modes, VecEnv, export.

use imitgym_env::{
    Action, ActionMode, Env, EnvConfig, EnvError, ReplayAgent, ReproductionLayout, ResetOptions,
    TaskSpec, VecEnv, run_episode, sub_seed, write_npz,
};

fn digest(env: &Env) -> u64 {
    env.simulation().state().digest()
}

#[test]
fn same_seed_same_demonstrations_and_bit_identical_rollouts_different_seed_differs() {
    let cfg = EnvConfig::new("box-goal");
    let (mut a, mut b) = (Env::new(&cfg).unwrap(), Env::new(&cfg).unwrap());
    let (oa, ia) = a.reset(Some(11), ResetOptions::default()).unwrap();
    let (ob, ib) = b.reset(Some(11), ResetOptions::default()).unwrap();
    assert_eq!(oa, ob);
    for (x, y) in ia.demonstrations.iter().zip(ib.demonstrations.iter()) {
        assert_eq!(x.recording, y.recording);
        assert_eq!(x.pushes, y.pushes);
    }
    // A cached reset (same seed again) is the same episode too.
    let (oc, _) = a.reset(Some(11), ResetOptions::default()).unwrap();
    assert_eq!(oa, oc);
    let mut q = vec![0.0; 30];
    for k in 0..120 {
        q[3] = (k as f64 * 0.02).sin() * 0.5;
        let sa = a.step(&Action::JointPosition(q.clone())).unwrap();
        let sb = b.step(&Action::JointPosition(q.clone())).unwrap();
        assert_eq!(sa.observation, sb.observation);
    }
    assert_eq!(digest(&a), digest(&b));
    let (od, idd) = b.reset(Some(12), ResetOptions::default()).unwrap();
    assert_ne!(od.box_pose, oa.box_pose);
    assert_ne!(
        idd.demonstrations[0].recording.box_pos,
        ia.demonstrations[0].recording.box_pos
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    match Env::new(&EnvConfig::new("no-such-task")) {
        Err(EnvError::UnknownTask { id, known }) => {
            assert_eq!(id, "no-such-task");
            assert!(known.contains("box-goal"));
        }
        other => panic!("{other:?}"),
    }
    // Malformed TOML: the message names the line and the key.
    let err = TaskSpec::from_toml_str(
        "id = \"x\"\nstrategy = \"s11\"\nlevel = 1\ndescription = \"d\"\nhorizon_s = \"long\"\n",
        "bad.toml",
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("line 5") && msg.contains("horizon_s"), "{msg}");
    let err = TaskSpec::from_toml_str("id = \"x\"\nstrategy = \"s99\"\n", "bad.toml").unwrap_err();
    assert!(err.to_string().contains("line 2"), "{err}");
    let err = TaskSpec::from_toml_str("id = \"x\"\nstrategy = \"s11\"\nlevel = 1\ndescription = \"d\"\nhorizon_s = 5.0\ncolour = 3\n", "bad.toml").unwrap_err();
    assert!(err.to_string().contains("colour"), "{err}");
    let err = TaskSpec::from_toml_str(
        "id = \"x\"\nstrategy = \"s11\"\nlevel = 2\ndescription = \"d\"\nhorizon_s = 5.0\n",
        "bad.toml",
    )
    .unwrap_err();
    assert!(err.to_string().contains("level"), "{err}");

    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    assert!(matches!(
        env.step(&Action::JointPosition(vec![0.0; 30])),
        Err(EnvError::NotRunning { .. })
    ));
    env.reset(Some(1), ResetOptions::default()).unwrap();
    assert!(matches!(
        env.step(&Action::JointPosition(vec![0.0; 29])),
        Err(EnvError::Action { .. })
    ));
    assert!(matches!(
        env.step(&Action::JointTorque(vec![0.0; 30])),
        Err(EnvError::Action { .. })
    ));
    let mut nan = vec![0.0; 30];
    nan[7] = f64::NAN;
    match env.step(&Action::JointPosition(nan)) {
        Err(EnvError::Action { reason }) => assert!(reason.contains("action[7]"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(Action::from_flat(ActionMode::HandTargets, &[0.0; 5]).is_err());
    // Run out the episode, then one step too many.
    let hold = Action::JointPosition(env.normalize_joint_position(&imitgym_sim::REST_POSTURE));
    for _ in 0..env.horizon() {
        env.step(&hold).unwrap();
    }
    assert!(matches!(
        env.step(&hold),
        Err(EnvError::NotRunning {
            when: "after the episode ended"
        })
    ));
    assert!(ActionMode::parse("fly").is_err());
}

#[test]
fn torque_and_hand_target_modes_drive_the_robot() {
    let mut env = Env::new(&EnvConfig {
        task: "box-goal".into(),
        action_mode: ActionMode::HandTargets,
    })
    .unwrap();
    let (obs, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    let target = [[0.30, -0.30, 1.25], obs.hand_pos[1]];
    let mut last = obs;
    for _ in 0..150 {
        last = env.step(&Action::HandTargets(target)).unwrap().observation;
    }
    let d: f64 = (0..3)
        .map(|k| (last.hand_pos[0][k] - target[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 0.02, "right hand {d} m from its target after 1.5 s");
    let mut env = Env::new(&EnvConfig {
        task: "box-goal".into(),
        action_mode: ActionMode::JointTorque,
    })
    .unwrap();
    let (o0, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    let s = env.step(&Action::JointTorque(vec![0.0; 30])).unwrap();
    // No torque: the arms start to fall under gravity.
    assert!(s.observation.hand_pos[0][2] < o0.hand_pos[0][2]);
}

#[test]
fn vec_env_of_4_equals_4_sequential_envs() {
    let cfg = EnvConfig::new("hand-choice");
    let mut venv = VecEnv::new(&cfg, 4).unwrap();
    let starts = venv.reset(100, ResetOptions::default()).unwrap();
    let mut seq: Vec<Env> = (0..4).map(|_| Env::new(&cfg).unwrap()).collect();
    for (i, env) in seq.iter_mut().enumerate() {
        let (o, info) = env
            .reset(Some(sub_seed(100, i, 0)), ResetOptions::default())
            .unwrap();
        assert_eq!(o, starts[i].0);
        assert_eq!(info.seed, starts[i].1.seed);
    }
    for k in 0..60 {
        let actions: Vec<Action> = (0..4)
            .map(|i| {
                let mut a = vec![0.0; 30];
                a[3 + i] = (k as f64 * 0.05).sin();
                Action::JointPosition(a)
            })
            .collect();
        let batched = venv.step(&actions).unwrap();
        for (i, env) in seq.iter_mut().enumerate() {
            let s = env.step(&actions[i]).unwrap();
            assert_eq!(
                s.observation, batched[i].step.observation,
                "env {i} step {k}"
            );
        }
    }
    assert!(venv.step(&[Action::JointPosition(vec![0.0; 30])]).is_err());
    assert!(VecEnv::new(&cfg, 0).is_err());
    // Distinct sub-env seeds.
    let seeds: std::collections::BTreeSet<u64> = (0..4)
        .flat_map(|i| (0..3).map(move |e| sub_seed(100, i, e)))
        .collect();
    assert_eq!(seeds.len(), 12);
}

#[test]
fn layout_options_and_npz_export() {
    let mut env = Env::new(&EnvConfig::new("box-direction")).unwrap();
    let (same, info) = env
        .reset(
            Some(5),
            ResetOptions {
                layout: Some(ReproductionLayout::Same),
            },
        )
        .unwrap();
    let first = &info.demonstrations[0].layout;
    for b in 0..3 {
        assert!((same.box_pose[b][0] - first.positions[b][0]).abs() < 1e-9);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demos.npz");
    write_npz(&path, &info.demonstrations, "{\"task\":\"box-direction\"}").unwrap();
    let mut npz = ndarray_npy::NpzReader::new(std::fs::File::open(&path).unwrap()).unwrap();
    let names = npz.names().unwrap();
    assert!(
        names.iter().any(|n| n.starts_with("demo4_events")),
        "{names:?}"
    );
    let q: ndarray::Array2<f64> = npz.by_name("demo0_joint_pos").unwrap();
    assert_eq!(q.ncols(), 30);
    assert_eq!(q, info.demonstrations[0].recording.joint_pos);
    let ev: ndarray::Array2<f64> = npz.by_name("demo0_events").unwrap();
    assert_eq!(ev.nrows(), info.demonstrations[0].events.len());
    // Nothing but the file itself in the directory (no temporary left).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // An unwritable destination is an error, not a panic.
    assert!(
        write_npz(
            std::path::Path::new("/nonexistent/dir/x.npz"),
            &info.demonstrations,
            "{}"
        )
        .is_err()
    );
    let _ = run_episode(
        &mut env,
        &mut ReplayAgent::default(),
        5,
        ResetOptions::default(),
    )
    .unwrap();
}

#[test]
fn vec_env_auto_resets_with_the_next_sub_seed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.toml");
    std::fs::write(
        &path,
        "id = \"short\"\nstrategy = \"s31\"\nlevel = 3\ndescription = \"five steps\"\nhorizon_s = 0.05\n",
    )
    .unwrap();
    let cfg = EnvConfig::new(path.to_str().unwrap());
    let mut venv = VecEnv::with_threads(&cfg, 3, 2).unwrap();
    venv.reset(9, ResetOptions::default()).unwrap();
    let hold = Action::JointPosition(vec![0.0; 30]);
    for k in 1..=5 {
        let out = venv.step(&vec![hold.clone(); 3]).unwrap();
        for (i, s) in out.iter().enumerate() {
            assert_eq!(s.step.truncated, k == 5);
            match &s.reset {
                Some((_, info)) => {
                    assert_eq!(k, 5);
                    assert_eq!(info.seed, sub_seed(9, i, 1));
                    assert!(s.step.info.score.is_some());
                }
                None => assert!(k < 5),
            }
        }
    }
    // The new episodes run on.
    assert!(
        venv.step(&vec![hold; 3])
            .unwrap()
            .iter()
            .all(|s| s.reset.is_none())
    );
}
