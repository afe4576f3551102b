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

/// The name of box `b`, or `box b` for an index the scene does not have (an invariant built by
/// hand: named, not a panic; it retrieves nothing and reads back as an error).
fn box_name(b: usize) -> std::borrow::Cow<'static, str> {
    match imitgym_sim::BOX_NAMES.get(b) {
        Some(name) => (*name).into(),
        None => format!("box {b}").into(),
    }
}

impl std::fmt::Display for Invariant {
    /// In words: `move the pink box`, `move the boxes in the order blue, green, pink`, ...
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Invariant::Box(b) => match imitgym_sim::BOX_NAMES.get(*b) {
                Some(n) => write!(f, "move the {n} box"),
                None => write!(f, "move box {b}, which the scene does not have"),
            },
            Invariant::Sequence(o) => write!(
                f,
                "move the boxes in the order {}, {}, {}",
                box_name(o[0]),
                box_name(o[1]),
                box_name(o[2])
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
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("strategy", self.strategy().name())?;
        match self {
            Invariant::Box(b) => m.serialize_entry("box", &box_name(*b))?,
            Invariant::Sequence(o) => {
                let names: Vec<_> = o.iter().map(|&b| box_name(b)).collect();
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

/// The map [`Invariant`]'s `Serialize` writes, read back: what an agent written in another
/// language (the Python layer sends its reports as JSON) reports. A box is named as in
/// [`imitgym_sim::BOX_NAMES`] or given by its index.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct InvariantMap {
    strategy: StrategyKind,
    #[serde(rename = "box")]
    box_: Option<BoxRef>,
    order: Option<Vec<BoxRef>>,
    direction: Option<u8>,
    hand: Option<String>,
    letter: Option<Letter>,
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum BoxRef {
    Index(usize),
    Name(String),
}

impl BoxRef {
    fn index(&self) -> Result<usize, String> {
        use imitgym_sim::BOX_NAMES;
        match self {
            BoxRef::Index(i) if *i < N_BOXES => Ok(*i),
            BoxRef::Name(n) => BOX_NAMES
                .iter()
                .position(|b| b == n)
                .ok_or_else(|| format!("unknown box `{n}` (boxes: {})", BOX_NAMES.join(", "))),
            BoxRef::Index(i) => Err(format!("box index {i} is not below {N_BOXES}")),
        }
    }
}

impl TryFrom<InvariantMap> for Invariant {
    type Error = String;

    fn try_from(m: InvariantMap) -> Result<Self, String> {
        let need = |what: &str| format!("a {} invariant needs `{what}`", m.strategy.name());
        Ok(match m.strategy {
            StrategyKind::S11 => {
                Invariant::Box(m.box_.as_ref().ok_or_else(|| need("box"))?.index()?)
            }
            StrategyKind::S12 => {
                let order = m.order.as_ref().ok_or_else(|| need("order"))?;
                let idx = order
                    .iter()
                    .map(BoxRef::index)
                    .collect::<Result<Vec<_>, _>>()?;
                let mut sorted = idx.clone();
                sorted.sort_unstable();
                if sorted != [0, 1, 2] {
                    return Err(format!(
                        "`order` must name each of the {N_BOXES} boxes once"
                    ));
                }
                Invariant::Sequence([idx[0], idx[1], idx[2]])
            }
            StrategyKind::S21 => {
                let k = m.direction.ok_or_else(|| need("direction"))?;
                Invariant::Direction(
                    Direction::from_number(k)
                        .ok_or_else(|| format!("direction {k} is not in 1..=8"))?,
                )
            }
            StrategyKind::S31 => match m.hand.as_deref().ok_or_else(|| need("hand"))? {
                "right" => Invariant::Hand(Hand::Right),
                "left" => Invariant::Hand(Hand::Left),
                other => return Err(format!("unknown hand `{other}` (right or left)")),
            },
            StrategyKind::S32 => Invariant::ClosestHand,
            StrategyKind::S4 => Invariant::Letter(m.letter.ok_or_else(|| need("letter"))?),
            StrategyKind::Discover => {
                return Err("`discover` is a task, not a strategy an invariant belongs to".into());
            }
        })
    }
}

impl<'de> serde::Deserialize<'de> for Invariant {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let map = InvariantMap::deserialize(d)?;
        Invariant::try_from(map).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every invariant reads back from what it serialises to, and a bad map says what is wrong.
    #[test]
    fn invariants_round_trip_through_json() {
        let all = [
            Invariant::Box(1),
            Invariant::Sequence([2, 0, 1]),
            Invariant::Direction(Direction::ALL[5]),
            Invariant::Hand(Hand::Left),
            Invariant::ClosestHand,
            Invariant::Letter(Letter::C),
        ];
        for inv in all {
            let json = serde_json::to_string(&inv).unwrap();
            let back: Invariant = serde_json::from_str(&json).unwrap();
            assert_eq!(back, inv, "{json}");
        }
        let by_index: Invariant = serde_json::from_str(r#"{"strategy":"s11","box":2}"#).unwrap();
        assert_eq!(by_index, Invariant::Box(2));
        for (bad, says) in [
            (r#"{"strategy":"s11"}"#, "needs `box`"),
            (r#"{"strategy":"s11","box":"box_red"}"#, "unknown box"),
            (
                r#"{"strategy":"s12","order":[0,0,1]}"#,
                "each of the 3 boxes once",
            ),
            (r#"{"strategy":"s21","direction":9}"#, "not in 1..=8"),
            (r#"{"strategy":"s31","hand":"both"}"#, "unknown hand"),
            (r#"{"strategy":"s4","letter":"Z"}"#, "unknown variant"),
            (r#"{"strategy":"s11","box":0,"colour":1}"#, "unknown field"),
        ] {
            let err = serde_json::from_str::<Invariant>(bad)
                .unwrap_err()
                .to_string();
            assert!(err.contains(says), "{bad}: {err}");
        }
        // A box the scene does not have (built by hand, 1-based): named in words and JSON,
        // not a panic, and refused when read back.
        assert_eq!(
            Invariant::Box(3).to_string(),
            "move box 3, which the scene does not have"
        );
        let json = serde_json::to_string(&Invariant::Sequence([0, 1, 5])).unwrap();
        assert!(json.contains("box 5"), "{json}");
        assert!(serde_json::from_str::<Invariant>(&json).is_err());
    }
}
