//! Baum-Welch's E-step on two (or more) cores, with the same bits as on one.
//!
//! The sequential E-step ([`crate::baum_welch`]) runs, sequence after sequence, a forward
//! pass, a backward pass that adds each γ_t to the emission and initial counts, and a pass
//! that adds ξ to the transition counts. Run on large problems it is the whole cost of a fit.
//! Here it is cut in two phases that split without changing a single addition:
//!
//! 1. **The recursions, two sequences a task, in parallel.** Each sequence's forward and
//!    backward passes depend on the model alone, so they run on any thread into that
//!    sequence's own buffers (two sequences' forward passes at once, `forward_into_pair`): α̂, c, the backward weights w_t and γ_t = α̂_t ∘ β̂_t (the very
//!    products the sequential pass adds, so the same roundings).
//! 2. **The counts, state by state in parallel.** Every count is a sum over (sequence, t) of
//!    terms of phase 1. Each thread takes a block of states (rows i of the counts) and adds
//!    their terms in the sequential order: sequences in order, t from the end to the start,
//!    four time steps a pass for ξ as [`crate::baum_welch`]'s `accumulate_xi` does. Every
//!    entry is therefore the same chain of additions as on one thread, whatever the number
//!    of threads or blocks.
//!
//! The threads are rayon's. Below [`PARALLEL_E_STEP_WORK`], and for models of at most 8
//! states, a problem runs sequentially (the paper's models, 7 states and sequences of 7, take
//! a few microseconds an E-step).
//! `tests/baum_welch.rs` checks that both forms give the same bits.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::forward_backward::{backward_step, forward_into, forward_into_pair, scaled_weights};
use crate::model::DiscreteHmm;

/// Least work of an E-step, Σ_k T_k · N² (sequence lengths T_k, N states), for which it runs
/// in parallel; smaller ones, a single sequence, or a model of at most 8 states (whose padded
/// form on one thread is faster: 2.1–2.3× this parallel form at 5–8 states and 117 000–512 000
/// of work) run on the calling thread.
///
/// Reason: the hand-over to rayon's threads and back costs some tens of microseconds on this
/// 2-vCPU machine. Measured there against the general form on one thread (20 re-estimations,
/// best of five, 2026-12-22): 0.95× at
/// 20 000 (4 sequences of 100, 7 states), 1.01× at 40 000–50 000, 1.42× at 100 000 (4 of 250,
/// 10 states), 1.5× at 200 000–400 000, 1.7× at 6.4 · 10⁶ (8 of 500, 40 states), but 1.1× at
/// 1.6 · 10⁶ with 20 states and 4 of 1000, whose stored passes (1.9 MB) no longer fit in a
/// core's cache. `imitgym bench hmm` reports the ratio for its large case in each run
/// (`parallel_over_sequential`).
pub const PARALLEL_E_STEP_WORK: usize = 100_000;

static SEQUENTIAL_ONLY: AtomicBool = AtomicBool::new(false);

/// Runs every E-step on the calling thread (`true`), or in parallel where it is large enough
/// (`false`, the default; [`PARALLEL_E_STEP_WORK`]). Results are bit-identical either way;
/// this is for tests and for measuring the difference. Process-wide.
pub fn use_sequential_e_step(sequential: bool) {
    SEQUENTIAL_ONLY.store(sequential, Ordering::Relaxed);
}

/// Whether Baum-Welch's E-steps over sequences of `lengths` with `n` states run in parallel
/// (enough work, [`PARALLEL_E_STEP_WORK`]; more than 8 states; two sequences or more; two
/// threads or more; not turned off by [`use_sequential_e_step`]).
pub fn parallel_e_step_applies(lengths: impl Iterator<Item = usize>, n: usize) -> bool {
    if SEQUENTIAL_ONLY.load(Ordering::Relaxed) || rayon::current_num_threads() < 2 {
        return false;
    }
    let (count, symbols) = lengths.fold((0, 0), |(c, s), t| (c + 1, s + t));
    n > crate::small_states::SMALL
        && count >= 2
        && symbols.saturating_mul(n * n) >= PARALLEL_E_STEP_WORK
}

