//! Replaying a demonstration: copy the whole motion, not its invariant.

use imitgym_env::gesture::GESTURE_JOINT_INDICES;
use imitgym_env::{
    Action, Agent, AgentError, Discovery, Observation, Observed, ObservedDemonstration,
};
use imitgym_sim::{N_JOINTS, REST_POSTURE};

use super::TargetStream;

/// Time (s) over which a replayed gesture first moves from rest to the demonstration's first
/// sample: a gesture demonstration is recorded from the pen at rest on the letter's first point
/// (the demonstrator's approach is not in it), and jumping there in one 10 ms step would be a
/// blow, not a copy.
pub const REPLAY_APPROACH_S: f64 = 1.0;

/// Replays the joint trajectory of one demonstration (by default the first), sample by sample:
/// the naive imitator that copies the whole demonstration instead of its invariant. For a
/// gesture it replays the four observed (noisy) joint channels, the other joints at rest.
/// Reports nothing.
#[derive(Debug, Default)]
pub struct ReplayAgent {
    /// Which demonstration to replay (0-based).
    pub demonstration: usize,
    stream: TargetStream,
    observed: Option<Observed>,
}

impl ReplayAgent {
    /// Replays demonstration `demonstration` (0-based).
    pub fn new(demonstration: usize) -> Self {
        ReplayAgent {
            demonstration,
            ..ReplayAgent::default()
        }
    }
}

impl Agent for ReplayAgent {
    fn observe(&mut self, observed: &Observed, _: &Observation) -> Result<(), AgentError> {
        let d = observed
            .demonstrations
            .get(self.demonstration)
            .ok_or_else(|| {
                format!(
                    "demonstration {} of {}",
                    self.demonstration,
                    observed.demonstrations.len()
                )
            })?;
        let frames: Vec<[f64; N_JOINTS]> = match d {
            ObservedDemonstration::Manipulation { recording, .. } => {
                let q = &recording.joint_pos;
                // Sample 0 is the start, at t = 0; the first action aims at t = 10 ms.
                (1..q.nrows())
                    .map(|t| std::array::from_fn(|j| q[[t, j]]))
                    .collect()
            }
            ObservedDemonstration::Gesture { joints, .. } => {
                let at = |t: usize| {
                    let mut q = REST_POSTURE;
                    for (c, &j) in GESTURE_JOINT_INDICES.iter().enumerate() {
                        q[j] = joints[[t, c]];
                    }
                    q
                };
                let start = at(0);
                let ramp = (REPLAY_APPROACH_S / observed.dt).round() as usize;
                let mut frames: Vec<[f64; N_JOINTS]> = (1..=ramp)
                    .map(|k| {
                        let f = k as f64 / ramp as f64;
                        std::array::from_fn(|j| REST_POSTURE[j] + f * (start[j] - REST_POSTURE[j]))
                    })
                    .collect();
                frames.extend((0..joints.nrows()).map(at));
                frames
            }
        };
        self.stream = TargetStream::new(frames);
        self.observed = Some(observed.clone());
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
