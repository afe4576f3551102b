//! The computed-torque tracker holds DB against gravity and never diverges on random targets.

use imitgym_sim::{Command, JointReference, N_JOINTS, REST_POSTURE, Scene, SimError, Simulation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn holds_the_rest_posture_against_gravity_for_5_s() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let out = sim.step(Command::hold(&REST_POSTURE)).unwrap();
        assert!(out.diverged.is_none());
        let q = sim.joint_positions();
        for i in 0..N_JOINTS {
            worst = worst.max((q[i] - REST_POSTURE[i]).abs());
        }
    }
    assert!((sim.time() - 5.0).abs() < 1e-9);
    assert!(worst < 0.01, "worst joint error {worst} rad");
    // Gravity is really acting: the shoulders need torque to hold the arms up.
    let tau = sim.joint_torques();
    let eb = scene.layout().joint_index("R_EB").unwrap();
    assert!(tau[eb].abs() > 1.0, "R_EB torque {}", tau[eb]);
}

#[test]
fn sixty_seconds_of_random_targets_never_diverge() {
    let scene = Scene::builtin().unwrap();
    let layout = scene.layout();
    let mut sim = Simulation::new(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (lo, hi) = (layout.lower_limits(), layout.upper_limits());
    let mut from = REST_POSTURE;
    // A new random in-limit posture every second, reached by a smooth (cosine) blend.
    for _segment in 0..60 {
        let to: [f64; N_JOINTS] = std::array::from_fn(|i| rng.random_range(lo[i]..=hi[i]));
        for k in 0..100 {
            let s = k as f64 / 100.0;
            let w = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
            let wd = 0.5 * std::f64::consts::PI * (std::f64::consts::PI * s).sin(); // per second
            let q: [f64; N_JOINTS] = std::array::from_fn(|i| from[i] + w * (to[i] - from[i]));
            let qd: [f64; N_JOINTS] = std::array::from_fn(|i| wd * (to[i] - from[i]));
            let out = sim
                .step(Command::Track(JointReference {
                    q: &q,
                    qd: Some(&qd),
                    qdd: None,
                }))
                .unwrap();
            assert!(out.diverged.is_none(), "diverged at t = {}", sim.time());
        }
        from = to;
    }
    assert!((sim.time() - 60.0).abs() < 1e-6);
    assert!(sim.state().qpos.iter().all(|v| v.is_finite()));
}

#[test]
fn tracks_a_moving_reference_closely() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let eb = scene.layout().joint_index("R_EB").unwrap();
    let mut worst = 0.0f64;
    for k in 0..200 {
        let t = k as f64 * 0.01;
        let mut q = REST_POSTURE;
        let mut qd = [0.0; N_JOINTS];
        let mut qdd = [0.0; N_JOINTS];
        q[eb] = 1.7 - 0.3 * (2.0 * t).cos(); // the hand moves up and down, clear of the table
        qd[eb] = 0.6 * (2.0 * t).sin(); // zero at t = 0, where the arm starts at rest
        qdd[eb] = 1.2 * (2.0 * t).cos();
        if k == 0 {
            sim.set_joint_positions(&q).unwrap();
        }
        sim.step(Command::Track(JointReference {
            q: &q,
            qd: Some(&qd),
            qdd: Some(&qdd),
        }))
        .unwrap();
        let want = 1.7 - 0.3 * (2.0 * (t + 0.01)).cos();
        worst = worst.max((sim.joint_positions()[eb] - want).abs());
    }
    assert!(worst < 0.005, "worst elbow error {worst}");
}

#[test]
fn bad_commands_are_typed_errors_and_simulate_nothing() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let short = [0.0; 29];
    assert!(matches!(
        sim.step(Command::hold(&short)),
        Err(SimError::Length {
            expected: 30,
            got: 29,
            ..
        })
    ));
    let mut nan = REST_POSTURE;
    nan[4] = f64::NAN;
    assert!(matches!(
        sim.step(Command::hold(&nan)),
        Err(SimError::NonFinite { index: 4, .. })
    ));
    let mut inf = [0.0; N_JOINTS];
    inf[0] = f64::INFINITY;
    assert!(matches!(
        sim.step(Command::Torque(&inf)),
        Err(SimError::NonFinite { index: 0, .. })
    ));
    let qd = [0.0; 31];
    let r = JointReference {
        q: &REST_POSTURE,
        qd: Some(&qd),
        qdd: None,
    };
    assert!(matches!(
        sim.step(Command::Track(r)),
        Err(SimError::Length { got: 31, .. })
    ));
    assert!(matches!(
        sim.set_joint_positions(&short),
        Err(SimError::Length { .. })
    ));
    assert_eq!(sim.steps(), 0, "a rejected command must not advance time");
}

#[test]
fn torques_are_clipped_to_the_limits() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    sim.step(Command::Torque(&[1e6; N_JOINTS])).unwrap();
    for (t, j) in sim.joint_torques().iter().zip(&scene.layout().joints) {
        assert!(t.abs() <= j.torque_limit + 1e-12);
    }
}

