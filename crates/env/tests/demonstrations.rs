//! The demonstrator's five demonstrations: the event segmentation recovers exactly what it did,
//! the invariant is constant across the five, and every nuisance factor varies.

use imitgym_env::{Demonstrator, Invariant, StrategyKind};
use imitgym_sim::{Scene, Simulation};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Seeds per strategy (the issue asks for 20).
const SEEDS: u64 = 20;

fn check(strategy: StrategyKind) {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut demonstrator = Demonstrator::new(&scene).unwrap();
    let mut values: [std::collections::BTreeSet<usize>; 4] = Default::default();
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let inv = Invariant::draw(strategy, &mut rng);
        let demos = demonstrator
            .demonstrate(&mut sim, &inv, 5, 0.015, &mut rng)
            .unwrap();
        assert_eq!(demos.len(), 5);
        for (i, d) in demos.iter().enumerate() {
            let seen: Vec<_> = d
                .events
                .iter()
                .map(|e| (e.box_index, e.direction, e.hand, e.closer))
                .collect();
            let did: Vec<_> = d
                .pushes
                .iter()
                .map(|p| (p.box_index, p.direction, p.hand, p.closer))
                .collect();
            assert_eq!(
                seen, did,
                "{strategy:?} seed {seed} demo {i}: events {:#?}",
                d.events
            );
            for p in &d.pushes {
                match inv {
                    Invariant::Box(b) => assert_eq!(p.box_index, b),
                    Invariant::Direction(dir) => assert_eq!(p.direction, dir),
                    Invariant::Hand(h) => assert_eq!(p.hand, h),
                    Invariant::ClosestHand => assert!(p.closer),
                    Invariant::Sequence(_) | Invariant::Letter(_) => {}
                }
                values[0].insert(p.box_index);
                values[1].insert(p.direction.index());
                values[2].insert(p.hand.index());
                values[3].insert(usize::from(p.closer));
            }
            if let Invariant::Sequence(order) = inv {
                let boxes: Vec<usize> = d.pushes.iter().map(|p| p.box_index).collect();
                assert_eq!(boxes, order.to_vec());
            }
        }
    }
    // Each nuisance factor takes at least two values across the seeds.
    let names = ["box", "direction", "hand", "close-far"];
    let invariant_factor = match strategy {
        StrategyKind::S11 => Some(0),
        StrategyKind::S21 => Some(1),
        StrategyKind::S31 => Some(2),
        StrategyKind::S32 => Some(3),
        _ => None,
    };
    for (k, v) in values.iter().enumerate() {
        if Some(k) != invariant_factor && !(strategy == StrategyKind::S31 && k == 2) {
            assert!(
                v.len() >= 2,
                "{strategy:?}: nuisance {} took only {v:?}",
                names[k]
            );
        }
    }
}

#[test]
fn box_goal_s11() {
    check(StrategyKind::S11);
}

#[test]
fn box_sequence_s12() {
    check(StrategyKind::S12);
}

#[test]
fn box_direction_s21() {
    check(StrategyKind::S21);
}

#[test]
fn hand_choice_s31() {
    check(StrategyKind::S31);
}

#[test]
fn hand_closest_s32() {
    check(StrategyKind::S32);
}
