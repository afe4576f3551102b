//! The paper's observation process (Section 4.1): from the events of the five demonstrations
//! to the probability of every strategy, the strategy, and its invariant.
//!
//! - P(s11), P(s21), P(s31), P(s32) are eq. 5–8 exactly: the largest share of the hits per
//!   box h, per compass direction d, per arm a, and per close-far c, over the events of all
//!   the demonstrations.
//! - **P(s12)**, which the paper does not define: the share of the demonstrations that moved
//!   all three boxes whose order of first hits is the most common such order (0 when no
//!   demonstration moved all three). Five demonstrations of one sequence give 1; a sequence
//!   that varies gives at most 4/5.
//! - **P(s4)**: 1 for a gesture episode (the demonstrations are joint trajectories and have no
//!   events), 0 for a manipulation episode, whose strategies are those of levels 1–3 only (the
//!   paper: eq. 5–8 are "valid for levels 1–3 only").
//!
//! The strategy is the one of largest probability. **Ties** (equal to within
//! [`TIE_TOLERANCE`]) go to the first in [`TIE_ORDER`], the lower level first (the simpler
//! explanation: reaching a box before a path, a path before a hand), and the tied strategies
//! are reported ([`Determination::tied`]). The invariant is the maximiser of the chosen
//! strategy's equation; within it, equal counts go to the lowest index (box 0, d1, the right
//! hand), also reported ([`Determination::invariant_tied`]). The demonstrator makes the true
//! strategy the unique maximum in every episode (`tests/benchmark.rs`), so neither tie rule
//! decides a benchmark episode whose events were perceived as performed.

use imitgym_env::{
    Direction, EpisodeKind, Event, EventCounts, Invariant, Observed, StrategyKind,
    StrategyProbabilities,
};
use imitgym_sim::{Hand, N_BOXES};
use serde::Serialize;

/// Two probabilities within this of each other are equal (they are ratios of small counts, so
/// real differences are at least 1/15).
pub const TIE_TOLERANCE: f64 = 1e-9;

/// The order in which tied strategies are preferred: by level, then by the paper's numbering.
pub const TIE_ORDER: [StrategyKind; 5] = [
    StrategyKind::S11,
    StrategyKind::S12,
    StrategyKind::S21,
    StrategyKind::S31,
    StrategyKind::S32,
];

/// What the observation process found in an episode's demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Determination {
    /// The event counts h, d, a, c over all the demonstrations.
    pub counts: EventCounts,
    /// Per demonstration, the boxes in the order of their first hit.
    pub orders: Vec<Vec<usize>>,
    /// The most common order of the demonstrations that moved all three boxes.
    pub sequence: Option<[usize; N_BOXES]>,
    /// P(s) of every strategy.
    pub probabilities: StrategyProbabilities,
    /// The strategy of largest probability (`None`: a manipulation episode without a hit).
    pub strategy: Option<StrategyKind>,
    /// Its invariant (for a gesture episode, left to the gesture pipeline: `None`).
    pub invariant: Option<Invariant>,
    /// The other strategies whose probability equalled the chosen one's.
    pub tied: Vec<StrategyKind>,
    /// The chosen strategy's maximiser was not unique (the lowest index was taken).
    pub invariant_tied: bool,
}

/// The largest share of `counts`, eq. 5–8's `max_i c(i) / Σ_j c(j)` (0 without counts), the
/// first index that reaches it, and whether another index reaches it too.
fn largest_share(counts: &[usize]) -> (f64, usize, bool) {
    let total: usize = counts.iter().sum();
    let mut best = 0;
    for (i, &c) in counts.iter().enumerate() {
        if c > counts[best] {
            best = i;
        }
    }
    let tied = counts.iter().filter(|&&c| c == counts[best]).count() > 1;
    if total == 0 {
        (0.0, 0, true)
    } else {
        (counts[best] as f64 / total as f64, best, tied)
    }
}

