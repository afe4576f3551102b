//! Scaled forward and backward recursions (Rabiner 1989, Section V-A).
//!
//! With c_t the sum of the unscaled forward variables at t (given the scaled ones at t − 1),
//! the scaled variables are α̂_t(i) = P(q_t = i | o_1..o_t), β̂_t(i) = β_t(i) / ∏_{s>t} c_s,
//! and ln P(O | λ) = Σ_t ln c_t. Their product α̂_t(i) β̂_t(i) is the state posterior γ_t(i).
//! Nothing underflows for any length: every α̂_t sums to 1.

use crate::error::{HmmError, Result};
use crate::log_product::LogProduct;
use crate::model::DiscreteHmm;

/// The scaled forward and backward variables of one sequence, from
/// [`DiscreteHmm::forward_backward`].
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardBackward {
    n_states: usize,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    scaling: Vec<f64>,
    log_likelihood: f64,
}

impl ForwardBackward {
    /// The length T of the sequence.
    pub fn len(&self) -> usize {
        self.scaling.len()
    }

    /// Always `false`: an empty sequence is an error before this is built.
    pub fn is_empty(&self) -> bool {
        self.scaling.is_empty()
    }

    /// α̂_t: the filtered state distribution P(q_t = · | o_1..o_t); sums to 1. `None` past the
    /// end.
    pub fn alpha(&self, t: usize) -> Option<&[f64]> {
        (t < self.len()).then(|| &self.alpha[t * self.n_states..(t + 1) * self.n_states])
    }

    /// β̂_t, scaled with the same c_s as α̂ (so that α̂_t ∘ β̂_t = γ_t). `None` past the end.
    pub fn beta(&self, t: usize) -> Option<&[f64]> {
        (t < self.len()).then(|| &self.beta[t * self.n_states..(t + 1) * self.n_states])
    }

    /// The scaling factors c_t = P(o_t | o_1..o_{t−1}).
    pub fn scaling(&self) -> &[f64] {
        &self.scaling
    }

    /// ln P(O | λ) = Σ_t ln c_t.
    pub fn log_likelihood(&self) -> f64 {
        self.log_likelihood
    }

    /// γ_t = P(q_t = · | O, λ), the smoothed state posterior at `t`. `None` past the end.
    pub fn posterior(&self, t: usize) -> Option<Vec<f64>> {
        Some(
            self.alpha(t)?
                .iter()
                .zip(self.beta(t)?)
                .map(|(a, b)| a * b)
                .collect(),
        )
    }
}

impl DiscreteHmm {
    /// ln P(O | λ), natural logarithm, by the scaled forward recursion; `-inf` if the sequence
    /// is impossible under the model (a numerical outcome, not an error).
    ///
    /// # Errors
    /// [`HmmError::EmptySequence`], [`HmmError::SymbolOutOfRange`].
    pub fn log_likelihood(&self, seq: &[usize]) -> Result<f64> {
        self.check_sequence(seq, 0)?;
        let n = self.n_states();
        let mut prev = vec![0.0; n];
        let mut cur = vec![0.0; n];
        Ok(forward_rolling(self, seq, &mut prev, &mut cur))
    }

    /// Σ ln P(O_k | λ) over several sequences.
    ///
    /// # Errors
    /// [`HmmError::NoSequences`] for an empty list; otherwise as
    /// [`DiscreteHmm::log_likelihood`], naming the sequence.
    pub fn total_log_likelihood<S: AsRef<[usize]>>(&self, sequences: &[S]) -> Result<f64> {
        if sequences.is_empty() {
            return Err(HmmError::NoSequences);
        }
        let n = self.n_states();
        let mut prev = vec![0.0; n];
        let mut cur = vec![0.0; n];
        let mut total = 0.0;
        for (k, s) in sequences.iter().enumerate() {
            self.check_sequence(s.as_ref(), k)?;
            total += forward_rolling(self, s.as_ref(), &mut prev, &mut cur);
        }
        Ok(total)
    }

