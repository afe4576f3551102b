//! Ground-truth scoring of a reproduction: the normalised error, in percent, of the invariant.
//!
//! Table 1 of the paper reports "the cost function averaged over the trials, in percent". Each
//! level's error is a number in [0, 100]: 0 for a perfect reproduction of the invariant, 100
//! for doing nothing. It is built from the imitated dataset D' (the episode's recording and its
//! event segmentation), never from the actions.

use imitgym_sim::N_BOXES;

use crate::events::{Event, MIN_HIT_DISPLACEMENT};
use crate::invariant::Invariant;

/// The displacement (m) that counts as a full reproduction of a push: the paper's |C| = 10 cm,
/// the hand–object distance the demonstrator pushes through (a push moves a box about 14 cm).
pub const REFERENCE_DISPLACEMENT: f64 = 0.10;

/// An episode succeeds when its error is at most this (percent). The paper's simulated retrieval
/// reached 0 % at every level and the robot 5–30 %; 10 % separates a reproduction of the
/// invariant from a near miss (measured by `crates/agents/tests/benchmark.rs`: the oracle's mean
/// at most 5 % on every manipulation task, doing nothing 100 %).
pub const SUCCESS_ERROR_PERCENT: f64 = 10.0;

/// The score of one episode, with every term named.
///
/// The error is 100 × the *largest* term, not their sum or mean: each term is one part of the
/// invariant (the right box moved, and no other box; the right direction, and no other), and
/// every part must hold. A mean would give half marks for moving all three boxes when one was
/// asked for, and would let a large failure in one part hide behind success in another. The
/// episode's reward is `1 − error / 100`, so it too is set by the worst term; the terms are
/// reported by name so an agent or a harness can see which part failed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Score {
    /// The normalised error (percent).
    pub error_percent: f64,
    /// `error_percent <= SUCCESS_ERROR_PERCENT`.
    pub success: bool,
    /// The named terms the error is the maximum of (each in [0, 1]).
    #[serde(serialize_with = "terms_as_map")]
    pub terms: Vec<(&'static str, f64)>,
}

fn terms_as_map<S: serde::Serializer>(
    terms: &[(&'static str, f64)],
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_map(terms.iter().map(|(k, v)| (*k, *v)))
}

impl Score {
    /// The score of an episode whose physics diverged: 100 %, with the single term `diverged`
    /// (never the state MuJoCo reset itself to).
    pub fn diverged() -> Self {
        Score::from_terms(vec![("diverged", 1.0)])
    }

    /// The error is 100 × the largest term: every part of the invariant must hold. A term that
    /// is not a number counts as a full failure (1), never as none.
    pub fn from_terms(terms: Vec<(&'static str, f64)>) -> Self {
        let worst = terms
            .iter()
            .map(|(_, v)| if v.is_nan() { 1.0 } else { v.clamp(0.0, 1.0) })
            .fold(0.0, f64::max);
        let error_percent = 100.0 * worst;
        Score {
            error_percent,
            success: error_percent <= SUCCESS_ERROR_PERCENT,
            terms,
        }
    }

    /// The episode's reward, `1 − error / 100`.
    pub fn reward(&self) -> f64 {
        1.0 - self.error_percent / 100.0
    }
}

/// A score read back from its JSON (a report gathered from other processes, as the Python
/// layer's distributed benchmark does), the terms in the order written. Their names are
/// interned: a handful of distinct names exist (`miss`, `spill`, `diverged`, ...), each kept
/// once for the process's life.
impl<'de> serde::Deserialize<'de> for Score {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            error_percent: f64,
            success: bool,
            terms: Terms,
        }
        struct Terms(Vec<(String, f64)>);
        impl<'de> serde::Deserialize<'de> for Terms {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct Visit;
                impl<'de> serde::de::Visitor<'de> for Visit {
                    type Value = Terms;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        f.write_str("a map of term names to values")
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        mut map: A,
                    ) -> Result<Terms, A::Error> {
                        let mut out = Vec::new();
                        while let Some(entry) = map.next_entry::<String, f64>()? {
                            out.push(entry);
                        }
                        Ok(Terms(out))
                    }
                }
                d.deserialize_map(Visit)
            }
        }
        let raw = Raw::deserialize(d)?;
        let score = Score::from_terms(
            raw.terms
                .0
                .into_iter()
                .map(|(k, v)| (intern(k), v))
                .collect(),
        );
        // The error and success are the terms' (a report merged from parts is checked, not
        // trusted).
        if score.error_percent.to_bits() != raw.error_percent.to_bits()
            || score.success != raw.success
        {
            return Err(serde::de::Error::custom(format!(
                "error_percent {} and success {} are not those of the terms ({}, {})",
                raw.error_percent, raw.success, score.error_percent, score.success
            )));
        }
        Ok(score)
    }
}

