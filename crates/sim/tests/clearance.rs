//! `Clearance`: distances between the arms and the boxes by MuJoCo's geometry, at a posture and
//! over a sweep of postures, agreeing with each other and with where the hands are; the arms'
//! sweep measured against placed boxes gives exactly the distances of a posture at a time.

use imitgym_sim::{
    BoxPose, Clearance, Hand, N_BOXES, N_JOINTS, REST_POSTURE, Scene, SimError, Simulation,
};
use rand::{Rng, SeedableRng};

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

/// Postures scattered about the rest posture (±0.6 rad a joint), and boxes placed about the
/// hands at those postures, turned any way (their quaternions a little off unit length, as a
/// simulation leaves them): `least_to_box` must give, bit for bit, `to_box` after `set` at
/// each posture (a sweep of one posture), and over the sweep of all the least of those, which
/// is what the demonstrator measured before; the scratch data holds other boxes' poses when it
/// is asked, so the poses measured are the placement's.
#[test]
fn a_sweep_against_placed_boxes_gives_the_distances_of_each_posture() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut c = Clearance::new(&scene);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2005);
    let (mut near, mut overlapping, mut compared) = (0, 0, 0);
    for _ in 0..12 {
        let postures: Vec<[f64; N_JOINTS]> = (0..8)
            .map(|_| REST_POSTURE.map(|q| q + rng.random_range(-0.6..0.6)))
            .collect();
        let sweep = c.arm_sweep(postures.iter().map(|q| q.as_slice())).unwrap();
        for _ in 0..6 {
            // About a hand of one of the postures.
            let q = postures[rng.random_range(0..postures.len())];
            sim.set_joint_positions(&q).unwrap();
            let boxes: [BoxPose; N_BOXES] = std::array::from_fn(|_| {
                let hand = sim
                    .hand_position(if rng.random_bool(0.5) {
                        Hand::Right
                    } else {
                        Hand::Left
                    })
                    .unwrap();
                let quat: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let norm = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
                let off = 1.0 + rng.random_range(-1e-12..1e-12);
                BoxPose {
                    pos: hand.map(|x| x + rng.random_range(-0.15..0.15)),
                    quat: quat.map(|v| v / norm * off),
                }
            });
            let placed = c.place(&boxes).unwrap();
            // Elsewhere, so that the scratch data holds other poses than those measured.
            let away: [BoxPose; N_BOXES] = std::array::from_fn(|o| BoxPose {
                pos: [0.3, 0.1 * o as f64, 2.0],
                quat: [1.0, 0.0, 0.0, 0.0],
            });
            for max in [0.02_f64, 0.05, 0.3] {
                for b in 0..N_BOXES {
                    let mut each = max;
                    for q in &postures {
                        c.set(q, &boxes).unwrap();
                        let at_q = c.to_box(b, max).unwrap();
                        each = each.min(at_q);
                        let one = c.arm_sweep([q.as_slice()]).unwrap();
                        c.set(q, &away).unwrap();
                        let swept_q = c.least_to_box(&one, b, &placed, max).unwrap();
                        assert_eq!(swept_q, at_q, "box {b} at {:?}, max {max}", boxes[b]);
                    }
                    c.set(&postures[0], &away).unwrap();
                    let swept = c.least_to_box(&sweep, b, &placed, max).unwrap();
                    assert_eq!(swept, each, "box {b} at {:?}, max {max}", boxes[b]);
                    compared += 1;
                    near += usize::from(each < max);
                    overlapping += usize::from(each < 0.0);
                }
            }
        }
    }
    // Not a comparison of caps: many are measured distances, some of them overlaps.
    assert!(
        near > compared / 4 && overlapping > 10,
        "{near} of {compared} within the cap, {overlapping} overlapping"
    );
    let rest = c.arm_sweep([REST_POSTURE.as_slice()]).unwrap();
    let placed = c.place(&boxes_at(&sim)).unwrap();
    assert!(matches!(
        c.least_to_box(&rest, 3, &placed, 0.05),
        Err(SimError::OutOfRange { .. })
    ));
    let mut bad = boxes_at(&sim);
    bad[1].quat[2] = f64::NAN;
    assert!(matches!(c.place(&bad), Err(SimError::NonFinite { .. })));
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