    /// The scaled forward and backward variables of `seq`, with its log-likelihood and state
    /// posteriors.
    ///
    /// # Errors
    /// [`HmmError::EmptySequence`], [`HmmError::SymbolOutOfRange`], and
    /// [`HmmError::ZeroLikelihood`] when the sequence is impossible (posteriors given an
    /// impossible observation are undefined).
    pub fn forward_backward(&self, seq: &[usize]) -> Result<ForwardBackward> {
        self.check_sequence(seq, 0)?;
        let n = self.n_states();
        let t_len = seq.len();
        let mut alpha = vec![0.0; t_len * n];
        let mut scaling = vec![0.0; t_len];
        let log_likelihood = forward_into(self, seq, &mut alpha, &mut scaling);
        if log_likelihood == f64::NEG_INFINITY {
            return Err(HmmError::ZeroLikelihood { sequence: 0 });
        }
        let mut beta = vec![0.0; t_len * n];
        beta[(t_len - 1) * n..].fill(1.0);
        let mut w = vec![0.0; n];
        for t in (1..t_len).rev() {
            let (head, tail) = beta.split_at_mut(t * n);
            scaled_weights(self, seq[t], scaling[t], &tail[..n], &mut w);
            backward_step(self, &w, &mut head[(t - 1) * n..]);
        }
        Ok(ForwardBackward {
            n_states: n,
            alpha,
            beta,
            scaling,
            log_likelihood,
        })
    }
}

/// The forward recursion keeping only two rows; returns ln P(O | λ) or `-inf`.
/// `seq` must be non-empty and in range.
pub(crate) fn forward_rolling(
    m: &DiscreteHmm,
    seq: &[usize],
    prev: &mut [f64],
    cur: &mut [f64],
) -> f64 {
    let mut ll = LogProduct::new();
    let c = start(m, seq[0], prev);
    ll.push(c);
    if c == 0.0 {
        return f64::NEG_INFINITY;
    }
    for &o in &seq[1..] {
        let c = step(m, o, prev, cur);
        if c == 0.0 {
            return f64::NEG_INFINITY;
        }
        ll.push(c);
        prev.copy_from_slice(cur);
    }
    ll.ln()
}

/// The forward recursion storing α̂ (T × N, row-major) and c_t; returns ln P(O | λ) or `-inf`
/// (then the rows after the first impossible step are unspecified).
/// `seq` must be non-empty and in range.
#[inline(always)]
pub(crate) fn forward_into(
    m: &DiscreteHmm,
    seq: &[usize],
    alpha: &mut [f64],
    scaling: &mut [f64],
) -> f64 {
    let n = m.n_states();
    scaling[0] = start(m, seq[0], &mut alpha[..n]);
    if scaling[0] == 0.0 {
        return f64::NEG_INFINITY;
    }
    let mut ll = LogProduct::new();
    ll.push(scaling[0]);
    forward_from(m, seq, alpha, scaling, 1, ll)
}

/// The forward recursion from step `t0` on (α̂ and c before it done, their product in `ll`):
/// ln P(O | λ), or `-inf` at the first impossible step.
#[inline(always)]
fn forward_from(
    m: &DiscreteHmm,
    seq: &[usize],
    alpha: &mut [f64],
    scaling: &mut [f64],
    t0: usize,
    mut ll: LogProduct,
) -> f64 {
    let n = m.n_states();
    for t in t0..seq.len() {
        let (done, rest) = alpha.split_at_mut(t * n);
        scaling[t] = step(m, seq[t], &done[(t - 1) * n..], &mut rest[..n]);
        if scaling[t] == 0.0 {
            return f64::NEG_INFINITY;
        }
        ll.push(scaling[t]);
    }
    ll.ln()
}

