//! The report directory: every figure as PNG, their data as JSON, Table 1, and an `index.md`
//! that shows them with what was measured.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::FigureError;
use super::fig8::Fig8Series;
use super::letters::LetterFigure;
use super::plot;
use super::strategy::StrategyFigure;
use crate::Table1;
use crate::harness::write_atomically;

/// What a report shows.
#[derive(Debug, Clone, Copy)]
pub struct ReportInputs<'a> {
    /// Fig. 6 (the first letter) and Fig. 9 (all).
    pub letters: &'a [LetterFigure],
    /// Fig. 7.
    pub strategy: &'a StrategyFigure,
    /// Fig. 8.
    pub noise: &'a Fig8Series,
    /// Table 1.
    pub table1: &'a Table1,
    /// The agents of Table 1's columns, in order.
    pub agents: &'a [String],
    /// The command that made the report (quoted in `index.md`).
    pub command: &'a str,
}

/// The files a report wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `index.md`.
    pub index: PathBuf,
    /// The PNG figures, in the order of `index.md`.
    pub figures: Vec<PathBuf>,
    /// `figures.json` (every figure's data) and `table1.json` (every episode).
    pub data: Vec<PathBuf>,
}

#[derive(Serialize)]
struct FigureData<'a> {
    fig6_fig9_letters: &'a [LetterFigure],
    fig7_strategy: &'a StrategyFigure,
    fig8_noise: &'a Fig8Series,
}

/// Writes the report into `dir` (created if missing): `fig6_<letter>.png`,
/// `fig7_strategies.png`, `fig8_noise.png`, `fig9_letters.png`, `figures.json`,
/// `table1.json` and `index.md`. Each file is written through a temporary file and a rename.
///
/// # Errors
/// [`FigureError`] naming the figure or the file; a missing font is reported before anything
/// is drawn.
pub fn write_report(dir: &Path, inputs: &ReportInputs<'_>) -> Result<ReportFiles, FigureError> {
    plot::register_figure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| crate::HarnessError::Write {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let first = inputs.letters.first().ok_or_else(|| FigureError::Plot {
        figure: "Fig. 6".into(),
        reason: "no letter to draw".into(),
    })?;
    let fig6 = dir.join(format!("fig6_{}.png", first.letter));
    plot::fig6(first, &fig6)?;
    let fig7 = dir.join("fig7_strategies.png");
    plot::fig7(inputs.strategy, &fig7)?;
    let fig8 = dir.join("fig8_noise.png");
    plot::fig8(inputs.noise, &fig8)?;
    let fig9 = dir.join("fig9_letters.png");
    plot::fig9(inputs.letters, &fig9)?;
    let data = dir.join("figures.json");
    write_atomically(
        &data,
        serde_json::to_string_pretty(&FigureData {
            fig6_fig9_letters: inputs.letters,
            fig7_strategy: inputs.strategy,
            fig8_noise: inputs.noise,
        })
        .expect("figure data serialise"),
    )?;
    let table1 = dir.join("table1.json");
    inputs.table1.write_json(&table1)?;
    let index = dir.join("index.md");
    write_atomically(&index, index_markdown(inputs, first))?;
    Ok(ReportFiles {
        index,
        figures: vec![fig6, fig7, fig8, fig9],
        data: vec![data, table1],
    })
}

/// The text of `index.md`.
fn index_markdown(inputs: &ReportInputs<'_>, first: &LetterFigure) -> String {
    let mut md = String::new();
    let s = inputs.strategy;
    let n = inputs.noise;
    let _ = writeln!(
        md,
        "# imitgym report: the figures and Table 1 of Billard et al. (2004), measured\n\n\
         Made by `{}`. Every number below was measured by that run; `figures.json` has each \
         figure's data and `table1.json` every episode of Table 1.\n",
        inputs.command
    );
    let _ = writeln!(
        md,
        "## Fig. 6: the joint trajectories of the letter {l}\n\n![Fig. 6](fig6_{l}.png)\n\n\
         The four joints of the right arm while drawing {l}: the {k} performances of the \
         paper's agent's training session (thin, time normalised over the drawing, with the \
         suit's sensor noise), the N + 1 = {p} segmentation points of the reproduction and the \
         reproduction the robot tracked (thick: the HMMs' most likely sequence, a cubic spline \
         between the points, the demonstrations' mean amplitude and duration). The env's \
         gesture error of the reproduction: {e:.1} %.\n",
        l = first.letter,
        k = first.demonstrations.len(),
        p = first.points.len(),
        e = first.error_percent
    );
    let probabilities: Vec<String> = s
        .probabilities
        .iter()
        .map(|(k, p)| format!("P({}) = {p:.2}", k.name()))
        .collect();
    let _ = writeln!(
        md,
        "## Fig. 7: the strategies' probabilities of one episode\n\n![Fig. 7](fig7_strategies.png)\n\n\
         Task `{}`, seed {}: the event counters over the five demonstrations (hits per box h, \
         per hand a, closer or farther hand c, per direction d) and the probability of each \
         strategy (eq. 5–8): {}. The paper's agent discovered {}; the hidden strategy was {} \
         (ground truth, never shown to the agent).\n",
        s.task,
        s.seed,
        probabilities.join(", "),
        s.discovered.map_or("nothing", |k| k.name()),
        s.truth.name()
    );
    let _ = writeln!(
        md,
        "## Fig. 8: the score against inserted errors\n\n![Fig. 8](fig8_noise.png)\n\n\
         {} models of N = {} states and M = {} symbols, each trained on {} random sequences of \
         length {}; {} noisy copies scored per error count. Line fit {:.3} {:+.3} per error \
         (R² = {:.3}); the threshold {} is crossed at {} noise (the paper: \"approximately \
         30 %\").\n",
        n.config.n_models,
        n.config.n_states,
        n.config.n_symbols,
        n.config.n_training_sequences,
        n.config.length,
        n.config.trials_per_level,
        n.fit.intercept,
        n.fit.slope,
        n.fit.r_squared,
        n.threshold,
        n.noise_at_threshold
            .map_or("no".to_string(), |x| format!("{:.0} %", 100.0 * x))
    );
    let errors: Vec<String> = inputs
        .letters
        .iter()
        .map(|f| format!("{} {:.1} %", f.letter, f.error_percent))
        .collect();
    let _ = writeln!(
        md,
        "## Fig. 9: the hand's path, demonstrations and reproduction\n\n![Fig. 9](fig9_letters.png)\n\n\
         The right hand in the drawing plane (letter units) for each letter: the training \
         performances (thin) and the robot's reproduction, tracked by the torque controller in \
         MuJoCo (bold). Reproduction errors: {}.\n",
        errors.join(", ")
    );
    let _ = writeln!(
        md,
        "## Table 1: imitation performance per level\n\n{}",
        inputs.table1.markdown(inputs.agents)
    );
    md
}