/// The boxes of a demonstration in the order of their first hit.
pub fn order_of_first_hits(events: &[Event]) -> Vec<usize> {
    let mut order = Vec::new();
    for e in events {
        if !order.contains(&e.box_index) {
            order.push(e.box_index);
        }
    }
    order
}

/// The observation process on an episode's demonstrations (see the [module docs](self)).
pub fn determine(observed: &Observed) -> Determination {
    if observed.kind == EpisodeKind::Gesture {
        let probabilities = StrategyProbabilities {
            s4: 1.0,
            ..StrategyProbabilities::default()
        };
        return Determination {
            counts: EventCounts::default(),
            orders: vec![Vec::new(); observed.demonstrations.len()],
            sequence: None,
            probabilities,
            strategy: Some(StrategyKind::S4),
            invariant: None,
            tied: Vec::new(),
            invariant_tied: false,
        };
    }
    let events: Vec<&[Event]> = observed.demonstrations.iter().map(|d| d.events()).collect();
    determine_from_events(&events)
}

/// The observation process on the events of manipulation demonstrations, one slice per
/// demonstration (levels 1–3; see the [module docs](self)). Events of no box of the scene (a
/// `box_index` of 3 or more, which neither the segmentation nor a checked file makes) are not
/// observed.
pub fn determine_from_events(demonstrations: &[&[Event]]) -> Determination {
    if demonstrations
        .iter()
        .any(|d| d.iter().any(|e| e.box_index >= N_BOXES))
    {
        let kept: Vec<Vec<Event>> = demonstrations
            .iter()
            .map(|d| {
                d.iter()
                    .filter(|e| e.box_index < N_BOXES)
                    .cloned()
                    .collect()
            })
            .collect();
        let slices: Vec<&[Event]> = kept.iter().map(Vec::as_slice).collect();
        return determine_from_events(&slices);
    }
    let orders: Vec<Vec<usize>> = demonstrations
        .iter()
        .map(|d| order_of_first_hits(d))
        .collect();
    let counts = EventCounts::of(demonstrations.iter().flat_map(|d| d.iter()));
    let mut probabilities = StrategyProbabilities::default();
    let full: Vec<[usize; N_BOXES]> = orders
        .iter()
        .filter_map(|o| <[usize; N_BOXES]>::try_from(o.as_slice()).ok())
        .collect();
    // The most common full order; among equally common ones the first performed.
    let mut sequence: Option<([usize; N_BOXES], usize)> = None;
    for o in &full {
        let n = full.iter().filter(|x| *x == o).count();
        if sequence.is_none_or(|(_, m)| n > m) {
            sequence = Some((*o, n));
        }
    }
    let sequence_tied = sequence.is_some_and(|(s, n)| {
        full.iter()
            .any(|o| *o != s && full.iter().filter(|x| *x == o).count() == n)
    });
    let (p11, box_index, box_tied) = largest_share(&counts.hits);
    let (p21, dir_index, dir_tied) = largest_share(&counts.directions);
    let (p31, hand_index, hand_tied) = largest_share(&counts.arms);
    let (p32, _, close_tied) = largest_share(&counts.close_far);
    probabilities.s11 = p11;
    probabilities.s12 = sequence.map_or(0.0, |(_, n)| n as f64 / full.len() as f64);
    probabilities.s21 = p21;
    probabilities.s31 = p31;
    probabilities.s32 = p32;
    let total: usize = counts.hits.iter().sum();
    if total == 0 {
        return Determination {
            counts,
            orders,
            sequence: None,
            probabilities,
            strategy: None,
            invariant: None,
            tied: Vec::new(),
            invariant_tied: false,
        };
    }
    let best = TIE_ORDER
        .iter()
        .map(|&s| probabilities.get(s))
        .fold(f64::NEG_INFINITY, f64::max);
    let mut at_best = TIE_ORDER
        .iter()
        .copied()
        .filter(|&s| best - probabilities.get(s) <= TIE_TOLERANCE);
    let strategy = at_best.next().expect("the maximum is attained");
    let tied: Vec<StrategyKind> = at_best.collect();
    let (invariant, invariant_tied) = match strategy {
        StrategyKind::S11 => (Invariant::Box(box_index), box_tied),
        StrategyKind::S12 => (
            Invariant::Sequence(sequence.expect("P(s12) > 0 has a sequence").0),
            sequence_tied,
        ),
        StrategyKind::S21 => (Invariant::Direction(Direction::ALL[dir_index]), dir_tied),
        StrategyKind::S31 => (Invariant::Hand(Hand::BOTH[hand_index]), hand_tied),
        // Eq. 8's maximum may be the farther hand's share; no task demonstrates that, and the
        // paper's s32 is "the hand closest to the target".
        _ => (Invariant::ClosestHand, close_tied),
    };
    Determination {
        counts,
        orders,
        sequence: sequence.map(|(s, _)| s),
        probabilities,
        strategy: Some(strategy),
        invariant: Some(invariant),
        tied,
        invariant_tied,
    }
}

