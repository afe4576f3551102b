//! Baum-Welch re-estimation over many sequences of different lengths (Rabiner 1989,
//! Sections III-C and V-B), with Dirichlet pseudo-counts.

use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Result};
use crate::forward_backward::{
    add4_rows, backward_step, forward_into, forward_into_pair, scaled_weights,
};
use crate::init::Init;
use crate::log_product::LogProduct;
use crate::model::DiscreteHmm;
use crate::parallel_e_step::ParallelEStep;
use crate::small_states::{SMALL, SmallEStep};
use crate::topology::Topology;

/// Default limit on re-estimations.
///
/// Reason: on the paper's size (7 states, 5 symbols, four random sequences of 7) training with
/// [`DEFAULT_TOLERANCE`] stopped after 22 to 164 re-estimations in 40 runs (median about 47);
/// the limit leaves three times the slowest and only bounds pathological cases. One
/// re-estimation of that size costs about a microsecond. Measured by
/// `tests/baum_welch.rs::defaults_converge_on_the_papers_size`.
pub const DEFAULT_MAX_ITERATIONS: usize = 500;

/// Default convergence tolerance, on the gain in the objective (the log-likelihood, plus the
/// log-prior of the pseudo-counts; see [`FitReport::objective_history`]) **per symbol** (the
/// total gain divided by the number of symbols of all sequences) between two re-estimations.
///
/// Reason: per symbol, so that the same tolerance means the same for four sequences of 7 and
/// for four of 1000. At 1e-6 per symbol, on the paper's size, the objective per training
/// sequence ends within about 2e-5 (median of 40 runs) of where a run 20 times longer ends;
/// the paper's threshold (0.3 · ln 5 · 7 ≈ 3.4 nats per sequence) is five orders of magnitude
/// coarser. EM has plateaus: in 3 of those 40 runs the longer run still found up to 0.1 more.
/// Measured by `tests/baum_welch.rs::defaults_converge_on_the_papers_size`.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Default pseudo-count added to every expected emission count at each re-estimation
/// (a Dirichlet(1 + c) prior on each row of B; the estimate is its mode).
///
/// Reason: without it a symbol never seen in a state gets b_i(k) = 0 and any sequence that
/// shows it there has log-likelihood −∞, which is what the paper's noise test (Fig. 8) does on
/// purpose. With the paper's data (4 sequences of 7, so about 4 visits per state), c = 0.1
/// gives an unseen symbol about 0.1 / 4.5 ≈ 2 %: small against the ≥ 25 % of a symbol seen
/// once in a state, yet finite, so that one changed symbol costs a bounded amount and the
/// score falls quasi-linearly (Fig. 8). The noise level at the paper's threshold depends on
/// it (about 22 % at 0.05, 27 % at 0.1, 38 % at 0.2 with the Bakis model): of those, 0.1 is
/// the one that keeps the paper's "approximately 30 %". Measured by `imitgym-agents`' `tests/fig8.rs`
/// (`threshold_falls_at_about_thirty_percent_noise`, `sensitivity_of_the_noise_level`).
pub const DEFAULT_EMISSION_PSEUDO_COUNT: f64 = 0.1;

/// Default pseudo-count added to every allowed expected transition and initial count.
///
/// Reason: zero keeps Baum-Welch's own estimate of the dynamics (the zeros of the topology are
/// kept in any case); in the paper's use the time structure is what the model must learn, and
/// a floor on emissions alone already keeps every sequence's likelihood finite as long as the
/// state path is possible, which the topology guarantees. Measured by `imitgym-agents`' `tests/fig8.rs` (finite
/// scores for every noisy sequence).
pub const DEFAULT_TRANSITION_PSEUDO_COUNT: f64 = 0.0;

/// Settings of a Baum-Welch run. Build with [`BaumWelch::new`] or `Default` (ergodic) and
/// change fields as needed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaumWelch {
    /// Which entries of π and A may be non-zero; [`BaumWelch::fit_from`] checks the starting
    /// model against it and pseudo-counts go only to allowed entries.
    pub topology: Topology,
    /// The most re-estimations to do.
    pub max_iterations: usize,
    /// Stop when an iteration gains less than this much objective per symbol (see
    /// [`DEFAULT_TOLERANCE`]); `None` runs exactly `max_iterations` re-estimations.
    pub tolerance: Option<f64>,
    /// Pseudo-count added to every expected emission count; ≥ 0.
    pub emission_pseudo_count: f64,
    /// Pseudo-count added to every allowed expected initial and transition count; ≥ 0.
    pub transition_pseudo_count: f64,
}

