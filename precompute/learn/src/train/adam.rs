//! Adam (Kingma & Ba 2015), the optimiser the paper trains with (§5):
//!
//! ```text
//! m ← β1 m + (1 − β1) g,   v ← β2 v + (1 − β2) g²
//! θ ← θ − lr · m̂ / (√v̂ + ε),   m̂ = m / (1 − β1ᵗ),  v̂ = v / (1 − β2ᵗ)
//! ```

use super::mlp::{Grads, Mlp};

/// Adam's hyper-parameters and moment estimates.
#[derive(Clone, Debug)]
pub struct Adam {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay β1.
    pub beta1: f64,
    /// Second-moment decay β2.
    pub beta2: f64,
    /// ε in the denominator.
    pub eps: f64,
    m: Grads,
    v: Grads,
    t: i32,
}

impl Adam {
    /// Zero moments shaped like `mlp`.
    pub fn new(mlp: &Mlp, lr: f64, beta1: f64, beta2: f64, eps: f64) -> Self {
        Self {
            lr,
            beta1,
            beta2,
            eps,
            m: Grads::zeros_like(mlp),
            v: Grads::zeros_like(mlp),
            t: 0,
        }
    }

    /// One update of `mlp` with gradient `g`.
    pub fn step(&mut self, mlp: &mut Mlp, g: &Grads) {
        self.t = self.t.saturating_add(1);
        let c1 = 1.0 - self.beta1.powi(self.t);
        let c2 = 1.0 - self.beta2.powi(self.t);
        let (b1, b2, lr, eps) = (self.beta1, self.beta2, self.lr, self.eps);
        let update = |p: &mut [f64], g: &[f64], m: &mut [f64], v: &mut [f64]| {
            for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *p -= lr * (*m / c1) / ((*v / c2).sqrt() + eps);
            }
        };
        for (((layer, (gw, gb)), (mw, mb)), (vw, vb)) in mlp
            .layers
            .iter_mut()
            .zip(&g.layers)
            .zip(&mut self.m.layers)
            .zip(&mut self.v.layers)
        {
            update(&mut layer.w, gw, mw, vw);
            update(&mut layer.b, gb, mb, vb);
        }
    }
}
