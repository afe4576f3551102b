//! The demonstrator's profile of a reset: its physics floor (`physics_kept`, what `imitgym
//! bench env` compares a reset with) counts the pushes of the set of demonstrations delivered,
//! and a set thrown away is waste, with the reason it was thrown away.

use imitgym_env::demonstrator::MAX_LAYOUT_ATTEMPTS;
use imitgym_env::{CacheSetting, DemonstratorProfile, Env, EnvConfig, ResetOptions};
use std::time::Duration;

#[test]
fn the_physics_floor_counts_the_delivered_pushes_only() {
    // box-direction seed 48: the first set of demonstrations finds no way around its
    // reserved reproduction layout and is thrown away; the second is delivered. On a pool of
    // one thread: when one demonstration of a set fails, the others stop at their next
    // layout, so what a thrown-away set counts depends on how far they had got, which on
    // several threads is the scheduler's doing (the demonstrations delivered are the same
    // on any number of threads: tests/parallel_demonstrations.rs).
    let mut env = Env::new(&EnvConfig::new("box-direction").with_cache(CacheSetting::Off)).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    one_thread
        .install(|| env.reset(Some(48), ResetOptions::default()))
        .unwrap();
    let p = env.demonstrator_profile().clone();
    let truth = env.ground_truth().unwrap();
    let delivered: usize = truth.demonstrations.iter().map(|d| d.pushes.len()).sum();
    assert_eq!(p.demonstration_sets, 2, "{p:?}");
    // Why the first set was thrown away, in the demonstrator's words.
    assert_eq!(p.discarded_sets.len(), 1, "{:?}", p.discarded_sets);
    let why = &p.discarded_sets[0];
    assert!(
        why.starts_with("set 1, around its reserved layout: demonstration ")
            && why.contains(&format!(
                "no clear, reachable, verified way in {MAX_LAYOUT_ATTEMPTS} layouts"
            )),
        "{why}"
    );
    assert_eq!(p.kept, delivered, "{p:?}");
    assert!(p.abandoned > 0, "the thrown-away set's pushes: {p:?}");
    assert!(
        p.control_steps_wasted > 0 && p.physics_wasted > Duration::ZERO,
        "{p:?}"
    );
    // The physics is a part of the simulating, which is a part of the reset.
    assert!(p.physics_kept > Duration::ZERO, "{p:?}");
    assert!(p.physics_kept + p.physics_wasted < p.simulating, "{p:?}");
}

#[test]
fn a_discarded_profile_keeps_nothing() {
    let p = DemonstratorProfile {
        kept: 15,
        abandoned: 2,
        control_steps_kept: 5565,
        control_steps_wasted: 100,
        physics_kept: Duration::from_millis(900),
        physics_wasted: Duration::from_millis(20),
        last_beside: 1,
        ..DemonstratorProfile::default()
    };
    let d = p.discarded();
    // A set thrown away kept no last demonstration either.
    assert_eq!(d.last_beside, 0);
    assert_eq!((d.kept, d.abandoned), (0, 17));
    assert_eq!((d.control_steps_kept, d.control_steps_wasted), (0, 5665));
    assert_eq!(d.physics_kept, Duration::ZERO);
    assert_eq!(d.physics_wasted, Duration::from_millis(920));
}
