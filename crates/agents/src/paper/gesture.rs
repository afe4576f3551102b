//! Level 4 of the imitation process (Sections 4.2.3 and 5): gestures encoded in discrete
//! HMMs, recognised by their normalised log-likelihood against the paper's threshold, and
//! reproduced from the models' most likely sequences through a third-order spline.
//!
//! - **Encoding** ([`encode`]; a training set with [`encode_set`]): the demonstration's
//!   drawing (its [`active_span`]: from the first motion to the last) is normalised in time
//!   by cutting it into N intervals of equal length (of its own time, the paper's, or of the
//!   set's common time after aligning the set, [`TimeAlignment::Barycentre`]), and in amplitude by
//!   mapping each joint's N + 1 points ([`segment_points`]) onto M angles evenly spaced between
//!   that joint's extremes in the drawing ([`quantize`]). A joint that moves less than
//!   [`MIN_RELATIVE_RANGE`] of the most-moving one is quantised over that share of its range
//!   instead (as the env's score normalises), so that a still joint's sensor noise does not
//!   become M random symbols. Each joint becomes a sequence of N + 1 symbols.
//! - **Models** ([`GestureModels`]): one discrete HMM per joint with M symbols and one state
//!   per segmentation point (N + 1: the paper has as many states as points, Fig. 6), a
//!   left-right model that may skip a state ([`GESTURE_TOPOLOGY`]), trained by Baum-Welch
//!   (`imitgym-hmm`) from a chain ([`CHAIN_ADVANCE`]) on the gesture's examples, with
//!   Dirichlet pseudo-counts on the emissions
//!   ([`imitgym_hmm::DEFAULT_EMISSION_PSEUDO_COUNT`]): a symbol never seen at a state keeps a
//!   small probability, so an unseen symbol in a noisy recording lowers a likelihood but
//!   never makes it −∞.
//! - **Recognition** ([`GestureLibrary::recognise`]): the score of a gesture's models on an
//!   example is the mean over the joints of each joint model's normalised log-likelihood on
//!   the paper's scale ([`PaperScale`]: 0 is as likely as the training examples). The joints
//!   are modelled independently, so the gesture's log-likelihood is the sum of the joints'
//!   and, normalised per symbol, their mean. The best-scoring gesture is recognised when its
//!   score is above the threshold ([`PAPER_THRESHOLD`], −0.3); when none passes the example
//!   is a new gesture.
//! - **Reproduction** ([`GestureModels::reproduce`]): each joint model's jointly most likely
//!   state and symbol sequence of length N + 1, mapped back to angles over the joint's range
//!   (the amplitude, a parameter) by the mean angle of each state ([`AngleMapping::StateMeans`],
//!   the default) or by the symbols' quantised angles as the paper does
//!   ([`AngleMapping::Symbols`]), placed at N + 1 equal times over the duration (the speed, a
//!   parameter), joined by a cubic spline with zero velocity at both ends.

use std::sync::{Arc, OnceLock};

use imitgym_env::gesture::{
    GESTURE_JOINT_INDICES, GestureDemo, Letter, MIN_RELATIVE_RANGE, active_span,
};
use imitgym_env::{AgentError, Demonstrator};
use imitgym_hmm::{
    BaumWelch, DEFAULT_EMISSION_PSEUDO_COUNT, DiscreteHmm, HmmError, PAPER_THRESHOLD, PaperScale,
    Topology,
};
use imitgym_sim::{JointTrajectory, N_JOINTS, REST_POSTURE, Scene, Simulation};
use ndarray::{Array2, ArrayView1, ArrayView2, s};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::discretise::{PAPER_INTERVALS, PAPER_SYMBOLS, level_angle, quantize, segment_points};

/// The HMMs' topology: left-right, each state staying, moving on, or skipping one (Bakis, as
/// the paper's sequential gestures and [`FIG8_TOPOLOGY`](crate::figures::fig8::FIG8_TOPOLOGY), on which the
/// threshold's 30 % noise level was measured).
pub const GESTURE_TOPOLOGY: Topology = Topology::LeftRight { max_jump: 2 };

/// The starting model of Baum-Welch: a chain that moves on to the next state with this
/// probability at every point (staying and skipping one share the rest), from the first
/// state, with uniform emissions. One state per segmentation point: a trained model then keeps
/// the points' order, so its most likely sequence has each point where the demonstrations had
/// it. From a uniform start the models of N = 10 or more settled on paths that stay in some
/// states and skip others, and reproduced the letters 13–18 % off instead of 1–3 % (measured
/// while this was chosen on gesture-letters seeds 0 and 9370218965779684112).
pub const CHAIN_ADVANCE: f64 = 0.8;

