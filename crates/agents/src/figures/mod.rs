//! The paper's figures, measured on this build: each as data (serialisable, for anyone who
//! would rather plot it their way) and as PNG ([`plot`]), gathered with Table 1 into a report
//! directory by [`write_report`] (`imitgym report --out DIR`).
//!
//! | figure | paper | data | picture |
//! | --- | --- | --- | --- |
//! | Fig. 6 | a letter's joint trajectories and the HMM reproduction | [`letters::letter_figures`] | [`plot::fig6`] |
//! | Fig. 7 | an episode's event counters and the pie of P(s) | [`strategy::strategy_figure`] | [`plot::fig7`] |
//! | Fig. 8 | score against errors inserted into a training sequence | [`fig8::noise_curve`] | [`plot::fig8`] |
//! | Fig. 9 | the hand's Cartesian path, demonstrations and reproduction, A–D | [`letters::letter_figures`] | [`plot::fig9`] |
//! | Table 1 | reproduction and retrieval error per level | [`Table1`](crate::Table1) | `index.md` |

pub mod fig8;
pub mod letters;
pub mod plot;
mod report;
pub mod strategy;

pub use report::{ReportFiles, ReportInputs, write_report};

use crate::HarnessError;

/// What can go wrong in drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// No TrueType font could be read for the figures' text.
    #[error(
        "no font for the figures' text: tried {tried}; install DejaVu Sans (Debian/Ubuntu: \
         apt install fonts-dejavu-core) or set IMITGYM_FONT to a .ttf file"
    )]
    Font {
        /// The paths tried, comma-separated.
        tried: String,
    },
    /// plotters or the PNG encoder failed.
    #[error("drawing {figure}: {reason}")]
    Plot {
        /// The figure.
        figure: String,
        /// What failed.
        reason: String,
    },
    /// Writing a file failed; nothing half-written is left.
    #[error(transparent)]
    Write(#[from] HarnessError),
}