/// The weights of eq. 2–3: `w_s = P(s) / Σ P` over the six strategies, by name (`s11` ...
/// `s4`), and the level weights of Section 4.2.2 over levels 1–3, `w_1&2 = Σ_{i≤2} P(s_ij) /
/// Σ_{i≤3} P(s_ij)` and `w_3 = Σ_j P(s_3j) / Σ_{i≤3} P(s_ij)`, and `w_4` (1 for a gesture
/// episode, 0 otherwise). All 0 when every probability is.
pub fn weights(p: &StrategyProbabilities) -> std::collections::BTreeMap<String, f64> {
    let mut w = std::collections::BTreeMap::new();
    let all = p.s11 + p.s12 + p.s21 + p.s31 + p.s32 + p.s4;
    for s in StrategyKind::ALL {
        let v = if all > 0.0 { p.get(s) / all } else { 0.0 };
        w.insert(format!("w_{}", s.name()), v);
    }
    let levels_1_3 = p.s11 + p.s12 + p.s21 + p.s31 + p.s32;
    let share = |x: f64| {
        if levels_1_3 > 0.0 {
            x / levels_1_3
        } else {
            0.0
        }
    };
    w.insert("w_1&2".into(), share(p.s11 + p.s12 + p.s21));
    w.insert("w_3".into(), share(p.s31 + p.s32));
    w.insert("w_4".into(), if p.s4 > 0.0 { 1.0 } else { 0.0 });
    w
}

#[cfg(test)]
mod tests {
    use super::*;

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

    fn run(demos: &[Vec<Event>]) -> Determination {
        let slices: Vec<&[Event]> = demos.iter().map(|d| d.as_slice()).collect();
        determine_from_events(&slices)
    }

    use Hand::{Left as L, Right as R};

    /// An event of a box the scene does not have (built by hand; neither the segmentation
    /// nor a checked file makes one) is not observed: the determination of the others, no
    /// panic.
    #[test]
    fn events_of_no_box_are_not_observed() {
        let demos: Vec<Vec<Event>> = (0..5).map(|_| vec![hit(1, 1, R, true)]).collect();
        let mut with_ghost = demos.clone();
        with_ghost[2].insert(0, hit(3, 5, L, false));
        with_ghost[4].push(hit(usize::MAX, 2, L, true));
        assert_eq!(run(&with_ghost), run(&demos));
        assert_eq!(
            EventCounts::of(with_ghost.iter().flatten()),
            EventCounts::of(demos.iter().flatten())
        );
    }

    #[test]
    fn one_box_in_varied_ways_is_s11() {
        let demos: Vec<Vec<Event>> = [
            (1, R, true),
            (3, L, false),
            (5, R, false),
            (7, L, true),
            (2, R, true),
        ]
        .iter()
        .map(|&(d, h, c)| vec![hit(1, d, h, c)])
        .collect();
        let det = run(&demos);
        assert_eq!(det.strategy, Some(StrategyKind::S11));
        assert_eq!(det.invariant, Some(Invariant::Box(1)));
        let p = det.probabilities;
        assert_eq!(
            (p.s11, p.s12, p.s21, p.s31, p.s32, p.s4),
            (1.0, 0.0, 0.2, 0.6, 0.6, 0.0)
        );
        assert!(det.tied.is_empty() && !det.invariant_tied);
    }