/// The chain Baum-Welch starts from ([`CHAIN_ADVANCE`]).
fn chain_start(n_states: usize, n_symbols: usize) -> Result<DiscreteHmm, HmmError> {
    let mut initial = vec![0.0; n_states];
    initial[0] = 1.0;
    let rest = 0.5 * (1.0 - CHAIN_ADVANCE);
    let transition = (0..n_states)
        .map(|i| {
            let mut row = vec![0.0; n_states];
            match n_states - 1 - i {
                0 => row[i] = 1.0,
                1 => {
                    row[i] = 1.0 - CHAIN_ADVANCE;
                    row[i + 1] = CHAIN_ADVANCE;
                }
                _ => {
                    row[i] = rest;
                    row[i + 1] = CHAIN_ADVANCE;
                    row[i + 2] = rest;
                }
            }
            row
        })
        .collect();
    let emission = vec![vec![1.0 / n_symbols as f64; n_symbols]; n_states];
    DiscreteHmm::new(initial, transition, emission)
}

/// How a reproduction's states or symbols become angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleMapping {
    /// Each state of the most likely path stands for the mean angle of the training points
    /// it explains (weighted by their posterior probability of being in that state, in units
    /// of each example's range): the HMM's path, without the quantisation error of the M
    /// levels. The default: with the paper's N = 7, M = 5 the letters come out 2–4 % off
    /// instead of 6–9 % (measured while this was chosen, gesture-letters seeds 0 and
    /// 9370218965779684112; the table in the crate README has the sweep).
    StateMeans,
    /// The paper's: each symbol of the most likely sequence goes back to its quantised angle
    /// ([`level_angle`]).
    Symbols,
}

/// How a gesture is discretised and recognised: the paper's N = 7, M = 5, −0.3 by default,
/// reproduced through [`AngleMapping::StateMeans`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GestureConfig {
    /// N: time intervals per trajectory (N + 1 points; one HMM state per point).
    pub intervals: usize,
    /// M: quantised angles (observation symbols) per joint.
    pub symbols: usize,
    /// The recognition threshold on the paper's scale.
    pub threshold: f64,
    /// How the reproduction maps states or symbols to angles.
    pub mapping: AngleMapping,
    /// The Dirichlet pseudo-count Baum-Welch adds to every expected emission count (the
    /// emission floor): a symbol never seen at a state keeps a probability of about
    /// c / (visits + M c), so that an unseen symbol lowers a likelihood but never makes it
    /// −∞. [`DEFAULT_EMISSION_PSEUDO_COUNT`] (0.1, chosen on the paper's Fig. 8); what it
    /// does on noisy recordings is measured by `tests/gesture_data.rs`
    /// (`the_emission_floor_keeps_noisy_recordings_finite`).
    pub emission_pseudo_count: f64,
    /// How a set of training examples is normalised in time before it is segmented: each
    /// on its own clock (the paper's), or aligned to their common time warp first.
    #[serde(default)]
    pub alignment: TimeAlignment,
}

/// How the training examples of a gesture are normalised in time before each is cut into N
/// intervals ([`encode_set`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeAlignment {
    /// The paper's: each example's drawing cut into N intervals of equal length of its own
    /// time. Repetitions paced differently put the same point of the letter at different
    /// normalised times, and the models' state means average them (a corner comes out
    /// rounded).
    #[default]
    Intervals,
    /// The examples' drawings first aligned in time to their DTW barycentre
    /// ([`super::alignment`]), then each cut into N intervals of equal length of the
    /// barycentre's time: the same point of the letter falls at the same normalised time in
    /// every example. Only a *set* of examples is aligned ([`encode_set`]); recognition
    /// encodes each example alone ([`encode`]), without alignment.
    Barycentre,
}

impl Default for GestureConfig {
    fn default() -> Self {
        GestureConfig {
            intervals: PAPER_INTERVALS,
            symbols: PAPER_SYMBOLS,
            threshold: PAPER_THRESHOLD,
            mapping: AngleMapping::StateMeans,
            emission_pseudo_count: DEFAULT_EMISSION_PSEUDO_COUNT,
            alignment: TimeAlignment::Intervals,
        }
    }
}

/// What can go wrong in the gesture pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GestureError {
    /// An example does not move (no motion above the score's speed threshold).
    #[error("gesture example `{example}` has no motion to encode")]
    NoMotion {
        /// Which example.
        example: String,
    },
    /// An example's shape does not fit the others (channels, samples, times).
    #[error("gesture example `{example}`: {what}")]
    Malformed {
        /// Which example.
        example: String,
        /// What is wrong.
        what: String,
    },
    /// A gesture needs at least one example, all with the same number of channels.
    #[error("gesture `{label}` has no examples to train on")]
    NoExamples {
        /// The gesture.
        label: String,
    },
    /// N or M out of range.
    #[error("bad gesture configuration: {0}")]
    Config(String),
    /// Training or scoring an HMM failed.
    #[error("gesture `{label}`: {source}")]
    Hmm {
        /// The gesture.
        label: String,
        /// Why.
        #[source]
        source: HmmError,
    },
}

