//! The paper's Fig. 8: a 7-state, 5-symbol model trained on random sequences of length 7
//! loses normalised log-likelihood quasi-linearly as 0..=7 symbols are changed, and the
//! threshold −0.3 falls at about 30 % noise.

use imitgym_agents::figures::fig8::{self, Fig8Config, Fig8Series};
use imitgym_hmm::{BaumWelch, Init, PAPER_THRESHOLD, Topology};

fn print(series: &Fig8Series) {
    eprintln!("errors  noise  mean ln P/T  score (paper scale) ± std");
    for p in &series.points {
        eprintln!(
            "{:>6}  {:>5.3}  {:>11.3}  {:>7.3} ± {:.3}",
            p.errors, p.noise_fraction, p.mean_normalized_log_likelihood, p.mean_score, p.std_score
        );
    }
    eprintln!(
        "fit: score = {:.4} {:+.4}·errors, R² = {:.4}; threshold {} at noise {:?} (curve), {:?} (fit); \
         {:.1} iterations per model, {} of {} converged",
        series.fit.intercept,
        series.fit.slope,
        series.fit.r_squared,
        series.threshold,
        series.noise_at_threshold,
        series.noise_at_threshold_from_fit,
        series.mean_iterations,
        series.converged_models,
        series.config.n_models,
    );
}

#[test]
fn score_falls_quasi_linearly_with_errors() {
    let series = fig8::noise_curve(2004, &Fig8Config::default()).unwrap();
    print(&series);
    assert_eq!(series.points.len(), 8);
    // Monotone fall, and a straight line explains it.
    for w in series.points.windows(2) {
        assert!(w[1].mean_score < w[0].mean_score, "{w:?}");
    }
    assert!(series.fit.slope < 0.0);
    assert!(series.fit.r_squared >= 0.9, "R² = {}", series.fit.r_squared);
    // Every noisy sequence kept a finite score (the emission pseudo-count at work).
    assert!(series.points.iter().all(|p| p.mean_score.is_finite()));

    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fig8.json");
    std::fs::write(&path, serde_json::to_string_pretty(&series).unwrap()).unwrap();
    eprintln!("wrote {}", path.display());
    let back: Fig8Series = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back.points.len(), series.points.len());
}

#[test]
fn threshold_falls_at_about_thirty_percent_noise() {
    // "We chose a threshold of −0.3 in log-likelihood, corresponding to approximately 30 % of
    // noise." Measured for three seeds; with T = 7, 2 errors are 28.6 % and 3 are 42.9 %.
    for seed in [1, 2, 3] {
        let series = fig8::noise_curve(seed, &Fig8Config::default()).unwrap();
        assert_eq!(series.threshold, PAPER_THRESHOLD);
        let noise = series
            .noise_at_threshold
            .expect("the curve reaches the threshold");
        let from_fit = series.noise_at_threshold_from_fit.unwrap();
        eprintln!("seed {seed}: noise at −0.3: {noise:.3} (curve), {from_fit:.3} (fit)");
        assert!((0.2..=0.4).contains(&noise), "seed {seed}: {noise}");
        assert!((0.2..=0.4).contains(&from_fit), "seed {seed}: {from_fit}");
    }
}

#[test]
fn sensitivity_of_the_noise_level() {
    // The noise level at the threshold is not a constant of nature: it depends on how the
    // models are trained. Reported for the topologies and emission pseudo-counts one might
    // choose; asserted is only what must hold whatever the numbers: a larger pseudo-count
    // makes an error cheaper, so the threshold is reached at more noise.
    let setups = [
        (
            "ergodic, random init",
            Topology::Ergodic,
            Init::Random { seed: 0 },
        ),
        (
            "left-right Δ=1",
            Topology::LeftRight { max_jump: 1 },
            Init::Uniform,
        ),
        (
            "left-right Δ=2 (default)",
            fig8::FIG8_TOPOLOGY,
            Init::Uniform,
        ),
    ];
    for (name, topology, init) in setups {
        let mut row = vec![];
        for pseudo in [0.05, 0.1, 0.2] {
            let config = Fig8Config {
                trainer: BaumWelch {
                    emission_pseudo_count: pseudo,
                    ..BaumWelch::new(topology)
                },
                init,
                n_models: 30,
                ..Fig8Config::default()
            };
            let s = fig8::noise_curve(7, &config).unwrap();
            row.push((pseudo, s.noise_at_threshold.unwrap(), s.fit.r_squared));
        }
        eprintln!(
            "{name:>26}: {}",
            row.iter()
                .map(|(c, n, r2)| format!("c = {c}: noise {n:.3}, R² {r2:.3}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        for w in row.windows(2) {
            assert!(w[1].1 > w[0].1, "{name}: {row:?}");
        }
    }
}
