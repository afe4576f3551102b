//! Helpers shared by the integration tests: seeded samples of configurations and targets.

#![allow(dead_code)]

use imitgym_ik::db::DbChain;
use imitgym_ik::{Kinematics, SerialChain};
use nalgebra::Vector3;
use rand::Rng;

/// A configuration uniformly inside `[lower + margin, upper − margin]`.
pub fn sample_q<R: Rng>(kin: &impl Kinematics, rng: &mut R, margin: f64) -> Vec<f64> {
    imitgym_ik::workload::sample_configuration(kin, margin, &mut || rng.random())
}

/// Hand positions of `q` for every hand site of `kind`.
pub fn hands(kind: DbChain, chain: &mut SerialChain, q: &[f64]) -> Vec<Vector3<f64>> {
    kind.hand_sites()
        .iter()
        .map(|&s| chain.frame(q, s).expect("frame").position)
        .collect()
}

/// A reachable target set: the hands of a random configuration inside the margined limits,
/// each at least `TABLE_MARGIN` above the table top (so the default problem can reach it).
pub fn reachable_targets<R: Rng>(
    kind: DbChain,
    chain: &mut SerialChain,
    rng: &mut R,
    margin: f64,
) -> (Vec<f64>, Vec<Vector3<f64>>) {
    imitgym_ik::workload::reachable_targets(kind, chain, margin, &mut || rng.random())
        .expect("preset frames")
}