/// The most time intervals N a gesture configuration may ask for: a letter's HMM has N + 1
/// states and is fitted to sequences of N + 1 symbols, so its dense transition matrix and each
/// Baum-Welch pass grow as N²: N = 200 (29× the paper's 7) is still a fraction of a second a
/// fit, and a larger N is a typo (`--intervals 100000` would need an 80 GB matrix; a value near
/// `usize::MAX` would wrap N + 1 to 0). Tested by `bad_examples_are_named_errors`.
pub const MAX_INTERVALS: usize = 200;

/// The most symbols M per channel: the emission rows hold M probabilities a state; 1000 (200×
/// the paper's 5) is far finer than the angles' noise, and a larger M is a typo.
pub const MAX_SYMBOLS: usize = 1000;

impl GestureConfig {
    /// Checks 1 ≤ N ≤ [`MAX_INTERVALS`], 2 ≤ M ≤ [`MAX_SYMBOLS`], a finite threshold and a
    /// finite, non-negative pseudo-count.
    pub fn validate(&self) -> Result<(), GestureError> {
        let fits = (1..=MAX_INTERVALS).contains(&self.intervals)
            && (2..=MAX_SYMBOLS).contains(&self.symbols)
            && self.threshold.is_finite()
            && self.emission_pseudo_count.is_finite()
            && self.emission_pseudo_count >= 0.0;
        if !fits {
            return Err(GestureError::Config(format!(
                "need 1 <= N <= {MAX_INTERVALS} intervals, 2 <= M <= {MAX_SYMBOLS} symbols, a \
                 finite threshold and a finite emission pseudo-count >= 0, got N = {}, M = {}, \
                 threshold {}, pseudo-count {}",
                self.intervals, self.symbols, self.threshold, self.emission_pseudo_count
            )));
        }
        Ok(())
    }
}

/// One example, encoded: per channel the N + 1 symbols, the range the angles were quantised
/// over, the segmentation points themselves, and the drawing's duration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Encoded {
    /// Per channel, N + 1 symbols in `0..M`.
    pub symbols: Vec<Vec<usize>>,
    /// Per channel, the least and largest angle of the drawing.
    pub range: Vec<[f64; 2]>,
    /// The segmentation points θ_{i,n}, shape (N + 1, channels).
    #[serde(skip)]
    pub points: Array2<f64>,
    /// The drawing's duration (s).
    pub duration: f64,
}

/// Encodes one example (`joints`: T × C angles sampled at `time`), cut to its drawing.
///
/// # Errors
/// [`GestureError::Malformed`] for mismatched lengths or non-finite values,
/// [`GestureError::NoMotion`] if it does not move.
pub fn encode(
    name: &str,
    time: ArrayView1<f64>,
    joints: ArrayView2<f64>,
    config: &GestureConfig,
) -> Result<Encoded, GestureError> {
    config.validate()?;
    let (a, b) = drawing_span(name, time, joints)?;
    let drawing = joints.slice(s![a..b, ..]);
    Ok(encode_drawing(
        drawing,
        drawing,
        time[b - 1] - time[a],
        config,
    ))
}

/// Encodes a set of training examples (`(name, time, joints)`, as for [`encode`]) with
/// `config`, aligned to each other in time first when `config.alignment` says so
/// ([`TimeAlignment::Barycentre`]).
///
/// # Errors
/// As [`encode`], naming the example.
pub fn encode_set(
    examples: &[(&str, ArrayView1<f64>, ArrayView2<f64>)],
    config: &GestureConfig,
) -> Result<Vec<Encoded>, GestureError> {
    config.validate()?;
    if examples.is_empty() {
        return Ok(Vec::new());
    }
    match config.alignment {
        TimeAlignment::Intervals => examples
            .iter()
            .map(|(name, time, joints)| encode(name, *time, *joints, config))
            .collect(),
        TimeAlignment::Barycentre => {
            let mut spans = Vec::with_capacity(examples.len());
            for (name, time, joints) in examples {
                spans.push(drawing_span(name, *time, *joints)?);
            }
            let drawings: Vec<ArrayView2<f64>> = examples
                .iter()
                .zip(&spans)
                .map(|((_, _, joints), &(a, b))| joints.slice(s![a..b, ..]))
                .collect();
            let aligned = super::alignment::align_drawings(&drawings).ok_or_else(|| {
                GestureError::Malformed {
                    example: examples.first().map_or("(none)", |e| e.0).to_string(),
                    what: "the examples' drawings could not be aligned in time".into(),
                }
            })?;
            Ok(examples
                .iter()
                .zip(&spans)
                .zip(drawings.iter().zip(&aligned))
                .map(|(((_, time, _), &(a, b)), (drawing, aligned))| {
                    encode_drawing(*drawing, aligned.view(), time[b - 1] - time[a], config)
                })
                .collect())
        }
    }
}

