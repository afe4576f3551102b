//! Seeded reaching workloads on the DB chains, shared by the criterion benches, the
//! `imitgym bench ik` command and the tests: reachable targets, and the states (configuration
//! and targets) of every tick of reaching them from rest with the default QP.
//!
//! The library has no random-number dependency: callers pass a source of uniform numbers in
//! `[0, 1)` (a seeded `ChaCha8Rng` in the benches and tests).

use nalgebra::Vector3;

use crate::Kinematics;
use crate::db::{DbChain, TABLE_TOP_HEIGHT};
use crate::error::IkError;
use crate::limits::{JOINT_LIMIT_MARGIN, TABLE_MARGIN};
use crate::qp::{QpIk, QpIkOptions};
use crate::solve::{DEFAULT_DT, DEFAULT_TOLERANCE, StepStatus};

/// The state one tick starts from.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Configuration (rad).
    pub q: Vec<f64>,
    /// One target per hand (m).
    pub targets: Vec<Vector3<f64>>,
}

/// A configuration drawn uniformly inside the limits of `kin` shrunk by `margin` on each side
/// (finite limits assumed, as on the presets).
pub fn sample_configuration<K: Kinematics + ?Sized>(
    kin: &K,
    margin: f64,
    uniform: &mut impl FnMut() -> f64,
) -> Vec<f64> {
    kin.lower_limits()
        .iter()
        .zip(kin.upper_limits())
        .map(|(&lo, &hi)| lo + margin + (hi - lo - 2.0 * margin) * uniform())
        .collect()
}

/// A configuration drawn by [`sample_configuration`] and the hand positions there; drawn again
/// until every hand is at least [`TABLE_MARGIN`] above the table top, so the default problem
/// of `kind` can reach them.
///
/// # Errors
/// An error of the chain's `frame` (none for the presets).
pub fn reachable_targets<K: Kinematics + ?Sized>(
    kind: DbChain,
    chain: &mut K,
    margin: f64,
    uniform: &mut impl FnMut() -> f64,
) -> Result<(Vec<f64>, Vec<Vector3<f64>>), IkError> {
    loop {
        let q = sample_configuration(chain, margin, uniform);
        let mut targets = Vec::new();
        for site in kind.hand_sites() {
            targets.push(chain.frame(&q, site)?.position);
        }
        if targets
            .iter()
            .all(|p| p.z >= TABLE_TOP_HEIGHT + TABLE_MARGIN)
        {
            return Ok((q, targets));
        }
    }
}

/// `n` reachable target sets for `kind` (see [`reachable_targets`], with
/// [`JOINT_LIMIT_MARGIN`]).
///
/// # Errors
/// As [`reachable_targets`].
pub fn target_sets(
    kind: DbChain,
    n: usize,
    uniform: &mut impl FnMut() -> f64,
) -> Result<Vec<Vec<Vector3<f64>>>, IkError> {
    let mut chain = kind.chain();
    (0..n)
        .map(|_| reachable_targets(kind, &mut chain, JOINT_LIMIT_MARGIN, uniform).map(|t| t.1))
        .collect()
}

/// The states of every tick of reaching each target set from rest with `kind`'s default QP
/// at [`DEFAULT_DT`], until 1 mm or `max_ticks` ticks per reach.
///
/// # Errors
/// As [`QpIk::new`] and [`QpIk::step`] (none for the presets).
pub fn reach_ticks(
    kind: DbChain,
    target_sets: &[Vec<Vector3<f64>>],
    max_ticks: usize,
) -> Result<Vec<Tick>, IkError> {
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default())?;
    let mut ticks = Vec::new();
    for targets in target_sets {
        let mut q = kind.rest();
        for _ in 0..max_ticks {
            let step = ik.step(&mut chain, &q, targets, DEFAULT_DT)?;
            ticks.push(Tick {
                q: q.clone(),
                targets: targets.clone(),
            });
            if step.residual <= DEFAULT_TOLERANCE || step.status != StepStatus::Solved {
                break;
            }
            for (qi, d) in q.iter_mut().zip(&step.dq) {
                *qi += d;
            }
        }
    }
    Ok(ticks)
}
