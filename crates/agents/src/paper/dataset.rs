//! Labelled gesture examples from a `.npz`: the level-4 pipeline on anyone's trajectories.
//!
//! Format: one array per example, key `<label>/<index>` (e.g. `A/0`), shape (T, C) float64
//! (any number of channels C, the same for every example; angles in radians, as the paper's
//! Xsens recordings), with its time stamps (s, strictly increasing) in the sibling key
//! `<label>/<index>/t`, shape (T,). Any sampling rate and any length: every example is
//! resampled to [`RESAMPLE_RATE_HZ`] before it is encoded. With numpy:
//! `np.savez("train.npz", **{"A/0": angles, "A/0/t": times, ...})`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

use imitgym_sim::JOINT_RATE_HZ;
use ndarray::{Array1, Array2};

use super::gesture::{GestureConfig, GestureError, GestureLibrary};

/// The rate every example is resampled to (linear interpolation) before it is encoded: the
/// env's joint rate, 100 Hz, the paper's Xsens rate. The motion detection that cuts a
/// performance to its drawing (`imitgym_env::gesture::active_span`) counts its smoothing and
/// least segment length in samples of this rate.
pub const RESAMPLE_RATE_HZ: f64 = JOINT_RATE_HZ;

/// The fewest examples `fit` accepts for a label: two. A model of one performance has
/// nothing to generalise over (the paper trained on four), and its own training score is
/// then the only reference of its scale.
pub const MIN_TRAINING_EXAMPLES: usize = 2;

/// The fewest samples an example may have: two, to have a time span at all.
pub const MIN_SAMPLES: usize = 2;

/// The longest example read (s): ten minutes, a hundred times a drawn letter's few seconds.
/// An example is resampled at [`RESAMPLE_RATE_HZ`] over its span, so time stamps in
/// nanoseconds (a 3 s drawing spanning 3·10⁹ "s") would ask for 3·10¹¹ samples and abort on
/// allocation. Tested by the bad-input corpus (`npz_gestures/time_in_nanoseconds.npz`).
pub const MAX_EXAMPLE_S: f64 = 600.0;

/// One labelled example, resampled to [`RESAMPLE_RATE_HZ`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledExample {
    /// The label (the key's part before the last `/`).
    pub label: String,
    /// The key in the file, `<label>/<index>`.
    pub key: String,
    /// Sample times (s, from the example's first time stamp, at [`RESAMPLE_RATE_HZ`]).
    pub time: Array1<f64>,
    /// T × C channel values at those times.
    pub channels: Array2<f64>,
}

/// What is wrong with a gesture `.npz`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// The file is missing, unreadable or not a `.npz`, or an array is malformed: the key
    /// names the array at fault when one is.
    #[error("{}{}: {reason}", path.display(), key.as_ref().map(|k| format!(", array `{k}`")).unwrap_or_default())]
    Read {
        /// The file.
        path: PathBuf,
        /// The array at fault.
        key: Option<String>,
        /// What is wrong.
        reason: String,
    },
}

/// Every example in `path`, sorted by label then index.
///
/// # Errors
/// [`DatasetError::Read`] naming the key: not a `.npz`, no example in it, a key that is not
/// `<label>/<index>` or `<label>/<index>/t`, an example without its time stamps (or time
/// stamps without an example), an example that is not a 2-d float64 array, time stamps that
/// are not 1-d, a length mismatch, fewer than [`MIN_SAMPLES`] samples, a non-finite value,
/// time stamps that do not increase, or examples with different numbers of channels.
pub fn read_gesture_npz(path: &Path) -> Result<Vec<LabelledExample>, DatasetError> {
    let file = File::open(path).map_err(|e| DatasetError::Read {
        path: path.to_path_buf(),
        key: None,
        reason: e.to_string(),
    })?;
    read_gesture_from(file, path)
}

