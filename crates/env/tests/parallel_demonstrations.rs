//! The first demonstrations of a set are performed at once on rayon's threads
//! (`Demonstrator::demonstrate`): the demonstrations must not depend on how many threads there
//! are, nor on what the demonstrator did before, since each starts afresh from its own seed;
//! nor on whether the last is performed beside the others (`Demonstrator::set_last_beside`).

use imitgym_env::{Demonstration, Demonstrator, Invariant, task::DEFAULT_JITTER_M};
use imitgym_sim::{Scene, Simulation};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Every recorded value and every push of `demos`, as text (serde_json writes each f64 in its
/// shortest round-trip form, so equal text is equal bits).
fn bits(demos: Vec<Demonstration>) -> Vec<(String, String)> {
    demos
        .into_iter()
        .map(|d| {
            let pushes = format!("{:?} {:?}", d.pushes, d.layout);
            let (observed, _) = d.split();
            (serde_json::to_string(&observed).unwrap(), pushes)
        })
        .collect()
}

fn demonstrate(
    demonstrator: &mut Demonstrator,
    sim: &mut Simulation,
    invariant: Invariant,
    seed: u64,
    threads: usize,
) -> Vec<(String, String)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let demos = pool
        .install(|| demonstrator.demonstrate(sim, &invariant, 5, DEFAULT_JITTER_M, None, &mut rng))
        .unwrap();
    bits(demos)
}

#[test]
fn the_demonstrations_depend_on_the_seed_alone() {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut demonstrator = Demonstrator::new(&scene).unwrap();
    let invariant = Invariant::Box(1);
    let one = demonstrate(&mut demonstrator, &mut sim, invariant, 11, 1);
    assert_eq!(one.len(), 5);
    // Another seed on the same demonstrator (its helpers now have a history), then the first
    // seed again on three threads and on a fresh demonstrator on two.
    let other = demonstrate(&mut demonstrator, &mut sim, invariant, 12, 3);
    assert_ne!(one, other, "another seed gives other demonstrations");
    let three = demonstrate(&mut demonstrator, &mut sim, invariant, 11, 3);
    assert_eq!(one, three, "one thread against three, after another set");
    let mut fresh = Demonstrator::new(&scene).unwrap();
    let mut fresh_sim = Simulation::new(&scene);
    let two = demonstrate(&mut fresh, &mut fresh_sim, invariant, 11, 2);
    assert_eq!(one, two, "a fresh demonstrator on two threads");
    // The five are different demonstrations, not one performed five times.
    for (i, a) in one.iter().enumerate() {
        for b in &one[i + 1..] {
            assert_ne!(a, b);
        }
    }
}

#[test]
fn the_last_demonstration_beside_the_others_is_the_one_after_them() {
    // Performed beside the first four on the guess that they vary every nuisance, the last
    // demonstration is kept only when they do, and is then the one performed after them; when
    // they do not, it is performed again after them. Both ways, the same demonstrations.
    use imitgym_env::direction::Direction;
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut beside = Demonstrator::new(&scene).unwrap();
    let mut after = Demonstrator::new(&scene).unwrap();
    after.set_last_beside(false);
    let mut kept = Vec::new();
    // One push a demonstration (s11): four may leave the hand or close-far unvaried (seeds 8
    // and 11 do); three pushes a demonstration nearly never.
    for (invariant, seed) in (6..12).map(|s| (Invariant::Box(1), s)).chain([
        (Invariant::Direction(Direction::ALL[3]), 2),
        (Invariant::ClosestHand, 3),
    ]) {
        let a = demonstrate(&mut beside, &mut sim, invariant, seed, 2);
        kept.push(beside.profile().last_beside);
        let b = demonstrate(&mut after, &mut sim, invariant, seed, 2);
        assert_eq!(after.profile().last_beside, 0);
        assert_eq!(a, b, "{invariant} seed {seed}");
    }
    // Both ways were taken.
    assert!(kept.contains(&0) && kept.contains(&1), "{kept:?}");
}