/// [`forward_into`] of two sequences at once, with the bits of each on its own: while both
/// run, each step's two recursions share one pass over A and their chains of additions (the
/// columns' sums, c_t's sum over the states, the normalisation) interleave, so that the one
/// hides the other's latency (a sequence's step waits on its previous one; two sequences' do
/// not wait on each other). Returns both ln P(O | λ), each `-inf` if impossible.
#[inline(always)]
pub(crate) fn forward_into_pair(
    m: &DiscreteHmm,
    seqs: [&[usize]; 2],
    alphas: [&mut [f64]; 2],
    scalings: [&mut [f64]; 2],
) -> [f64; 2] {
    let n = m.n_states();
    let [s0, s1] = seqs;
    let [a0, a1] = alphas;
    let [c0, c1] = scalings;
    let mut ll = [LogProduct::new(), LogProduct::new()];
    c0[0] = start(m, s0[0], &mut a0[..n]);
    c1[0] = start(m, s1[0], &mut a1[..n]);
    let mut alive = [c0[0] != 0.0, c1[0] != 0.0];
    ll[0].push(c0[0]);
    ll[1].push(c1[0]);
    let both = s0.len().min(s1.len());
    let mut t = 1;
    while t < both && alive[0] && alive[1] {
        let (done0, rest0) = a0.split_at_mut(t * n);
        let (done1, rest1) = a1.split_at_mut(t * n);
        let c = step_pair(
            m,
            [s0[t], s1[t]],
            [&done0[(t - 1) * n..], &done1[(t - 1) * n..]],
            [&mut rest0[..n], &mut rest1[..n]],
        );
        (c0[t], c1[t]) = (c[0], c[1]);
        for k in 0..2 {
            alive[k] = c[k] != 0.0;
            if alive[k] {
                ll[k].push(c[k]);
            }
        }
        t += 1;
    }
    // Whatever is left of either, on its own.
    let rest = |k: usize, seq: &[usize], alpha: &mut [f64], scaling: &mut [f64]| {
        if alive[k] {
            forward_from(m, seq, alpha, scaling, t, ll[k])
        } else {
            f64::NEG_INFINITY
        }
    };
    [rest(0, s0, a0, c0), rest(1, s1, a1, c1)]
}

/// [`step`] of two sequences at once: the same bits for each.
#[inline(always)]
fn step_pair(m: &DiscreteHmm, o: [usize; 2], prev: [&[f64]; 2], cur: [&mut [f64]; 2]) -> [f64; 2] {
    let n = m.n_states();
    let [cur0, cur1] = cur;
    combine_rows_pair(prev, m.transition(), [&mut *cur0, &mut *cur1]);
    let b0 = &m.emission_by_symbol[o[0] * n..(o[0] + 1) * n];
    let b1 = &m.emission_by_symbol[o[1] * n..(o[1] + 1) * n];
    let (mut c0, mut c1) = (0.0, 0.0);
    for j in 0..n {
        cur0[j] *= b0[j];
        c0 += cur0[j];
        cur1[j] *= b1[j];
        c1 += cur1[j];
    }
    [normalise(cur0, c0), normalise(cur1, c1)]
}

/// [`combine_rows`] of two vectors over the same rows: each pass's loads of the rows serve
/// both, and the two sets of sums are independent chains.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn combine_rows_pair(x: [&[f64]; 2], rows: &[f64], out: [&mut [f64]; 2]) {
    let [out0, out1] = out;
    let n = out0.len();
    let groups = n / 4;
    for (j0, c) in column_passes(groups, MAX_PAIR_COLUMN_GROUPS) {
        let o = [&mut *out0, &mut *out1];
        match c {
            1 => columns_pair::<1>(x, rows, n, j0, o),
            2 => columns_pair::<2>(x, rows, n, j0, o),
            3 => columns_pair::<3>(x, rows, n, j0, o),
            4 => columns_pair::<4>(x, rows, n, j0, o),
            _ => columns_pair::<MAX_PAIR_COLUMN_GROUPS>(x, rows, n, j0, o),
        }
    }
    for j in 4 * groups..n {
        let (mut s0, mut s1) = (0.0, 0.0);
        for r in 0..x[0].len() {
            s0 += x[0][r] * rows[r * n + j];
            s1 += x[1][r] * rows[r * n + j];
        }
        out0[j] = s0;
        out1[j] = s1;
    }
}

/// The most groups of four columns per pass of [`combine_rows_pair`]: five groups of two
/// vectors are ten accumulator registers, with the row's loads and two broadcast weights
/// within AVX2's sixteen.
const MAX_PAIR_COLUMN_GROUPS: usize = 5;

/// Columns `j0 .. j0 + 4C` of [`combine_rows_pair`].
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn columns_pair<const C: usize>(
    x: [&[f64]; 2],
    rows: &[f64],
    n: usize,
    j0: usize,
    out: [&mut [f64]; 2],
) {
    let mut acc = [[[0.0f64; 4]; C]; 2];
    for (r, (&x0, &x1)) in x[0].iter().zip(x[1]).enumerate() {
        let row = &rows[r * n + j0..][..4 * C];
        for q in 0..C {
            for l in 0..4 {
                acc[0][q][l] += x0 * row[4 * q + l];
                acc[1][q][l] += x1 * row[4 * q + l];
            }
        }
    }
    for (o, a) in out.into_iter().zip(&acc) {
        for q in 0..C {
            o[j0 + 4 * q..][..4].copy_from_slice(&a[q]);
        }
    }
}