/// The one `&'static str` of each term name read back.
fn intern(name: String) -> &'static str {
    static NAMES: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
    let mut names = NAMES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(n) = names.iter().find(|n| **n == name) {
        return n;
    }
    let leaked: &'static str = Box::leak(name.into_boxed_str());
    names.push(leaked);
    leaked
}

/// Edit distance between two sequences.
fn levenshtein(a: &[usize], b: &[usize]) -> usize {
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, x) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, y) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(x != y))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Scores a manipulation reproduction from its events (levels 1–3).
///
/// - s11, box b: `miss` = 1 − min(1, |Δx_b| / [`REFERENCE_DISPLACEMENT`]) for box b's net
///   planar displacement, `spill` = the fraction of the other two boxes that were hit or moved
///   at least [`MIN_HIT_DISPLACEMENT`] all the same (shoved by the pushed box: no hand touched
///   them, so no event).
/// - s12, order o: `sequence` = edit distance between the boxes hit (in order, repeats of the
///   same box merged) and o, over 3.
/// - s21, direction d: `miss` = 1 − min(1, Σ over hits of max(0, Δx·d̂) / reference),
///   `misdirected` = the fraction of hits in another compass direction.
/// - s31, hand h / s32: `miss` = 1 if nothing was hit, `wrong_hand` = the fraction of hits by
///   the other hand (s31) or by the farther hand (s32).
///
/// `box_displacement[b]` is box b's net planar displacement over the episode.
pub fn score_manipulation(
    invariant: &Invariant,
    events: &[Event],
    box_displacement: &[[f64; 2]; N_BOXES],
) -> Score {
    let n = events.len() as f64;
    let frac = |pred: &dyn Fn(&Event) -> bool| {
        if events.is_empty() {
            0.0
        } else {
            events.iter().filter(|e| pred(e)).count() as f64 / n
        }
    };
    let miss_if_none = if events.is_empty() { 1.0 } else { 0.0 };
    match *invariant {
        // A box the scene does not have (an invariant built by hand): nothing of it moved.
        Invariant::Box(b) if b >= N_BOXES => Score::from_terms(vec![("miss", 1.0)]),
        Invariant::Box(b) => {
            let d = box_displacement[b][0].hypot(box_displacement[b][1]);
            let moved = |o: usize| {
                let [dx, dy] = box_displacement[o];
                dx.hypot(dy) >= MIN_HIT_DISPLACEMENT
            };
            let others = (0..N_BOXES)
                .filter(|&o| o != b && (events.iter().any(|e| e.box_index == o) || moved(o)))
                .count();
            Score::from_terms(vec![
                ("miss", 1.0 - (d / REFERENCE_DISPLACEMENT).min(1.0)),
                ("spill", others as f64 / (N_BOXES - 1) as f64),
            ])
        }
        Invariant::Sequence(order) => {
            let mut seq: Vec<usize> = events.iter().map(|e| e.box_index).collect();
            seq.dedup();
            Score::from_terms(vec![(
                "sequence",
                levenshtein(&seq, &order) as f64 / N_BOXES as f64,
            )])
        }
        Invariant::Direction(d) => {
            let u = d.unit();
            let along: f64 = events
                .iter()
                .map(|e| (e.displacement[0] * u[0] + e.displacement[1] * u[1]).max(0.0))
                .sum();
            Score::from_terms(vec![
                ("miss", 1.0 - (along / REFERENCE_DISPLACEMENT).min(1.0)),
                ("misdirected", frac(&|e| e.direction != d)),
            ])
        }
        Invariant::Hand(h) => Score::from_terms(vec![
            ("miss", miss_if_none),
            ("wrong_hand", frac(&|e| e.hand != h)),
        ]),
        Invariant::ClosestHand => Score::from_terms(vec![
            ("miss", miss_if_none),
            ("wrong_hand", frac(&|e| !e.closer)),
        ]),
        Invariant::Letter(_) => Score::from_terms(vec![("not_a_manipulation_task", 1.0)]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::direction::Direction;
    use imitgym_sim::Hand;

    /// A score reads back from its JSON, terms in order, names interned once.
    #[test]
    fn a_score_round_trips_through_json() {
        let s = Score::from_terms(vec![("miss", 0.25), ("spill", 0.5)]);
        let json = serde_json::to_string(&s).unwrap();
        let back: Score = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s, "{json}");
        let again: Score = serde_json::from_str(&json).unwrap();
        assert!(std::ptr::eq(back.terms[0].0, again.terms[0].0));
        assert!(serde_json::from_str::<Score>(r#"{"error_percent":1,"success":true}"#).is_err());
    }

    /// s11's spill counts another box that moved without a hand touching it (shoved by the
    /// pushed one) as one that was hit; a box nudged less than a hit's displacement is not.
    #[test]
    fn a_box_shoved_by_the_pushed_one_is_spilled() {
        let mut moved = [[0.0; 2]; 3];
        moved[1] = [0.14, 0.0];
        let push = [hit(1, 1, Hand::Right, true)];
        assert_eq!(
            score_manipulation(&Invariant::Box(1), &push, &moved).error_percent,
            0.0
        );
        moved[2] = [0.0, MIN_HIT_DISPLACEMENT * 0.5];
        assert_eq!(
            score_manipulation(&Invariant::Box(1), &push, &moved).error_percent,
            0.0
        );
        moved[2] = [0.0, MIN_HIT_DISPLACEMENT];
        let s = score_manipulation(&Invariant::Box(1), &push, &moved);
        assert_eq!(s.terms[1], ("spill", 0.5), "{s:?}");
        assert_eq!(s.error_percent, 50.0);
    }

    /// A NaN term is a full failure, not a pass; a box the scene does not have scores 100 %,
    /// not a panic; a score read from JSON must be its terms' score.
    #[test]
    fn nan_terms_fail_and_read_scores_are_checked() {
        let s = Score::from_terms(vec![("shape", f64::NAN)]);
        assert_eq!((s.error_percent, s.success), (100.0, false));
        let none = [[0.0; 2]; 3];
        assert_eq!(
            score_manipulation(&Invariant::Box(3), &[], &none).error_percent,
            100.0
        );
        let forged = r#"{"error_percent":0,"success":true,"terms":{"miss":1}}"#;
        assert!(serde_json::from_str::<Score>(forged).is_err());
    }

    fn hit(b: usize, d: u8, hand: Hand, closer: bool) -> Event {
        let dir = Direction::from_number(d).unwrap();
        let u = dir.unit();
        Event {
            start: 0.0,
            end: 1.0,
            box_index: b,
            direction: dir,
            hand,
            closer,
            displacement: [0.14 * u[0], 0.14 * u[1]],
        }
    }

    #[test]
    fn both_ends_of_every_level() {
        let none = [[0.0; 2]; 3];
        let moved = |b: usize| {
            let mut m = none;
            m[b] = [0.14, 0.0];
            m
        };
        // Doing nothing: 100 % everywhere.
        for inv in [
            Invariant::Box(1),
            Invariant::Sequence([2, 0, 1]),
            Invariant::Direction(Direction::ALL[3]),
            Invariant::Hand(Hand::Left),
            Invariant::ClosestHand,
        ] {
            assert_eq!(
                score_manipulation(&inv, &[], &none).error_percent,
                100.0,
                "{inv:?}"
            );
        }
        // Perfect: 0 %.
        assert_eq!(
            score_manipulation(
                &Invariant::Box(1),
                &[hit(1, 1, Hand::Right, true)],
                &moved(1)
            )
            .error_percent,
            0.0
        );
        let seq = [
            hit(2, 1, Hand::Right, true),
            hit(0, 5, Hand::Left, false),
            hit(1, 3, Hand::Left, true),
        ];
        assert_eq!(
            score_manipulation(&Invariant::Sequence([2, 0, 1]), &seq, &none).error_percent,
            0.0
        );
        assert!(
            (score_manipulation(&Invariant::Sequence([0, 2, 1]), &seq, &none).error_percent
                - 66.666)
                .abs()
                < 0.1
        );
        assert_eq!(
            score_manipulation(
                &Invariant::Direction(Direction::ALL[4]),
                &[hit(0, 5, Hand::Left, true)],
                &none
            )
            .error_percent,
            0.0
        );
        assert_eq!(
            score_manipulation(
                &Invariant::Hand(Hand::Left),
                &[hit(0, 5, Hand::Left, false)],
                &none
            )
            .error_percent,
            0.0
        );
        assert_eq!(
            score_manipulation(
                &Invariant::ClosestHand,
                &[hit(0, 5, Hand::Left, true)],
                &none
            )
            .error_percent,
            0.0
        );
        // Wrong: the other box, the other hand, the far hand, another direction.
        let mut m = moved(1);
        m[0] = [0.0, 0.14];
        let s = score_manipulation(
            &Invariant::Box(1),
            &[hit(1, 1, Hand::Right, true), hit(0, 3, Hand::Right, true)],
            &m,
        );
        assert_eq!(s.error_percent, 50.0);
        assert_eq!(
            score_manipulation(
                &Invariant::Hand(Hand::Right),
                &[hit(0, 5, Hand::Left, true)],
                &none
            )
            .error_percent,
            100.0
        );
        assert_eq!(
            score_manipulation(
                &Invariant::ClosestHand,
                &[hit(0, 5, Hand::Left, false)],
                &none
            )
            .error_percent,
            100.0
        );
        assert_eq!(
            score_manipulation(
                &Invariant::Direction(Direction::ALL[0]),
                &[hit(0, 5, Hand::Left, true)],
                &none
            )
            .error_percent,
            100.0
        );
    }

    #[test]
    fn edit_distance() {
        assert_eq!(levenshtein(&[], &[1, 2, 3]), 3);
        assert_eq!(levenshtein(&[1, 2, 3], &[1, 2, 3]), 0);
        assert_eq!(levenshtein(&[2, 1, 3], &[1, 2, 3]), 2);
    }
}
