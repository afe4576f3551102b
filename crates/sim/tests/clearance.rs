//! `Clearance`: distances between the arms and the boxes by MuJoCo's geometry, at a posture and
//! over a sweep of postures, agreeing with each other and with where the hands are.

use imitgym_sim::{BoxPose, Clearance, Hand, N_BOXES, REST_POSTURE, Scene, SimError, Simulation};

fn boxes_at(sim: &Simulation) -> [BoxPose; N_BOXES] {
    std::array::from_fn(|b| sim.box_pose(b).unwrap())
}

#[test]
fn distances_at_a_posture_and_over_a_sweep() {
    let scene = Scene::builtin().unwrap();
    let sim = Simulation::new(&scene);
    let mut c = Clearance::new(&scene);
    let mut boxes = boxes_at(&sim);
    // At rest no arm touches a box (the green box stands 3.7 cm from the left forearm), and
    // the cap is the answer when nothing is closer.
    c.set(&REST_POSTURE, &boxes).unwrap();
    for b in 0..N_BOXES {
        let d = c.to_box(b, 0.05).unwrap();
        assert!(
            d > 0.01 && d <= 0.05,
            "box {b} is {d} m from an arm at rest"
        );
    }
    assert_eq!(c.to_box(0, 0.02).unwrap(), 0.02);
    // A box where the right hand is overlaps its palm; 30 cm below the hand it does not.
    let hand = sim.hand_position(Hand::Right).unwrap();
    boxes[0].pos = hand;
    c.set(&REST_POSTURE, &boxes).unwrap();
    let touching = c.to_box(0, 0.05).unwrap();
    assert!(touching < 0.0, "a box at the hand is {touching} m from it");
    boxes[0].pos = [hand[0], hand[1], hand[2] - 0.3];
    c.set(&REST_POSTURE, &boxes).unwrap();
    let below = c.to_box(0, 0.5).unwrap();
    assert!(
        below > 0.1 && below < 0.3,
        "30 cm below the hand: {below} m"
    );
    // The sweep of the rest posture gives the same distances as the posture itself.
    let rest: &[f64] = &REST_POSTURE;
    let sweep = c.sweep([rest], 10.0).unwrap();
    assert!(!sweep.is_empty());
    let at_hand = BoxPose {
        pos: hand,
        quat: [1.0, 0.0, 0.0, 0.0],
    };
    assert!((c.sweep_to_box(&sweep, 0, &at_hand, 0.05).unwrap() - touching).abs() < 1e-9);
    let far = BoxPose {
        pos: [hand[0], hand[1], hand[2] - 0.3],
        quat: [1.0, 0.0, 0.0, 0.0],
    };
    assert!((c.sweep_to_box(&sweep, 0, &far, 0.5).unwrap() - below).abs() < 1e-9);
    // Nothing of the rest posture reaches below the floor.
    assert!(c.sweep([rest], -1.0).unwrap().is_empty());
}

#[test]
fn bad_input_is_a_typed_error() {
    let scene = Scene::builtin().unwrap();
    let sim = Simulation::new(&scene);
    let mut c = Clearance::new(&scene);
    let boxes = boxes_at(&sim);
    assert!(matches!(
        c.set(&REST_POSTURE[..10], &boxes),
        Err(SimError::Length { .. })
    ));
    let mut nan = REST_POSTURE;
    nan[3] = f64::NAN;
    assert!(matches!(
        c.set(&nan, &boxes),
        Err(SimError::NonFinite { .. })
    ));
    assert!(matches!(
        c.to_box(3, 0.05),
        Err(SimError::OutOfRange { .. })
    ));
}