impl Default for BaumWelch {
    fn default() -> Self {
        Self::new(Topology::Ergodic)
    }
}

/// What a Baum-Welch run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The number of re-estimations done.
    pub iterations: usize,
    /// Total log-likelihood of the training sequences (natural log, summed over sequences):
    /// entry `k` under the model after `k` re-estimations, so entry 0 is the starting model
    /// and the last entry the returned one (`iterations + 1` entries).
    pub log_likelihood_history: Vec<f64>,
    /// The objective Baum-Welch with pseudo-counts maximises, entry by entry as
    /// `log_likelihood_history`: the log-likelihood plus Σ c · ln θ over the parameters that get
    /// a pseudo-count c (the log-density of the Dirichlet prior, up to a constant). It never
    /// decreases; the log-likelihood alone can, slightly, once the prior pulls against it.
    /// Equal to the log-likelihood when both pseudo-counts are 0. Convergence is judged on it.
    pub objective_history: Vec<f64>,
    /// Whether training stopped because the gain fell below the tolerance (`false`: it ran
    /// into `max_iterations`, or no tolerance was set).
    pub converged: bool,
}

impl FitReport {
    /// Total log-likelihood of the training sequences under the returned model (the last
    /// entry of the history; `None` only for a hand-made report with an empty history).
    pub fn final_log_likelihood(&self) -> Option<f64> {
        self.log_likelihood_history.last().copied()
    }
}

impl BaumWelch {
    /// The default settings for `topology`: [`DEFAULT_MAX_ITERATIONS`],
    /// [`DEFAULT_TOLERANCE`], [`DEFAULT_EMISSION_PSEUDO_COUNT`],
    /// [`DEFAULT_TRANSITION_PSEUDO_COUNT`].
    pub fn new(topology: Topology) -> Self {
        Self {
            topology,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            tolerance: Some(DEFAULT_TOLERANCE),
            emission_pseudo_count: DEFAULT_EMISSION_PSEUDO_COUNT,
            transition_pseudo_count: DEFAULT_TRANSITION_PSEUDO_COUNT,
        }
    }

    /// Trains a model with `n_states` states and `n_symbols` symbols from the starting point
    /// `init`.
    ///
    /// # Errors
    /// As [`Init::model`] and [`BaumWelch::fit_from`].
    pub fn fit<S: AsRef<[usize]>>(
        &self,
        n_states: usize,
        n_symbols: usize,
        sequences: &[S],
        init: Init,
    ) -> Result<(DiscreteHmm, FitReport)> {
        self.validate()?;
        let start = init.model(self.topology, n_states, n_symbols)?;
        self.fit_from(&start, sequences)
    }