/// Phase 1's buffers of one sequence.
#[derive(Debug, Default)]
struct SequencePass {
    alpha: Vec<f64>,
    scaling: Vec<f64>,
    /// w_t (row-major T × N); row 0 unused.
    w: Vec<f64>,
    /// γ_t = α̂_t ∘ β̂_t (row-major T × N).
    gamma: Vec<f64>,
    beta: Vec<f64>,
    beta_prev: Vec<f64>,
    log_likelihood: f64,
}

/// Phase 2's counts of a block of states `rows`.
#[derive(Debug, Default)]
struct RowBlock {
    rows: std::ops::Range<usize>,
    initial: Vec<f64>,
    /// Rows `rows` of Σ α̂_{t−1}(i) w_t(j), row-major.
    xi: Vec<f64>,
    /// Σ γ_t(i) by symbol, row-major `n_symbols × rows.len()`.
    emission: Vec<f64>,
}

/// The parallel E-step's buffers, kept between the iterations of a fit.
#[derive(Debug, Default)]
pub(crate) struct ParallelEStep {
    passes: Vec<SequencePass>,
    blocks: Vec<RowBlock>,
}

impl ParallelEStep {
    /// The E-step of `sequences` under `model`: the counts into `initial`, `xi` and
    /// `emission_by_symbol` (laid out as [`crate::baum_welch`]'s workspace), returning the
    /// total log-likelihood, or `Err(k)` for the first sequence `k` that is impossible.
    pub(crate) fn run<S: AsRef<[usize]> + Sync>(
        &mut self,
        model: &DiscreteHmm,
        sequences: &[S],
        initial: &mut [f64],
        xi: &mut [f64],
        emission_by_symbol: &mut [f64],
    ) -> Result<f64, usize> {
        let (n, m) = (model.n_states(), model.n_symbols());
        self.passes
            .resize_with(sequences.len(), SequencePass::default);
        // Two sequences a task, their forward passes at once (`forward_into_pair`).
        self.passes
            .par_chunks_mut(2)
            .zip(sequences.par_chunks(2))
            .for_each(|(passes, seqs)| SequencePass::run(passes, seqs, model));
        let mut total = 0.0;
        for (k, pass) in self.passes.iter().enumerate() {
            if pass.log_likelihood == f64::NEG_INFINITY {
                return Err(k);
            }
            total += pass.log_likelihood;
        }

        let threads = rayon::current_num_threads().clamp(1, n);
        let per_block = n.div_ceil(threads);
        let ranges: Vec<_> = (0..n)
            .step_by(per_block)
            .map(|i0| i0..(i0 + per_block).min(n))
            .collect();
        self.blocks.resize_with(ranges.len(), RowBlock::default);
        for (block, rows) in self.blocks.iter_mut().zip(ranges) {
            block.resize(rows, n, m);
        }
        let passes = &self.passes;
        self.blocks
            .par_iter_mut()
            .for_each(|block| block.accumulate(passes, sequences, n));

        for block in &self.blocks {
            let rows = block.rows.clone();
            let r = rows.len();
            initial[rows.clone()].copy_from_slice(&block.initial);
            xi[rows.start * n..rows.end * n].copy_from_slice(&block.xi);
            for k in 0..m {
                emission_by_symbol[k * n + rows.start..k * n + rows.end]
                    .copy_from_slice(&block.emission[k * r..(k + 1) * r]);
            }
        }
        Ok(total)
    }
}

impl SequencePass {
    /// Phase 1 for one or two sequences, in the AVX2 form where the CPU has it
    /// ([`crate::kernels`]).
    fn run<S: AsRef<[usize]>>(passes: &mut [SequencePass], seqs: &[S], model: &DiscreteHmm) {
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { Self::run_avx2(passes, seqs, model) };
        }
        Self::run_inline(passes, seqs, model)
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2<S: AsRef<[usize]>>(
        passes: &mut [SequencePass],
        seqs: &[S],
        model: &DiscreteHmm,
    ) {
        Self::run_inline(passes, seqs, model)
    }

