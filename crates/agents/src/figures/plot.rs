//! The figures drawn as PNG with `plotters` (its bitmap backend, text through `ab_glyph` with a
//! TrueType font found at run time: [`FONT_CANDIDATES`] or `IMITGYM_FONT`). Every file is
//! encoded in memory and written through a temporary file and a rename.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use imitgym_env::gesture::GESTURE_JOINTS;
use imitgym_env::{Direction, StrategyKind};
use imitgym_sim::BOX_NAMES;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::FigureError;
use super::fig8::Fig8Series;
use super::letters::LetterFigure;
use super::strategy::StrategyFigure;
use crate::harness::write_atomically;

/// Where a sans-serif TrueType font is looked for, in order, when `IMITGYM_FONT` is not set:
/// DejaVu Sans (Debian's and Ubuntu's `fonts-dejavu-core`, which `scripts/setup.sh` installs;
/// Arch; Fedora), Liberation Sans, and macOS's and Windows' Arial.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The family the figures' text is drawn in (the font found is registered under it).
const FAMILY: &str = "sans-serif";

/// The demonstrations' colour, the reproduction's and the threshold's.
const DEMO: RGBColor = RGBColor(70, 110, 180);
const ROBOT: RGBColor = RGBColor(200, 40, 30);
const GUIDE: RGBColor = RGBColor(150, 150, 150);

/// The words of the gesture joints ([`GESTURE_JOINTS`]).
const JOINT_WORDS: [&str; 4] = [
    "shoulder flexion",
    "shoulder abduction",
    "humeral rotation",
    "elbow flexion",
];

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// A group of Fig. 7's counters: its legend, colour, and (bar label, count) pairs.
type CounterGroup = (&'static str, RGBColor, Vec<(String, usize)>);

/// Registers the figures' font once per process.
///
/// # Errors
/// [`FigureError::Font`] listing every path tried.
pub fn register_figure_font() -> Result<(), FigureError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let paths: Vec<PathBuf> = match std::env::var_os("IMITGYM_FONT") {
                Some(p) => vec![PathBuf::from(p)],
                None => FONT_CANDIDATES.iter().map(PathBuf::from).collect(),
            };
            for p in &paths {
                let Ok(bytes) = std::fs::read(p) else {
                    continue;
                };
                // plotters keeps the font for the process: leak it once.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                let ok = register_font(FAMILY, FontStyle::Normal, bytes).is_ok()
                    && register_font(FAMILY, FontStyle::Bold, bytes).is_ok();
                if ok {
                    return Ok(());
                }
            }
            Err(paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "))
        })
        .clone()
        .map_err(|tried| FigureError::Font { tried })
}

/// Draws with `draw` on a white `size` canvas and writes it to `path` as PNG.
fn render(
    path: &Path,
    figure: &str,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> PlotResult,
) -> Result<(), FigureError> {
    register_figure_font()?;
    let plot_err = |e: &dyn std::fmt::Display| FigureError::Plot {
        figure: figure.to_string(),
        reason: e.to_string(),
    };
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&e))?;
        draw(&root).map_err(|e| plot_err(&e))?;
        root.present().map_err(|e| plot_err(&e))?;
    }
    let image = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| plot_err(&"buffer size"))?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| plot_err(&e))?;
    write_atomically(path, &png)?;
    Ok(())
}

fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

/// The least and largest of `values`, widened by 8 % (and to a non-empty span).
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = (0.08 * (hi - lo)).max(1e-3);
    (lo - pad, hi + pad)
}

