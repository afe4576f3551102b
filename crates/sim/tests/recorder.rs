//! The recorder samples at the paper's rates and differentiates accurately.

use imitgym_sim::{Command, Frame, N_BOXES, N_JOINTS, REST_POSTURE, Recorder, Scene, Simulation};

/// Frames of a time that is not finite or not after the last are dropped (a NaN time made the
/// recorder loop for ever), and an infinite duration reserves room for a while, not for ever.
#[test]
fn frames_out_of_time_are_dropped() {
    let frame = |t: f64| Frame {
        t,
        boxes: [[t, 0.0, 0.0]; N_BOXES],
        joints: [t; N_JOINTS].into(),
        hands: [[0.0, t, 0.0]; 2].into(),
        contacts: [[false; N_BOXES]; 2].into(),
    };
    let record = |times: &[f64]| {
        let mut rec = Recorder::for_duration(f64::INFINITY);
        for &t in times {
            rec.push(&frame(t));
        }
        rec.finish()
    };
    let clean = record(&[0.0, 0.1, 0.2, 0.3]);
    let noisy = record(&[
        f64::NAN,
        0.0,
        0.1,
        f64::INFINITY,
        0.05,
        0.1,
        f64::NAN,
        0.2,
        f64::NEG_INFINITY,
        0.3,
    ]);
    assert_eq!(noisy, clean);
    assert_eq!(clean.joint_time.len(), 31);
}

/// x(t) = A sin(ω t): the recorder's velocity and acceleration against the analytic ones.
#[test]
fn derivatives_match_an_analytic_trajectory() {
    let (a, w) = (0.1, 2.0 * std::f64::consts::PI * 0.5); // 10 cm at 0.5 Hz, a slow push
    let mut rec = Recorder::new();
    let dt = 0.002; // fed at the physics rate
    for n in 0..=1500 {
        let t = n as f64 * dt;
        let x = a * (w * t).sin();
        rec.push(&Frame {
            t,
            boxes: [[x, 0.0, 0.0]; N_BOXES],
            joints: [x; N_JOINTS].into(),
            hands: [[0.0, x, 0.0]; 2].into(),
            contacts: [[n == 700; N_BOXES]; 2].into(),
        });
    }
    let r = rec.finish();
    // 3 s at 60 Hz and 100 Hz, both ends included.
    assert_eq!(r.box_time.len(), 181);
    assert_eq!(r.joint_time.len(), 301);
    assert!((r.box_time[1] - 1.0 / 60.0).abs() < 1e-12);
    assert!((r.joint_time[1] - 0.01).abs() < 1e-12);
    let mut worst = [0.0f64; 4];
    for (i, &t) in r.box_time.iter().enumerate().skip(2).take(176) {
        worst[0] = worst[0].max((r.box_pos[[i, 1, 0]] - a * (w * t).sin()).abs());
        worst[1] = worst[1].max((r.box_vel[[i, 1, 0]] - a * w * (w * t).cos()).abs());
        worst[2] = worst[2].max((r.box_acc[[i, 1, 0]] + a * w * w * (w * t).sin()).abs());
    }
    for (i, &t) in r.joint_time.iter().enumerate().skip(2).take(296) {
        worst[3] = worst[3].max((r.joint_vel[[i, 5]] - a * w * (w * t).cos()).abs());
        assert!((r.hand_vel[[i, 1, 1]] - r.joint_vel[[i, 5]]).abs() < 1e-12);
    }
    eprintln!(
        "worst errors: pos {:.2e} m, vel {:.2e} m/s, acc {:.2e} m/s², joint vel {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    // Linear interpolation of 2 ms frames: position error <= A ω² dt² / 8.
    assert!(worst[0] < 1e-6);
    // Central differences: error ≈ A ω³ h² / 6 (h = 1/60 s): 1.4e-4 m/s; acceleration likewise.
    assert!(worst[1] < 2e-4, "velocity error {}", worst[1]);
    assert!(worst[2] < 2e-3, "acceleration error {}", worst[2]);
    assert!(worst[3] < 1e-4, "joint velocity error {}", worst[3]);
    // The single-frame contact at t = 1.4 s is kept in the 100 Hz sample that follows it.
    let hits: Vec<usize> = (0..r.joint_time.len())
        .filter(|&i| r.contacts[[i, 0, 2]])
        .collect();
    assert_eq!(hits, vec![140]);
}

#[test]
fn recording_a_simulation_gives_the_paper_rates() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    sim.start_recording(Recorder::new());
    for _ in 0..100 {
        sim.step(Command::hold(&REST_POSTURE)).unwrap();
    }
    let r = sim.finish_recording().unwrap();
    assert_eq!(r.joint_time.len(), 101); // 0 ..= 1 s at 100 Hz
    assert_eq!(r.box_time.len(), 61); // 0 ..= 1 s at 60 Hz
    assert_eq!(r.joint_pos.dim(), (101, 30));
    assert_eq!(r.box_pos.dim(), (61, 3, 3));
    assert_eq!(r.hand_pos.dim(), (101, 2, 3));
    // Holding still: the boxes rest on the table (settling into the soft contact by a fraction
    // of a millimetre) and the joints stay at rest.
    for b in 0..3 {
        for k in 0..3 {
            let d = (r.box_pos[[60, b, k]] - r.box_pos[[0, b, k]]).abs();
            assert!(d < 1e-3, "box {b} axis {k} moved {d} m");
        }
    }
    assert!((r.joint_pos[[100, 6]] - REST_POSTURE[6]).abs() < 1e-3);
}
