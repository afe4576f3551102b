//! The reach primitive and pushing a box, in MuJoCo physics with the tracking controller.

use imitgym_sim::{Hand, REST_POSTURE, ReachPlanner, Scene, Simulation};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn right_hand_reaches_above_a_box_within_1_cm_of_the_commanded_pose() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let b = sim.box_pose(2).unwrap().pos; // blue, on the right
    let above = [b[0], b[1], b[2] + 0.12];
    let mut planner = ReachPlanner::new(&scene, Hand::Right, false).unwrap();
    let traj = planner.plan(&REST_POSTURE, &[above], 0.8).unwrap();
    // The commanded joint-space target and its hand position (forward kinematics).
    let (_, knots) = traj.knots();
    let target_q = *knots.last().unwrap();
    let mut probe = Simulation::new(&scene);
    probe.set_joint_positions(&target_q).unwrap();
    let commanded_hand = probe.hand_position(Hand::Right).unwrap();
    assert!(
        dist(commanded_hand, above) < 1e-3,
        "IK put the hand {} m from the point",
        dist(commanded_hand, above)
    );
    // A NaN time samples the start, as times before it do (it underflowed an index); a
    // settle that is not finite is an error, not a loop for ever.
    assert_eq!(traj.sample(f64::NAN), traj.sample(-1.0));
    assert!(matches!(
        traj.follow(&mut sim, f64::INFINITY),
        Err(imitgym_sim::SimError::NonFinite { what: "settle", .. })
    ));
    let out = traj.follow(&mut sim, 0.5).unwrap();
    assert!(out.diverged.is_none());
    let d = dist(sim.hand_position(Hand::Right).unwrap(), commanded_hand);
    assert!(d < 0.01, "hand ends {d} m from the commanded pose");
}

#[test]
fn pushing_a_box_moves_it_without_passing_through_table_or_hand() {
    let scene = Scene::builtin().unwrap();
    let layout = scene.layout();
    let mut sim = Simulation::new(&scene);
    let b0 = sim.box_pose(2).unwrap().pos;
    let c = 0.10; // the paper's 10 cm
    // Approach from above and behind, then the paper's three points along +x, then lift.
    let points = [
        [b0[0] - c, b0[1], b0[2] + 0.10],
        [b0[0] - c, b0[1], b0[2]],
        [b0[0], b0[1], b0[2]],
        [b0[0] + c, b0[1], b0[2]],
        [b0[0] + c, b0[1], b0[2] + 0.10],
    ];
    let mut planner = ReachPlanner::new(&scene, Hand::Right, true).unwrap();
    let traj = planner.plan(&REST_POSTURE, &points, 0.7).unwrap();
    let dt = sim.control_dt();
    let mut closest = [f64::INFINITY; 3];
    let mut lowest_box = f64::INFINITY;
    let mut touched = false;
    let steps = ((traj.duration() + 0.5) / dt).ceil() as usize;
    for k in 0..steps {
        let (q, qd, qdd) = traj.sample(k as f64 * dt);
        let out = sim
            .step(imitgym_sim::Command::Track(imitgym_sim::JointReference {
                q: &q,
                qd: Some(&qd),
                qdd: Some(&qdd),
            }))
            .unwrap();
        assert!(out.diverged.is_none());
        let hand = sim.hand_position(Hand::Right).unwrap();
        for (i, p) in points[1..4].iter().enumerate() {
            closest[i] = closest[i].min(dist(hand, *p));
        }
        lowest_box = lowest_box.min(sim.box_pose(2).unwrap().pos[2]);
        touched |= sim.hand_box_contacts()[0][2];
        // The hand plate never sinks into the box (MuJoCo's soft contacts allow millimetres).
        assert!(
            sim.max_penetration() < 0.005,
            "penetration {} m at t = {}",
            sim.max_penetration(),
            sim.time()
        );
    }
    let b1 = sim.box_pose(2).unwrap().pos;
    let moved = ((b1[0] - b0[0]).powi(2) + (b1[1] - b0[1]).powi(2)).sqrt();
    eprintln!(
        "box moved {moved:.3} m; closest approach to the 3 points {closest:?}; lowest box z {lowest_box:.4}"
    );
    assert!(touched, "the hand touched the box");
    assert!(moved > 0.05, "box moved only {moved} m");
    assert!(b1[0] - b0[0] > 0.05, "box pushed along +x");
    let half = layout.boxes[2].half_size;
    assert!(
        lowest_box > layout.table_height + half - 0.003,
        "box sank into the table: z = {lowest_box}"
    );
    for (i, d) in closest.iter().enumerate() {
        assert!(*d < 0.01, "hand passed {d} m from target point {i}");
    }
}

#[test]
fn both_hands_reach_around_every_box_with_the_trunk() {
    // The reason for the SAA zero offset in mjcf/generate_db_humanoid.py: each hand reaches
    // 10 cm before and after every box of the default layout, along x and y.
    let scene = Scene::builtin().unwrap();
    let sim = Simulation::new(&scene);
    for hand in Hand::BOTH {
        let mut planner = ReachPlanner::new(&scene, hand, true).unwrap();
        for b in 0..3 {
            let p = sim.box_pose(b).unwrap().pos;
            for (dx, dy) in [(-0.1, 0.0), (0.1, 0.0), (0.0, -0.1), (0.0, 0.1)] {
                let target = [p[0] + dx, p[1] + dy, p[2]];
                let above = [target[0], target[1], target[2] + 0.1];
                if let Err(e) = planner.plan(&REST_POSTURE, &[above, target], 0.5) {
                    panic!("{hand:?} hand cannot reach {target:?} around box {b}: {e}");
                }
            }
        }
    }
}

#[test]
fn unreachable_and_malformed_targets_are_errors_not_panics() {
    let scene = Scene::builtin().unwrap();
    let mut planner = ReachPlanner::new(&scene, Hand::Right, false).unwrap();
    let far = planner.plan(&REST_POSTURE, &[[2.0, 0.0, 1.0]], 0.5);
    assert!(
        matches!(
            far,
            Err(imitgym_sim::ReachError::Unreachable { index: 0, .. })
        ),
        "{far:?}"
    );
    assert!(
        planner
            .plan(&REST_POSTURE, &[[f64::NAN, 0.0, 1.0]], 0.5)
            .is_err()
    );
    assert!(
        planner
            .plan(&REST_POSTURE, &[[0.3, -0.2, 1.0]], 0.0)
            .is_err()
    );
}
