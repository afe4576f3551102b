//! The Env API: determinism, typed errors for bad input, action modes, VecEnv, export.

use imitgym_env::{
    Action, ActionMode, AutoReset, Env, EnvConfig, EnvError, Observation, ReproductionLayout,
    ResetOptions, TaskSpec, VecEnv, sub_seed, write_npz,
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
    assert_eq!(ia, ib);
    assert_eq!(a.ground_truth(), b.ground_truth());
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
        idd.demonstrations[0].recording().unwrap().box_pos,
        ia.demonstrations[0].recording().unwrap().box_pos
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
    // Horizons: fewer than five control steps (1e-9 s once gave an empty episode scored
    // 100 %), or beyond ten minutes, name the key; the bounds themselves are accepted.
    let task = |h: &str| {
        TaskSpec::from_toml_str(
            &format!(
                "id = \"x\"\nstrategy = \"s11\"\nlevel = 1\ndescription = \"d\"\nhorizon_s = {h}\n"
            ),
            "h.toml",
        )
    };
    for bad in ["1e-9", "0.049", "0", "-1", "600.5", "nan", "inf"] {
        let err = task(bad).expect_err(bad);
        assert!(err.to_string().contains("horizon_s"), "{bad}: {err}");
    }
    for good in ["0.05", "600.0"] {
        task(good).unwrap();
    }
    // A spec changed in code (its fields are public) is checked by the env as a file is:
    // a NaN horizon once made an episode of no step, no demonstrations a panic at reset.
    let spec = TaskSpec::load("box-goal").unwrap();
    let scene = || imitgym_sim::Scene::builtin().unwrap();
    for (key, bad) in [
        (
            "horizon_s",
            TaskSpec {
                horizon_s: f64::NAN,
                ..spec.clone()
            },
        ),
        (
            "horizon_s",
            TaskSpec {
                horizon_s: 1e12,
                ..spec.clone()
            },
        ),
        (
            "demonstrations",
            TaskSpec {
                demonstrations: 0,
                ..spec.clone()
            },
        ),
        (
            "level",
            TaskSpec {
                level: 4,
                ..spec.clone()
            },
        ),
    ] {
        let err = Env::with_spec(bad, ActionMode::JointPosition, scene()).unwrap_err();
        assert!(matches!(err, EnvError::TaskSpec { .. }), "{key}: {err}");
        assert!(
            err.to_string().contains(key) && err.to_string().contains("box-goal"),
            "{err}"
        );
    }
    Env::with_spec(spec, ActionMode::JointPosition, scene()).unwrap();

    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    assert!(matches!(
        env.step(&Action::JointPosition(vec![0.0; 30])),
        Err(EnvError::NotRunning { .. })
    ));
    env.reset(Some(1), ResetOptions::default()).unwrap();
    assert!(matches!(
        env.step(&Action::JointPosition(vec![0.0; 29])),
        Err(EnvError::ActionLength {
            mode: "joint_position",
            expected: 30,
            got: 29
        })
    ));
    assert!(matches!(
        env.step(&Action::JointTorque(vec![0.0; 30])),
        Err(EnvError::ActionMode {
            expected: "joint_position",
            got: "joint_torque"
        })
    ));
    let mut nan = vec![0.0; 30];
    nan[7] = f64::NAN;
    match env.step(&Action::JointPosition(nan)) {
        Err(EnvError::ActionNotFinite { index, value }) => {
            assert_eq!(index, 7);
            assert!(value.is_nan());
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Action::from_flat(ActionMode::HandTargets, &[0.0; 5], 30, 2),
        Err(EnvError::ActionLength {
            expected: 6,
            got: 5,
            ..
        })
    ));
    // Three hands: an error (no robot has more than two), not the inline vector's panic.
    assert!(matches!(
        Action::from_flat(ActionMode::HandTargets, &[0.0; 9], 30, 3),
        Err(EnvError::Option { name: "hands", .. })
    ));
    // A flat action is checked once, by the step.
    let infinite = Action::from_flat(
        ActionMode::HandTargets,
        &[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0],
        30,
        2,
    )
    .unwrap();
    let mut hands = Env::new(&{
        let mut c = EnvConfig::new("box-goal");
        c.action_mode = ActionMode::HandTargets;
        c
    })
    .unwrap();
    hands.reset(Some(1), ResetOptions::default()).unwrap();
    assert!(matches!(
        hands.step(&infinite),
        Err(EnvError::ActionNotFinite { index: 2, .. })
    ));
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
    assert!(matches!(
        ActionMode::parse("fly"),
        Err(EnvError::Option {
            name: "action_mode",
            ..
        })
    ));
    assert!(matches!(
        ReproductionLayout::parse("sideways"),
        Err(EnvError::Option { name: "layout", .. })
    ));
}

