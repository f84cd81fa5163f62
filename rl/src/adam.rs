//! Adam over one flat parameter buffer: one vectorised loop per step instead of one set of
//! tensor ops per parameter tensor. Same arithmetic as burn's `Adam` (β₁ 0.9, β₂ 0.999, the
//! bias corrections folded into the step and ε scaled by `√(1 − β₂ᵗ)`), in the same `f32`
//! operation order, so it takes the same steps (checked against burn in the tests).

use crate::fused::multiversion;

const BETA_1: f32 = 0.9;
const BETA_2: f32 = 0.999;

/// Adam's moments for every parameter of one network.
#[derive(Debug, Clone)]
pub struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    time: i32,
    epsilon: f32,
}

multiversion!(
    fn adam_loop(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], k: &[f32; 3]) {
        let [combined, eps, lr] = *k;
        for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            *m = *m * BETA_1 + g * (1.0 - BETA_1);
            *v = *v * BETA_2 + g * g * (1.0 - BETA_2);
            let step = *m * combined / (v.sqrt() + eps);
            *p -= step * lr;
        }
    }
);

impl Adam {
    /// Zero moments for `n` parameters.
    pub fn new(n: usize, epsilon: f64) -> Self {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            time: 0,
            epsilon: epsilon as f32,
        }
    }

    /// Steps taken.
    pub fn steps(&self) -> i32 {
        self.time
    }

    /// Parameters it was made for.
    pub fn len(&self) -> usize {
        self.m.len()
    }

    /// Whether it was made for no parameters.
    pub fn is_empty(&self) -> bool {
        self.m.is_empty()
    }

    /// One step `params -= lr·m̂/(√v̂ + ε)` with gradient `grads`.
    ///
    /// # Panics
    /// If `params` or `grads` is not as long as the buffer the optimiser was made for.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32], lr: f64) {
        assert!(params.len() == self.m.len() && grads.len() == self.m.len());
        self.time += 1;
        let bc2 = (1.0 - BETA_2.powi(self.time)).sqrt();
        let combined = bc2 / (1.0 - BETA_1.powi(self.time));
        let k = [combined, self.epsilon * bc2, lr as f32];
        adam_loop(params, grads, &mut self.m, &mut self.v, &k);
    }
}