/// α̂_1 = π ∘ b(o_1) / c_1 into `alpha`; returns c_1 (0 if o_1 is impossible).
#[inline(always)]
pub(crate) fn start(m: &DiscreteHmm, o: usize, alpha: &mut [f64]) -> f64 {
    let n = m.n_states();
    let b = &m.emission_by_symbol[o * n..(o + 1) * n];
    let mut c = 0.0;
    for ((a, &p), &e) in alpha.iter_mut().zip(m.initial()).zip(b) {
        *a = p * e;
        c += *a;
    }
    normalise(alpha, c)
}

/// α̂_t = (α̂_{t−1} A) ∘ b(o_t) / c_t into `cur`; returns c_t (0 if o_t is impossible).
#[inline(always)]
pub(crate) fn step(m: &DiscreteHmm, o: usize, prev: &[f64], cur: &mut [f64]) -> f64 {
    let n = m.n_states();
    combine_rows(prev, m.transition(), cur);
    let b = &m.emission_by_symbol[o * n..(o + 1) * n];
    let mut c = 0.0;
    for (x, &e) in cur.iter_mut().zip(b) {
        *x *= e;
        c += *x;
    }
    normalise(cur, c)
}

#[inline(always)]
fn normalise(v: &mut [f64], c: f64) -> f64 {
    if c > 0.0 {
        let inv = 1.0 / c;
        v.iter_mut().for_each(|x| *x *= inv);
    }
    c
}

/// w_j = b_j(o_t) β̂_t(j) / c_t.
#[inline(always)]
pub(crate) fn scaled_weights(m: &DiscreteHmm, o: usize, c: f64, beta: &[f64], w: &mut [f64]) {
    let n = m.n_states();
    let b = &m.emission_by_symbol[o * n..(o + 1) * n];
    let inv = 1.0 / c;
    for ((x, &e), &be) in w.iter_mut().zip(b).zip(beta) {
        *x = e * be * inv;
    }
}

/// β̂_{t−1}(i) = Σ_j a_ij w_j into `beta_prev`, as a sum of the rows of Aᵀ scaled by w_j.
#[inline(always)]
pub(crate) fn backward_step(m: &DiscreteHmm, w: &[f64], beta_prev: &mut [f64]) {
    let n = m.n_states();
    combine_rows(w, &m.transition_t, &mut beta_prev[..n]);
}

/// `out = Σ_r x[r] · rows[r]` for the row-major `rows` (`x.len()` rows of `out.len()`).
///
/// Every entry is summed row by row in order from `+0`, `((0 + x₀r₀) + x₁r₁) + …`: the same
/// bits as one row at a time. The loops run over passes of up to [`MAX_COLUMN_GROUPS`] groups
/// of four columns, rows inside: each group's four sums stay in a vector register for the
/// whole pass (no store and reload of `out` between rows), and the groups' chains of additions
/// are independent, enough of them to hide each addition's latency. The groups are spread
/// evenly over as few passes as hold them (20 columns: one pass of five groups, not one of
/// four and then a lone group whose single chain of additions waits on each one).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // indexing slices cut to their length is what vectorises
pub(crate) fn combine_rows(x: &[f64], rows: &[f64], out: &mut [f64]) {
    let n = out.len();
    let groups = n / 4;
    for (j0, c) in column_passes(groups, MAX_COLUMN_GROUPS) {
        match c {
            1 => columns::<1>(x, rows, n, j0, out),
            2 => columns::<2>(x, rows, n, j0, out),
            3 => columns::<3>(x, rows, n, j0, out),
            4 => columns::<4>(x, rows, n, j0, out),
            5 => columns::<5>(x, rows, n, j0, out),
            _ => columns::<MAX_COLUMN_GROUPS>(x, rows, n, j0, out),
        }
    }
    for j in 4 * groups..n {
        let mut sum = 0.0;
        for r in 0..x.len() {
            sum += x[r] * rows[r * n + j];
        }
        out[j] = sum;
    }
}