/// Every observation lies in the observation space, also when every joint is slammed at its
/// full torque (the bounds' constants say this test measures them), and the flat space
/// matches `Observation::to_vec`.
#[test]
fn observations_stay_in_the_space() {
    let mut env = Env::new(&EnvConfig {
        task: "box-goal".into(),
        action_mode: ActionMode::JointTorque,
        cache: Default::default(),
        imitator: Default::default(),
    })
    .unwrap();
    let (o, observed) = env.reset(Some(3), ResetOptions::default()).unwrap();
    let flat = env.observation_space().flat();
    assert_eq!(flat.len(), o.to_vec().len());
    assert_eq!(&observed.observation_space, env.observation_space());
    assert!(flat.low.iter().zip(&flat.high).all(|(l, h)| l < h));
    let names: Vec<&str> = env
        .observation_space()
        .entries
        .iter()
        .map(|e| e.name)
        .collect();
    assert_eq!(
        names,
        [
            "joint_pos",
            "joint_vel",
            "hand_pos",
            "box_pose",
            "box_vel",
            "time"
        ]
    );
    // Clipping into a space of another robot (fewer joints) or of bounds that are not an
    // interval clips what it can, and panics on none of it.
    let mut odd = env.observation_space().clone();
    for e in &mut odd.entries {
        e.low.truncate(e.low.len() / 2);
        e.high.truncate(e.high.len() / 2);
        if let Some(l) = e.low.first_mut() {
            *l = f64::NAN;
        }
        if let Some(h) = e.high.last_mut() {
            *h = f64::NEG_INFINITY;
        }
    }
    let clipped = o.clone().clipped(&odd);
    assert_eq!(clipped.to_vec().len(), o.to_vec().len());
    // The joint ranges are finite bounds (with the documented margin).
    let jp = env.observation_space().get("joint_pos").unwrap();
    assert!(jp.low.iter().chain(&jp.high).all(|v| v.is_finite()));
    let (mut worst_range, mut worst_speed) = (0.0f64, 0.0f64);
    let ranges = observed.joint_ranges.clone();
    for k in 0..400 {
        // Full torque, flipping every 0.5 s: each joint is driven into both of its limits.
        let sign = if (k / 50) % 2 == 0 { 1.0 } else { -1.0 };
        let s = env.step(&Action::JointTorque(vec![sign; 30])).unwrap();
        assert!(flat.contains(&s.observation.to_vec()), "step {k}");
        // The raw state, before the observation's clipping.
        let raw_q = env.simulation().joint_positions();
        let raw_v = env.simulation().joint_velocities();
        for (j, q) in raw_q.iter().enumerate() {
            let out = (ranges[j][0] - q).max(q - ranges[j][1]);
            worst_range = worst_range.max(out);
        }
        let v = raw_v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        worst_speed = worst_speed.max(v);
        if s.terminated {
            break;
        }
    }
    // Full torque on the light joints (eyes, wrists) goes beyond the bounds: the observation
    // is clipped into the space (asserted above at every step); how far the raw state went is
    // printed, for the constants' documentation.
    println!("full torque: {worst_range:.4} rad past a limit, {worst_speed:.1} rad/s at most");
    assert!(worst_range > 0.0 && worst_speed > 0.0);
}

