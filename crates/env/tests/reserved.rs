//! The reserved reproduction layout (`BoxLayout::reserved`, the default relocated reproduction):
//! where it is drawn, and why there. A box in `RESERVED_REGIONS` lies under the strokes or arms
//! of few of the demonstrator's pushes from the slots; a box nearer the robot under most of
//! them, so the demonstrations could not keep clear of it. And the layouts it reserves leave
//! the demonstrations possible (`RESERVED_DEMONSTRABLE_SHARE`).

use imitgym_env::BoxLayout;
use imitgym_env::Demonstrator;
use imitgym_env::demonstrator::{CLEARANCE_STRIDE, RESERVED_PLAN_MARGIN};
use imitgym_env::direction::Direction;
use imitgym_env::layout::{
    RELOCATION_ARM_CLEARANCE, RELOCATION_MIN_ABS_Y, RELOCATION_SPACING, RESERVED_REGIONS,
    RESERVED_SLOT_DISTANCE, Stroke, slot_centres,
};
use imitgym_sim::{BoxPose, Clearance, Hand, REST_POSTURE, Scene, Simulation, Sweep};
use rand::SeedableRng;

/// Every push the demonstrator can plan from a slot centre (4 centres × 8 directions × 2
/// hands): its stroke and where its arms went near the table.
fn slot_pushes(scene: &Scene, clearance: &mut Clearance) -> Vec<(Stroke, Sweep)> {
    let mut demonstrator = Demonstrator::new(scene).unwrap();
    let dt = Simulation::new(scene).control_dt();
    let half = scene.layout().boxes[0].half_size;
    let z = scene.layout().table_height + half;
    let mut pushes = Vec::new();
    for s in slot_centres() {
        for d in Direction::ALL {
            for hand in Hand::BOTH {
                let Some(plan) = demonstrator
                    .plan_push_and_return(&REST_POSTURE, [s[0], s[1], z], d, hand)
                    .unwrap()
                else {
                    continue;
                };
                let postures = plan.targets(dt);
                let sweep = clearance
                    .sweep(
                        postures
                            .iter()
                            .step_by(CLEARANCE_STRIDE)
                            .map(|q| q.as_slice()),
                        z + half + RELOCATION_ARM_CLEARANCE + RESERVED_PLAN_MARGIN,
                    )
                    .unwrap();
                pushes.push((Stroke::of_push(s, d), sweep));
            }
        }
    }
    pushes
}

/// How many of `pushes` a box at `p` would be in the way of, by the demonstrator's own rule
/// (stroke within `RELOCATION_CLEARANCE`, or arms within `RELOCATION_ARM_CLEARANCE +
/// RESERVED_PLAN_MARGIN`).
fn blocked(
    pushes: &[(Stroke, Sweep)],
    clearance: &mut Clearance,
    scene: &Scene,
    p: [f64; 2],
) -> usize {
    let z = scene.layout().table_height + scene.layout().boxes[0].half_size;
    let at = BoxPose {
        pos: [p[0], p[1], z],
        quat: [1.0, 0.0, 0.0, 0.0],
    };
    let max = RELOCATION_ARM_CLEARANCE + RESERVED_PLAN_MARGIN;
    pushes
        .iter()
        .filter(|(stroke, sweep)| {
            !stroke.passes(p) || clearance.sweep_to_box(sweep, 0, &at, max).unwrap() < max
        })
        .count()
}

#[test]
fn reserved_regions_are_in_the_way_of_few_pushes_and_the_rest_of_the_table_of_most() {
    let scene = Scene::builtin().unwrap();
    let mut clearance = Clearance::new(&scene);
    let pushes = slot_pushes(&scene, &mut clearance);
    // Every push from every slot centre can be planned.
    assert_eq!(pushes.len(), 64);
    let mut inside = Vec::new();
    for r in RESERVED_REGIONS {
        let [[x0, x1], [y0, y1]] = r;
        for x in [x0, (x0 + x1) / 2.0, x1] {
            for y in [y0, (y0 + y1) / 2.0, y1] {
                inside.push(([x, y], blocked(&pushes, &mut clearance, &scene, [x, y])));
            }
        }
    }
    let mut nearer = Vec::new();
    for x in [0.25, 0.31, 0.37] {
        for y in [-0.27, -0.15, -0.06, 0.06, 0.15, 0.27] {
            nearer.push(([x, y], blocked(&pushes, &mut clearance, &scene, [x, y])));
        }
    }
    println!("in the reserved regions: {inside:?}\nnearer the robot: {nearer:?}");
    // Measured: 0 to 32 in the regions (32 at the far band's nearest centre), 47 to 64 nearer.
    for (p, n) in &inside {
        assert!(
            *n <= 32,
            "a reserved box at {p:?} is in the way of {n} of 64 pushes"
        );
    }
    for (p, n) in &nearer {
        assert!(
            *n >= 40,
            "a box at {p:?} is in the way of only {n} of 64 pushes"
        );
    }
}

#[test]
fn reserved_layouts_lie_in_the_regions_spaced_and_away_from_the_slots() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let l = BoxLayout::reserved(&mut rng, |_| true).unwrap();
        for (a, p) in l.positions.iter().enumerate() {
            assert!(
                RESERVED_REGIONS
                    .iter()
                    .any(|[x, y]| (x[0]..=x[1]).contains(&p[0]) && (y[0]..=y[1]).contains(&p[1])),
                "{p:?} is in no reserved region"
            );
            assert!(p[1].abs() >= RELOCATION_MIN_ABS_Y);
            for s in slot_centres() {
                assert!((p[0] - s[0]).hypot(p[1] - s[1]) >= RESERVED_SLOT_DISTANCE);
            }
            for q in &l.positions[a + 1..] {
                assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= RELOCATION_SPACING);
            }
        }
    }
    // An impossible requirement is a `None`, not a hang.
    assert!(BoxLayout::reserved(&mut rng, |_| false).is_none());
}

#[test]
fn reserved_layouts_leave_the_demonstrations_possible() {
    // Box-direction seeds whose demonstrations, before `RESERVED_DEMONSTRABLE_SHARE`, found no
    // way around their first reserved layouts and were thrown away (2002 in d4: one set, 2006
    // in d6: three, 2013 and 2015 in d5: three each, then fell back to an unreserved set). Now
    // the first set is kept, around the layout reserved for it.
    use imitgym_env::{CacheSetting, Env, EnvConfig, ResetOptions};
    let mut env = Env::new(&EnvConfig::new("box-direction").with_cache(CacheSetting::Off)).unwrap();
    for seed in [2002, 2006, 2013, 2015] {
        env.reset(Some(seed), ResetOptions::default()).unwrap();
        let p = env.demonstrator_profile();
        assert_eq!(
            (p.demonstration_sets, p.reserved_layouts),
            (1, 1),
            "seed {seed}: {:?}",
            p.discarded_sets
        );
        assert!(
            !env.ground_truth().unwrap().reproduction_layout_redrawn,
            "seed {seed}"
        );
    }
}