    /// Trains from the model `start`, which must respect [`BaumWelch::topology`].
    ///
    /// # Errors
    /// [`HmmError::InvalidSetting`] for a bad setting, [`HmmError::TopologyViolation`],
    /// [`HmmError::NoSequences`], [`HmmError::EmptySequence`],
    /// [`HmmError::SymbolOutOfRange`], and [`HmmError::ZeroLikelihood`] if a sequence is
    /// impossible under the starting model.
    pub fn fit_from<S: AsRef<[usize]>>(
        &self,
        start: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<(DiscreteHmm, FitReport)> {
        self.validate()?;
        self.topology.check(start)?;
        if sequences.is_empty() {
            return Err(HmmError::NoSequences);
        }
        for (k, s) in sequences.iter().enumerate() {
            start.check_sequence(s.as_ref(), k)?;
        }
        let total_symbols: usize = sequences.iter().map(|s| s.as_ref().len()).sum();
        let max_len = sequences
            .iter()
            .map(|s| s.as_ref().len())
            .max()
            .unwrap_or(0);

        let n = start.n_states();
        let mut work = Workspace::new(n, start.n_symbols(), max_len);
        let sequences: Vec<&[usize]> = sequences.iter().map(|s| s.as_ref()).collect();
        let parallel =
            crate::parallel_e_step::parallel_e_step_applies(sequences.iter().map(|s| s.len()), n);
        let initial_mask = self.topology.initial_mask(n);
        let transition_mask = self.topology.transition_mask(n);

        let mut fit = || -> Result<(DiscreteHmm, FitReport)> {
            let mut model = start.clone();
            // The next model's storage, swapped with the current one's at each re-estimation.
            let mut next = start.clone();
            let mut history = Vec::new();
            let mut objective = Vec::new();
            let mut converged = false;
            loop {
                let ll = if parallel {
                    work.expectation_parallel(&model, &sequences)?
                } else {
                    work.expectation(&model, &sequences)?
                };
                history.push(ll);
                objective.push(ll + self.log_prior(&model, &initial_mask, &transition_mask));
                let k = history.len() - 1;
                if let Some(tol) = self.tolerance
                    && k > 0
                    && (objective[k] - objective[k - 1]) / (total_symbols as f64) < tol
                {
                    converged = true;
                    break;
                }
                if k == self.max_iterations {
                    break;
                }
                work.maximisation(&model, &mut next, self, &initial_mask, &transition_mask);
                std::mem::swap(&mut model, &mut next);
            }
            let report = FitReport {
                iterations: history.len() - 1,
                log_likelihood_history: history,
                objective_history: objective,
                converged,
            };
            Ok((model, report))
        };
        if parallel {
            // The whole fit on one of rayon's threads, so that each E-step hands work to the
            // others from inside the pool (they are still awake from the last one) instead of
            // waking a worker from outside and sleeping until it is done, twice an E-step:
            // from outside, the wake-ups ate most of the gain on this 2-vCPU machine.
            rayon::scope(|_| fit())
        } else {
            fit()
        }
    }

    /// Σ c · ln θ over the entries that get a pseudo-count c > 0.
    fn log_prior(
        &self,
        model: &DiscreteHmm,
        initial_mask: &[bool],
        transition_mask: &[bool],
    ) -> f64 {
        let masked = |values: &[f64], mask: &[bool]| -> f64 {
            let mut lp = LogProduct::new();
            values
                .iter()
                .zip(mask)
                .filter(|(_, ok)| **ok)
                .for_each(|(&p, _)| lp.push(p));
            lp.ln()
        };
        let mut lp = 0.0;
        if self.transition_pseudo_count > 0.0 {
            lp += self.transition_pseudo_count
                * (masked(model.initial(), initial_mask)
                    + masked(model.transition(), transition_mask));
        }
        if self.emission_pseudo_count > 0.0 {
            lp += self.emission_pseudo_count * model.emission().iter().map(|p| p.ln()).sum::<f64>();
        }
        lp
    }

    fn validate(&self) -> Result<()> {
        self.topology.validate()?;
        for (name, value) in [
            ("emission_pseudo_count", self.emission_pseudo_count),
            ("transition_pseudo_count", self.transition_pseudo_count),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(HmmError::InvalidSetting {
                    name,
                    value,
                    reason: "a pseudo-count must be finite and non-negative",
                });
            }
        }
        if let Some(tol) = self.tolerance
            && !(tol.is_finite() && tol >= 0.0)
        {
            return Err(HmmError::InvalidSetting {
                name: "tolerance",
                value: tol,
                reason: "a tolerance must be finite and non-negative (None for no tolerance)",
            });
        }
        Ok(())
    }
}

/// Buffers and expected counts, allocated once per run.
struct Workspace {
    n: usize,
    m: usize,
    alpha: Vec<f64>,
    scaling: Vec<f64>,
    /// α̂ and c of the second sequence of a pair ([`Workspace::expectation_general`]).
    alpha_pair: Vec<f64>,
    scaling_pair: Vec<f64>,
    beta: Vec<f64>,
    beta_prev: Vec<f64>,
    /// w_t = b(o_t) ∘ β̂_t / c_t for every t (row-major T × N).
    w: Vec<f64>,
    /// Σ γ_1(i) over sequences.
    initial: Vec<f64>,
    /// Σ_t α̂_t(i) w_{t+1}(j); the expected transition count is a_ij times this.
    xi: Vec<f64>,
    /// Σ_{t: o_t = k} γ_t(i), row-major `n_symbols × n_states`.
    emission_by_symbol: Vec<f64>,
    /// The buffers of [`Workspace::expectation_parallel`].
    parallel: ParallelEStep,
    /// The buffers of [`Workspace::expectation_small`].
    small: SmallEStep,
}

