//! Baum-Welch's E-step for models of at most [`SMALL`] states (the paper's have 7), on rows
//! padded to [`SMALL`] entries, with the same bits as the general form.
//!
//! The general recursions ([`crate::forward_backward`]) loop over slices of run-time length:
//! at 7 states each pass over a row is one group of four entries and three single ones, and
//! each sum over rows one group of four rows and three single ones, so loop control, not
//! arithmetic, is what a step costs. Here every row is an array of [`SMALL`] entries, the
//! model's rows and columns beyond its states are zeros, and each loop has a fixed length the
//! compiler unrolls into whole vector operations.
//!
//! The bits are the general form's because every entry is the same chain of operations: each
//! sum over rows or time steps runs in the same order and grouping (four rows or four time
//! steps a pass, left to right), and the padding only appends terms `0 · x = +0` to sums of
//! non-negative numbers (probabilities and their products), which leaves them unchanged;
//! padded entries stay zero and are never copied out. `baum_welch`'s unit tests compare the two
//! forms on random models of 1 to 8 states.

use crate::log_product::LogProduct;
use crate::model::DiscreteHmm;

/// Largest number of states the padded form handles; the width of its rows.
pub(crate) const SMALL: usize = 8;

type Row = [f64; SMALL];

/// The model's parameters as padded rows, and the E-step's buffers and counts.
#[derive(Debug, Default)]
pub(crate) struct SmallEStep {
    n: usize,
    initial: Row,
    transition: [Row; SMALL],
    transition_t: [Row; SMALL],
    emission_by_symbol: Vec<Row>,
    alpha: Vec<Row>,
    scaling: Vec<f64>,
    w: Vec<Row>,
    counts_initial: Row,
    counts_xi: [Row; SMALL],
    counts_emission: Vec<Row>,
}

/// `out = Σ_r x[r] · rows[r]`, four rows a pass, each entry summed row by row in order:
/// [`crate::forward_backward`]'s `combine_rows` on padded rows.
#[inline(always)]
fn combine(x: &Row, rows: &[Row; SMALL], out: &mut Row) {
    *out = [0.0; SMALL];
    for r in (0..SMALL).step_by(4) {
        let (x0, x1, x2, x3) = (x[r], x[r + 1], x[r + 2], x[r + 3]);
        let (r0, r1, r2, r3) = (&rows[r], &rows[r + 1], &rows[r + 2], &rows[r + 3]);
        for j in 0..SMALL {
            out[j] = out[j] + x0 * r0[j] + x1 * r1[j] + x2 * r2[j] + x3 * r3[j];
        }
    }
}

/// `v / c` where `c > 0` (the general form's `normalise`), returning `c`.
#[inline(always)]
fn normalise(v: &mut Row, c: f64) -> f64 {
    if c > 0.0 {
        let inv = 1.0 / c;
        v.iter_mut().for_each(|x| *x *= inv);
    }
    c
}

impl SmallEStep {
    /// Pads `model`'s parameters (at most [`SMALL`] states) and clears the counts.
    #[inline(always)]
    pub(crate) fn start(&mut self, model: &DiscreteHmm, max_len: usize) {
        let (n, m) = (model.n_states(), model.n_symbols());
        debug_assert!(n <= SMALL);
        self.n = n;
        self.initial = [0.0; SMALL];
        self.initial[..n].copy_from_slice(model.initial());
        self.transition = [[0.0; SMALL]; SMALL];
        self.transition_t = [[0.0; SMALL]; SMALL];
        for i in 0..n {
            self.transition[i][..n].copy_from_slice(&model.transition()[i * n..(i + 1) * n]);
            self.transition_t[i][..n].copy_from_slice(&model.transition_t[i * n..(i + 1) * n]);
        }
        self.emission_by_symbol.clear();
        self.emission_by_symbol.resize(m, [0.0; SMALL]);
        for (k, row) in self.emission_by_symbol.iter_mut().enumerate() {
            row[..n].copy_from_slice(&model.emission_by_symbol[k * n..(k + 1) * n]);
        }
        self.alpha.resize(max_len, [0.0; SMALL]);
        self.w.resize(max_len, [0.0; SMALL]);
        self.scaling.resize(max_len, 0.0);
        self.counts_initial = [0.0; SMALL];
        self.counts_xi = [[0.0; SMALL]; SMALL];
        self.counts_emission.clear();
        self.counts_emission.resize(m, [0.0; SMALL]);
    }

