//! The scene's sleeping islands (`mjcf/scene.xml`): boxes at rest leave the physics, wake when
//! something awake touches them, and a checkpoint or a copy keeps them bit for bit where the
//! integration state alone does not.

use imitgym_sim::{BoxPose, Command, N_BOXES, REST_POSTURE, Scene, Simulation};

/// Holds the rest posture for `steps` control steps.
fn hold(sim: &mut Simulation, steps: usize) {
    for _ in 0..steps {
        let out = sim.step(Command::hold(&REST_POSTURE)).unwrap();
        assert!(out.diverged.is_none());
    }
}

/// A simulation whose boxes have come to rest and fallen asleep.
fn asleep() -> Simulation {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    assert_eq!(sim.boxes_asleep(), [false; N_BOXES], "awake after a reset");
    hold(&mut sim, 50);
    sim
}

#[test]
fn boxes_at_rest_fall_asleep_and_stay_put() {
    let mut sim = asleep();
    assert_eq!(sim.boxes_asleep(), [true; N_BOXES]);
    let before: Vec<BoxPose> = (0..N_BOXES).map(|b| sim.box_pose(b).unwrap()).collect();
    hold(&mut sim, 100);
    for (b, pose) in before.iter().enumerate() {
        assert_eq!(&sim.box_pose(b).unwrap(), pose, "box {b} moved asleep");
    }
    // The robot, actuated, never sleeps: it still tracks a new target.
    let mut q = REST_POSTURE;
    q[3] += 0.2;
    let at = sim.joint_positions()[3];
    for _ in 0..20 {
        sim.step(Command::hold(&q)).unwrap();
    }
    assert!(sim.joint_positions()[3] - at > 0.05);
}

#[test]
fn a_box_dropped_on_a_sleeping_box_wakes_it() {
    let mut sim = asleep();
    // Box 1 straight above box 0: moving it wakes it (its position changed), and when it
    // lands the contact wakes box 0.
    let below = sim.box_pose(0).unwrap();
    let mut above = below;
    above.pos[2] += 0.2;
    sim.set_box_pose(1, &above).unwrap();
    let mut woke = false;
    for _ in 0..40 {
        sim.step(Command::hold(&REST_POSTURE)).unwrap();
        woke |= !sim.boxes_asleep()[0];
    }
    assert!(woke, "box 0 slept through a box landing on it");
    let after = sim.box_pose(0).unwrap();
    assert!(
        (after.pos[2] - below.pos[2]).abs() > 1e-6
            || after.pos[..2] != below.pos[..2]
            || after.quat != below.quat,
        "box 0 took the landing without moving at all"
    );
}

#[test]
fn a_checkpoint_and_a_copy_keep_sleeping_boxes_bit_for_bit() {
    let mut sim = asleep();
    let scene = Scene::builtin().unwrap();
    let saved = sim.checkpoint();
    let mut copy = Simulation::new(&scene);
    copy.copy_from(&sim).unwrap();
    let mut woken = Simulation::new(&scene);
    woken.set_state(&sim.state()).unwrap();
    assert_eq!(
        woken.boxes_asleep(),
        [false; N_BOXES],
        "set_state wakes what sleeps"
    );
    // Something happens: a box dropped onto another.
    let run = |s: &mut Simulation| {
        let mut above = s.box_pose(0).unwrap();
        above.pos[2] += 0.2;
        s.set_box_pose(1, &above).unwrap();
        let mut q = REST_POSTURE;
        for k in 0..120 {
            q[3] = -0.2 + 0.002 * k as f64;
            s.step(Command::hold(&q)).unwrap();
        }
        (s.state(), s.boxes_asleep())
    };
    let first = run(&mut sim);
    sim.restore(&saved).unwrap();
    assert_eq!(run(&mut sim), first, "restored from the checkpoint");
    assert_eq!(run(&mut copy), first, "copied with copy_from");
    // The integration state alone: the same motion, not the same bits.
    let (state, _) = run(&mut woken);
    assert_ne!(state.digest(), first.0.digest());
    let worst = state
        .qpos
        .iter()
        .zip(&first.0.qpos)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "set_state's run strayed {worst}");
}

#[test]
fn set_state_wakes_a_sleeping_simulation() {
    // Into itself: the same bits written back, yet every island awake afterwards.
    let mut sim = asleep();
    let state = sim.state();
    sim.set_state(&state).unwrap();
    assert_eq!(sim.boxes_asleep(), [false; N_BOXES]);
    assert_eq!(sim.state(), state);
}

#[test]
fn the_floor_s_bare_steps_keep_one_box_awake() {
    let mut sim = asleep();
    let state = sim.state();
    sim.set_state(&state).unwrap();
    sim.raw_mj_steps_with_box_awake(500, 1);
    assert_eq!(sim.boxes_asleep(), [true, false, true]);
    // Plain steps let it sleep again.
    sim.raw_mj_steps(50);
    assert_eq!(sim.boxes_asleep(), [true; N_BOXES]);
}