/// The passes of [`combine_rows`] and [`combine_rows_pair`]: (first column, groups of four
/// columns) for `groups` groups spread evenly over as few passes of at most `max` as hold them.
#[inline(always)]
fn column_passes(groups: usize, max: usize) -> impl Iterator<Item = (usize, usize)> {
    let passes = groups.div_ceil(max);
    (0..passes).scan(0, move |done, p| {
        let c = (groups - *done).div_ceil(passes - p);
        let j0 = 4 * *done;
        *done += c;
        Some((j0, c))
    })
}

/// The most groups of four columns that [`combine_rows`] sums in one pass: six groups are
/// twenty-four accumulators in six AVX2 registers, beside the row's loads and the broadcast
/// weight, within the sixteen registers. Reason: `imitgym bench hmm`'s large case has 20
/// states, five groups, which a limit of four ran as a pass of four and then a lone group
/// whose one chain of additions waits on each of them; one pass of five: its sequential
/// E-step 17.2 → 16.95 ms and 17.6 → 17.4 ms (two runs alternating the builds, 2026-12-23),
/// a small gain. The `combine_rows` test checks the bits at every width to 40.
const MAX_COLUMN_GROUPS: usize = 6;

/// Columns `j0 .. j0 + 4C` of [`combine_rows`].
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn columns<const C: usize>(x: &[f64], rows: &[f64], n: usize, j0: usize, out: &mut [f64]) {
    let mut acc = [[0.0f64; 4]; C];
    for (r, &xr) in x.iter().enumerate() {
        let row = &rows[r * n + j0..][..4 * C];
        for q in 0..C {
            for l in 0..4 {
                acc[q][l] += xr * row[4 * q + l];
            }
        }
    }
    for q in 0..C {
        out[j0 + 4 * q..][..4].copy_from_slice(&acc[q]);
    }
}