/// Fig. 6: one letter's four joint trajectories, the training performances thin (normalised in
/// time over their drawing), the reproduction's N + 1 segmentation points and the reproduction
/// the robot tracked thick.
///
/// # Errors
/// [`FigureError`] for a missing font, a drawing or a write that fails.
pub fn fig6(letter: &LetterFigure, path: &Path) -> Result<(), FigureError> {
    render(path, "Fig. 6", (900, 1100), |root| {
        let title = format!(
            "Fig. 6: the letter {}: joint trajectories of {} demonstrations (thin) and the HMM reproduction (thick)",
            letter.letter,
            letter.demonstrations.len()
        );
        let body = root.titled(&title, font(18))?;
        let n = letter.points.len().saturating_sub(1).max(1);
        for (c, area) in body.split_evenly((4, 1)).iter().enumerate() {
            let (lo, hi) = bounds(
                letter
                    .demonstrations
                    .iter()
                    .chain(std::iter::once(&letter.reproduction))
                    .flat_map(|t| t.joints.iter().map(move |q| q[c])),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} ({})", GESTURE_JOINTS[c], JOINT_WORDS[c]),
                    font(15),
                )
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..1.0, lo..hi)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_desc(if c == 3 {
                    "time over the drawing (normalised)"
                } else {
                    ""
                })
                .y_desc("angle (rad)")
                .label_style(font(12))
                .draw()?;
            // The N intervals of equal length.
            for k in 0..=n {
                let x = k as f64 / n as f64;
                chart.draw_series(LineSeries::new([(x, lo), (x, hi)], GUIDE.mix(0.5)))?;
            }
            for (i, d) in letter.demonstrations.iter().enumerate() {
                let s = chart.draw_series(LineSeries::new(
                    d.phase.iter().zip(&d.joints).map(|(&p, q)| (p, q[c])),
                    DEMO.mix(0.7).stroke_width(1),
                ))?;
                if i == 0 && c == 0 {
                    s.label("demonstrations").legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], DEMO.stroke_width(1))
                    });
                }
            }
            let s = chart.draw_series(LineSeries::new(
                letter
                    .reproduction
                    .phase
                    .iter()
                    .zip(&letter.reproduction.joints)
                    .map(|(&p, q)| (p, q[c])),
                ROBOT.stroke_width(3),
            ))?;
            if c == 0 {
                s.label(format!(
                    "reproduction (spline through the HMM's {} points, tracked)",
                    letter.points.len()
                ))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], ROBOT.stroke_width(3))
                });
            }
            chart.draw_series(
                letter
                    .points
                    .iter()
                    .map(|(p, q)| Circle::new((*p, q[c]), 5, ROBOT.filled())),
            )?;
            if c == 0 {
                chart
                    .configure_series_labels()
                    .label_font(font(12))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()?;
            }
        }
        Ok(())
    })
}

