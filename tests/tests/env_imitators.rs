//! The env with imitators from URDF: the DB humanoid demonstrates, another robot reproduces in
//! the same world. Its action and observation spaces follow its joints and hands, its
//! reproduction is recorded and scored as the DB humanoid's is (levels 1–3 read the boxes and
//! the hands), the `hand_targets` mode drives its hands' chains by the QP IK, and tasks it
//! cannot be scored on are refused with an error that says why.

use imitgym_env::{
    Action, ActionMode, CacheSetting, Env, EnvConfig, EnvError, ImitatorSetting, Observation,
    ResetOptions, Step,
};
use imitgym_robot::{HandSpec, ImitatorOptions};
use imitgym_tests::{fixtures, hand, uniform};

fn arm7() -> ImitatorSetting {
    ImitatorSetting::Urdf {
        path: fixtures().join("robots/arm7.urdf"),
        options: ImitatorOptions {
            hands: vec![hand("tool", [0.0, 0.0, 0.08])],
            ..Default::default()
        },
    }
}

/// The test arm's URDF as `edit` makes it (which must change it), written into a temporary
/// directory that lives as long as the guard returned with its path.
fn edited_arm7(edit: impl FnOnce(&str) -> String) -> (tempfile::TempDir, std::path::PathBuf) {
    let text = std::fs::read_to_string(fixtures().join("robots/arm7.urdf")).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("arm7.urdf");
    std::fs::write(&path, edited).unwrap();
    (dir, path)
}

fn torso2() -> ImitatorSetting {
    torso2_at([0.0; 3])
}

/// The torso with its root link at `xyz`.
fn torso2_at(xyz: [f64; 3]) -> ImitatorSetting {
    ImitatorSetting::Urdf {
        path: fixtures().join("robots/torso2.urdf"),
        options: ImitatorOptions {
            hands: vec![
                hand("right_palm", [0.0, 0.0, -0.1]),
                hand("left_palm", [0.0, 0.0, -0.1]),
            ],
            packages: vec![fixtures()],
            base: imitgym_robot::Pose { xyz, rpy: [0.0; 3] },
            ..Default::default()
        },
    }
}

fn env(task: &str, mode: ActionMode, imitator: ImitatorSetting) -> Result<Env, EnvError> {
    let mut config = EnvConfig::new(task)
        .with_cache(CacheSetting::Off)
        .with_imitator(imitator);
    config.action_mode = mode;
    Env::new(&config)
}

fn in_space(env: &Env, o: &Observation) -> bool {
    env.observation_space().flat().contains(&o.to_vec())
}

/// Holds the imitator's rest posture to the horizon; returns every observation and the last
/// step.
fn hold_rest(env: &mut Env) -> (Vec<Observation>, Step) {
    let rest: Vec<f64> = env.scene().layout().rest.clone();
    let action = Action::JointPosition(env.normalize_joint_position(&rest));
    let mut observations = Vec::new();
    loop {
        let step = env.step(&action).unwrap();
        observations.push(step.observation.clone());
        if step.truncated || step.terminated {
            return (observations, step);
        }
    }
}

