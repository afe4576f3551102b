//! Level 4 by the paper's own protocol (Section 5): "Sixteen HMM models were trained to encode
//! 4 gestures ... Each gesture was presented four times"; then performances of the letters are
//! recognised, and the retrieval error is the share recognised wrongly. Here the 16 models are
//! the paper's agent's ([`LetterModels`], four performances of each letter from
//! [`LETTER_TRAINING_SEED`]); the held-out performances come from the same performer with
//! another seed, each recognised on its own (not by the majority of an episode's five, which
//! is what Table 1's level-4 row from the harness counts).

use std::collections::BTreeMap;

use imitgym_env::AgentError;
use imitgym_sim::Scene;
use serde::Serialize;

use super::LETTER_TRAINING_SEED;
use super::TRAINING_PER_LETTER;
use super::gesture::{
    GestureConfig, GestureLibrary, LetterModels, encode, letter_label, training_performances,
};

/// Added to a benchmark's seed to draw the held-out performances, so that they never share the
/// training session's seed.
pub const HELD_OUT_SEED_OFFSET: u64 = 0x4E1D_0077;

/// The outcome of the protocol.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GestureProtocol {
    /// N, M and the threshold the models were trained and recognised with.
    pub config: GestureConfig,
    /// Training performances per letter (the paper's four).
    pub training_per_letter: usize,
    /// Held-out performances per letter.
    pub held_out_per_letter: usize,
    /// The seed the held-out performances were drawn from.
    pub held_out_seed: u64,
    /// Held-out performances in all.
    pub performances: usize,
    /// Recognised as their own letter.
    pub right: usize,
    /// Below the threshold for every model (a "new" gesture).
    pub new: usize,
    /// Recognised as another letter.
    pub wrong_letter: usize,
    /// The retrieval error: the share not recognised as their own letter (percent).
    pub error_percent: f64,
    /// Letter → recognised label (or `new`) → performances.
    pub confusion: BTreeMap<String, BTreeMap<String, usize>>,
}

/// The held-out seed of a benchmark `seed` (never the training session's).
pub fn held_out_seed(seed: u64) -> u64 {
    let s = seed.wrapping_add(HELD_OUT_SEED_OFFSET);
    if s == LETTER_TRAINING_SEED { s + 1 } else { s }
}

/// Runs the protocol: the paper's agent's 16 models (trained with `config`:
/// [`LetterModels::trained`] from [`LETTER_TRAINING_SEED`]) recognise `held_out_per_letter`
/// new performances of each letter drawn from `held_out_seed`.
///
/// # Errors
/// A performance the performer cannot draw, or a model that does not train.
pub fn gesture_protocol(
    scene: &Scene,
    config: GestureConfig,
    held_out_per_letter: usize,
    held_out_seed: u64,
) -> Result<GestureProtocol, AgentError> {
    let library = LetterModels::trained(scene, config, LETTER_TRAINING_SEED).get()?;
    recognise_held_out(scene, &library, config, held_out_per_letter, held_out_seed)
}

/// The protocol with the 16 models given (`library`, trained with `config`).
///
/// # Errors
/// A performance the performer cannot draw, or one that does not encode.
pub fn recognise_held_out(
    scene: &Scene,
    library: &GestureLibrary,
    config: GestureConfig,
    held_out_per_letter: usize,
    held_out_seed: u64,
) -> Result<GestureProtocol, AgentError> {
    let mut out = GestureProtocol {
        config,
        training_per_letter: TRAINING_PER_LETTER,
        held_out_per_letter,
        held_out_seed,
        performances: 0,
        right: 0,
        new: 0,
        wrong_letter: 0,
        error_percent: 0.0,
        confusion: BTreeMap::new(),
    };
    for (letter, performances) in training_performances(scene, held_out_per_letter, held_out_seed)?
    {
        let label = letter_label(letter);
        for (k, g) in performances.iter().enumerate() {
            // Each held-out performance on its own, as a robot meets it.
            let e = encode(
                &format!("{label}/{k}"),
                g.time.view(),
                g.joints.view(),
                &config,
            )?;
            let r = library.recognise(&e, config.threshold)?;
            out.performances += 1;
            match r.label.as_deref() {
                Some(l) if l == label => out.right += 1,
                Some(_) => out.wrong_letter += 1,
                None => out.new += 1,
            }
            *out.confusion
                .entry(label.clone())
                .or_default()
                .entry(r.label.unwrap_or_else(|| "new".to_string()))
                .or_default() += 1;
        }
    }
    out.error_percent = if out.performances == 0 {
        0.0
    } else {
        100.0 * (out.new + out.wrong_letter) as f64 / out.performances as f64
    };
    Ok(out)
}