    #[test]
    fn one_order_of_all_boxes_is_s12() {
        let demos: Vec<Vec<Event>> = (0..5)
            .map(|k| {
                [2usize, 0, 1]
                    .iter()
                    .enumerate()
                    .map(|(i, &b)| {
                        let d = ((k + 3 * i) % 8 + 1) as u8;
                        let h = if (k + i) % 2 == 0 { R } else { L };
                        hit(b, d, h, (k * i) % 3 != 0)
                    })
                    .collect()
            })
            .collect();
        let det = run(&demos);
        assert_eq!(det.strategy, Some(StrategyKind::S12));
        assert_eq!(det.invariant, Some(Invariant::Sequence([2, 0, 1])));
        assert_eq!(det.probabilities.s12, 1.0);
        assert!((det.probabilities.s11 - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn all_boxes_one_way_is_s21_and_the_farther_hand_counts_in_eq_8() {
        let demos: Vec<Vec<Event>> = (0..5)
            .map(|k| {
                let order = if k % 2 == 0 { [0, 1, 2] } else { [2, 1, 0] };
                order
                    .iter()
                    .enumerate()
                    .map(|(i, &b)| hit(b, 4, if i == 1 { L } else { R }, i != 2))
                    .collect()
            })
            .collect();
        let det = run(&demos);
        assert_eq!(det.strategy, Some(StrategyKind::S21));
        assert_eq!(
            det.invariant,
            Some(Invariant::Direction(Direction::from_number(4).unwrap()))
        );
        assert!((det.probabilities.s12 - 0.6).abs() < 1e-12);
        assert!((det.probabilities.s32 - 10.0 / 15.0).abs() < 1e-12);
    }

    #[test]
    fn ties_go_to_the_lower_level_and_are_reported() {
        // One box, always the same direction and hand: s11, s21 and s31 all have P = 1.
        let demos: Vec<Vec<Event>> = (0..5).map(|k| vec![hit(2, 3, L, k % 2 == 0)]).collect();
        let det = run(&demos);
        assert_eq!(det.strategy, Some(StrategyKind::S11));
        assert_eq!(det.tied, vec![StrategyKind::S21, StrategyKind::S31]);
        // Two boxes hit equally often: the lower index, reported.
        let demos = vec![
            vec![hit(0, 1, R, true)],
            vec![hit(1, 2, L, false)],
            vec![hit(0, 3, R, true)],
            vec![hit(1, 4, L, false)],
        ];
        let det = run(&demos);
        assert_eq!(det.strategy, Some(StrategyKind::S11));
        assert_eq!(det.invariant, Some(Invariant::Box(0)));
        assert!(det.invariant_tied);
        assert_eq!(det.tied, vec![StrategyKind::S31, StrategyKind::S32]);
    }

    #[test]
    fn no_hit_discovers_nothing_and_weights_are_normalised() {
        let det = run(&[Vec::new(), Vec::new()]);
        assert_eq!((det.strategy, det.invariant), (None, None));
        let w = weights(&det.probabilities);
        assert!(w.values().all(|&v| v == 0.0));
        let demos: Vec<Vec<Event>> = (0..5).map(|k| vec![hit(1, 1 + k as u8, R, true)]).collect();
        let det = run(&demos);
        let w = weights(&det.probabilities);
        let sum: f64 = StrategyKind::ALL
            .iter()
            .map(|s| w[&format!("w_{}", s.name())])
            .sum();
        assert!((sum - 1.0).abs() < 1e-12, "eq. 3: {w:?}");
        assert!((w["w_1&2"] + w["w_3"] - 1.0).abs() < 1e-12);
    }
}