impl Workspace {
    fn new(n: usize, m: usize, max_len: usize) -> Self {
        Self {
            n,
            m,
            alpha: vec![0.0; max_len * n],
            scaling: vec![0.0; max_len],
            alpha_pair: vec![0.0; max_len * n],
            scaling_pair: vec![0.0; max_len],
            beta: vec![0.0; n],
            beta_prev: vec![0.0; n],
            w: vec![0.0; max_len * n],
            initial: vec![0.0; n],
            xi: vec![0.0; n * n],
            emission_by_symbol: vec![0.0; m * n],
            parallel: ParallelEStep::default(),
            small: SmallEStep::default(),
        }
    }

    /// [`Workspace::expectation`] on rayon's threads, with the same bits
    /// ([`crate::parallel_e_step`]).
    fn expectation_parallel(&mut self, model: &DiscreteHmm, sequences: &[&[usize]]) -> Result<f64> {
        self.parallel
            .run(
                model,
                sequences,
                &mut self.initial,
                &mut self.xi,
                &mut self.emission_by_symbol,
            )
            .map_err(|sequence| HmmError::ZeroLikelihood { sequence })
    }

    /// The E-step: expected counts of all sequences under `model`; returns the total
    /// log-likelihood. In the AVX2 form where the CPU has it ([`crate::kernels`]; the same
    /// bits).
    fn expectation<S: AsRef<[usize]>>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<f64> {
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.expectation_avx2(model, sequences) };
        }
        self.expectation_inline(model, sequences)
    }

    /// [`Workspace::expectation`] compiled for AVX2 (without FMA).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn expectation_avx2<S: AsRef<[usize]>>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<f64> {
        self.expectation_inline(model, sequences)
    }

    #[inline(always)]
    fn expectation_inline<S: AsRef<[usize]>>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<f64> {
        if self.n <= SMALL {
            self.expectation_small(model, sequences)
        } else {
            self.expectation_general(model, sequences)
        }
    }

    /// The E-step on rows padded to [`SMALL`] states, with the general form's bits
    /// ([`crate::small_states`]).
    #[inline(always)]
    fn expectation_small<S: AsRef<[usize]>>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<f64> {
        self.small.start(model, self.scaling.len());
        let mut total = 0.0;
        for (k, s) in sequences.iter().enumerate() {
            let ll = self.small.accumulate(s.as_ref());
            if ll == f64::NEG_INFINITY {
                return Err(HmmError::ZeroLikelihood { sequence: k });
            }
            total += ll;
        }
        self.small.finish(
            self.n,
            &mut self.initial,
            &mut self.xi,
            &mut self.emission_by_symbol,
        );
        Ok(total)
    }

    #[inline(always)]
    fn expectation_general<S: AsRef<[usize]>>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
    ) -> Result<f64> {
        self.initial.fill(0.0);
        self.xi.fill(0.0);
        self.emission_by_symbol.fill(0.0);
        let n = self.n;
        let mut total = 0.0;
        // Two sequences' forward passes at once (`forward_into_pair`: the same bits as one at
        // a time), then each one's backward pass and counts, in order.
        for (p, pair) in sequences.chunks(2).enumerate() {
            let k = 2 * p;
            let lls = match pair {
                [a, b] => {
                    let (a, b) = (a.as_ref(), b.as_ref());
                    forward_into_pair(
                        model,
                        [a, b],
                        [
                            &mut self.alpha[..a.len() * n],
                            &mut self.alpha_pair[..b.len() * n],
                        ],
                        [
                            &mut self.scaling[..a.len()],
                            &mut self.scaling_pair[..b.len()],
                        ],
                    )
                }
                [a] => {
                    let a = a.as_ref();
                    let ll = forward_into(
                        model,
                        a,
                        &mut self.alpha[..a.len() * n],
                        &mut self.scaling[..a.len()],
                    );
                    [ll, f64::NAN]
                }
                _ => unreachable!("chunks of two"),
            };
            for (q, (s, ll)) in pair.iter().zip(lls).enumerate() {
                if ll == f64::NEG_INFINITY {
                    return Err(HmmError::ZeroLikelihood { sequence: k + q });
                }
                if q == 1 {
                    std::mem::swap(&mut self.alpha, &mut self.alpha_pair);
                    std::mem::swap(&mut self.scaling, &mut self.scaling_pair);
                }
                self.backward_counts(model, s.as_ref());
                total += ll;
            }
        }
        Ok(total)
    }

    /// The backward pass of a sequence whose forward pass is in `alpha` and `scaling`: adds γ
    /// and ξ to the counts as it goes (β̂ is never stored).
    #[inline(always)]
    fn backward_counts(&mut self, model: &DiscreteHmm, seq: &[usize]) {
        let n = self.n;
        let t_len = seq.len();
        self.beta.fill(1.0);
        for t in (0..t_len).rev() {
            let alpha_t = &self.alpha[t * n..(t + 1) * n];
            let counts = &mut self.emission_by_symbol[seq[t] * n..(seq[t] + 1) * n];
            for ((c, &a), &b) in counts.iter_mut().zip(alpha_t).zip(&self.beta) {
                *c += a * b;
            }
            if t == 0 {
                for ((c, &a), &b) in self.initial.iter_mut().zip(alpha_t).zip(&self.beta) {
                    *c += a * b;
                }
                break;
            }
            let w_t = &mut self.w[t * n..(t + 1) * n];
            scaled_weights(model, seq[t], self.scaling[t], &self.beta, w_t);
            backward_step(model, w_t, &mut self.beta_prev);
            std::mem::swap(&mut self.beta, &mut self.beta_prev);
        }
        accumulate_xi(&mut self.xi, &self.alpha, &self.w, n, t_len, 0..n);
    }

    /// The M-step: normalised expected counts plus pseudo-counts, from `model`'s counts into
    /// `next` (of the same size). A row whose counts are all zero (a state never visited, no
    /// pseudo-count) keeps its previous values.
    fn maximisation(
        &self,
        model: &DiscreteHmm,
        next: &mut DiscreteHmm,
        settings: &BaumWelch,
        initial_mask: &[bool],
        transition_mask: &[bool],
    ) {
        let (n, m) = (self.n, self.m);
        let pt = settings.transition_pseudo_count;
        let pe = settings.emission_pseudo_count;
        let with_pseudo = |count: f64, allowed: bool| if allowed { count + pt } else { 0.0 };
        next.rewrite(|initial, transition, emission| {
            for ((p, &c), &ok) in initial.iter_mut().zip(&self.initial).zip(initial_mask) {
                *p = with_pseudo(c, ok);
            }
            normalise_row(initial, model.initial());

            for i in 0..n {
                let row = &mut transition[i * n..(i + 1) * n];
                for (j, a) in row.iter_mut().enumerate() {
                    let ij = i * n + j;
                    *a = with_pseudo(model.transition()[ij] * self.xi[ij], transition_mask[ij]);
                }
                normalise_row(row, &model.transition()[i * n..(i + 1) * n]);
            }

            for i in 0..n {
                let row = &mut emission[i * m..(i + 1) * m];
                for (k, e) in row.iter_mut().enumerate() {
                    *e = self.emission_by_symbol[k * n + i] + pe;
                }
                normalise_row(row, &model.emission()[i * m..(i + 1) * m]);
            }
        });
    }
}

