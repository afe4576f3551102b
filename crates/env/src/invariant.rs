//! The invariant of an episode: what the five demonstrations share, drawn at reset.

use imitgym_sim::{Hand, N_BOXES};
use rand::Rng;
use rand::seq::SliceRandom;

use crate::direction::Direction;
use crate::gesture::Letter;
use crate::task::StrategyKind;

/// What to imitate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Invariant {
    /// s11: move this box.
    Box(usize),
    /// s12: move the boxes in this order.
    Sequence([usize; N_BOXES]),
    /// s21: move boxes in this direction.
    Direction(Direction),
    /// s31: use this hand.
    Hand(Hand),
    /// s32: use the hand closer to the box.
    ClosestHand,
    /// s4: draw this letter.
    Letter(Letter),
}

impl Invariant {
    /// Draws the invariant of `strategy` (for `discover`, first the strategy itself).
    pub fn draw(strategy: StrategyKind, rng: &mut impl Rng) -> Self {
        match strategy {
            StrategyKind::S11 => Invariant::Box(rng.random_range(0..N_BOXES)),
            StrategyKind::S12 => {
                let mut order = [0, 1, 2];
                order.shuffle(rng);
                Invariant::Sequence(order)
            }
            StrategyKind::S21 => Invariant::Direction(Direction::ALL[rng.random_range(0..8)]),
            StrategyKind::S31 => Invariant::Hand(if rng.random_bool(0.5) {
                Hand::Right
            } else {
                Hand::Left
            }),
            StrategyKind::S32 => Invariant::ClosestHand,
            StrategyKind::S4 => {
                Invariant::Letter(Letter::ALL[rng.random_range(0..Letter::ALL.len())])
            }
            StrategyKind::Discover => {
                let s = StrategyKind::MANIPULATION
                    [rng.random_range(0..StrategyKind::MANIPULATION.len())];
                Self::draw(s, rng)
            }
        }
    }

    /// The strategy this invariant belongs to.
    pub fn strategy(&self) -> StrategyKind {
        match self {
            Invariant::Box(_) => StrategyKind::S11,
            Invariant::Sequence(_) => StrategyKind::S12,
            Invariant::Direction(_) => StrategyKind::S21,
            Invariant::Hand(_) => StrategyKind::S31,
            Invariant::ClosestHand => StrategyKind::S32,
            Invariant::Letter(_) => StrategyKind::S4,
        }
    }
}