/// Checks an example (lengths, finite values, increasing times) and finds its drawing, the
/// [`active_span`] (half-open sample range).
fn drawing_span(
    name: &str,
    time: ArrayView1<f64>,
    joints: ArrayView2<f64>,
) -> Result<(usize, usize), GestureError> {
    let malformed = |what: String| GestureError::Malformed {
        example: name.to_string(),
        what,
    };
    if time.len() != joints.nrows() {
        return Err(malformed(format!(
            "{} time stamps for {} samples",
            time.len(),
            joints.nrows()
        )));
    }
    if let Some(k) = joints.iter().position(|v| !v.is_finite()) {
        return Err(malformed(format!(
            "non-finite angle at sample {}, channel {}",
            k / joints.ncols().max(1),
            k % joints.ncols().max(1)
        )));
    }
    if time.iter().any(|t| !t.is_finite()) || time.windows(2).into_iter().any(|w| w[1] <= w[0]) {
        return Err(malformed(
            "time stamps are not finite and increasing".into(),
        ));
    }
    active_span(joints).ok_or_else(|| GestureError::NoMotion {
        example: name.to_string(),
    })
}

/// Encodes a drawing: `drawing` (the example's angles over its drawing) gives the ranges
/// the angles are quantised over, `timed` (the same drawing, or it aligned in time) the N + 1
/// segmentation points, `duration` the drawing's duration (s).
fn encode_drawing(
    drawing: ArrayView2<f64>,
    timed: ArrayView2<f64>,
    duration: f64,
    config: &GestureConfig,
) -> Encoded {
    let points = segment_points(timed, config.intervals + 1);
    let mut range: Vec<[f64; 2]> = (0..drawing.ncols())
        .map(|c| {
            let col = drawing.column(c);
            [
                col.fold(f64::INFINITY, |m, &v| m.min(v)),
                col.fold(f64::NEG_INFINITY, |m, &v| m.max(v)),
            ]
        })
        .collect();
    // A joint that hardly moves is quantised over a least range, centred on its own, so that
    // its sensor noise is not stretched over all M levels.
    let widest = range.iter().map(|[lo, hi]| hi - lo).fold(0.0, f64::max);
    let least = MIN_RELATIVE_RANGE * widest;
    for r in &mut range {
        if r[1] - r[0] < least {
            let mid = 0.5 * (r[0] + r[1]);
            *r = [mid - 0.5 * least, mid + 0.5 * least];
        }
    }
    let symbols = range
        .iter()
        .enumerate()
        .map(|(c, &[lo, hi])| quantize(points.column(c), config.symbols, lo, hi))
        .collect();
    Encoded {
        symbols,
        range,
        points,
        duration,
    }
}

/// The models of one gesture: one HMM per channel with the scale of its training examples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GestureModels {
    /// The gesture's name (a letter's, or `new`).
    pub label: String,
    /// Per channel, the HMM and its paper scale.
    pub channels: Vec<(DiscreteHmm, PaperScale)>,
    /// Per channel and state, the mean angle of the training points in that state, as a
    /// fraction of each example's range ([`AngleMapping::StateMeans`]).
    pub state_angles: Vec<Vec<f64>>,
    /// How it was encoded.
    pub config: GestureConfig,
}