    /// Adds the counts of `seq` (non-empty, in range): the general form's `accumulate`.
    /// Returns ln P(seq), `-inf` if it is impossible (then nothing is added).
    #[inline(always)]
    pub(crate) fn accumulate(&mut self, seq: &[usize]) -> f64 {
        let t_len = seq.len();
        // Forward: α̂_1 = π ∘ b(o_1) / c_1, then α̂_t = (α̂_{t−1} A) ∘ b(o_t) / c_t.
        let mut ll = LogProduct::new();
        {
            let b = &self.emission_by_symbol[seq[0]];
            let a = &mut self.alpha[0];
            let mut c = 0.0;
            for j in 0..SMALL {
                a[j] = self.initial[j] * b[j];
                c += a[j];
            }
            self.scaling[0] = normalise(a, c);
        }
        if self.scaling[0] == 0.0 {
            return f64::NEG_INFINITY;
        }
        ll.push(self.scaling[0]);
        for t in 1..t_len {
            let (done, rest) = self.alpha.split_at_mut(t);
            let cur = &mut rest[0];
            combine(&done[t - 1], &self.transition, cur);
            let b = &self.emission_by_symbol[seq[t]];
            let mut c = 0.0;
            for j in 0..SMALL {
                cur[j] *= b[j];
                c += cur[j];
            }
            self.scaling[t] = normalise(cur, c);
            if self.scaling[t] == 0.0 {
                return f64::NEG_INFINITY;
            }
            ll.push(self.scaling[t]);
        }
        let ll = ll.ln();

        // Backward, adding γ_t = α̂_t ∘ β̂_t to the emission and initial counts.
        let mut beta = [1.0; SMALL];
        let mut beta_prev = [0.0; SMALL];
        for t in (0..t_len).rev() {
            let alpha_t = &self.alpha[t];
            let counts = &mut self.counts_emission[seq[t]];
            for j in 0..SMALL {
                counts[j] += alpha_t[j] * beta[j];
            }
            if t == 0 {
                for j in 0..SMALL {
                    self.counts_initial[j] += alpha_t[j] * beta[j];
                }
                break;
            }
            let b = &self.emission_by_symbol[seq[t]];
            let inv = 1.0 / self.scaling[t];
            let w_t = &mut self.w[t];
            for j in 0..SMALL {
                w_t[j] = b[j] * beta[j] * inv;
            }
            combine(w_t, &self.transition_t, &mut beta_prev);
            std::mem::swap(&mut beta, &mut beta_prev);
        }

        // ξ: xi[i][j] += Σ_{t = T−1 … 1} α̂_{t−1}(i) w_t(j), four time steps a pass from the end.
        for i in 0..self.n {
            let row = &mut self.counts_xi[i];
            let a = |t: usize| self.alpha[t - 1][i];
            let mut t = t_len - 1;
            while t >= 4 {
                let (a0, a1, a2, a3) = (a(t), a(t - 1), a(t - 2), a(t - 3));
                let (w0, w1, w2, w3) = (&self.w[t], &self.w[t - 1], &self.w[t - 2], &self.w[t - 3]);
                for j in 0..SMALL {
                    row[j] = row[j] + a0 * w0[j] + a1 * w1[j] + a2 * w2[j] + a3 * w3[j];
                }
                t -= 4;
            }
            while t >= 1 {
                let (at, wt) = (a(t), &self.w[t]);
                for j in 0..SMALL {
                    row[j] += at * wt[j];
                }
                t -= 1;
            }
        }
        ll
    }

    /// The counts, in the general form's layouts (`initial`: N; `xi`: N × N; emission: M × N).
    pub(crate) fn finish(
        &self,
        n: usize,
        initial: &mut [f64],
        xi: &mut [f64],
        emission: &mut [f64],
    ) {
        initial.copy_from_slice(&self.counts_initial[..n]);
        for i in 0..n {
            xi[i * n..(i + 1) * n].copy_from_slice(&self.counts_xi[i][..n]);
        }
        for (k, row) in self.counts_emission.iter().enumerate() {
            emission[k * n..(k + 1) * n].copy_from_slice(&row[..n]);
        }
    }
}