#[test]
fn same_commands_give_bit_identical_states_and_a_copy_replays_exactly() {
    let scene = Scene::builtin().unwrap();
    let run = || {
        let mut sim = Simulation::new(&scene);
        let mut q = REST_POSTURE;
        for k in 0..150 {
            q[3] = -0.2 + 0.01 * k as f64;
            sim.step(Command::hold(&q)).unwrap();
        }
        sim
    };
    let (a, b) = (run(), run());
    assert_eq!(a.state(), b.state());
    assert_eq!(a.state().digest(), b.state().digest());
    // Copying the simulation (its boxes asleep by now: tests/sleep.rs) and replaying gives the
    // same bits as never stopping.
    let mut c = Simulation::new(&scene);
    c.copy_from(&a).unwrap();
    let mut a = a;
    for _ in 0..20 {
        a.step(Command::hold(&REST_POSTURE)).unwrap();
        c.step(Command::hold(&REST_POSTURE)).unwrap();
    }
    assert_eq!(a.state().digest(), c.state().digest());
    // A different command gives a different state.
    let mut d = Simulation::new(&scene);
    d.step(Command::hold(&[0.1; N_JOINTS])).unwrap();
    let mut e = Simulation::new(&scene);
    e.step(Command::hold(&REST_POSTURE)).unwrap();
    assert_ne!(d.state().digest(), e.state().digest());
}

#[test]
fn physics_divergence_is_reported_not_fatal() {
    // A model that blows up: a hinge with a huge initial velocity and no damping, one step.
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut st = sim.state();
    st.qvel.iter_mut().for_each(|v| *v = 1e12);
    sim.set_state(&st).unwrap();
    let out = sim.step(Command::Torque(&[0.0; N_JOINTS])).unwrap();
    assert!(out.diverged.is_some(), "{out:?}");
    // The simulation is still usable afterwards.
    sim.reset();
    assert!(
        sim.step(Command::hold(&REST_POSTURE))
            .unwrap()
            .diverged
            .is_none()
    );
    // The same divergence again, after a state was set or straight on: reported each time
    // (MuJoCo's reset after a bad acceleration sets its warning's count back to 1, which
    // once read as nothing new), and steps that do not diverge are not reported.
    for _ in 0..3 {
        sim.set_state(&st).unwrap();
        let out = sim.step(Command::Torque(&[0.0; N_JOINTS])).unwrap();
        assert!(out.diverged.is_some(), "{out:?}");
    }
    sim.reset();
    for _ in 0..5 {
        assert!(
            sim.step(Command::hold(&REST_POSTURE))
                .unwrap()
                .diverged
                .is_none()
        );
    }
}

#[test]
fn physics_time_counts_the_physics_steps_only() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    assert_eq!(sim.physics_time(), std::time::Duration::ZERO);
    let saved = sim.checkpoint();
    let t = std::time::Instant::now();
    for _ in 0..50 {
        sim.step(Command::hold(&REST_POSTURE)).unwrap();
    }
    let wall = t.elapsed();
    let physics = sim.physics_time();
    assert!(
        physics > std::time::Duration::ZERO && physics < wall,
        "{physics:?} of {wall:?}"
    );
    // A rejected command simulates nothing; going back in the state does not turn it back.
    assert!(sim.step(Command::hold(&[f64::NAN; N_JOINTS])).is_err());
    sim.restore(&saved).unwrap();
    sim.reset();
    assert_eq!(sim.physics_time(), physics);
}

/// A light wrist with 1 N m of dry friction (as published arms have): the servo's
/// inertia-scaled torque alone stalls 3.2e-2 rad away from rest (measured with the
/// compensation taken out); with it the rest is held well within the 1e-2 rad `robot check`
/// asks.
#[test]
fn dry_friction_is_compensated() {
    let wrist = |frictionloss: f64| {
        format!(
            r#"<mujoco><worldbody><body name="wrist" pos="0 0 1.5">
                 <inertial pos="0.05 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/>
                 <joint name="w" type="hinge" axis="0 1 0" range="-1 1" armature="0.01"
                        frictionloss="{frictionloss}"/>
               </body></worldbody>
               <actuator><motor name="w" joint="w" ctrllimited="true" ctrlrange="-8 8"/></actuator>
             </mujoco>"#
        )
    };
    let held = imitgym_sim::hold_rest(&wrist(1.0), 2.0).unwrap();
    assert!(!held.diverged);
    assert!(
        held.max_error[0] < imitgym_sim::FRICTION_BAND * 2.0,
        "{:?}",
        held.max_error
    );
    // Without friction the same wrist is held as tightly: the compensation adds nothing there.
    let free = imitgym_sim::hold_rest(&wrist(0.0), 2.0).unwrap();
    assert!(free.max_error[0] < 1e-4, "{:?}", free.max_error);
}