impl GestureModels {
    /// Trains one HMM per channel on `examples` (all with the same channels), from a uniform
    /// start (deterministic).
    ///
    /// # Errors
    /// [`GestureError::NoExamples`], [`GestureError::Malformed`] for examples with different
    /// channels, [`GestureError::Hmm`] if training fails.
    pub fn train(
        label: &str,
        examples: &[Encoded],
        config: &GestureConfig,
    ) -> Result<Self, GestureError> {
        config.validate()?;
        let first = examples.first().ok_or_else(|| GestureError::NoExamples {
            label: label.to_string(),
        })?;
        let channels = first.symbols.len();
        if let Some(k) = examples.iter().position(|e| e.symbols.len() != channels) {
            return Err(GestureError::Malformed {
                example: format!("{label}/{k}"),
                what: format!(
                    "{} channels, the first example has {channels}",
                    examples[k].symbols.len()
                ),
            });
        }
        let hmm = |source| GestureError::Hmm {
            label: label.to_string(),
            source,
        };
        let trainer = BaumWelch {
            emission_pseudo_count: config.emission_pseudo_count,
            ..BaumWelch::new(GESTURE_TOPOLOGY)
        };
        let n_states = config.intervals + 1;
        let mut out = Vec::with_capacity(channels);
        let mut state_angles = Vec::with_capacity(channels);
        for c in 0..channels {
            let seqs: Vec<&[usize]> = examples.iter().map(|e| e.symbols[c].as_slice()).collect();
            let start = chain_start(n_states, config.symbols).map_err(hmm)?;
            let (model, _) = trainer.fit_from(&start, &seqs).map_err(hmm)?;
            let scale = PaperScale::from_training(&model, &seqs).map_err(hmm)?;
            // The mean angle of each state, from the posteriors of the training points.
            let (mut weight, mut sum) = (vec![0.0; n_states], vec![0.0; n_states]);
            for e in examples {
                let [lo, hi] = e.range[c];
                let fb = model.forward_backward(&e.symbols[c]).map_err(hmm)?;
                for t in 0..e.symbols[c].len() {
                    let x = if hi > lo {
                        (e.points[(t, c)] - lo) / (hi - lo)
                    } else {
                        0.5
                    };
                    let g = fb.posterior(t).unwrap_or_default();
                    let total: f64 = g.iter().sum();
                    if total > 0.0 {
                        for (i, gi) in g.iter().enumerate() {
                            weight[i] += gi / total;
                            sum[i] += gi / total * x;
                        }
                    }
                }
            }
            // A state no training point visits stands for the level of its likeliest symbol.
            let angles = (0..n_states)
                .map(|i| {
                    if weight[i] > 1e-12 {
                        sum[i] / weight[i]
                    } else {
                        let row = model.emission_row(i).unwrap_or(&[]);
                        let k = (0..row.len())
                            .max_by(|&a, &b| row[a].total_cmp(&row[b]))
                            .unwrap_or(0);
                        level_angle(k, config.symbols, 0.0, 1.0)
                    }
                })
                .collect();
            out.push((model, scale));
            state_angles.push(angles);
        }
        Ok(GestureModels {
            label: label.to_string(),
            channels: out,
            state_angles,
            config: *config,
        })
    }

    /// Per channel, the example's score on the paper's scale.
    ///
    /// # Errors
    /// [`GestureError::Malformed`] when the channels differ, [`GestureError::Hmm`].
    pub fn scores(&self, example: &Encoded) -> Result<Vec<f64>, GestureError> {
        if example.symbols.len() != self.channels.len() {
            return Err(GestureError::Malformed {
                example: "(recognised)".into(),
                what: format!(
                    "{} channels, the models of `{}` have {}",
                    example.symbols.len(),
                    self.label,
                    self.channels.len()
                ),
            });
        }
        self.channels
            .iter()
            .zip(&example.symbols)
            .map(|((m, scale), seq)| {
                scale
                    .score_sequence(m, seq)
                    .map_err(|source| GestureError::Hmm {
                        label: self.label.clone(),
                        source,
                    })
            })
            .collect()
    }

    /// The gesture's score: the mean of [`GestureModels::scores`].
    ///
    /// # Errors
    /// As [`GestureModels::scores`].
    pub fn score(&self, example: &Encoded) -> Result<f64, GestureError> {
        let s = self.scores(example)?;
        Ok(s.iter().sum::<f64>() / s.len().max(1) as f64)
    }

    /// The reproduction's segmentation points, shape (N + 1, channels): each channel's most
    /// likely state and symbol sequence mapped back to angles over `range[c]` (by the
    /// [`AngleMapping`] of the configuration).
    ///
    /// # Errors
    /// [`GestureError::Malformed`] when `range` has another number of channels,
    /// [`GestureError::Hmm`].
    pub fn reproduce(&self, range: &[[f64; 2]]) -> Result<Array2<f64>, GestureError> {
        if range.len() != self.channels.len() {
            return Err(GestureError::Malformed {
                example: "(reproduction)".into(),
                what: format!(
                    "{} ranges for {} channels",
                    range.len(),
                    self.channels.len()
                ),
            });
        }
        let n = self.config.intervals + 1;
        let mut points = Array2::zeros((n, self.channels.len()));
        for (c, (model, _)) in self.channels.iter().enumerate() {
            let seq = model
                .most_likely_sequence(n)
                .map_err(|source| GestureError::Hmm {
                    label: self.label.clone(),
                    source,
                })?;
            let [lo, hi] = range[c];
            for (k, (&state, &sym)) in seq.states.iter().zip(&seq.symbols).enumerate() {
                points[(k, c)] = match self.config.mapping {
                    AngleMapping::Symbols => level_angle(sym, self.config.symbols, lo, hi),
                    AngleMapping::StateMeans => lo + self.state_angles[c][state] * (hi - lo),
                };
            }
        }
        Ok(points)
    }
}

/// The outcome of recognising one example.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecognitionResult {
    /// The recognised gesture, `None` for a new one (no model passed the threshold).
    pub label: Option<String>,
    /// Every gesture's score, in the library's order.
    pub scores: Vec<(String, f64)>,
}

/// Known gestures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct GestureLibrary {
    /// The gestures' models.
    pub gestures: Vec<GestureModels>,
}