#[test]
fn torque_and_hand_target_modes_drive_the_robot() {
    let mut env = Env::new(&EnvConfig {
        task: "box-goal".into(),
        action_mode: ActionMode::HandTargets,
        cache: Default::default(),
        imitator: Default::default(),
    })
    .unwrap();
    let (obs, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    let target = [[0.30, -0.30, 1.25], obs.hand_pos[1]];
    let mut last = obs;
    for _ in 0..150 {
        last = env
            .step(&Action::HandTargets(target.into()))
            .unwrap()
            .observation;
    }
    let d: f64 = (0..3)
        .map(|k| (last.hand_pos[0][k] - target[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 0.02, "right hand {d} m from its target after 1.5 s");
    let mut env = Env::new(&EnvConfig {
        task: "box-goal".into(),
        action_mode: ActionMode::JointTorque,
        cache: Default::default(),
        imitator: Default::default(),
    })
    .unwrap();
    let (o0, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    let s = env.step(&Action::JointTorque(vec![0.0; 30])).unwrap();
    // No torque: the arms start to fall under gravity.
    assert!(s.observation.hand_pos[0][2] < o0.hand_pos[0][2]);
}

/// An episode in `hand_targets` is the same bits in a new env and after other episodes of the
/// same env (as the harness runs them, one env a worker). The IK's Clarabel solver, which keeps
/// the scaling of the first problem it solved, is made anew at every reset; its steps are
/// polished to the active set's exact solution, and with these targets (out of reach: more
/// than the joints' speed limits allow, so that Clarabel solves some ticks) they gave the same
/// bits without the reset too (2026-12-24): this guards the property, whichever keeps it.
#[test]
fn a_hand_target_episode_does_not_depend_on_the_episodes_before() {
    let cfg = EnvConfig {
        action_mode: ActionMode::HandTargets,
        ..EnvConfig::new("box-goal")
    };
    let episode = |env: &mut Env, seed: u64, targets: [[f64; 3]; 2]| {
        let (first, _) = env.reset(Some(seed), ResetOptions::default()).unwrap();
        let mut obs = vec![first.to_vec()];
        for _ in 0..60 {
            let s = env.step(&Action::HandTargets(targets.into())).unwrap();
            obs.push(s.observation.to_vec());
        }
        obs.iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<u64>>()
    };
    let far = [[0.9, -0.6, 0.7], [0.9, 0.6, 1.6]];
    let other = [[0.1, 0.5, 1.6], [0.8, -0.5, 0.6]];
    let fresh = episode(&mut Env::new(&cfg).unwrap(), 2, far);
    let mut used = Env::new(&cfg).unwrap();
    episode(&mut used, 5, other);
    episode(&mut used, 7, far);
    assert!(
        episode(&mut used, 2, far) == fresh,
        "the same episode after two others differs"
    );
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
        assert_eq!(info, starts[i].1);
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
    // A batch with one bad action is refused whole: no sub-env steps (the next good batch
    // still matches the sequential envs, which did not step either).
    let mut bad: Vec<Action> = (0..4)
        .map(|_| Action::JointPosition(vec![0.1; 30]))
        .collect();
    bad[2] = Action::JointPosition({
        let mut a = vec![0.1; 30];
        a[5] = f64::NAN;
        a
    });
    assert!(matches!(
        venv.step(&bad),
        Err(EnvError::ActionNotFinite { index: 5, .. })
    ));
    let good: Vec<Action> = (0..4)
        .map(|_| Action::JointPosition(vec![0.1; 30]))
        .collect();
    let batched = venv.step(&good).unwrap();
    for (i, env) in seq.iter_mut().enumerate() {
        assert_eq!(
            env.step(&good[i]).unwrap().observation,
            batched[i].step.observation
        );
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
    let first = &env.ground_truth().unwrap().demonstrations[0].layout.clone();
    for b in 0..3 {
        assert!((same.box_pose[b][0] - first.positions[b][0]).abs() < 1e-9);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demos.npz");
    let truth = env.ground_truth().unwrap().clone();
    write_npz(
        &path,
        &info.demonstrations,
        Some(&truth.demonstrations),
        "{\"task\":\"box-direction\"}",
    )
    .unwrap();
    let mut npz = ndarray_npy::NpzReader::new(std::fs::File::open(&path).unwrap()).unwrap();
    let names = npz.names().unwrap();
    assert!(
        names.iter().any(|n| n.starts_with("demo4_events")),
        "{names:?}"
    );
    let q: ndarray::Array2<f64> = npz.by_name("demo0_joint_pos").unwrap();
    assert_eq!(q.ncols(), 30);
    assert_eq!(q, info.demonstrations[0].recording().unwrap().joint_pos);
    let ev: ndarray::Array2<f64> = npz.by_name("demo0_events").unwrap();
    assert_eq!(ev.nrows(), info.demonstrations[0].events().len());
    let pushes: ndarray::Array2<i64> = npz.by_name("demo0_pushes").unwrap();
    assert_eq!(pushes.nrows(), truth.demonstrations[0].pushes.len());
    // Nothing but the file itself in the directory (no temporary left).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // An unwritable destination is an error, not a panic.
    assert!(
        write_npz(
            std::path::Path::new("/nonexistent/dir/x.npz"),
            &info.demonstrations,
            None,
            "{}"
        )
        .is_err()
    );
}

/// A task of five-step s31 episodes, written into `dir`: episodes that end within a test.
fn five_step_task(dir: &tempfile::TempDir) -> EnvConfig {
    let path = dir.path().join("short.toml");
    std::fs::write(
        &path,
        "id = \"short\"\nstrategy = \"s31\"\nlevel = 3\ndescription = \"five steps\"\nhorizon_s = 0.05\n",
    )
    .unwrap();
    EnvConfig::new(path.to_str().unwrap())
}

#[test]
fn vec_env_auto_resets_with_the_next_sub_seed() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = five_step_task(&dir);
    let mut venv = VecEnv::with_threads(&cfg, 3, 2).unwrap();
    venv.reset(9, ResetOptions::default()).unwrap();
    let hold = Action::JointPosition(vec![0.0; 30]);
    for k in 1..=5 {
        let out = venv.step(&vec![hold.clone(); 3]).unwrap();
        for (i, s) in out.iter().enumerate() {
            assert_eq!(s.step.terminated, k == 5);
            assert!(!s.step.truncated);
            match &s.reset {
                Some((first, observed)) => {
                    assert_eq!(k, 5);
                    let mut alone = Env::new(&cfg).unwrap();
                    let expected = alone
                        .reset(Some(sub_seed(9, i, 1)), ResetOptions::default())
                        .unwrap();
                    assert_eq!((first, observed), (&expected.0, &expected.1));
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

#[test]
fn vec_env_next_step_autoreset_resets_in_the_step_after_and_ignores_that_action() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = five_step_task(&dir);
    let mut venv = VecEnv::with_autoreset(&cfg, 2, 2, AutoReset::NextStep).unwrap();
    venv.reset(9, ResetOptions::default()).unwrap();
    let hold = Action::JointPosition(vec![0.0; 30]);
    for k in 1..=5 {
        let out = venv.step(&vec![hold.clone(); 2]).unwrap();
        assert!(
            out.iter()
                .all(|s| s.step.terminated == (k == 5) && s.reset.is_none())
        );
    }
    // The step after the end: a reset with the next sub-seed, whatever the action (a NaN).
    let out = venv
        .step(&vec![Action::JointPosition(vec![f64::NAN; 30]); 2])
        .unwrap();
    for (i, s) in out.iter().enumerate() {
        let (first, observed) = s.reset.as_ref().expect("a reset entry");
        let mut alone = Env::new(&cfg).unwrap();
        let expected = alone
            .reset(Some(sub_seed(9, i, 1)), ResetOptions::default())
            .unwrap();
        assert_eq!((first, observed), (&expected.0, &expected.1));
        assert_eq!(&s.step.observation, first);
        assert!(!s.step.terminated && !s.step.truncated && s.step.reward == 0.0);
    }
    assert!(
        venv.step(&vec![hold; 2])
            .unwrap()
            .iter()
            .all(|s| s.reset.is_none())
    );
}

#[test]
fn vec_env_survives_a_panicking_sub_env_on_the_callers_thread_and_on_a_worker() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = five_step_task(&dir);
    // Three sub-envs on two threads: 0 and 2 on the caller's, 1 on the worker.
    let mut venv = VecEnv::with_threads(&cfg, 3, 2).unwrap();
    let first = venv.reset(9, ResetOptions::default()).unwrap();
    venv.inject_panic(0, 2).unwrap();
    venv.inject_panic(1, 3).unwrap();
    let hold = Action::JointPosition(vec![0.0; 30]);
    let mut alone: Vec<Env> = (0..3).map(|_| Env::new(&cfg).unwrap()).collect();
    for (i, env) in alone.iter_mut().enumerate() {
        assert_eq!(
            env.reset(Some(sub_seed(9, i, 0)), ResetOptions::default())
                .unwrap(),
            first[i]
        );
    }
    let mut last: Vec<Observation> = first.iter().map(|(o, _)| o.clone()).collect();
    for k in 1..=4u64 {
        let out = venv.step(&vec![hold.clone(); 3]).unwrap();
        for (i, s) in out.iter().enumerate() {
            let panics = (i == 0 && k == 2) || (i == 1 && k == 3);
            if panics {
                // The episode ends there: terminated, the last observation as the final one,
                // the message kept, no reward; the sub-env starts its next episode at once.
                let msg = s
                    .step
                    .info
                    .panicked
                    .as_deref()
                    .expect("the panic's message");
                assert!(msg.contains("injected"), "{msg}");
                assert!(s.step.terminated && !s.step.truncated && s.step.reward == 0.0);
                assert_eq!(s.step.observation, last[i]);
                let (obs, observed) = s.reset.as_ref().expect("the next episode");
                alone[i] = Env::new(&cfg).unwrap();
                let expected = alone[i]
                    .reset(Some(sub_seed(9, i, 1)), ResetOptions::default())
                    .unwrap();
                assert_eq!((obs, observed), (&expected.0, &expected.1));
                last[i] = obs.clone();
            } else {
                // Every other step is what the sub-env alone would have done.
                let expected = alone[i].step(&hold).unwrap();
                assert_eq!(
                    s.step.observation, expected.observation,
                    "sub-env {i} step {k}"
                );
                assert!(s.step.info.panicked.is_none() && s.reset.is_none());
                last[i] = s.step.observation.clone();
            }
        }
    }
}

/// A sub-env whose next episode cannot be reset (its demonstrations cannot be made) skips that
/// seed for its next one, says so in `skipped`, and the batch goes on; every other sub-env's
/// step is delivered. Three seeds in a row that fail are the error.
#[test]
fn vec_env_skips_a_seed_whose_reset_fails() {
    use imitgym_env::{AUTORESET_ATTEMPTS, AutoReset};
    let dir = tempfile::tempdir().unwrap();
    let cfg = five_step_task(&dir);
    let hold = Action::JointPosition(vec![0.0; 30]);
    for autoreset in [AutoReset::SameStep, AutoReset::NextStep] {
        let mut venv = VecEnv::with_autoreset(&cfg, 2, 2, autoreset).unwrap();
        venv.reset(9, ResetOptions::default()).unwrap();
        // Sub-env 1's episode 1 fails; its episode 2 is what it plays next.
        venv.inject_reset_failure(1, sub_seed(9, 1, 1)).unwrap();
        let mut resets = Vec::new();
        for _ in 0..6 {
            for (i, s) in venv
                .step(&vec![hold.clone(); 2])
                .unwrap()
                .into_iter()
                .enumerate()
            {
                if let Some(r) = s.reset {
                    resets.push((i, r, s.skipped));
                } else {
                    assert!(s.skipped.is_empty());
                }
            }
        }
        assert_eq!(resets.len(), 2, "{autoreset:?}");
        for (i, (obs, observed), skipped) in resets {
            let episode = if i == 1 { 2 } else { 1 };
            let expected = Env::new(&cfg)
                .unwrap()
                .reset(Some(sub_seed(9, i, episode)), ResetOptions::default())
                .unwrap();
            assert_eq!((obs, observed), expected, "{autoreset:?} sub-env {i}");
            if i == 1 {
                assert_eq!(skipped.len(), 1);
                assert_eq!(skipped[0].0, sub_seed(9, 1, 1));
                assert!(skipped[0].1.contains("injected"), "{}", skipped[0].1);
            } else {
                assert!(skipped.is_empty());
            }
        }
    }
    // Every attempt failing: the error, after AUTORESET_ATTEMPTS seeds.
    let mut venv = VecEnv::with_threads(&cfg, 1, 1).unwrap();
    venv.reset(4, ResetOptions::default()).unwrap();
    for e in 1..=AUTORESET_ATTEMPTS {
        venv.inject_reset_failure(0, sub_seed(4, 0, e)).unwrap();
    }
    let mut failed = false;
    for _ in 0..5 {
        match venv.step(std::slice::from_ref(&hold)) {
            Ok(_) => {}
            Err(e) => {
                assert!(e.to_string().contains("injected"), "{e}");
                failed = true;
                break;
            }
        }
    }
    assert!(failed);
}

/// `reset(None)` continues a sequence that the last `reset(Some(seed))` seeded, as gymnasium's
/// `reset(seed=)` seeds its generator: the same seed, the same unseeded episodes after it.
#[test]
fn unseeded_resets_follow_the_last_seed() {
    let cfg = EnvConfig::new("box-goal");
    let unseeded_after = |seed: u64| {
        let mut env = Env::new(&cfg).unwrap();
        env.reset(Some(seed), ResetOptions::default()).unwrap();
        env.reset(None, ResetOptions::default()).unwrap();
        env.ground_truth().unwrap().seed
    };
    let after_5 = unseeded_after(5);
    assert_eq!(unseeded_after(5), after_5);
    assert_ne!(unseeded_after(6), after_5);
    assert_ne!(after_5, 5);
}