    /// The sequential E-step's forward and backward passes, storing what it adds.
    #[inline(always)]
    fn run_inline<S: AsRef<[usize]>>(passes: &mut [SequencePass], seqs: &[S], model: &DiscreteHmm) {
        let n = model.n_states();
        for (pass, seq) in passes.iter_mut().zip(seqs) {
            pass.resize(n, seq.as_ref().len());
        }
        match (passes, seqs) {
            ([p0, p1], [s0, s1]) => {
                let lls = forward_into_pair(
                    model,
                    [s0.as_ref(), s1.as_ref()],
                    [&mut p0.alpha, &mut p1.alpha],
                    [&mut p0.scaling, &mut p1.scaling],
                );
                (p0.log_likelihood, p1.log_likelihood) = (lls[0], lls[1]);
                p0.backward(model, s0.as_ref());
                p1.backward(model, s1.as_ref());
            }
            (passes, seqs) => {
                for (pass, seq) in passes.iter_mut().zip(seqs) {
                    let seq = seq.as_ref();
                    pass.log_likelihood =
                        forward_into(model, seq, &mut pass.alpha, &mut pass.scaling);
                    pass.backward(model, seq);
                }
            }
        }
    }

    fn resize(&mut self, n: usize, t_len: usize) {
        for v in [&mut self.alpha, &mut self.w, &mut self.gamma] {
            v.resize(t_len * n, 0.0);
        }
        self.scaling.resize(t_len, 0.0);
        self.beta.resize(n, 0.0);
        self.beta_prev.resize(n, 0.0);
    }

    /// The backward pass after the forward one (nothing for an impossible sequence).
    #[inline(always)]
    fn backward(&mut self, model: &DiscreteHmm, seq: &[usize]) {
        let n = model.n_states();
        let t_len = seq.len();
        if self.log_likelihood == f64::NEG_INFINITY {
            return;
        }
        self.beta.fill(1.0);
        for t in (0..t_len).rev() {
            let alpha_t = &self.alpha[t * n..(t + 1) * n];
            let gamma_t = &mut self.gamma[t * n..(t + 1) * n];
            for ((g, &a), &b) in gamma_t.iter_mut().zip(alpha_t).zip(&self.beta) {
                *g = a * b;
            }
            if t == 0 {
                break;
            }
            let w_t = &mut self.w[t * n..(t + 1) * n];
            scaled_weights(model, seq[t], self.scaling[t], &self.beta, w_t);
            backward_step(model, w_t, &mut self.beta_prev);
            std::mem::swap(&mut self.beta, &mut self.beta_prev);
        }
    }
}

impl RowBlock {
    fn resize(&mut self, rows: std::ops::Range<usize>, n: usize, m: usize) {
        let r = rows.len();
        self.rows = rows;
        self.initial.resize(r, 0.0);
        self.xi.resize(r * n, 0.0);
        self.emission.resize(m * r, 0.0);
    }

    /// Phase 2 for this block's states, in the AVX2 form where the CPU has it.
    fn accumulate<S: AsRef<[usize]>>(&mut self, passes: &[SequencePass], seqs: &[S], n: usize) {
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.accumulate_avx2(passes, seqs, n) };
        }
        self.accumulate_inline(passes, seqs, n)
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn accumulate_avx2<S: AsRef<[usize]>>(
        &mut self,
        passes: &[SequencePass],
        seqs: &[S],
        n: usize,
    ) {
        self.accumulate_inline(passes, seqs, n)
    }

    /// The sequential E-step's additions for rows `self.rows`, in its order.
    #[inline(always)]
    fn accumulate_inline<S: AsRef<[usize]>>(
        &mut self,
        passes: &[SequencePass],
        seqs: &[S],
        n: usize,
    ) {
        let rows = self.rows.clone();
        let r = rows.len();
        self.initial.fill(0.0);
        self.xi.fill(0.0);
        self.emission.fill(0.0);
        for (pass, seq) in passes.iter().zip(seqs) {
            let seq = seq.as_ref();
            let t_len = seq.len();
            for t in (0..t_len).rev() {
                let gamma = &pass.gamma[t * n + rows.start..t * n + rows.end];
                let counts = &mut self.emission[seq[t] * r..(seq[t] + 1) * r];
                for (c, &g) in counts.iter_mut().zip(gamma) {
                    *c += g;
                }
                if t == 0 {
                    for (c, &g) in self.initial.iter_mut().zip(gamma) {
                        *c += g;
                    }
                }
            }
            crate::baum_welch::accumulate_xi(
                &mut self.xi,
                &pass.alpha,
                &pass.w,
                n,
                t_len,
                rows.clone(),
            );
        }
    }
}