/// Fig. 7: the event counters of an episode's five demonstrations (left) and the pie of the
/// strategies' probabilities (right).
///
/// # Errors
/// [`FigureError`] for a missing font, a drawing or a write that fails.
pub fn fig7(f: &StrategyFigure, path: &Path) -> Result<(), FigureError> {
    render(path, "Fig. 7", (1200, 560), |root| {
        let title = format!(
            "Fig. 7: task {} seed {}: the agent discovered {}; the hidden strategy was {}",
            f.task,
            f.seed,
            f.discovered.map_or("nothing", StrategyKind::name),
            f.truth.name()
        );
        let body = root.titled(&title, font(18))?;
        let (left, right) = body.split_horizontally(760);
        // The counters: hits per box, per hand, closer/farther, per direction.
        let groups: [CounterGroup; 4] = [
            (
                "h: hits per box",
                RGBColor(60, 120, 200),
                f.hits
                    .iter()
                    .enumerate()
                    .map(|(i, &h)| {
                        let name = BOX_NAMES.get(i).copied().unwrap_or("box");
                        (name.trim_start_matches("box_").to_string(), h)
                    })
                    .collect(),
            ),
            (
                "a: hits per hand",
                RGBColor(230, 140, 40),
                ["right", "left"]
                    .iter()
                    .zip(&f.arms)
                    .map(|(n, &a)| (n.to_string(), a))
                    .collect(),
            ),
            (
                "c: closer or farther hand",
                RGBColor(90, 170, 90),
                ["closer", "farther"]
                    .iter()
                    .zip(&f.close_far)
                    .map(|(n, &c)| (n.to_string(), c))
                    .collect(),
            ),
            (
                "d: hits per direction",
                RGBColor(150, 100, 190),
                Direction::ALL
                    .iter()
                    .zip(&f.directions)
                    .map(|(d, &n)| {
                        let name = d.to_string();
                        let short = name
                            .split_once('(')
                            .map_or(name.as_str(), |(_, r)| r.trim_end_matches(')'));
                        (short.to_string(), n)
                    })
                    .collect(),
            ),
        ];
        let names: Vec<String> = groups
            .iter()
            .flat_map(|g| g.2.iter().map(|b| b.0.clone()))
            .collect();
        let top = groups
            .iter()
            .flat_map(|g| g.2.iter().map(|b| b.1))
            .max()
            .unwrap_or(0)
            + 2;
        let mut chart = ChartBuilder::on(&left)
            .caption("event counters over the five demonstrations", font(15))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d((0..names.len() as i32 - 1).into_segmented(), 0..top as i32)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(names.len())
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => names.get(*i as usize).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .y_desc("hits")
            .label_style(font(11))
            .draw()?;
        let mut i = 0;
        for (label, color, bars) in &groups {
            let data: Vec<(i32, i32)> = bars
                .iter()
                .enumerate()
                .map(|(k, b)| ((i + k) as i32, b.1 as i32))
                .collect();
            i += bars.len();
            let color = *color;
            chart
                .draw_series(
                    Histogram::vertical(&chart)
                        .style(color.filled())
                        .margin(6)
                        .data(data),
                )?
                .label(*label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .label_font(font(12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        // The pie of P(s), slices above half a percent.
        // The pie is drawn in the canvas' pixels: place it by the area's origin.
        let (w, h) = right.dim_in_pixel();
        let (x0, y0) = right.get_base_pixel();
        let centre = (x0 + w as i32 / 2, y0 + h as i32 / 2 + 10);
        let radius = 0.3 * f64::from(w.min(h));
        let shown: Vec<&(StrategyKind, f64)> =
            f.probabilities.iter().filter(|(_, p)| *p > 0.005).collect();
        right.draw(&Text::new(
            "P(s) of each strategy (eq. 5-8), slices in proportion",
            (20, 10),
            font(15),
        ))?;
        if shown.is_empty() {
            right.draw(&Text::new(
                "no strategy has any probability",
                (centre.0 - 100, centre.1),
                font(14),
            ))?;
        } else {
            const SLICES: [RGBColor; 6] = [
                RGBColor(60, 120, 200),
                RGBColor(230, 140, 40),
                RGBColor(90, 170, 90),
                RGBColor(200, 60, 60),
                RGBColor(150, 100, 190),
                RGBColor(140, 140, 140),
            ];
            let sizes: Vec<f64> = shown.iter().map(|(_, p)| *p).collect();
            let colors: Vec<RGBColor> = shown
                .iter()
                .map(|(k, _)| {
                    let i = StrategyKind::ALL.iter().position(|a| a == k).unwrap_or(0);
                    SLICES[i % SLICES.len()]
                })
                .collect();
            let labels: Vec<String> = shown
                .iter()
                .map(|(k, p)| format!("{} {:.2}", k.name(), p))
                .collect();
            let mut pie = Pie::new(&centre, &radius, &sizes, &colors, &labels);
            pie.start_angle(-90.0);
            pie.label_style(font(15));
            right.draw(&pie)?;
        }
        Ok(())
    })
}

/// Fig. 8: the mean score (paper scale) of a trained model against the number of errors
/// inserted into a training sequence, ± one standard deviation, its line fit and the
/// threshold.
///
/// # Errors
/// [`FigureError`] for a missing font, a drawing or a write that fails.
pub fn fig8(series: &Fig8Series, path: &Path) -> Result<(), FigureError> {
    render(path, "Fig. 8", (900, 600), |root| {
        let c = &series.config;
        let title = format!(
            "Fig. 8: N = {}, M = {}, T = {}, {} models x {} trials per level",
            c.n_states, c.n_symbols, c.length, c.n_models, c.trials_per_level
        );
        let (lo, hi) = bounds(
            series
                .points
                .iter()
                .flat_map(|p| [p.mean_score - p.std_score, p.mean_score + p.std_score])
                .chain([series.threshold, 0.0]),
        );
        let max_errors = series.points.iter().map(|p| p.errors).max().unwrap_or(1) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.3..max_errors + 0.3, lo..hi)?;
        chart
            .configure_mesh()
            .x_labels(max_errors as usize + 1)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("errors inserted in the sequence")
            .y_desc("normalised log-likelihood (paper scale)")
            .label_style(font(13))
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                [
                    (-0.3, series.threshold),
                    (max_errors + 0.3, series.threshold),
                ],
                GUIDE.stroke_width(2),
            ))?
            .label(format!(
                "threshold {} (noise {})",
                series.threshold,
                series
                    .noise_at_threshold
                    .map_or("not reached".to_string(), |n| format!("{:.0} %", 100.0 * n))
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GUIDE.stroke_width(2)));
        let fit = &series.fit;
        chart
            .draw_series(LineSeries::new(
                [0.0, max_errors].map(|x| (x, fit.intercept + fit.slope * x)),
                BLACK.mix(0.6).stroke_width(1),
            ))?
            .label(format!(
                "line fit: {:.3} {:+.3} per error, R² = {:.3}",
                fit.intercept, fit.slope, fit.r_squared
            ))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6).stroke_width(1))
            });
        for p in &series.points {
            let x = p.errors as f64;
            chart.draw_series(LineSeries::new(
                [
                    (x, p.mean_score - p.std_score),
                    (x, p.mean_score + p.std_score),
                ],
                DEMO.stroke_width(2),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(
                series
                    .points
                    .iter()
                    .map(|p| (p.errors as f64, p.mean_score)),
                ROBOT.stroke_width(2),
            ))?
            .label("mean score ± one standard deviation")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ROBOT.stroke_width(2)));
        chart.draw_series(
            series
                .points
                .iter()
                .map(|p| Circle::new((p.errors as f64, p.mean_score), 5, ROBOT.filled())),
        )?;
        chart
            .configure_series_labels()
            .label_font(font(13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    })
}