/// `out[j] = (((out[j] + x₀r₀[j]) + x₁r₁[j]) + x₂r₂[j]) + x₃r₃[j]` for every j, four entries
/// at a time: each group of four is straight-line code the compiler turns into one vector
/// operation a term without having to prove that `out` and the rows do not overlap (it did
/// not, and ran the loop one entry at a time), then the entries left over.
#[inline(always)]
pub(crate) fn add4_rows(out: &mut [f64], x: [f64; 4], rows: [&[f64]; 4]) {
    let n = out.len();
    let [x0, x1, x2, x3] = x;
    let [r0, r1, r2, r3] = rows.map(|r| &r[..n]);
    let mut o4 = out.chunks_exact_mut(4);
    let (mut c0, mut c1, mut c2, mut c3) = (
        r0.chunks_exact(4),
        r1.chunks_exact(4),
        r2.chunks_exact(4),
        r3.chunks_exact(4),
    );
    for ((((o, a), b), c), d) in o4
        .by_ref()
        .zip(c0.by_ref())
        .zip(c1.by_ref())
        .zip(c2.by_ref())
        .zip(c3.by_ref())
    {
        // Every load before the store, so that the four entries are independent even if
        // `out` overlapped a row.
        let load = |s: &[f64]| -> [f64; 4] { [s[0], s[1], s[2], s[3]] };
        let (ov, av, bv, cv, dv) = (load(o), load(a), load(b), load(c), load(d));
        let sum: [f64; 4] =
            std::array::from_fn(|l| ov[l] + x0 * av[l] + x1 * bv[l] + x2 * cv[l] + x3 * dv[l]);
        o.copy_from_slice(&sum);
    }
    let rest = o4.into_remainder();
    for ((((o, &a), &b), &c), &d) in rest
        .iter_mut()
        .zip(c0.remainder())
        .zip(c1.remainder())
        .zip(c2.remainder())
        .zip(c3.remainder())
    {
        *o = *o + x0 * a + x1 * b + x2 * c + x3 * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rabiner's urn-and-ball style two-state model.
    fn model() -> DiscreteHmm {
        DiscreteHmm::new(
            vec![0.6, 0.4],
            vec![vec![0.7, 0.3], vec![0.4, 0.6]],
            vec![vec![0.5, 0.4, 0.1], vec![0.1, 0.3, 0.6]],
        )
        .unwrap()
    }

    /// P(O) by summing over every state path.
    fn brute_force(m: &DiscreteHmm, seq: &[usize]) -> f64 {
        let n = m.n_states();
        let mut total = 0.0;
        for code in 0..n.pow(seq.len() as u32) {
            let path: Vec<usize> = (0..seq.len()).map(|t| code / n.pow(t as u32) % n).collect();
            let mut p = m.initial()[path[0]] * m.emission_row(path[0]).unwrap()[seq[0]];
            for t in 1..seq.len() {
                p *= m.transition_row(path[t - 1]).unwrap()[path[t]]
                    * m.emission_row(path[t]).unwrap()[seq[t]];
            }
            total += p;
        }
        total
    }

    /// [`combine_rows`]'s column blocks give the bits of the plain sum, row by row in order
    /// from `+0`, for every width around the blocks' edges (1 to 40 columns, 1 to 9 rows) and
    /// with zeros, negative zeros and subnormals among the entries.
    #[test]
    fn combine_rows_gives_the_bits_of_the_row_by_row_sum() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(40);
        let mut next = move || match rng.random_range(0..11) {
            0 => 0.0,
            1 => -0.0,
            2 => f64::MIN_POSITIVE / 8.0,
            _ => rng.random_range(-0.3..0.7),
        };
        for n in 1..=40 {
            for r in 1..=9 {
                let x: Vec<f64> = (0..r).map(|_| next()).collect();
                let rows: Vec<f64> = (0..r * n).map(|_| next()).collect();
                let mut out = vec![f64::NAN; n];
                combine_rows(&x, &rows, &mut out);
                for j in 0..n {
                    let mut sum = 0.0;
                    for k in 0..r {
                        sum += x[k] * rows[k * n + j];
                    }
                    assert_eq!(
                        out[j].to_bits(),
                        sum.to_bits(),
                        "n {n}, rows {r}, column {j}"
                    );
                }
            }
        }
    }

    /// [`forward_into_pair`] gives each sequence the bits [`forward_into`] gives it alone: α̂,
    /// c and ln P, for sequences of different lengths, at widths around the column groups,
    /// and with either sequence (or both) impossible at some step (then only ln P = -inf is
    /// specified), the other one running on alone after it.
    #[test]
    fn forward_pairs_give_the_bits_of_one_at_a_time() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
        for n in [1, 3, 4, 9, 20, 21, 24, 25, 33] {
            let row = |rng: &mut rand_chacha::ChaCha8Rng, k: usize| -> Vec<f64> {
                let v: Vec<f64> = (0..k).map(|_| rng.random_range(0.01..1.0)).collect();
                let s: f64 = v.iter().sum();
                v.iter().map(|x| x / s).collect()
            };
            // Symbol 2 is impossible in every state: a sequence holding it has P = 0 there.
            let emission = (0..n)
                .map(|_| {
                    let mut r = row(&mut rng, 2);
                    r.push(0.0);
                    r
                })
                .collect();
            let model = DiscreteHmm::new(
                row(&mut rng, n),
                (0..n).map(|_| row(&mut rng, n)).collect(),
                emission,
            )
            .unwrap();
            for (l0, l1, bad0, bad1) in [
                (40, 40, None, None),
                (7, 55, None, None),
                (60, 1, None, None),
                (30, 30, Some(12), None),
                (30, 30, None, Some(0)),
                (25, 40, Some(3), Some(9)),
                (50, 20, None, Some(19)),
            ] {
                let seq = |rng: &mut rand_chacha::ChaCha8Rng, len: usize, bad: Option<usize>| {
                    let mut s: Vec<usize> = (0..len).map(|_| rng.random_range(0..2)).collect();
                    if let Some(t) = bad {
                        s[t] = 2;
                    }
                    s
                };
                let (s0, s1) = (seq(&mut rng, l0, bad0), seq(&mut rng, l1, bad1));
                let alone = |s: &[usize]| {
                    let (mut a, mut c) = (vec![0.0; s.len() * n], vec![0.0; s.len()]);
                    let ll = forward_into(&model, s, &mut a, &mut c);
                    (a, c, ll)
                };
                let ((a0, c0, ll0), (a1, c1, ll1)) = (alone(&s0), alone(&s1));
                let (mut p0, mut p1) = (vec![0.0; l0 * n], vec![0.0; l1 * n]);
                let (mut q0, mut q1) = (vec![0.0; l0], vec![0.0; l1]);
                let lls =
                    forward_into_pair(&model, [&s0, &s1], [&mut p0, &mut p1], [&mut q0, &mut q1]);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let case = format!("n {n}, lengths {l0} {l1}, impossible at {bad0:?} {bad1:?}");
                assert_eq!(
                    [lls[0].to_bits(), lls[1].to_bits()],
                    [ll0.to_bits(), ll1.to_bits()],
                    "{case}"
                );
                assert_eq!(ll0 == f64::NEG_INFINITY, bad0.is_some(), "{case}");
                assert_eq!(ll1 == f64::NEG_INFINITY, bad1.is_some(), "{case}");
                if bad0.is_none() {
                    assert_eq!((bits(&p0), bits(&q0)), (bits(&a0), bits(&c0)), "{case}");
                }
                if bad1.is_none() {
                    assert_eq!((bits(&p1), bits(&q1)), (bits(&a1), bits(&c1)), "{case}");
                }
            }
        }
    }

    #[test]
    fn log_likelihood_equals_the_sum_over_paths() {
        let m = model();
        for seq in [vec![0], vec![2, 1], vec![0, 1, 2, 2, 0, 1]] {
            let ll = m.log_likelihood(&seq).unwrap();
            assert!((ll - brute_force(&m, &seq).ln()).abs() < 1e-12, "{seq:?}");
        }
    }

    #[test]
    fn long_sequences_do_not_underflow() {
        let m = model();
        let seq: Vec<usize> = (0..100_000).map(|t| (t * 7 + t / 3) % 3).collect();
        let ll = m.log_likelihood(&seq).unwrap();
        assert!(ll.is_finite() && ll < -50_000.0, "{ll}");
    }

    #[test]
    fn posteriors_sum_to_one_and_match_the_forward_pass() {
        let m = model();
        let seq = [0, 1, 2, 2, 0];
        let fb = m.forward_backward(&seq).unwrap();
        assert_eq!(fb.len(), 5);
        assert!((fb.log_likelihood() - m.log_likelihood(&seq).unwrap()).abs() < 1e-14);
        let from_c: f64 = fb.scaling().iter().map(|c| c.ln()).sum();
        assert!((from_c - fb.log_likelihood()).abs() < 1e-12);
        for t in 0..5 {
            let g = fb.posterior(t).unwrap();
            assert!((g.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // γ_T(i) = α̂_T(i): at the last step smoothing and filtering agree.
        assert_eq!(fb.posterior(4).unwrap(), fb.alpha(4).unwrap());
        assert!(fb.posterior(5).is_none());
    }

    #[test]
    fn impossible_sequences_have_minus_infinity() {
        let m = DiscreteHmm::new(
            vec![1.0, 0.0],
            vec![vec![0.0, 1.0], vec![0.0, 1.0]],
            vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        )
        .unwrap();
        assert_eq!(m.log_likelihood(&[0, 0]).unwrap(), f64::NEG_INFINITY);
        assert_eq!(m.log_likelihood(&[1]).unwrap(), f64::NEG_INFINITY);
        assert_eq!(m.log_likelihood(&[0, 1, 1]).unwrap(), 0.0);
        assert_eq!(
            m.forward_backward(&[0, 0]),
            Err(HmmError::ZeroLikelihood { sequence: 0 })
        );
    }

    #[test]
    fn bad_sequences_are_errors() {
        let m = model();
        assert_eq!(
            m.log_likelihood(&[]),
            Err(HmmError::EmptySequence { sequence: 0 })
        );
        assert!(matches!(
            m.log_likelihood(&[0, 3]),
            Err(HmmError::SymbolOutOfRange {
                position: 1,
                symbol: 3,
                ..
            })
        ));
        assert!(matches!(
            m.total_log_likelihood(&[vec![0], vec![]]),
            Err(HmmError::EmptySequence { sequence: 1 })
        ));
        assert_eq!(
            m.total_log_likelihood::<Vec<usize>>(&[]),
            Err(HmmError::NoSequences)
        );
        assert!(m.forward_backward(&[9]).is_err());
    }
}