/// [`read_gesture_npz`] of a `.npz` already open (or in memory); `path` names it in errors.
pub fn read_gesture_from<R: Read + Seek>(
    reader: R,
    path: &Path,
) -> Result<Vec<LabelledExample>, DatasetError> {
    let err = |key: Option<&str>, reason: String| DatasetError::Read {
        path: path.to_path_buf(),
        key: key.map(str::to_string),
        reason,
    };
    let mut npz = imitgym_env::open_npz(reader).map_err(|(key, why)| err(key.as_deref(), why))?;
    let names = npz.names().map_err(|e| err(None, e.to_string()))?;
    let names: Vec<String> = names
        .into_iter()
        .map(|n| n.strip_suffix(".npy").map(str::to_string).unwrap_or(n))
        .collect();
    // (label, index) -> key, for the examples; the time stamps are looked up beside them.
    let mut examples: BTreeMap<(String, u64), String> = BTreeMap::new();
    for name in &names {
        if let Some(example) = name.strip_suffix("/t") {
            if !names.iter().any(|n| n == example) {
                return Err(err(
                    Some(name),
                    format!("time stamps without their example `{example}`"),
                ));
            }
            continue;
        }
        let parsed = name
            .rsplit_once('/')
            .and_then(|(label, index)| Some((label, index.parse::<u64>().ok()?)))
            .filter(|(label, _)| !label.is_empty());
        let Some((label, index)) = parsed else {
            return Err(err(
                Some(name),
                "not an example key: expected `<label>/<index>` (e.g. `A/0`) with its time \
                 stamps in `<label>/<index>/t`"
                    .into(),
            ));
        };
        if let Some(other) = examples.insert((label.to_string(), index), name.clone()) {
            // `A/1` and `A/01` are one example twice: neither is dropped silently.
            return Err(err(
                Some(name),
                format!("the same example as `{other}` (index {index} of `{label}`)"),
            ));
        }
    }
    if examples.is_empty() {
        return Err(err(None, "no `<label>/<index>` example in the file".into()));
    }
    let mut out = Vec::with_capacity(examples.len());
    let mut channels: Option<(usize, String)> = None;
    for ((label, _), key) in examples {
        let tkey = format!("{key}/t");
        if !names.contains(&tkey) {
            return Err(err(
                Some(&key),
                format!("no time stamps: expected the array `{tkey}`"),
            ));
        }
        let values: Array2<f64> = npz
            .by_name(&key)
            .map_err(|e| err(Some(&key), format!("not a (T, C) float64 array: {e}")))?;
        let time: Array1<f64> = npz
            .by_name(&tkey)
            .map_err(|e| err(Some(&tkey), format!("not a (T,) float64 array: {e}")))?;
        if time.len() != values.nrows() {
            return Err(err(
                Some(&tkey),
                format!(
                    "{} time stamps for the {} samples of `{key}`",
                    time.len(),
                    values.nrows()
                ),
            ));
        }
        if values.nrows() < MIN_SAMPLES || values.ncols() == 0 {
            return Err(err(
                Some(&key),
                format!(
                    "shape ({}, {}): need at least {MIN_SAMPLES} samples of at least one channel",
                    values.nrows(),
                    values.ncols()
                ),
            ));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            let c = values.ncols();
            return Err(err(
                Some(&key),
                format!(
                    "sample {}, channel {} is {}",
                    k / c,
                    k % c,
                    values[(k / c, k % c)]
                ),
            ));
        }
        if let Some(k) = time.iter().position(|v| !v.is_finite()) {
            return Err(err(Some(&tkey), format!("time stamp {k} is {}", time[k])));
        }
        let span = time[time.len() - 1] - time[0];
        if span > MAX_EXAMPLE_S {
            return Err(err(
                Some(&tkey),
                format!(
                    "the example lasts {span} s, more than the {MAX_EXAMPLE_S} s read (time \
                     stamps are in seconds)"
                ),
            ));
        }
        if let Some(k) = (1..time.len()).find(|&k| time[k] <= time[k - 1]) {
            return Err(err(
                Some(&tkey),
                format!(
                    "time stamps must increase: {} at {k} after {} at {}",
                    time[k],
                    time[k - 1],
                    k - 1
                ),
            ));
        }
        match &channels {
            None => channels = Some((values.ncols(), key.clone())),
            Some((c, first)) if *c != values.ncols() => {
                return Err(err(
                    Some(&key),
                    format!(
                        "{} channels, but `{first}` has {c}: every example needs the same",
                        values.ncols()
                    ),
                ));
            }
            Some(_) => {}
        }
        let (time, channels) = resample(&time, &values);
        out.push(LabelledExample {
            label,
            key,
            time,
            channels,
        });
    }
    Ok(out)
}