/// `xi[i][j] += Σ_{t = T−1 … 1} α̂_{t−1}(i) w_t(j)` for the states i of `rows` (`xi` holds
/// those rows only), four time steps per pass over a row of `xi` and in that order of t, so
/// the result is the same as one step at a time. The passes go in blocks of
/// [`XI_BLOCK_PASSES`], every row through a block before the next block: the block's rows of
/// w stay in the first-level cache for all the states instead of being read again from the
/// whole sequence's for each (each entry still gets its terms in the same order).
#[allow(clippy::needless_range_loop)] // indexing slices cut to `n` is what vectorises
#[inline(always)]
pub(crate) fn accumulate_xi(
    xi: &mut [f64],
    alpha: &[f64],
    w: &[f64],
    n: usize,
    t_len: usize,
    rows: std::ops::Range<usize>,
) {
    let a = |t: usize, i: usize| alpha[(t - 1) * n + i];
    let w_row = |t: usize| &w[t * n..][..n];
    // The passes start at t = T − 1, T − 5, … while t ≥ 4; the steps left are one at a time.
    let mut t_hi = t_len - 1;
    while t_hi >= 4 {
        let passes = ((t_hi - 4) / 4 + 1).min(XI_BLOCK_PASSES);
        for i in rows.clone() {
            let row = &mut xi[(i - rows.start) * n..][..n];
            let mut t = t_hi;
            for _ in 0..passes {
                let x = [a(t, i), a(t - 1, i), a(t - 2, i), a(t - 3, i)];
                add4_rows(row, x, [w_row(t), w_row(t - 1), w_row(t - 2), w_row(t - 3)]);
                t -= 4;
            }
        }
        t_hi -= 4 * passes;
    }
    for i in rows.clone() {
        let row = &mut xi[(i - rows.start) * n..][..n];
        for t in (1..=t_hi).rev() {
            let (at, wt) = (a(t, i), w_row(t));
            for j in 0..n {
                row[j] += at * wt[j];
            }
        }
    }
}