/// Fig. 9: for each letter, the right hand's path in the drawing plane: the training
/// performances thin, the robot's reproduction bold.
///
/// # Errors
/// [`FigureError`] for a missing font, a drawing or a write that fails.
pub fn fig9(letters: &[LetterFigure], path: &Path) -> Result<(), FigureError> {
    render(path, "Fig. 9", (1000, 1040), |root| {
        let body = root.titled(
            "Fig. 9: the hand in the drawing plane: demonstrations (thin) and the robot's reproduction (bold)",
            font(17),
        )?;
        let cols = 2;
        let rows = letters.len().div_ceil(cols).max(1);
        for (f, area) in letters.iter().zip(body.split_evenly((rows, cols)).iter()) {
            let all = || {
                f.demonstrations
                    .iter()
                    .chain(std::iter::once(&f.reproduction))
                    .flat_map(|t| t.hand.iter())
            };
            let (ulo, uhi) = bounds(all().map(|p| p[0]));
            let (vlo, vhi) = bounds(all().map(|p| p[1]));
            // Equal scales on both axes: a letter keeps its shape.
            let half = 0.5 * (uhi - ulo).max(vhi - vlo);
            let (uc, vc) = (0.5 * (ulo + uhi), 0.5 * (vlo + vhi));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{}: reproduction error {:.1} %", f.letter, f.error_percent),
                    font(15),
                )
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(uc - half..uc + half, vc - half..vc + half)?;
            chart
                .configure_mesh()
                .x_desc("across (letter units)")
                .y_desc("up")
                .label_style(font(11))
                .draw()?;
            for d in &f.demonstrations {
                chart.draw_series(LineSeries::new(
                    d.hand.iter().map(|p| (p[0], p[1])),
                    DEMO.mix(0.7).stroke_width(1),
                ))?;
            }
            chart.draw_series(LineSeries::new(
                f.reproduction.hand.iter().map(|p| (p[0], p[1])),
                ROBOT.stroke_width(3),
            ))?;
        }
        Ok(())
    })
}
