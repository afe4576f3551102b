//! Event segmentation of a recording (Section 3.2): hits h(1..3), directed hits d(1..8),
//! arm-choice a(1..2) and close-far c(1..2).

use imitgym_sim::{Hand, N_BOXES, Recording};

use serde::Serialize;

use crate::direction::Direction;

/// A box is moving when its planar speed exceeds this (m/s). The tracker's noise floor at rest
/// is below 1 mm/s; a push moves a box at 10–40 cm/s (`crates/agents/tests/benchmark.rs`, whose events match the pushes).
pub const MOVING_SPEED: f64 = 0.02;
/// Moving spells closer together than this (s) are one hit (a box that stutters under the
/// plate is still one displacement).
pub const MERGE_GAP_S: f64 = 0.15;
/// A displacement shorter than this (m) is a touch, not a hit (the paper's Fig. 7 counts a box
/// "touched only once and very briefly" apart from one that is moved). A push moves a box
/// about 14 cm.
pub const MIN_HIT_DISPLACEMENT: f64 = 0.03;
/// A hand counts as the hitter if it touched the box at most this long (s) before the box
/// started moving, or while it moved.
pub const CONTACT_LEAD_S: f64 = 0.1;

/// One hit: a displacement of a box by a hand.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// When the box started moving (s).
    pub start: f64,
    /// When it stopped (s).
    pub end: f64,
    /// Which box (0 green, 1 pink, 2 blue).
    pub box_index: usize,
    /// The compass direction of its net planar displacement.
    pub direction: Direction,
    /// The hand that touched it.
    #[serde(serialize_with = "serialize_hand")]
    pub hand: Hand,
    /// Whether that hand's shoulder was the closer one to the box (c1) or not (c2).
    pub closer: bool,
    /// Net planar displacement (m).
    pub displacement: [f64; 2],
}

/// The paper's counters over a set of events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct EventCounts {
    /// h(i): hits of box i.
    pub hits: [usize; N_BOXES],
    /// d(i): hits in compass direction i.
    pub directions: [usize; 8],
    /// a(i): hits with the right (0) and left (1) hand.
    pub arms: [usize; 2],
    /// c(i): hits with the closer (0) and the farther (1) hand.
    pub close_far: [usize; 2],
}

impl EventCounts {
    /// Counts `events`; an event of no box of the scene (a `box_index` of 3 or more, which
    /// neither the segmentation nor a checked file makes) is not counted.
    pub fn of<'a>(events: impl IntoIterator<Item = &'a Event>) -> Self {
        let mut c = EventCounts::default();
        for e in events {
            let Some(hits) = c.hits.get_mut(e.box_index) else {
                continue;
            };
            *hits += 1;
            c.directions[e.direction.index()] += 1;
            c.arms[e.hand.index()] += 1;
            c.close_far[usize::from(!e.closer)] += 1;
        }
        c
    }
}

/// Serialises a hand as `"right"` or `"left"`.
pub fn serialize_hand<S: serde::Serializer>(hand: &Hand, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(hand_name(*hand))
}

/// `"right"` or `"left"`.
pub fn hand_name(hand: Hand) -> &'static str {
    match hand {
        Hand::Right => "right",
        Hand::Left => "left",
    }
}

/// Whether `hand` is the closer hand to a box at `p`, by the distances from the box to the
/// shoulders (`shoulders[hand.index()]`). The one hand of a one-armed robot is the closer.
pub fn is_closer(hand: Hand, p: [f64; 3], shoulders: &[[f64; 3]]) -> bool {
    let d = |s: &[f64; 3]| (0..3).map(|k| (s[k] - p[k]).powi(2)).sum::<f64>();
    match (
        shoulders.get(hand.index()),
        shoulders.get(hand.other().index()),
    ) {
        (Some(this), Some(other)) => d(this) < d(other),
        _ => true,
    }
}

/// Segments a recording into hits, in order of their start. `shoulders` are the shoulder
/// positions used for close-far: the rest posture's, where the choice of hand is made (one
/// per hand recorded).
pub fn segment(rec: &Recording, shoulders: &[[f64; 3]]) -> Vec<Event> {
    let hands = rec.contacts.shape()[1].min(2);
    let n = rec.box_time.len();
    let mut events = Vec::new();
    for b in 0..N_BOXES {
        let moving: Vec<bool> = (0..n)
            .map(|t| rec.box_vel[[t, b, 0]].hypot(rec.box_vel[[t, b, 1]]) > MOVING_SPEED)
            .collect();
        // Runs of motion, merged across short gaps.
        let mut runs: Vec<(usize, usize)> = Vec::new();
        let mut t = 0;
        while t < n {
            if !moving[t] {
                t += 1;
                continue;
            }
            let start = t;
            while t < n && moving[t] {
                t += 1;
            }
            let end = t - 1;
            match runs.last_mut() {
                Some(last) if rec.box_time[start] - rec.box_time[last.1] < MERGE_GAP_S => {
                    last.1 = end
                }
                _ => runs.push((start, end)),
            }
        }
        for (i0, i1) in runs {
            let (a, z) = (i0.saturating_sub(1), (i1 + 1).min(n - 1));
            let disp = [
                rec.box_pos[[z, b, 0]] - rec.box_pos[[a, b, 0]],
                rec.box_pos[[z, b, 1]] - rec.box_pos[[a, b, 1]],
            ];
            if disp[0].hypot(disp[1]) < MIN_HIT_DISPLACEMENT {
                continue;
            }
            let (t0, t1) = (rec.box_time[a], rec.box_time[z]);
            let mut touches = [0usize; 2];
            for (k, &tj) in rec.joint_time.iter().enumerate() {
                if tj >= t0 - CONTACT_LEAD_S && tj <= t1 {
                    for (h, count) in touches.iter_mut().enumerate().take(hands) {
                        *count += usize::from(rec.contacts[[k, h, b]]);
                    }
                }
            }
            if touches == [0, 0] {
                continue; // moved, but not by a hand (pushed by another box, or fell)
            }
            let hand = if touches[0] >= touches[1] {
                Hand::Right
            } else {
                Hand::Left
            };
            let p = [
                rec.box_pos[[a, b, 0]],
                rec.box_pos[[a, b, 1]],
                rec.box_pos[[a, b, 2]],
            ];
            events.push(Event {
                start: t0,
                end: t1,
                box_index: b,
                direction: Direction::of(disp[0], disp[1])
                    .expect("a displacement of at least 3 cm"),
                hand,
                closer: is_closer(hand, p, shoulders),
                displacement: disp,
            });
        }
    }
    events.sort_by(|x, y| x.start.total_cmp(&y.start));
    events
}
