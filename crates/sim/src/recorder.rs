//! The paper's observations D = {X̄, X̄_O, Θ̄} (Section 3.2): box trajectories at 60 Hz, joint
//! angles and hand trajectories at 100 Hz, each with velocity and acceleration.

use ndarray::{Array, Array1, Array2, Array3, ArrayD, Axis, Dimension, IxDyn};

use crate::N_BOXES;
use crate::SimError;
use crate::inline_vec::{HandContacts, HandValues, JointValues};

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
    pub joints: JointValues,
    /// Hand site positions (m), right then left (the hands the robot has).
    pub hands: HandValues,
    /// Whether hand h touches box b at this instant.
    pub contacts: HandContacts,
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
    /// Joint angles, shape (T, joints): 30 on the DB humanoid.
    pub joint_pos: Array2<f64>,
    /// Joint velocities, shape (T, joints).
    pub joint_vel: Array2<f64>,
    /// Joint accelerations, shape (T, joints).
    pub joint_acc: Array2<f64>,
    /// Hand positions, shape (T, hands, 3): 2 hands on the DB humanoid.
    pub hand_pos: Array3<f64>,
    /// Hand velocities, shape (T, 2, 3).
    pub hand_vel: Array3<f64>,
    /// Hand accelerations, shape (T, 2, 3).
    pub hand_acc: Array3<f64>,
    /// Hand–box contact, shape (T, hands, 3 boxes): true when the pair touched at any physics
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
    /// Joints and hands of the recorded robot, from the first frame.
    widths: Option<(usize, usize)>,
    /// Samples of the joint stream to make room for at the first frame.
    joint_samples: usize,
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
        // Room for an hour at most: a longer recording grows as it goes (an infinite duration
        // once overflowed the count).
        let seconds = seconds.clamp(0.0, 3600.0);
        let samples = |rate: f64| (seconds * rate).ceil() as usize + 2;
        let (nb, nj) = (samples(r.boxes.rate), samples(r.joints.rate));
        r.boxes.times.reserve(nb);
        r.boxes.values.reserve(nb * 3 * N_BOXES);
        r.joints.times.reserve(nj);
        // The joint values and contacts are reserved at the first frame, which says how many
        // joints and hands the robot has.
        r.joint_samples = nj;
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
            widths: None,
            joint_samples: 0,
            boxes: Stream::new(box_rate),
            joints: Stream::new(joint_rate),
            contacts: Vec::new(),
            pending_contacts: [[false; N_BOXES]; 2],
        })
    }

    /// Feeds one physics frame. Frames must come in increasing time; the first sets t = 0 of
    /// every stream and the number of joints and hands recorded (later frames of other sizes
    /// are a bug of the caller: they are cut or padded to those). A frame whose time is not
    /// finite, or not after the previous frame's, is a bug of the caller too: it is dropped
    /// (a NaN time once made this loop for ever).
    pub fn push(&mut self, frame: &Frame) {
        if !frame.t.is_finite() || self.prev.as_ref().is_some_and(|p| frame.t <= p.t) {
            return;
        }
        let t0 = *self.t0.get_or_insert(frame.t);
        let (nj, nh) = *self.widths.get_or_insert_with(|| {
            let (nj, nh) = (frame.joints.len(), frame.hands.len());
            self.joints
                .values
                .reserve(self.joint_samples * (nj + 3 * nh));
            self.contacts.reserve(self.joint_samples * nh * N_BOXES);
            (nj, nh)
        });
        for (pending, now) in self.pending_contacts.iter_mut().zip(frame.contacts.iter()) {
            for (p, &c) in pending.iter_mut().zip(now) {
                *p |= c;
            }
        }
        let cur_boxes = frame.boxes.as_flattened();
        let prev_boxes = self.prev.as_ref().map(|p| (p.t, p.boxes.as_flattened()));
        self.boxes.push(t0, prev_boxes, (frame.t, cur_boxes));

        // Joints then hands, the joint stream's sample.
        let stacked = |f: &Frame| {
            let mut all = [0.0; crate::MAX_JOINTS + 6];
            let joints = &f.joints[..nj.min(f.joints.len())];
            all[..joints.len()].copy_from_slice(joints);
            let hands = &f.hands.as_flattened()[..(3 * nh).min(3 * f.hands.len())];
            all[nj..nj + hands.len()].copy_from_slice(hands);
            all
        };
        let width = nj + 3 * nh;
        let cur = stacked(frame);
        let prev_joint = self.prev.as_ref().map(|p| (p.t, stacked(p)));
        let n = self.joints.push(
            t0,
            prev_joint.as_ref().map(|(t, v)| (*t, &v[..width])),
            (frame.t, &cur[..width]),
        );
        for _ in 0..n {
            self.contacts
                .extend(self.pending_contacts[..nh].as_flattened());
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
        // A recorder that saw no frame records the DB humanoid's widths, empty.
        let (joints, hands) = self.widths.unwrap_or((crate::N_JOINTS, 2));
        let box_pos = Array3::from_shape_vec((nb, N_BOXES, 3), self.boxes.values)
            .expect("box samples are whole");
        let joint_all = Array2::from_shape_vec((nj, joints + 3 * hands), self.joints.values)
            .expect("joint samples are whole");
        let joint_pos = joint_all.slice(ndarray::s![.., ..joints]).to_owned();
        let hand_pos = joint_all
            .slice(ndarray::s![.., joints..])
            .to_owned()
            .into_shape_with_order((nj, hands, 3))
            .expect("hand samples are whole");
        let box_dt = 1.0 / self.boxes.rate;
        let joint_dt = 1.0 / self.joints.rate;
        let (box_vel, box_acc) = derivatives(&box_pos, box_dt);
        let (joint_vel, joint_acc) = derivatives(&joint_pos, joint_dt);
        let (hand_vel, hand_acc) = derivatives(&hand_pos, joint_dt);
        let contacts = Array3::from_shape_vec((nj, hands, N_BOXES), self.contacts)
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

/// The first and second [`derivative`] of samples along axis 0 (velocities and accelerations
/// of positions sampled every `dt`), each of the input's shape: what a [`Recording`] holds
/// beside its positions, bit for bit.
pub fn derivatives<D: Dimension>(x: &Array<f64, D>, dt: f64) -> (Array<f64, D>, Array<f64, D>) {
    let n = x.len_of(Axis(0));
    let standard = x.as_standard_layout();
    let v = derivative_rows(standard.as_slice().expect("standard layout"), n, dt);
    let a = derivative_rows(&v, n, dt);
    (
        Array::from_shape_vec(x.raw_dim(), v).expect("same shape"),
        Array::from_shape_vec(x.raw_dim(), a).expect("same shape"),
    )
}

/// d/dt along axis 0 of uniformly sampled data: central differences inside, second-order
/// one-sided differences at both ends (numpy's `gradient(..., edge_order=2)`); zeros when there
/// are fewer than three samples.
pub fn derivative(x: &ArrayD<f64>, dt: f64) -> ArrayD<f64> {
    let n = x.len_of(Axis(0));
    let standard = x.as_standard_layout();
    let flat = standard.as_slice().expect("standard layout");
    ArrayD::from_shape_vec(IxDyn(x.shape()), derivative_rows(flat, n, dt))
        .expect("the derivative has the shape of its input")
}

/// [`derivative`] of `n` samples stored row after row in `x` (each sample `x.len() / n`
/// values, in standard order). The one implementation: the recorder and the demonstration
/// cache (which stores positions only and derives the rest on reading) must give the same bits.
pub(crate) fn derivative_rows(x: &[f64], n: usize, dt: f64) -> Vec<f64> {
    if n < 3 {
        return vec![0.0; x.len()];
    }
    let m = x.len() / n;
    let h = 2.0 * dt;
    let row = |i: usize| &x[i * m..(i + 1) * m];
    // (wa·a + wb·b + wc·c) / 2dt entry by entry, pushed in order rather than written into
    // zeros (no pass of memset over fresh pages); the samples inside as one run over rows
    // 0..n-2, 1..n-1 and 2..n, which vectorises better than row by row.
    let three = |out: &mut Vec<f64>, a: &[f64], b: &[f64], c: &[f64], w: [f64; 3]| {
        out.extend(
            a.iter()
                .zip(b)
                .zip(c)
                .map(|((&pa, &pb), &pc)| (w[0] * pa + w[1] * pb + w[2] * pc) / h),
        );
    };
    let mut out = Vec::with_capacity(x.len());
    three(&mut out, row(0), row(1), row(2), [-3.0, 4.0, -1.0]);
    three(
        &mut out,
        &x[..(n - 2) * m],
        &x[m..(n - 1) * m],
        &x[2 * m..],
        [-1.0, 0.0, 1.0],
    );
    three(
        &mut out,
        row(n - 3),
        row(n - 2),
        row(n - 1),
        [1.0, -4.0, 3.0],
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `derivative_rows` gives the bits of the plain formula, entry by entry and row by row
    /// (its form before the samples inside ran as one pass), on random data of many shapes
    /// with zeros of both signs, infinities and NaN among the values.
    #[test]
    fn derivative_rows_gives_the_plain_formulas_bits() {
        fn plain(x: &[f64], n: usize, dt: f64) -> Vec<f64> {
            if n < 3 {
                return vec![0.0; x.len()];
            }
            let m = x.len() / n;
            let mut out = Vec::with_capacity(x.len());
            for i in 0..n {
                let (a, b, c, wa, wb, wc) = if i == 0 {
                    (0, 1, 2, -3.0, 4.0, -1.0)
                } else if i == n - 1 {
                    (n - 3, n - 2, n - 1, 1.0, -4.0, 3.0)
                } else {
                    (i - 1, i, i + 1, -1.0, 0.0, 1.0)
                };
                for j in 0..m {
                    let (pa, pb, pc) = (x[a * m + j], x[b * m + j], x[c * m + j]);
                    out.push((wa * pa + wb * pb + wc * pc) / (2.0 * dt));
                }
            }
            out
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let special = [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, 1e-310, -1e300];
        for case in 0..300 {
            let (n, m) = (1 + case % 9, 1 + (case / 9) % 31);
            let x: Vec<f64> = (0..n * m)
                .map(|_| {
                    if rng.random_bool(0.05) {
                        special[rng.random_range(0..special.len())]
                    } else {
                        rng.random_range(-3.0..3.0)
                    }
                })
                .collect();
            let dt = [0.01, 1.0 / 60.0, 0.3][case % 3];
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&derivative_rows(&x, n, dt)),
                bits(&plain(&x, n, dt)),
                "{n} samples of {m}"
            );
        }
    }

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
