//! The refinement of a fitted network's f32 parameters — every row's scale and every bias —
//! with its levels fixed ([`super::RoundingConfig::refine`]).

use rayon::prelude::*;

use super::{OUTPUTS, SUM_CHUNK, Work};
use deepwarp_fem::progress::Progress;
use deepwarp_runtime::net::MAX_WIDTH;

impl Work {
    /// Lowers J over the parameters the format keeps in f32 — each row's scale s_o (as
    /// log s_o, so it stays positive) and each bias — with the levels fixed: `steps` steps of
    /// full-batch Adam at a rate falling from 1e-3 to 1e-5 (cosine), keeping the best
    /// parameters seen, each rounded to f32 as the file stores it.
    pub(super) fn refine(&mut self, steps: usize, progress: &dyn Progress) {
        let count: usize = self.layers.iter().map(|l| 2 * l.outputs).sum();
        let den: f64 = self.weight.iter().sum();
        if den <= 0.0 || count == 0 {
            return;
        }
        let (mut m, mut v) = (vec![0.0; count], vec![0.0; count]);
        let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-12);
        let mut best = (self.objective(), self.parameters());
        for t in 1..=steps {
            let g = self.gradient();
            let rate = 1e-5
                + 0.5
                    * (1e-3 - 1e-5)
                    * (1.0 + (std::f64::consts::PI * t as f64 / steps as f64).cos());
            let mut p = self.parameters();
            for k in 0..count {
                let gk = g[k] / den;
                m[k] = b1 * m[k] + (1.0 - b1) * gk;
                v[k] = b2 * v[k] + (1.0 - b2) * gk * gk;
                let mh = m[k] / (1.0 - b1.powi(t as i32));
                let vh = v[k] / (1.0 - b2.powi(t as i32));
                p[k] -= rate * mh / (vh.sqrt() + eps);
            }
            self.set_parameters(&p);
            let j = self.objective();
            if j < best.0 {
                best = (j, self.parameters());
            }
            progress.advance(1);
        }
        self.set_parameters(&best.1);
        self.num = self.objective() * den;
    }

    /// Per layer, log s_o for every row, then b_o.
    fn parameters(&self) -> Vec<f64> {
        let mut p = Vec::new();
        for layer in &self.layers {
            p.extend(layer.scales.iter().map(|s| s.ln()));
            p.extend(&layer.b);
        }
        p
    }

    /// Sets [`Self::parameters`], each rounded to the f32 the file stores, and recomputes
    /// every sample.
    fn set_parameters(&mut self, p: &[f64]) {
        let mut at = 0;
        for layer in &mut self.layers {
            let n = layer.outputs;
            for (o, s) in layer.scales.iter_mut().enumerate() {
                let stored = p[at + o].exp() as f32;
                if stored > 0.0 && stored.is_finite() {
                    *s = f64::from(stored);
                }
            }
            for (o, b) in layer.b.iter_mut().enumerate() {
                *b = f64::from(p[at + n + o] as f32);
            }
            at += 2 * n;
            for (k, w) in layer.w.iter_mut().enumerate() {
                *w = layer.scales[k / layer.inputs] * f64::from(layer.q[k]);
            }
        }
        self.refresh(0);
    }

    /// ∂(Σ_i w_i |σ ⊙ (y − y_ref)|²) / ∂[`Self::parameters`], by backpropagation through
    /// each sample's cached record; summed in fixed chunks in order, like [`ordered_sum`].
    fn gradient(&self) -> Vec<f64> {
        let count: usize = self.layers.iter().map(|l| 2 * l.outputs).sum();
        let mut offsets = Vec::new();
        let mut at = 0;
        for layer in &self.layers {
            offsets.push(at);
            at += 2 * layer.outputs;
        }
        let last = self.layers.len() - 1;
        let parts: Vec<Vec<f64>> = (0..self.n.div_ceil(SUM_CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut g = vec![0.0; count];
                for i in c * SUM_CHUNK..self.n.min((c + 1) * SUM_CHUNK) {
                    let rec = &self.state[i * self.stride..][..self.stride];
                    let y = &rec[self.pre_at[last]..][..OUTPUTS];
                    let r = &self.reference[i * OUTPUTS..][..OUTPUTS];
                    let mut dz = [0.0; MAX_WIDTH];
                    for c in 0..OUTPUTS {
                        dz[c] = 2.0 * self.weight[i] * self.output_std2[c] * (y[c] - r[c]);
                    }
                    for (l, layer) in self.layers.iter().enumerate().rev() {
                        let (inp, pre, off) = (self.input_at[l], self.pre_at[l], offsets[l]);
                        for o in 0..layer.outputs {
                            // z_o = b_o + s_o a_o: ∂z/∂log s = z − b, ∂z/∂b = 1.
                            g[off + o] += dz[o] * (rec[pre + o] - layer.b[o]);
                            g[off + layer.outputs + o] += dz[o];
                        }
                        if l == 0 {
                            break;
                        }
                        let mut below = [0.0; MAX_WIDTH];
                        for (j, bj) in below.iter_mut().enumerate().take(layer.inputs) {
                            let back: f64 = (0..layer.outputs)
                                .map(|o| dz[o] * layer.w[o * layer.inputs + j])
                                .sum();
                            let h = rec[inp + j];
                            *bj = back * (1.0 - h * h);
                        }
                        dz = below;
                    }
                }
                g
            })
            .collect();
        let mut g = vec![0.0; count];
        for part in parts {
            g.iter_mut().zip(part).for_each(|(a, b)| *a += b);
        }
        g
    }
}
