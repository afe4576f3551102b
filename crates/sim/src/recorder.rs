//! The paper's observations D = {X̄, X̄_O, Θ̄} (Section 3.2): box trajectories at 60 Hz, joint
//! angles and hand trajectories at 100 Hz, each with velocity and acceleration.

use ndarray::{Array1, Array2, Array3, ArrayD, Axis, IxDyn};

use crate::SimError;
use crate::layout::{N_BOXES, N_JOINTS};

/// Rate of the box tracking (Hz): the paper's stereo colour-blob tracker ran at 60 Hz.
pub const BOX_RATE_HZ: f64 = 60.0;
/// Rate of the joint and hand recording (Hz): the paper's Xsens sensors ran at 100 Hz.
pub const JOINT_RATE_HZ: f64 = 100.0;

/// What the recorder sees at one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// Box centre positions (m), box order.
    pub boxes: [[f64; 3]; N_BOXES],
    /// Joint angles (rad), joint order.
    pub joints: [f64; N_JOINTS],
    /// Hand site positions (m), right then left.
    pub hands: [[f64; 3]; 2],
    /// Whether hand h touches box b at this instant.
    pub contacts: [[bool; N_BOXES]; 2],
}

/// The recorded trajectories, with derivatives. Every array's first axis is time.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Time stamps of the box samples (s), at [`BOX_RATE_HZ`].
    pub box_time: Array1<f64>,
    /// Box positions, shape (T, 3 boxes, 3).
    pub box_pos: Array3<f64>,
    /// Box velocities, shape (T, 3, 3).
    pub box_vel: Array3<f64>,
    /// Box accelerations, shape (T, 3, 3).
    pub box_acc: Array3<f64>,
    /// Time stamps of the joint and hand samples (s), at [`JOINT_RATE_HZ`].
    pub joint_time: Array1<f64>,
    /// Joint angles, shape (T, 30).
    pub joint_pos: Array2<f64>,
    /// Joint velocities, shape (T, 30).
    pub joint_vel: Array2<f64>,
    /// Joint accelerations, shape (T, 30).
    pub joint_acc: Array2<f64>,
    /// Hand positions, shape (T, 2 hands, 3).
    pub hand_pos: Array3<f64>,
    /// Hand velocities, shape (T, 2, 3).
    pub hand_vel: Array3<f64>,
    /// Hand accelerations, shape (T, 2, 3).
    pub hand_acc: Array3<f64>,
    /// Hand–box contact, shape (T, 2 hands, 3 boxes): true when the pair touched at any physics
    /// step since the previous sample (so that no brief hit is lost between samples).
    pub contacts: Array3<bool>,
}

