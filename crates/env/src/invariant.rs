//! The invariant of an episode: what the five demonstrations share, drawn at reset.

use imitgym_sim::{Hand, N_BOXES};
use rand::Rng;
use rand::seq::SliceRandom;

use serde::ser::SerializeMap;

use crate::direction::Direction;
use crate::events::hand_name;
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
    /// Draws the invariant of `strategy` (for `discover`, first the strategy itself). Private
    /// to the crate: an episode's invariant comes from its seed through this, and agents must
    /// not be able to recompute it.
    pub(crate) fn draw(strategy: StrategyKind, rng: &mut impl Rng) -> Self {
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

impl std::fmt::Display for Invariant {
    /// In words: `move the pink box`, `move the boxes in the order blue, green, pink`, ...
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use imitgym_sim::BOX_NAMES;
        match self {
            Invariant::Box(b) => write!(f, "move the {} box", BOX_NAMES[*b]),
            Invariant::Sequence(o) => write!(
                f,
                "move the boxes in the order {}, {}, {}",
                BOX_NAMES[o[0]], BOX_NAMES[o[1]], BOX_NAMES[o[2]]
            ),
            Invariant::Direction(d) => write!(f, "move the boxes in direction {d}"),
            Invariant::Hand(h) => write!(f, "use the {} hand", hand_name(*h)),
            Invariant::ClosestHand => write!(f, "use the hand closer to the box"),
            Invariant::Letter(l) => write!(f, "draw the letter {l}"),
        }
    }
}

/// Serialised as a map: `{"strategy": "s11", "box": "pink"}`, `{"strategy": "s12", "order":
/// ["blue", "green", "pink"]}`, `{"strategy": "s21", "direction": 3}`, `{"strategy": "s31",
/// "hand": "left"}`, `{"strategy": "s32"}`, `{"strategy": "s4", "letter": "A"}`.
impl serde::Serialize for Invariant {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use imitgym_sim::BOX_NAMES;
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("strategy", self.strategy().name())?;
        match self {
            Invariant::Box(b) => m.serialize_entry("box", BOX_NAMES[*b])?,
            Invariant::Sequence(o) => {
                let names: Vec<&str> = o.iter().map(|&b| BOX_NAMES[b]).collect();
                m.serialize_entry("order", &names)?
            }
            Invariant::Direction(d) => m.serialize_entry("direction", d)?,
            Invariant::Hand(h) => m.serialize_entry("hand", hand_name(*h))?,
            Invariant::ClosestHand => {}
            Invariant::Letter(l) => m.serialize_entry("letter", l)?,
        }
        m.end()
    }
}