/// Passes of four time steps per block of [`accumulate_xi`]: 32 rows of w, 5 KB at 20 states
/// (25 KB at 100), within a first-level data cache. Measured on `imitgym bench hmm`'s large
/// case (20 states, four sequences of 1000, 20 re-estimations, sequential E-step, a driver
/// alternating the two builds, 2026-12-23): 15.4–16.2 ms unblocked, 14.5–15.3 ms with this.
const XI_BLOCK_PASSES: usize = 8;

fn normalise_row(row: &mut [f64], previous: &[f64]) {
    let sum: f64 = row.iter().sum();
    if sum > 0.0 && sum.is_finite() {
        row.iter_mut().for_each(|x| *x /= sum);
    } else {
        row.copy_from_slice(previous);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The padded form for at most `SMALL` states and the general form give the same bits:
    /// counts and log-likelihood, on random models of 1 to 8 states (some of them sparse, as
    /// a left-right model is), sequences of 1 to 40 symbols, and an impossible sequence.
    #[test]
    fn the_small_form_gives_the_general_forms_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for case in 0..400 {
            let n = 1 + case % SMALL;
            let m = 1 + rng.random_range(0..6);
            let mut row = |len: usize, sparse: bool| -> Vec<f64> {
                let mut v: Vec<f64> = (0..len)
                    .map(|_| {
                        if sparse && rng.random_bool(0.4) {
                            0.0
                        } else {
                            rng.random_range(0.01..1.0)
                        }
                    })
                    .collect();
                if v.iter().all(|&x| x == 0.0) {
                    v[0] = 1.0;
                }
                let sum: f64 = v.iter().sum();
                v.iter_mut().for_each(|x| *x /= sum);
                v
            };
            let sparse = case % 3 == 0;
            let initial = row(n, sparse);
            let transition: Vec<Vec<f64>> = (0..n).map(|_| row(n, sparse)).collect();
            let emission: Vec<Vec<f64>> = (0..n).map(|_| row(m, sparse)).collect();
            let model = DiscreteHmm::new(initial, transition, emission).unwrap();
            let sequences: Vec<Vec<usize>> = (0..1 + rng.random_range(0..4))
                .map(|_| {
                    let len = 1 + rng.random_range(0..40);
                    (0..len).map(|_| rng.random_range(0..m)).collect()
                })
                .collect();
            let max_len = sequences.iter().map(Vec::len).max().unwrap();
            let run = |small: bool| {
                let mut work = Workspace::new(n, m, max_len);
                let out = if small {
                    work.expectation_small(&model, &sequences)
                } else {
                    work.expectation_general(&model, &sequences)
                };
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                (
                    out.map(f64::to_bits),
                    bits(&work.initial),
                    bits(&work.xi),
                    bits(&work.emission_by_symbol),
                )
            };
            let (small, general) = (run(true), run(false));
            assert_eq!(small.0, general.0, "case {case}: {n} states");
            if general.0.is_ok() {
                assert_eq!(small, general, "case {case}: {n} states, {m} symbols");
            }
        }
    }
}