/// A stream sampled at a fixed rate by linear interpolation between physics frames.
#[derive(Debug, Clone)]
struct Stream {
    rate: f64,
    next: u64,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Stream {
    fn new(rate: f64) -> Self {
        Stream {
            rate,
            next: 0,
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    /// Emits every sample time in (prev.t, cur.t], interpolated; returns how many were emitted.
    fn push(&mut self, t0: f64, prev: Option<(f64, &[f64])>, cur: (f64, &[f64])) -> usize {
        let mut emitted = 0;
        loop {
            let ts = t0 + self.next as f64 / self.rate;
            if ts > cur.0 + 1e-12 {
                break;
            }
            let w = match prev {
                Some((tp, _)) if cur.0 > tp => ((ts - tp) / (cur.0 - tp)).clamp(0.0, 1.0),
                _ => 1.0,
            };
            for (i, &c) in cur.1.iter().enumerate() {
                let p = prev.map_or(c, |(_, pv)| pv[i]);
                self.values.push(p + w * (c - p));
            }
            self.times.push(ts);
            self.next += 1;
            emitted += 1;
        }
        emitted
    }
}

/// Samples [`Frame`]s, fed at the physics rate in time order, into a [`Recording`].
#[derive(Debug, Clone)]
pub struct Recorder {
    t0: Option<f64>,
    prev: Option<Frame>,
    boxes: Stream,
    joints: Stream,
    contacts: Vec<bool>,
    pending_contacts: [[bool; N_BOXES]; 2],
}

impl Recorder {
    /// A recorder at the paper's rates ([`BOX_RATE_HZ`], [`JOINT_RATE_HZ`]).
    pub fn new() -> Self {
        Self::with_rates(BOX_RATE_HZ, JOINT_RATE_HZ).expect("the default rates are valid")
    }

    /// A recorder at the paper's rates with room for `seconds` of samples, so that recording
    /// an episode of that length never grows its buffers (the env's step allocates nothing).
    pub fn for_duration(seconds: f64) -> Self {
        let mut r = Self::new();
        let samples = |rate: f64| (seconds.max(0.0) * rate).ceil() as usize + 2;
        let (nb, nj) = (samples(r.boxes.rate), samples(r.joints.rate));
        r.boxes.times.reserve(nb);
        r.boxes.values.reserve(nb * 3 * N_BOXES);
        r.joints.times.reserve(nj);
        r.joints.values.reserve(nj * (N_JOINTS + 6));
        r.contacts.reserve(nj * 2 * N_BOXES);
        r
    }

    /// A recorder at other rates (Hz); each must be finite and positive.
    pub fn with_rates(box_rate: f64, joint_rate: f64) -> Result<Self, SimError> {
        for (what, r) in [("box_rate", box_rate), ("joint_rate", joint_rate)] {
            if !(r.is_finite() && r > 0.0) {
                return Err(SimError::OutOfRange {
                    what,
                    value: r.to_string(),
                    allowed: "finite and > 0".into(),
                });
            }
        }
        Ok(Recorder {
            t0: None,
            prev: None,
            boxes: Stream::new(box_rate),
            joints: Stream::new(joint_rate),
            contacts: Vec::new(),
            pending_contacts: [[false; N_BOXES]; 2],
        })
    }

    /// Feeds one physics frame. Frames must come in increasing time; the first sets t = 0 of
    /// every stream.
    pub fn push(&mut self, frame: &Frame) {
        let t0 = *self.t0.get_or_insert(frame.t);
        for h in 0..2 {
            for b in 0..N_BOXES {
                self.pending_contacts[h][b] |= frame.contacts[h][b];
            }
        }
        let cur_boxes = frame.boxes.as_flattened();
        let prev_boxes = self.prev.as_ref().map(|p| (p.t, p.boxes.as_flattened()));
        self.boxes.push(t0, prev_boxes, (frame.t, cur_boxes));

        let mut cur = [0.0; N_JOINTS + 6];
        cur[..N_JOINTS].copy_from_slice(&frame.joints);
        cur[N_JOINTS..].copy_from_slice(frame.hands.as_flattened());
        let prev_joint = self.prev.as_ref().map(|p| {
            let mut v = [0.0; N_JOINTS + 6];
            v[..N_JOINTS].copy_from_slice(&p.joints);
            v[N_JOINTS..].copy_from_slice(p.hands.as_flattened());
            (p.t, v)
        });
        let n = self.joints.push(
            t0,
            prev_joint.as_ref().map(|(t, v)| (*t, &v[..])),
            (frame.t, &cur),
        );
        for _ in 0..n {
            self.contacts.extend(self.pending_contacts.as_flattened());
            self.pending_contacts = [[false; N_BOXES]; 2];
        }
        self.prev = Some(*frame);
    }

    /// Number of (box, joint) samples so far.
    pub fn len(&self) -> (usize, usize) {
        (self.boxes.times.len(), self.joints.times.len())
    }

    /// Whether nothing has been sampled yet.
    pub fn is_empty(&self) -> bool {
        self.boxes.times.is_empty() && self.joints.times.is_empty()
    }

    /// The recording, with velocities and accelerations by second-order finite differences.
    pub fn finish(self) -> Recording {
        let nb = self.boxes.times.len();
        let nj = self.joints.times.len();
        let box_pos = Array3::from_shape_vec((nb, N_BOXES, 3), self.boxes.values)
            .expect("box samples are whole");
        let joint_all = Array2::from_shape_vec((nj, N_JOINTS + 6), self.joints.values)
            .expect("joint samples are whole");
        let joint_pos = joint_all.slice(ndarray::s![.., ..N_JOINTS]).to_owned();
        let hand_pos = joint_all
            .slice(ndarray::s![.., N_JOINTS..])
            .to_owned()
            .into_shape_with_order((nj, 2, 3))
            .expect("hand samples are whole");
        let box_dt = 1.0 / self.boxes.rate;
        let joint_dt = 1.0 / self.joints.rate;
        let d3 = |a: &Array3<f64>, dt| {
            derivative(&a.clone().into_dyn(), dt)
                .into_dimensionality()
                .expect("same rank")
        };
        let d2 = |a: &Array2<f64>, dt| {
            derivative(&a.clone().into_dyn(), dt)
                .into_dimensionality()
                .expect("same rank")
        };
        let box_vel = d3(&box_pos, box_dt);
        let box_acc = d3(&box_vel, box_dt);
        let joint_vel = d2(&joint_pos, joint_dt);
        let joint_acc = d2(&joint_vel, joint_dt);
        let hand_vel = d3(&hand_pos, joint_dt);
        let hand_acc = d3(&hand_vel, joint_dt);
        let contacts = Array3::from_shape_vec((nj, 2, N_BOXES), self.contacts)
            .expect("contact samples are whole");
        Recording {
            box_time: Array1::from(self.boxes.times),
            box_pos,
            box_vel,
            box_acc,
            joint_time: Array1::from(self.joints.times),
            joint_pos,
            joint_vel,
            joint_acc,
            hand_pos,
            hand_vel,
            hand_acc,
            contacts,
        }
    }
}

impl Default for Recorder {
    fn default() -> Self {
        Self::new()
    }
}

/// d/dt along axis 0 of uniformly sampled data: central differences inside, second-order
/// one-sided differences at both ends (numpy's `gradient(..., edge_order=2)`); zeros when there
/// are fewer than three samples.
pub fn derivative(x: &ArrayD<f64>, dt: f64) -> ArrayD<f64> {
    let n = x.len_of(Axis(0));
    let mut out = ArrayD::zeros(IxDyn(x.shape()));
    if n < 3 {
        return out;
    }
    for i in 0..n {
        let (a, b, c, wa, wb, wc) = if i == 0 {
            (0, 1, 2, -3.0, 4.0, -1.0)
        } else if i == n - 1 {
            (n - 3, n - 2, n - 1, 1.0, -4.0, 3.0)
        } else {
            (i - 1, i, i + 1, -1.0, 0.0, 1.0)
        };
        let mut row = out.index_axis_mut(Axis(0), i);
        let (xa, xb, xc) = (
            x.index_axis(Axis(0), a),
            x.index_axis(Axis(0), b),
            x.index_axis(Axis(0), c),
        );
        ndarray::Zip::from(&mut row)
            .and(&xa)
            .and(&xb)
            .and(&xc)
            .for_each(|r, &pa, &pb, &pc| {
                *r = (wa * pa + wb * pb + wc * pc) / (2.0 * dt);
            });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_of_a_quadratic_is_exact() {
        let dt = 0.01;
        let x = ArrayD::from_shape_fn(IxDyn(&[50]), |i| {
            let t = i[0] as f64 * dt;
            3.0 * t * t - t
        });
        let v = derivative(&x, dt);
        for (i, vi) in v.iter().enumerate() {
            let t = i as f64 * dt;
            assert!((vi - (6.0 * t - 1.0)).abs() < 1e-9, "at {i}: {vi}");
        }
    }

    #[test]
    fn rejects_bad_rates() {
        assert!(Recorder::with_rates(0.0, 100.0).is_err());
        assert!(Recorder::with_rates(60.0, f64::NAN).is_err());
    }
}
