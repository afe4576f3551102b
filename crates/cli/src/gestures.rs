//! `imitgym gestures fit` and `imitgym gestures recognise`: the paper's level-4 pipeline
//! (Sections 4.2.3 and 5) on anyone's trajectories, in the `.npz` format of
//! `imitgym_agents::paper::dataset` (`<label>/<index>` of shape (T, C), time stamps in
//! `<label>/<index>/t`).

use std::path::Path;

use anyhow::Context;
use imitgym_agents::paper::dataset::{self, LabelledExample, by_label, read_gesture_npz};
use imitgym_agents::paper::gesture::{GestureConfig, GestureLibrary, encode};
use imitgym_agents::write_atomically;
use serde::{Deserialize, Serialize};
use serde_json::json;

/// What `fit` writes: the models with what they were made from.
#[derive(Debug, Serialize, Deserialize)]
struct ModelFile {
    /// Always [`FORMAT`].
    format: String,
    /// Channels every example must have.
    channels: usize,
    /// The training file.
    trained_on: String,
    /// The gestures.
    library: GestureLibrary,
}

/// The `format` of a models file.
const FORMAT: &str = "imitgym-gesture-models/1";

/// Trains one set of models per label of `train` and writes them to `out` (atomically).
pub fn fit(train: &Path, out: &Path, config: &GestureConfig, json_out: bool) -> anyhow::Result<()> {
    config.validate()?;
    let examples = read_gesture_npz(train)?;
    let labelled = by_label(train, &examples)?;
    let library = dataset::fit(&labelled, config)?;
    let file = ModelFile {
        format: FORMAT.to_string(),
        channels: examples[0].channels.ncols(),
        trained_on: train.display().to_string(),
        library,
    };
    write_atomically(out, &serde_json::to_string_pretty(&file)?)?;
    let summary = json!({
        "models": out.display().to_string(),
        "gestures": labelled.iter().map(|(l, v)| json!({"label": l, "examples": v.len()})).collect::<Vec<_>>(),
        "channels": file.channels,
        "config": config,
    });
    if json_out {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "trained {} gestures ({}) on {} examples of {} channels; models in {}",
            labelled.len(),
            labelled.keys().cloned().collect::<Vec<_>>().join(", "),
            examples.len(),
            file.channels,
            out.display()
        );
    }
    Ok(())
}

/// Recognises every example of `test` with the models of `models` and prints, per example,
/// the recognised label (or `new`) and every model's score, and the accuracy over the
/// examples whose label is a known model.
pub fn recognise(models: &Path, test: &Path, json_out: bool) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(models)
        .with_context(|| format!("reading the models file {}", models.display()))?;
    let file: ModelFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a models file written by `imitgym gestures fit`",
            models.display()
        )
    })?;
    if file.format != FORMAT {
        anyhow::bail!(
            "{}: format `{}`, this version reads `{FORMAT}`",
            models.display(),
            file.format
        );
    }
    let config = file
        .library
        .config()
        .with_context(|| format!("{} holds no gestures", models.display()))?;
    let examples = read_gesture_npz(test)?;
    if examples[0].channels.ncols() != file.channels {
        anyhow::bail!(
            "{}, array `{}`: {} channels, the models were trained on {}",
            test.display(),
            examples[0].key,
            examples[0].channels.ncols(),
            file.channels
        );
    }
    let mut rows = Vec::with_capacity(examples.len());
    let (mut known, mut correct, mut unseen, mut unseen_new) = (0usize, 0usize, 0usize, 0usize);
    for e in &examples {
        let r = recognise_one(&file.library, &config, e)?;
        let recognised = r.label.clone().unwrap_or_else(|| "new".to_string());
        let is_known = file.library.get(&e.label).is_some();
        let right = if is_known {
            known += 1;
            r.label.as_deref() == Some(e.label.as_str())
        } else {
            unseen += 1;
            r.label.is_none()
        };
        if right && is_known {
            correct += 1;
        } else if right {
            unseen_new += 1;
        }
        rows.push(json!({
            "key": e.key,
            "label": e.label,
            "recognised": recognised,
            "correct": right,
            "scores": r.scores.iter().map(|(l, s)| (l.clone(), json!(s))).collect::<serde_json::Map<_, _>>(),
        }));
    }
    let share = |a: usize, n: usize| (n > 0).then(|| a as f64 / n as f64);
    let value = json!({
        "models": models.display().to_string(),
        "test": test.display().to_string(),
        "threshold": config.threshold,
        "accuracy": share(correct, known),
        "known_examples": known,
        "unseen_examples": unseen,
        "unseen_recognised_as_new": share(unseen_new, unseen),
        "examples": rows,
    });
    if json_out {
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let labels: Vec<&str> = file
        .library
        .gestures
        .iter()
        .map(|g| g.label.as_str())
        .collect();
    println!(
        "| example | recognised | {} |\n| --- | --- |{}",
        labels.join(" | "),
        " --- |".repeat(labels.len())
    );
    for row in &rows {
        let scores: Vec<String> = labels
            .iter()
            .map(|l| format!("{:.2}", row["scores"][*l].as_f64().unwrap_or(f64::NAN)))
            .collect();
        println!(
            "| {} | {}{} | {} |",
            row["key"].as_str().unwrap_or(""),
            row["recognised"].as_str().unwrap_or(""),
            if row["correct"].as_bool() == Some(true) {
                ""
            } else {
                " (wrong)"
            },
            scores.join(" | ")
        );
    }
    match share(correct, known) {
        Some(a) => println!(
            "accuracy {:.1} % ({correct} of {known} examples of known gestures); threshold {}",
            100.0 * a,
            config.threshold
        ),
        None => println!(
            "no example of a known gesture; threshold {}",
            config.threshold
        ),
    }
    if unseen > 0 {
        println!("{unseen_new} of {unseen} examples of unseen gestures recognised as new");
    }
    Ok(())
}

fn recognise_one(
    library: &GestureLibrary,
    config: &GestureConfig,
    e: &LabelledExample,
) -> anyhow::Result<imitgym_agents::paper::gesture::RecognitionResult> {
    let encoded = encode(&e.key, e.time.view(), e.channels.view(), config)?;
    Ok(library.recognise(&encoded, config.threshold)?)
}