impl GestureLibrary {
    /// Scores `example` against every gesture (see the [module docs](self)).
    ///
    /// # Errors
    /// As [`GestureModels::score`].
    pub fn recognise(
        &self,
        example: &Encoded,
        threshold: f64,
    ) -> Result<RecognitionResult, GestureError> {
        let mut scores = Vec::with_capacity(self.gestures.len());
        for g in &self.gestures {
            scores.push((g.label.clone(), g.score(example)?));
        }
        let best = scores
            .iter()
            .filter(|(_, s)| *s > threshold)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(l, _)| l.clone());
        Ok(RecognitionResult {
            label: best,
            scores,
        })
    }

    /// Trains one gesture per label on its examples (`(key, time, channels)`: T × C values
    /// sampled at `time`), in the given order: the level-4 pipeline on anyone's recordings.
    ///
    /// # Errors
    /// A [`GestureError`] naming the example or label at fault.
    pub fn fit<'a>(
        labelled: impl IntoIterator<
            Item = (
                &'a str,
                Vec<(&'a str, ArrayView1<'a, f64>, ArrayView2<'a, f64>)>,
            ),
        >,
        config: &GestureConfig,
    ) -> Result<Self, GestureError> {
        let mut gestures = Vec::new();
        for (label, examples) in labelled {
            let encoded = encode_set(&examples, config)?;
            gestures.push(GestureModels::train(label, &encoded, config)?);
        }
        Ok(GestureLibrary { gestures })
    }

    /// The configuration the gestures were encoded with (the first's; `None` when empty).
    pub fn config(&self) -> Option<GestureConfig> {
        self.gestures.first().map(|g| g.config)
    }

    /// The gesture called `label`.
    pub fn get(&self, label: &str) -> Option<&GestureModels> {
        self.gestures.iter().find(|g| g.label == label)
    }
}

/// The performances of the paper's training session for the letters: `per_letter` labelled
/// performances of each of A–D by the benchmark's own performer
/// ([`Demonstrator::demonstrate_gesture`]: each from rest, with its own amplitude, speed, time
/// warp and sensor noise), drawn from `seed` (the agent's own, never an episode's).
///
/// # Errors
/// A performance the performer cannot draw.
pub fn training_performances(
    scene: &Scene,
    per_letter: usize,
    seed: u64,
) -> Result<Vec<(Letter, Vec<GestureDemo>)>, AgentError> {
    let mut sim = Simulation::new(scene);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for letter in Letter::ALL {
        let performances =
            Demonstrator::demonstrate_gesture(&mut sim, letter, per_letter, &mut rng)?
                .into_iter()
                .map(|d| d.gesture.ok_or("a gesture demonstration has its joints"))
                .collect::<Result<Vec<_>, _>>()?;
        out.push((letter, performances));
    }
    Ok(out)
}

/// One letter's performances encoded (`<label>/<k>`) with `config`, as a training set
/// ([`encode_set`]: aligned in time to each other when the configuration says so).
///
/// # Errors
/// A performance without motion, as [`encode`] reports it, or performances that cannot be
/// aligned (as [`encode_set`]).
pub fn encode_performances(
    label: &str,
    performances: &[GestureDemo],
    config: &GestureConfig,
) -> Result<Vec<Encoded>, GestureError> {
    let names: Vec<String> = (0..performances.len())
        .map(|k| format!("{label}/{k}"))
        .collect();
    let examples: Vec<_> = performances
        .iter()
        .zip(&names)
        .map(|(g, name)| (name.as_str(), g.time.view(), g.joints.view()))
        .collect();
    encode_set(&examples, config)
}

/// The paper's training session for the letters: the [`training_performances`] encoded and
/// trained into 4 × 4 = 16 models.
///
/// # Errors
/// A performance the performer cannot draw, or a [`GestureError`].
pub fn train_letters(
    scene: &Scene,
    config: &GestureConfig,
    per_letter: usize,
    seed: u64,
) -> Result<GestureLibrary, AgentError> {
    Ok(library_from(
        &training_performances(scene, per_letter, seed)?,
        config,
    )?)
}

/// One gesture's models per letter of `performances`, encoded as training sets with
/// `config`.
fn library_from(
    performances: &[(Letter, Vec<GestureDemo>)],
    config: &GestureConfig,
) -> Result<GestureLibrary, GestureError> {
    let mut gestures = Vec::new();
    for (letter, performances) in performances {
        let label = letter_label(*letter);
        let examples = encode_performances(&label, performances, config)?;
        gestures.push(GestureModels::train(&label, &examples, config)?);
    }
    Ok(GestureLibrary { gestures })
}

