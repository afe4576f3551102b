//! Copy everything, discover nothing: the most frequent box, direction, hand and order.

use imitgym_env::demonstrator::PUSH_TRAVEL;
use imitgym_env::{
    Action, Agent, AgentError, Demonstrator, Direction, Discovery, Event, EventCounts, Observation,
    Observed,
};
use imitgym_sim::{Hand, N_BOXES, REST_POSTURE, Scene};

use super::TargetStream;

/// Reproduces the most frequent features of the demonstrations all at once, without deciding
/// which of them matters: as many pushes as the demonstrations most often had, of the most
/// often hit boxes in their most frequent order, in the most frequent direction, with the most
/// often used hand. Ties go to the lowest index (box 0, d1, the right hand). When that exact
/// push is blocked or out of reach in the reproduction layout, it keeps the box and tries the
/// other directions in order of their frequency, then the other hand. Plans open loop, from
/// the first observation, with the robot's own IK (no rehearsal); reports nothing.
pub struct ModalCopyAgent {
    demonstrator: Demonstrator,
    stream: TargetStream,
    observed: Option<Observed>,
}

impl std::fmt::Debug for ModalCopyAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModalCopyAgent").finish()
    }
}

fn argmax(counts: &[usize]) -> usize {
    let mut best = 0;
    for (i, &c) in counts.iter().enumerate() {
        if c > counts[best] {
            best = i;
        }
    }
    best
}

/// The most frequent of `items` (the first seen among equals).
fn mode<T: PartialEq + Clone>(items: &[T]) -> Option<T> {
    let mut best: Option<(&T, usize)> = None;
    for x in items {
        let n = items.iter().filter(|y| *y == x).count();
        if best.is_none_or(|(_, m)| n > m) {
            best = Some((x, n));
        }
    }
    best.map(|(x, _)| x.clone())
}

/// The boxes a demonstration moved, in the order of their first hit.
fn order_of(events: &[Event]) -> Vec<usize> {
    let mut order = Vec::new();
    for e in events {
        if !order.contains(&e.box_index) {
            order.push(e.box_index);
        }
    }
    order
}

impl ModalCopyAgent {
    /// An agent with the robot's own kinematics (`scene`'s) for its IK.
    pub fn new(scene: &Scene) -> Result<Self, AgentError> {
        Ok(ModalCopyAgent {
            demonstrator: Demonstrator::new(scene)?,
            stream: TargetStream::default(),
            observed: None,
        })
    }
}

impl Agent for ModalCopyAgent {
    fn observe(&mut self, observed: &Observed, first: &Observation) -> Result<(), AgentError> {
        self.observed = Some(observed.clone());
        let per_demo: Vec<&[Event]> = observed.demonstrations.iter().map(|d| d.events()).collect();
        let counts = EventCounts::of(per_demo.iter().flat_map(|e| e.iter()));
        let n_pushes = mode(
            &per_demo
                .iter()
                .map(|e| order_of(e).len())
                .collect::<Vec<_>>(),
        )
        .unwrap_or(0);
        if n_pushes == 0 {
            self.stream = TargetStream::new(Vec::new());
            return Ok(());
        }
        let full_orders: Vec<Vec<usize>> = per_demo
            .iter()
            .map(|e| order_of(e))
            .filter(|o| o.len() == n_pushes)
            .collect();
        let boxes_in_order = mode(&full_orders).unwrap_or_else(|| vec![argmax(&counts.hits)]);
        let direction = Direction::ALL[argmax(&counts.directions)];
        let hand = Hand::BOTH[argmax(&counts.arms)];
        let mut by_frequency: Vec<Direction> = Direction::ALL.to_vec();
        by_frequency.sort_by_key(|d| std::cmp::Reverse(counts.directions[d.index()]));
        let mut options: Vec<(Direction, Hand)> = vec![(direction, hand)];
        for h in [hand, hand.other()] {
            options.extend(by_frequency.iter().map(|&d| (d, h)));
        }
        options.dedup();
        let mut boxes: [[f64; 3]; N_BOXES] = std::array::from_fn(|b| {
            [
                first.box_pose[b][0],
                first.box_pose[b][1],
                first.box_pose[b][2],
            ]
        });
        let mut targets = Vec::new();
        for &b in &boxes_in_order {
            for &(d, h) in &options {
                if !Demonstrator::push_is_clear(&boxes, b, d) {
                    continue;
                }
                let Some(plan) =
                    self.demonstrator
                        .plan_push_and_return(&REST_POSTURE, boxes[b], d, h)?
                else {
                    continue;
                };
                targets.extend(plan.targets(observed.dt));
                let u = d.unit();
                boxes[b][0] += PUSH_TRAVEL * u[0];
                boxes[b][1] += PUSH_TRAVEL * u[1];
                break;
            }
        }
        self.stream = TargetStream::new(targets);
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        let observed = self.observed.as_ref().ok_or("act called before observe")?;
        Ok(self.stream.next(observed))
    }

    fn report(&self) -> Option<Discovery> {
        None
    }
}