#[test]
fn a_one_armed_imitator_has_spaces_of_its_own_and_is_recorded_and_scored() {
    let mut env = env("box-goal", ActionMode::JointPosition, arm7()).unwrap();
    // Seven joints, one hand: the spaces say so.
    assert_eq!(env.action_space().shape, vec![7]);
    let space = env.observation_space();
    assert_eq!(space.get("joint_pos").unwrap().shape, vec![7]);
    assert_eq!(space.get("joint_vel").unwrap().shape, vec![7]);
    assert_eq!(space.get("hand_pos").unwrap().shape, vec![1, 3]);
    let names: Vec<String> = (1..=7).map(|k| format!("joint{k}")).collect();
    assert_eq!(env.imitator().joint_names, names);
    assert_eq!(env.imitator().name, "arm7");
    assert_eq!(env.imitator().hands(), 1);

    let (first, observed) = env.reset(Some(5), ResetOptions::default()).unwrap();
    // The demonstrations are the DB humanoid's (30 joints); the imitator is told of itself.
    match &observed.demonstrations[0] {
        imitgym_env::ObservedDemonstration::Manipulation { recording, .. } => {
            assert_eq!(recording.joint_pos.shape()[1], 30);
            assert_eq!(recording.hand_pos.shape()[1], 2);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(observed.joint_ranges.len(), 7);
    assert_eq!(observed.imitator.shoulders.len(), 1);
    assert_eq!(observed.action_space.shape, vec![7]);
    assert_eq!(first.joint_pos.len(), 7);
    assert_eq!(first.hand_pos.len(), 1);
    assert!(in_space(&env, &first));
    // A wrong-length action names the imitator's length.
    match env.step(&Action::JointPosition(vec![0.0; 30])) {
        Err(EnvError::ActionLength {
            expected: 7,
            got: 30,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }

    let (observations, last) = hold_rest(&mut env);
    assert_eq!(observations.len(), env.horizon());
    assert!(observations.iter().all(|o| in_space(&env, o)));
    // Held at rest, arm straight up: the joints stay put, and no box moves, so the box-goal
    // reproduction fails and is scored as failed.
    let rest = &env.scene().layout().rest;
    let drift = observations
        .iter()
        .flat_map(|o| o.joint_pos.iter().zip(rest).map(|(q, r)| (q - r).abs()))
        .fold(0.0, f64::max);
    assert!(drift < 0.01, "the arm drifts {drift} rad from its rest");
    let score = last.info.score.as_ref().unwrap();
    assert!(
        !score.success && score.error_percent > 50.0,
        "doing nothing scores {score:?}"
    );
    let rep = last.info.reproduction.as_ref().unwrap();
    assert_eq!(rep.recording.joint_pos.shape()[1], 7);
    assert_eq!(rep.recording.hand_pos.shape()[1..], [1, 3]);
    assert_eq!(rep.recording.contacts.shape()[1..], [1, 3]);
    assert!(rep.events.is_empty(), "{:?}", rep.events);

    // The same seed again: the same demonstrations and a bit-identical reproduction.
    let (again, observed_again) = env.reset(Some(5), ResetOptions::default()).unwrap();
    assert_eq!(again, first);
    assert_eq!(observed_again, observed);
    let (observations_again, _) = hold_rest(&mut env);
    assert_eq!(observations_again, observations);
}

#[test]
fn hand_targets_move_a_urdf_arm_hand_to_the_target() {
    let mut env = env("box-goal", ActionMode::HandTargets, arm7()).unwrap();
    assert_eq!(env.action_space().shape, vec![1, 3]);
    env.reset(Some(5), ResetOptions::default()).unwrap();
    // In front of the stand, above the table.
    let target = [0.35, 0.0, 1.1];
    let action = Action::HandTargets([target].into());
    let mut hand = [0.0; 3];
    for _ in 0..300 {
        hand = env.step(&action).unwrap().observation.hand_pos[0];
    }
    let d = (0..3)
        .map(|k| (hand[k] - target[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 0.02, "the hand ends {d} m from its target, at {hand:?}");
    // Two targets for one hand are the wrong length.
    assert!(matches!(
        env.step(&Action::HandTargets([target, target].into())),
        Err(EnvError::ActionLength {
            expected: 3,
            got: 6,
            ..
        })
    ));
}

#[test]
fn a_two_armed_torso_has_both_hands_and_moves_each_to_its_target() {
    let mut env = env("hand-choice", ActionMode::HandTargets, torso2()).unwrap();
    assert_eq!(env.action_space().shape, vec![2, 3]);
    assert_eq!(
        env.observation_space().get("hand_pos").unwrap().shape,
        vec![2, 3]
    );
    assert_eq!(env.imitator().hands(), 2);
    let (first, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    assert!(in_space(&env, &first));
    // Its arms hang beside the table at rest (hands at z = 0.66 m, in front of the table's
    // edge): targets in front of the edge, at the table's height.
    let targets = [[0.1, -0.3, 1.0], [0.1, 0.3, 1.0]];
    let action = Action::HandTargets(targets.into());
    let mut last = first;
    for _ in 0..300 {
        last = env.step(&action).unwrap().observation;
        assert!(in_space(&env, &last));
    }
    for (h, t) in targets.iter().enumerate() {
        let p = last.hand_pos[h];
        let d = (0..3).map(|k| (p[k] - t[k]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 0.03, "hand {h} ends {d} m from {t:?}, at {p:?}");
    }
}

#[test]
fn the_hand_target_box_holds_where_a_hanging_hand_rests() {
    // The torso's hands hang beside the table, below its top (z = 0.66 m): the action space
    // grows down to them, so that holding the rest is an action, and sending the rest as hand
    // targets leaves the hands there instead of lifting them to the table top's height (a
    // humanoid's forearm went into the table's edge so, and every push of Talos failed).
    let mut env = env("hand-choice", ActionMode::HandTargets, torso2()).unwrap();
    let (first, _) = env.reset(Some(2), ResetOptions::default()).unwrap();
    let space = env.action_space();
    let at_rest = imitgym_sim::Simulation::new(env.scene());
    let hands = [imitgym_sim::Hand::Right, imitgym_sim::Hand::Left]
        .map(|h| at_rest.hand_position(h).unwrap());
    let rest: Vec<f64> = hands.iter().flatten().copied().collect();
    assert!(space.contains(&rest), "{rest:?} outside {space:?}");
    for p in &hands {
        assert!(p[2] < imitgym_env::HAND_TARGET_LOW[2] - 0.2, "{p:?}");
    }
    // Only what the rest needs: the lower corner is the lower hand's height.
    let lowest = hands.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    assert_eq!(space.low[2], lowest);
    // The DB humanoid's box is unchanged.
    let db = env_db_hand_space();
    assert_eq!(db.low[..3], imitgym_env::HAND_TARGET_LOW);
    assert_eq!(db.high[..3], imitgym_env::HAND_TARGET_HIGH);
    let action = Action::HandTargets(hands.into());
    let mut last = first;
    for _ in 0..400 {
        last = env.step(&action).unwrap().observation;
    }
    for (h, p) in hands.iter().enumerate() {
        let d = (0..3)
            .map(|k| (last.hand_pos[h][k] - p[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d < 0.02,
            "hand {h} moved {d} m from its rest, to {:?}",
            last.hand_pos[h]
        );
    }
}

/// The DB humanoid's `hand_targets` action space.
fn env_db_hand_space() -> imitgym_env::BoxSpace {
    let mut config = EnvConfig::new("hand-choice").with_cache(CacheSetting::Off);
    config.action_mode = ActionMode::HandTargets;
    Env::new(&config).unwrap().action_space()
}

#[test]
fn tasks_an_imitator_cannot_be_scored_on_are_refused_with_the_reason() {
    for task in ["hand-choice", "hand-closest", "discover"] {
        match env(task, ActionMode::JointPosition, arm7()) {
            Err(e @ EnvError::NotApplicable { .. }) => {
                let m = e.to_string();
                assert!(
                    m.contains(task) && m.contains("arm7") && m.contains("one hand"),
                    "{m}"
                );
            }
            other => panic!("{task}: {other:?}"),
        }
    }
    // A URDF that does not exist is the robot crate's error, not a panic.
    let missing = ImitatorSetting::Urdf {
        path: fixtures().join("robots/nothing.urdf"),
        options: ImitatorOptions {
            hands: vec![HandSpec::at("tool")],
            ..Default::default()
        },
    };
    assert!(matches!(
        env("box-goal", ActionMode::JointPosition, missing),
        Err(EnvError::Robot(_))
    ));
}

/// The hand box of an imitator's observation space comes from `Simulation::hand_reach`: no
/// configuration within the joint ranges puts a hand outside its ball.
#[test]
fn no_configuration_puts_a_hand_outside_its_reach() {
    for imitator in [arm7(), torso2()] {
        let env = env("box-goal", ActionMode::JointPosition, imitator).unwrap();
        let scene = env.scene().clone();
        let mut sim = imitgym_sim::Simulation::new(&scene);
        let hands = scene.layout().hands();
        let balls: Vec<_> = hands.iter().map(|&h| sim.hand_reach(h).unwrap()).collect();
        let mut state = 11;
        let mut closest = f64::INFINITY;
        for _ in 0..300 {
            let q: Vec<f64> = scene
                .layout()
                .joints
                .iter()
                .map(|j| j.range[0] + (j.range[1] - j.range[0]) * uniform(&mut state))
                .collect();
            sim.set_joint_positions(&q).unwrap();
            for (&h, (centre, reach)) in hands.iter().zip(&balls) {
                let p = sim.hand_position(h).unwrap();
                let d = (0..3)
                    .map(|k| (p[k] - centre[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    d <= *reach,
                    "{} hand {h:?} at {d} m > {reach}",
                    env.imitator().name
                );
                closest = closest.min(reach - d);
            }
        }
        // A bound, not a guess: the robots come within 30 cm of it.
        assert!(closest < 0.3, "{}: {closest}", env.imitator().name);
    }
}

/// The DB humanoid resolved as any imitator has its SL joints, arms and hands.
#[test]
fn the_generic_layout_of_the_db_humanoid_is_its_own() {
    let builtin = imitgym_sim::Scene::builtin().unwrap();
    let generic = imitgym_sim::Scene::imitator(imitgym_sim::BUILTIN_MJCF[1].1).unwrap();
    let (a, b) = (builtin.layout(), generic.layout());
    assert!(a.is_db_humanoid() && b.is_db_humanoid());
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.hand_geoms, b.hand_geoms);
    assert_eq!(a.hand_sites, b.hand_sites);
    // Another imitator's rest: every joint at 0, kept a tenth of its range inside its limits.
    let m = imitgym_sim::REST_LIMIT_MARGIN;
    let zeros: Vec<f64> = b
        .joints
        .iter()
        .map(|j| {
            let span = j.range[1] - j.range[0];
            0.0f64.clamp(j.range[0] + m * span, j.range[1] - m * span)
        })
        .collect();
    assert_eq!(b.rest, zeros);
}

/// The paper's agent's errors with `imitator` on `tasks` over `trials` seeds (printed).
fn paper_agent_errors(
    imitator: ImitatorSetting,
    tasks: &[&str],
    trials: usize,
) -> Vec<(String, f64, f64)> {
    let tasks: Vec<String> = tasks.iter().map(|t| t.to_string()).collect();
    let options = imitgym_agents::BenchmarkOptions {
        trials,
        workers: 2,
        progress: false,
        imitator,
        action_mode: ActionMode::HandTargets,
        ..Default::default()
    };
    let agents = [imitgym_agents::reference_agent("paper").unwrap()];
    let report = imitgym_agents::benchmark(&agents, &tasks, &options).unwrap();
    tasks
        .iter()
        .map(|task| {
            let s = report.summary(task, "paper").unwrap();
            for e in &s.episodes {
                eprintln!(
                    "{task} seed {}: error {:.1} %, retrieved {}, {:?}, {:?}",
                    e.seed,
                    e.error_percent,
                    e.retrieved,
                    e.score.as_ref().map(|s| s.terms.clone()),
                    e.failure
                );
            }
            (
                task.clone(),
                s.reproduction_error_percent.unwrap_or(100.0),
                s.retrieval_error_percent.unwrap_or(100.0),
            )
        })
        .collect()
}

/// Trials per task of the paper's agent with each test robot here (the README's 20-seed
/// figures come from `imitgym table1 --imitator`).
const AGENT_TRIALS: usize = 3;

/// The most a task's mean reproduction error may be over [`AGENT_TRIALS`] episodes: one
/// failed episode of three (doing nothing scores 100 %, as does an imitator that cannot reach).
const AGENT_MAX_ERROR: f64 = 100.0 / 3.0 + 1e-9;

fn assert_reproduced(errors: &[(String, f64, f64)]) {
    for (task, reproduction, retrieval) in errors {
        assert!(
            *reproduction <= AGENT_MAX_ERROR,
            "{task}: reproduction error {reproduction} %"
        );
        assert_eq!(*retrieval, 0.0, "{task}: the invariant was not retrieved");
    }
}

/// The paper's agent with the one-armed arm (hand paths in `hand_targets` mode): it discovers
/// the invariant from the DB humanoid's demonstrations and reproduces it with its own body,
/// the letters as the demonstrator's hand path.
#[test]
fn the_paper_agent_reproduces_box_tasks_with_a_one_armed_imitator() {
    let tasks = [
        "box-goal",
        "box-sequence",
        "box-direction",
        "gesture-letters",
    ];
    assert_reproduced(&paper_agent_errors(arm7(), &tasks, AGENT_TRIALS));
}

/// With the two-armed torso, every manipulation task, and the letters. It stands 4 cm further forward than the
/// DB humanoid's pelvis (its chest 1 cm from the table's edge): it cannot lean over the table
/// as the humanoid does.
#[test]
fn the_paper_agent_reproduces_every_manipulation_task_with_a_two_armed_imitator() {
    let tasks = [
        "box-goal",
        "box-sequence",
        "box-direction",
        "hand-choice",
        "hand-closest",
        "gesture-letters",
    ];
    let errors = paper_agent_errors(torso2_at([0.04, 0.0, 0.0]), &tasks, AGENT_TRIALS);
    assert_reproduced(&errors);
}

/// `--base auto`: the nearest base pose from which a hand reaches every place a box can be
/// put at, checked by the env's IK; a base that is fine is kept, one too far back is moved
/// forward, and a robot that cannot be placed within the search is an error that says how
/// close it came.
#[test]
fn the_base_pose_is_chosen_so_that_a_hand_reaches_every_box_place() {
    use imitgym_env::base_pose::{MAX_RAISE, choose_base, reach_points};
    let path = fixtures().join("robots/arm7.urdf");
    let at = |xyz: [f64; 3]| ImitatorOptions {
        hands: vec![hand("tool", [0.0, 0.0, 0.08])],
        base: imitgym_robot::Pose { xyz, rpy: [0.0; 3] },
        ..Default::default()
    };
    let kept = choose_base(&path, &at([0.0; 3])).unwrap();
    assert_eq!(kept.tried, 1);
    assert_eq!(kept.base.xyz, [0.0; 3]);
    assert_eq!(kept.reached.len(), reach_points().len());
    // 35 cm behind the pelvis the far corners are out of reach: moved forward, no further
    // than it must.
    let moved = choose_base(&path, &at([-0.35, 0.0, 0.0])).unwrap();
    assert!(moved.tried > 1);
    assert_eq!(moved.reached.len(), reach_points().len());
    assert!(
        moved.base.xyz[0] > -0.35 && moved.base.xyz[0] <= 0.05 + 1e-9,
        "{:?}",
        moved.base
    );
    assert!(
        moved
            .reached
            .iter()
            .all(|(_, h)| *h == imitgym_sim::Hand::Right)
    );
    // A metre under the floor, beyond the search's reach (which may raise an arm to the
    // table's height).
    match choose_base(&path, &at([0.0, 0.0, -1.0 - MAX_RAISE])) {
        Err(e @ EnvError::NotApplicable { .. }) => {
            let m = e.to_string();
            assert!(m.contains("arm7") && m.contains("reaches 0 of"), "{m}");
        }
        other => panic!("{other:?}"),
    }
}

/// Another imitator's letter is scored on its hand's path: one that does not draw scores 100 %.
#[test]
fn a_letter_not_drawn_by_another_imitator_scores_as_failed() {
    let mut env = env("gesture-letters", ActionMode::JointPosition, arm7()).unwrap();
    env.reset(Some(4), ResetOptions::default()).unwrap();
    let (_, last) = hold_rest(&mut env);
    let score = last.info.score.unwrap();
    assert_eq!(score.error_percent, 100.0, "{score:?}");
    assert!(score.terms.iter().any(|(k, v)| *k == "shape" && *v == 1.0));
}

/// The hand-path score tells the letters apart: another imitator drawing the demonstrator's
/// hand path of the episode's letter scores low, drawing any other letter's scores higher.
#[test]
fn another_imitators_letter_is_told_from_the_other_letters() {
    use imitgym_agents::paper::hand_path::{HandPusher, demonstrator_hand_path};
    use imitgym_env::gesture::{GestureVariation, Letter, plan_gesture};
    let mut env = env("gesture-letters", ActionMode::HandTargets, arm7()).unwrap();
    let (first, observed) = env.reset(Some(4), ResetOptions::default()).unwrap();
    let imitgym_env::Invariant::Letter(shown) = env.ground_truth().unwrap().invariant else {
        panic!("not a letter")
    };
    let chains = observed.imitator.hand_chains.clone().unwrap();
    let mut pusher = HandPusher::new(env.scene(), &chains).unwrap();
    let db = imitgym_sim::Scene::builtin().unwrap();
    let dt = env.dt();
    let mut errors = Vec::new();
    for letter in Letter::ALL {
        let traj = plan_gesture(
            &db,
            letter,
            &GestureVariation::NOMINAL,
            &imitgym_sim::REST_POSTURE,
        )
        .unwrap();
        let path = demonstrator_hand_path(&traj, 0.0, traj.duration(), dt).unwrap();
        let (targets, _) = pusher
            .follow(
                &first.joint_pos,
                &first.hand_pos,
                imitgym_sim::Hand::Right,
                &path,
                1.0,
                dt,
            )
            .unwrap()
            .unwrap();
        env.reset(Some(4), ResetOptions::default()).unwrap();
        let mut k = 0;
        let score = loop {
            let t = targets[k.min(targets.len() - 1)];
            k += 1;
            let step = env.step(&Action::HandTargets(t)).unwrap();
            if step.truncated || step.terminated {
                break step.info.score.unwrap();
            }
        };
        errors.push((letter, score.error_percent));
    }
    eprintln!("shown {shown:?}: {errors:?}");
    let own = errors.iter().find(|(l, _)| *l == shown).unwrap().1;
    assert!(own < 10.0, "{errors:?}");
    for (l, e) in &errors {
        if *l != shown {
            assert!(
                *e > own + 10.0,
                "letter {l:?} scores {e} against {own}: {errors:?}"
            );
        }
    }
}

/// A robot mounted where no hand reaches every place a box can be put at is refused the tasks
/// with boxes (it could not be scored fairly), by name and with how far it came; its gestures
/// need no table and are run.
#[test]
fn a_hand_without_collision_geometry_is_refused_the_box_tasks() {
    // The test arm with the `<collision>` of its last link and tool left out (as a published
    // humanoid's hands are, commented out): the hand would pass through the boxes.
    let (_dir, path) = edited_arm7(|text| {
        let stripped: String = text
            .lines()
            .map(|l| {
                if l.contains("<link name=\"link7\"") || l.contains("<link name=\"tool\"") {
                    let (a, rest) = l.split_once("<collision>").unwrap();
                    let (_, b) = rest.split_once("</collision>").unwrap();
                    format!("{a}{b}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        assert!(stripped.len() < text.len());
        stripped
    });
    let bare = ImitatorSetting::Urdf {
        path,
        options: ImitatorOptions {
            hands: vec![hand("tool", [0.0, 0.0, 0.08])],
            ..Default::default()
        },
    };
    match env("box-goal", ActionMode::HandTargets, bare.clone()) {
        Err(e @ EnvError::NotApplicable { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("box-goal") && m.contains("right hand has no colliding geometry"),
                "{m}"
            );
        }
        other => panic!("{other:?}"),
    }
    // The gestures need no contact.
    assert!(env("gesture-letters", ActionMode::HandTargets, bare).is_ok());
    // The arm as published has it.
    let sim = imitgym_sim::Simulation::new(
        env("box-goal", ActionMode::HandTargets, arm7())
            .unwrap()
            .scene(),
    );
    assert!(sim.hand_contact_gap(imitgym_sim::Hand::Right).unwrap() < 0.035);
}

#[test]
fn a_robot_that_cannot_reach_the_boxes_is_refused_the_box_tasks() {
    let far = ImitatorSetting::Urdf {
        path: fixtures().join("robots/arm7.urdf"),
        options: ImitatorOptions {
            hands: vec![hand("tool", [0.0, 0.0, 0.08])],
            base: imitgym_robot::Pose {
                xyz: [-0.8, 0.0, 0.0],
                rpy: [0.0; 3],
            },
            ..Default::default()
        },
    };
    match env("box-goal", ActionMode::HandTargets, far.clone()) {
        Err(e @ EnvError::NotApplicable { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("box-goal")
                    && m.contains("arm7")
                    && m.contains("reaches only 0 of the 13"),
                "{m}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(env("gesture-letters", ActionMode::JointPosition, far).is_ok());
    // Nearer, it reaches the near places but not the far corners: the count is of every
    // place it reaches, not of those before the first it does not (the far corners come
    // first).
    let nearer = |x: f64| ImitatorSetting::Urdf {
        path: fixtures().join("robots/arm7.urdf"),
        options: ImitatorOptions {
            hands: vec![hand("tool", [0.0, 0.0, 0.08])],
            base: imitgym_robot::Pose {
                xyz: [x, 0.0, 0.0],
                rpy: [0.0; 3],
            },
            ..Default::default()
        },
    };
    match env("box-goal", ActionMode::HandTargets, nearer(-0.3)) {
        Err(e @ EnvError::NotApplicable { .. }) => {
            let m = e.to_string();
            let n: usize = m
                .split("reaches only ")
                .nth(1)
                .and_then(|t| t.split(' ').next())
                .and_then(|k| k.parse().ok())
                .unwrap_or_else(|| panic!("{m}"));
            assert!(0 < n && n < 13, "{m}");
        }
        other => panic!("{other:?}"),
    }
}

/// A hand point on a link's origin whose z axis runs back up the arm (a wrist link's, as
/// JVRC-1's), with the hand's bulk below it: the tool axis points at the bulk
/// (`imitgym_env::TOOL_AXIS_MASS_OFFSET`), so that the fingers beyond the point are found
/// (`imitgym robot check` warns) and turned down to push, not up.
#[test]
fn a_wrist_hand_point_turns_its_fingers_down() {
    // The test arm with its last link and tool reaching along −z of the last joint's frame.
    let (_dir, path) = edited_arm7(|text| {
        let flipped: String = text
            .lines()
            .map(|l| {
                let l = if l.contains("<link name=\"link7\"") {
                    l.replace(" 0.02\"", " -0.02\"")
                } else if l.contains("<link name=\"tool\"")
                    || l.contains("<joint name=\"tool_fixed\"")
                {
                    l.replace(" 0.04\"", " -0.04\"")
                } else {
                    l.to_string()
                };
                format!("{l}\n")
            })
            .collect();
        assert_eq!(flipped.matches("-0.0").count(), 6 + 1, "{flipped}");
        flipped
    });
    let at_link7 = |path: std::path::PathBuf| ImitatorSetting::Urdf {
        path,
        options: ImitatorOptions {
            hands: vec![hand("link7", [0.0; 3])],
            ..Default::default()
        },
    };
    let bulk_and_overhang = |setting: ImitatorSetting| {
        let env = env("gesture-letters", ActionMode::HandTargets, setting).unwrap();
        let sim = imitgym_sim::Simulation::new(env.scene());
        let c = sim.hand_mass_centre(imitgym_sim::Hand::Right).unwrap();
        (
            c,
            imitgym_env::tool_overhangs(env.scene()).unwrap()[0].overhang,
        )
    };
    // Link7's 0.4 kg 2 cm and the tool's 0.2 kg 8 cm from the joint: 4 cm along the bulk.
    let (c, overhang) = bulk_and_overhang(at_link7(path));
    assert!(c[0].abs() < 1e-9 && c[1].abs() < 1e-9, "{c:?}");
    assert!((c[2] + 0.04).abs() < 1e-9, "{c:?}");
    // The tool box reaches 12 cm down its bulk, as the arm as published does up its z axis.
    assert!((overhang - 0.12).abs() < 1e-6, "{overhang}");
    let (c, published) = bulk_and_overhang(at_link7(fixtures().join("robots/arm7.urdf")));
    assert!((c[2] - 0.04).abs() < 1e-9, "{c:?}");
    assert!(
        (published - overhang).abs() < 1e-9,
        "{published} {overhang}"
    );
    const { assert!(imitgym_env::TOOL_AXIS_MASS_OFFSET < 0.04) };
}

/// `counterbalanced` carries the robot's weight outside its motors (MuJoCo's `gravcomp` on
/// every link): the test arm with a tenth of its motors' torque cannot hold its arm leaning
/// forward 1 rad at the shoulder, and holds it counterbalanced.
#[test]
fn a_counterbalanced_robot_holds_up_what_its_motors_alone_cannot() {
    let (_dir, path) = edited_arm7(|text| {
        text.replace("effort=\"80\"", "effort=\"8\"")
            .replace("effort=\"60\"", "effort=\"6\"")
            .replace("effort=\"20\"", "effort=\"2\"")
    });
    let lean_error = |counterbalanced: bool| {
        let setting = ImitatorSetting::Urdf {
            path: path.clone(),
            options: ImitatorOptions {
                hands: vec![hand("tool", [0.0, 0.0, 0.08])],
                counterbalanced,
                ..Default::default()
            },
        };
        let mut env = env("gesture-letters", ActionMode::JointPosition, setting).unwrap();
        let gravcomp = env.scene().model().body_gravcomp().contains(&1.0);
        assert_eq!(gravcomp, counterbalanced);
        env.reset(Some(1), ResetOptions::default()).unwrap();
        let mut q = env.scene().layout().rest.clone();
        let shoulder = env.scene().layout().joint_index("joint2").unwrap();
        q[shoulder] = 1.0;
        let action = Action::JointPosition(env.normalize_joint_position(&q));
        let mut last = None;
        for _ in 0..400 {
            last = Some(env.step(&action).unwrap().observation);
        }
        (last.unwrap().joint_pos[shoulder] - 1.0).abs()
    };
    let (alone, counterbalanced) = (lean_error(false), lean_error(true));
    assert!(alone > 0.3, "the weak motors held the arm: {alone} rad");
    assert!(
        counterbalanced < 1e-2,
        "counterbalanced: {counterbalanced} rad"
    );
}