/// The amplitude and speed of a reproduction from `examples`: each joint's mean range and
/// the mean duration of their drawings (the paper's agent's parameters, "normalized in time
/// and amplitude ... vary the amplitude and speed of the gesture at will").
pub fn mean_extent(examples: &[Encoded]) -> (Vec<[f64; 2]>, f64) {
    let n = examples.len().max(1) as f64;
    let channels = examples.first().map_or(0, |e| e.range.len());
    let range = (0..channels)
        .map(|c| {
            let lo = examples.iter().map(|e| e.range[c][0]).sum::<f64>() / n;
            let hi = examples.iter().map(|e| e.range[c][1]).sum::<f64>() / n;
            [lo, hi]
        })
        .collect();
    let duration = examples.iter().map(|e| e.duration).sum::<f64>() / n;
    (range, duration)
}

/// The letters' models of [`train_letters`], trained on first use and then shared by every
/// clone of this handle (every episode of an agent factory): one training session, whatever
/// the number of episodes, and none for an agent that never sees a gesture. It may hold a
/// second library, trained on the same performances with another configuration, that
/// reproduces the letters ([`LetterModels::trained_for`]).
#[derive(Clone)]
pub struct LetterModels {
    source: Option<TrainingSource>,
    cell: Arc<OnceLock<Result<Libraries, String>>>,
}

/// What a [`LetterModels`] trains from: the scene, the recognising and the reproducing
/// configuration, and the training session's seed.
#[derive(Clone)]
struct TrainingSource {
    scene: Scene,
    recognition: GestureConfig,
    reproduction: GestureConfig,
    seed: u64,
}

/// The recognising and the reproducing library (the same one when their configurations are).
#[derive(Clone)]
struct Libraries {
    recognition: Arc<GestureLibrary>,
    reproduction: Arc<GestureLibrary>,
}

impl std::fmt::Debug for LetterModels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LetterModels")
            .field("trained", &self.cell.get().is_some())
            .finish()
    }
}

impl LetterModels {
    /// The models [`train_letters`] makes for `scene` with `config` and `seed`
    /// ([`TRAINING_PER_LETTER`](super::TRAINING_PER_LETTER) performances of each letter).
    pub fn trained(scene: &Scene, config: GestureConfig, seed: u64) -> Self {
        Self::trained_for(scene, config, config, seed)
    }

    /// Two libraries trained on the same session of [`TRAINING_PER_LETTER`](super::TRAINING_PER_LETTER)
    /// performances per letter: one with `recognition` ([`LetterModels::get`]), one with
    /// `reproduction` ([`LetterModels::reproduction`]; the same library when the
    /// configurations are equal).
    pub fn trained_for(
        scene: &Scene,
        recognition: GestureConfig,
        reproduction: GestureConfig,
        seed: u64,
    ) -> Self {
        LetterModels {
            source: Some(TrainingSource {
                scene: scene.clone(),
                recognition,
                reproduction,
                seed,
            }),
            cell: Arc::default(),
        }
    }

    /// A library given whole (for example trained on a user's own recordings), which both
    /// recognises and reproduces.
    pub fn given(library: GestureLibrary) -> Self {
        let library = Arc::new(library);
        let cell = OnceLock::new();
        let _ = cell.set(Ok(Libraries {
            recognition: library.clone(),
            reproduction: library,
        }));
        LetterModels {
            source: None,
            cell: Arc::new(cell),
        }
    }

    fn libraries(&self) -> Result<&Libraries, AgentError> {
        let r = self.cell.get_or_init(|| {
            let Some(src) = &self.source else {
                return Err("no letter models were given".to_string());
            };
            let failed =
                |e: &dyn std::fmt::Display| format!("training the letters' models failed: {e}");
            let performances =
                training_performances(&src.scene, super::TRAINING_PER_LETTER, src.seed)
                    .map_err(|e| failed(&e))?;
            let recognition =
                Arc::new(library_from(&performances, &src.recognition).map_err(|e| failed(&e))?);
            let reproduction = if src.reproduction == src.recognition {
                recognition.clone()
            } else {
                Arc::new(library_from(&performances, &src.reproduction).map_err(|e| failed(&e))?)
            };
            Ok(Libraries {
                recognition,
                reproduction,
            })
        });
        r.as_ref().map_err(|e| e.clone().into())
    }

    /// The recognising library, trained now if it has not been.
    ///
    /// # Errors
    /// The training's error (the same message on every call).
    pub fn get(&self) -> Result<Arc<GestureLibrary>, AgentError> {
        Ok(self.libraries()?.recognition.clone())
    }

    /// The reproducing library, trained now if it has not been.
    ///
    /// # Errors
    /// The training's error (the same message on every call).
    pub fn reproduction(&self) -> Result<Arc<GestureLibrary>, AgentError> {
        Ok(self.libraries()?.reproduction.clone())
    }
}

/// The label of a built-in letter's models.
pub fn letter_label(letter: Letter) -> String {
    letter.as_char().to_string()
}