/// The examples by label, in label order; for training, every label must have at least
/// [`MIN_TRAINING_EXAMPLES`].
///
/// # Errors
/// [`DatasetError::Read`] naming a label's only example when it has too few.
pub fn by_label(
    path: &Path,
    examples: &[LabelledExample],
) -> Result<BTreeMap<String, Vec<LabelledExample>>, DatasetError> {
    let mut out: BTreeMap<String, Vec<LabelledExample>> = BTreeMap::new();
    for e in examples {
        out.entry(e.label.clone()).or_default().push(e.clone());
    }
    for (label, v) in &out {
        if v.len() < MIN_TRAINING_EXAMPLES {
            return Err(DatasetError::Read {
                path: path.to_path_buf(),
                key: Some(v[0].key.clone()),
                reason: format!(
                    "label `{label}` has {} example, training needs at least \
                     {MIN_TRAINING_EXAMPLES}",
                    v.len()
                ),
            });
        }
    }
    Ok(out)
}

/// One gesture per label of `labelled` ([`by_label`]), trained on its examples
/// ([`GestureLibrary::fit`]), in label order.
///
/// # Errors
/// A [`GestureError`] naming the example or label at fault.
pub fn fit(
    labelled: &BTreeMap<String, Vec<LabelledExample>>,
    config: &GestureConfig,
) -> Result<GestureLibrary, GestureError> {
    GestureLibrary::fit(
        labelled.iter().map(|(label, v)| {
            (
                label.as_str(),
                v.iter()
                    .map(|e| (e.key.as_str(), e.time.view(), e.channels.view()))
                    .collect(),
            )
        }),
        config,
    )
}

/// `values` (sampled at `time`) linearly resampled at [`RESAMPLE_RATE_HZ`] from the first
/// time stamp to the last (times from 0).
fn resample(time: &Array1<f64>, values: &Array2<f64>) -> (Array1<f64>, Array2<f64>) {
    let t0 = time[0];
    let span = time[time.len() - 1] - t0;
    let n = ((span * RESAMPLE_RATE_HZ).floor() as usize + 1).max(MIN_SAMPLES);
    let dt = span / (n - 1) as f64;
    let mut out = Array2::zeros((n, values.ncols()));
    let mut j = 0;
    for k in 0..n {
        let t = t0 + k as f64 * dt;
        while j + 2 < time.len() && time[j + 1] < t {
            j += 1;
        }
        let (a, b) = (time[j], time[j + 1]);
        let w = ((t - a) / (b - a)).clamp(0.0, 1.0);
        for c in 0..values.ncols() {
            out[(k, c)] = (1.0 - w) * values[(j, c)] + w * values[(j + 1, c)];
        }
    }
    (Array1::from_iter((0..n).map(|k| k as f64 * dt)), out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn resampling_is_linear_and_keeps_the_ends() {
        let t = array![0.0, 0.05, 0.2];
        let v = array![[0.0, 1.0], [0.5, 1.0], [2.0, 0.0]];
        let (rt, rv) = resample(&t, &v);
        assert_eq!(rt.len(), 21);
        assert!((rt[20] - 0.2).abs() < 1e-12);
        assert!((rv[(5, 0)] - 0.5).abs() < 1e-12);
        assert!((rv[(20, 0)] - 2.0).abs() < 1e-12);
        assert!((rv[(10, 1)] - (1.0 - 0.05 / 0.15)).abs() < 1e-12);
    }
}