/// A reproduction: from `start` (the robot's posture), to the drawing's first point in
/// `approach` s, still for `settle` s, the drawing through `points` (N + 1 × the gesture
/// channels, at [`GESTURE_JOINT_INDICES`]) over `duration` s, still at its end. Every other
/// joint stays at the rest posture.
///
/// # Errors
/// A non-finite point or duration, as [`JointTrajectory::from_knots`] reports it.
pub fn drawing_trajectory(
    start: &[f64; N_JOINTS],
    points: ArrayView2<f64>,
    duration: f64,
    approach: f64,
    settle: f64,
) -> Result<JointTrajectory, imitgym_sim::SimError> {
    let n = points.nrows();
    let posture = |k: usize| {
        let mut q = REST_POSTURE;
        for (c, &j) in GESTURE_JOINT_INDICES.iter().enumerate() {
            q[j] = points[(k, c)];
        }
        q
    };
    let mut times = vec![0.0, approach, approach + settle];
    let mut knots = vec![*start, posture(0), posture(0)];
    let mut stops = vec![true, true, true];
    for k in 1..n {
        times.push(approach + settle + duration * k as f64 / (n - 1) as f64);
        knots.push(posture(k));
        stops.push(k == n - 1);
    }
    times.push(approach + settle + duration + settle);
    knots.push(posture(n - 1));
    stops.push(true);
    JointTrajectory::from_knots(times, knots, &stops)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array1;

    /// A ramp up and back on channel 0, a slower swing on channel 1, still before and after.
    fn example(amplitude: f64, samples: usize) -> (Array1<f64>, Array2<f64>) {
        let t = Array1::from_shape_fn(samples + 100, |i| i as f64 / 100.0);
        let x = Array2::from_shape_fn((samples + 100, 2), |(i, c)| {
            let k = i.saturating_sub(50).min(samples) as f64 / samples as f64;
            let phase = std::f64::consts::PI * k;
            amplitude
                * if c == 0 {
                    phase.sin()
                } else {
                    (0.5 * phase).sin()
                }
        });
        (t, x)
    }

    #[test]
    fn encoding_is_free_of_amplitude_and_speed() {
        let cfg = GestureConfig::default();
        let (t, x) = example(1.0, 300);
        let a = encode("a", t.view(), x.view(), &cfg).unwrap();
        // The same motion smaller: the same symbols.
        let (t, x) = example(0.6, 300);
        let b = encode("b", t.view(), x.view(), &cfg).unwrap();
        assert_eq!(a.symbols, b.symbols);
        assert_eq!(a.symbols[0].len(), PAPER_INTERVALS + 1);
        // Twice as fast: within one level everywhere (where the drawing starts and ends is cut
        // by a speed threshold, so a faster motion is cut a little differently).
        let (t, x) = example(0.6, 150);
        let c = encode("c", t.view(), x.view(), &cfg).unwrap();
        for (p, q) in a.symbols.iter().flatten().zip(c.symbols.iter().flatten()) {
            assert!(p.abs_diff(*q) <= 1, "{:?} vs {:?}", a.symbols, c.symbols);
        }
        assert!(
            a.duration > c.duration * 1.5,
            "{} {}",
            a.duration,
            c.duration
        );
    }

    #[test]
    fn bad_examples_are_named_errors() {
        let cfg = GestureConfig::default();
        let still = Array2::zeros((200, 2));
        let t = Array1::from_shape_fn(200, |i| i as f64 / 100.0);
        let e = encode("A/3", t.view(), still.view(), &cfg).unwrap_err();
        assert!(e.to_string().contains("A/3"), "{e}");
        let (t, mut x) = example(1.0, 300);
        x[(7, 1)] = f64::NAN;
        let e = encode("B/0", t.view(), x.view(), &cfg).unwrap_err();
        assert!(matches!(e, GestureError::Malformed { .. }), "{e}");
        let short = t.slice(s![..10]);
        let e = encode("C/1", short, x.view(), &cfg).unwrap_err();
        assert!(e.to_string().contains("time stamps"), "{e}");
        for bad in [
            GestureConfig { symbols: 1, ..cfg },
            GestureConfig {
                symbols: MAX_SYMBOLS + 1,
                ..cfg
            },
            GestureConfig {
                intervals: 0,
                ..cfg
            },
            GestureConfig {
                intervals: MAX_INTERVALS + 1,
                ..cfg
            },
            GestureConfig {
                intervals: usize::MAX,
                ..cfg
            },
        ] {
            let e = bad.validate().unwrap_err();
            assert!(matches!(e, GestureError::Config(_)), "{e}");
        }
        for good in [
            GestureConfig {
                intervals: MAX_INTERVALS,
                symbols: MAX_SYMBOLS,
                ..cfg
            },
            GestureConfig {
                intervals: 1,
                symbols: 2,
                ..cfg
            },
        ] {
            good.validate().unwrap();
        }
    }
}
