//! Running statistics: observation normalisation (per feature mean/std) and reward scaling by
//! the running std of the discounted return (cleanrl's `NormalizeObservation` /
//! `NormalizeReward`). Both are part of a policy's checkpoint.

/// Per-feature running mean and variance (Chan et al.'s parallel update, in f64).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunningMeanStd {
    /// Mean of each feature.
    pub mean: Vec<f64>,
    /// Population variance of each feature.
    pub var: Vec<f64>,
    /// Number of samples seen (starts at a tiny positive value, as in cleanrl).
    pub count: f64,
    /// Lower bound on each feature's scale (empty: none). Design features of the graph
    /// policy get physical scales here, so that a small change of a limb is not many standard
    /// deviations of a statistic pooled over one robot's nearly identical limbs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub floor: Vec<f64>,
}

/// Added to the variance before taking the square root.
const VAR_EPS: f64 = 1e-8;

/// A feature whose variance stayed below this never varied in training (a structural feature
/// such as an unused depth slot). It is only centred, not scaled: dividing by its ~0 std would
/// turn any other value on another robot into ±clip, while the weights never saw it move.
pub const CONSTANT_VAR: f64 = 1e-6;

impl RunningMeanStd {
    /// Statistics for `dim` features: mean 0, variance 1, (almost) no samples.
    pub fn new(dim: usize) -> Self {
        RunningMeanStd {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
            floor: Vec::new(),
        }
    }

    /// The same statistics with a lower bound on each feature's scale (`floor.len()` must be
    /// the number of features, or 0 for none).
    pub fn with_floor(mut self, floor: Vec<f64>) -> Self {
        if floor.len() == self.dim() {
            self.floor = floor;
        }
        self
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Adds a batch of samples given row-major (`rows × dim`).
    pub fn update(&mut self, rows: &[f32]) {
        let dim = self.dim();
        if dim == 0 || rows.is_empty() {
            return;
        }
        let n = rows.len() / dim;
        let mut bmean = vec![0.0f64; dim];
        for row in rows.chunks_exact(dim) {
            for (m, &x) in bmean.iter_mut().zip(row) {
                *m += x as f64;
            }
        }
        bmean.iter_mut().for_each(|m| *m /= n as f64);
        let mut bvar = vec![0.0f64; dim];
        for row in rows.chunks_exact(dim) {
            for ((v, &x), m) in bvar.iter_mut().zip(row).zip(&bmean) {
                let d = x as f64 - m;
                *v += d * d;
            }
        }
        bvar.iter_mut().for_each(|v| *v /= n as f64);
        self.merge(&bmean, &bvar, n as f64);
    }

    /// Adds a batch summarised by its mean, population variance and count.
    pub fn merge(&mut self, bmean: &[f64], bvar: &[f64], bcount: f64) {
        let total = self.count + bcount;
        for i in 0..self.dim() {
            let delta = bmean[i] - self.mean[i];
            let m_a = self.var[i] * self.count;
            let m_b = bvar[i] * bcount;
            let m2 = m_a + m_b + delta * delta * self.count * bcount / total;
            self.mean[i] += delta * bcount / total;
            self.var[i] = m2 / total;
        }
        self.count = total;
    }

    /// Normalises `x` (any multiple of `dim` long) in place: `(x − mean)/std`, clipped to ±`clip`.
    pub fn normalize(&self, x: &mut [f32], clip: f64) {
        let dim = self.dim();
        if dim == 0 {
            return;
        }
        let inv: Vec<f64> = self
            .var
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let floor = self.floor.get(i).copied().unwrap_or(0.0);
                if floor > 0.0 {
                    1.0 / (v + VAR_EPS).sqrt().max(floor)
                } else if v < CONSTANT_VAR {
                    1.0
                } else {
                    1.0 / (v + VAR_EPS).sqrt()
                }
            })
            .collect();
        for row in x.chunks_exact_mut(dim) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&inv) {
                *v = ((*v as f64 - m) * s).clamp(-clip, clip) as f32;
            }
        }
    }
}

/// Scales rewards by the running std of each environment's discounted return.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardScaler {
    /// Statistics of the discounted return (one feature).
    pub stats: RunningMeanStd,
    /// Discount used for the return (the PPO γ).
    pub gamma: f64,
    /// Running discounted return of each environment (not saved: per-run state).
    #[serde(skip)]
    returns: Vec<f64>,
}

impl RewardScaler {
    /// A scaler with no statistics yet.
    pub fn new(gamma: f64) -> Self {
        RewardScaler {
            stats: RunningMeanStd::new(1),
            gamma,
            returns: Vec::new(),
        }
    }

    /// Feeds one step of raw rewards (one per environment) and the done flags of that step,
    /// then returns the scaled, clipped rewards.
    pub fn scale(&mut self, rewards: &[f64], dones: &[bool], clip: f64) -> Vec<f64> {
        if self.returns.len() != rewards.len() {
            self.returns = vec![0.0; rewards.len()];
        }
        for (ret, &r) in self.returns.iter_mut().zip(rewards) {
            *ret = *ret * self.gamma + r;
        }
        let batch: Vec<f32> = self.returns.iter().map(|&r| r as f32).collect();
        self.stats.update(&batch);
        for (ret, &d) in self.returns.iter_mut().zip(dones) {
            if d {
                *ret = 0.0;
            }
        }
        let std = (self.stats.var[0] + VAR_EPS).sqrt();
        rewards
            .iter()
            .map(|r| (r / std).clamp(-clip, clip))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_match_the_direct_statistics() {
        let data: Vec<f32> = (0..200)
            .map(|i| ((i * 37) % 101) as f32 * 0.1 - 3.0)
            .collect();
        let mut rms = RunningMeanStd::new(2);
        for chunk in data.chunks(14) {
            rms.update(chunk);
        }
        for f in 0..2 {
            let col: Vec<f64> = data.iter().skip(f).step_by(2).map(|&x| x as f64).collect();
            let n = col.len() as f64;
            let mean = col.iter().sum::<f64>() / n;
            let var = col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
            assert!(
                (rms.mean[f] - mean).abs() < 1e-4,
                "{} vs {mean}",
                rms.mean[f]
            );
            assert!((rms.var[f] - var).abs() < 1e-3, "{} vs {var}", rms.var[f]);
        }
    }

    #[test]
    fn features_constant_in_training_are_only_centred() {
        let mut rms = RunningMeanStd::new(2);
        // Feature 0 varies, feature 1 is always 0 (e.g. an unused depth slot). 400 rows, so the
        // prior (variance 1 with weight 1e-4) has faded below CONSTANT_VAR.
        let rows: Vec<f32> = (0..400)
            .flat_map(|i| [[1.0f32, -1.0, 3.0, -3.0][i % 4], 0.0])
            .collect();
        rms.update(&rows);
        let mut x = [1.0f32, 1.0];
        rms.normalize(&mut x, 10.0);
        assert!((x[0] - 1.0 / 5f32.sqrt()).abs() < 1e-3, "{}", x[0]);
        assert!(
            (x[1] - 1.0).abs() < 1e-3,
            "unseen value passes through centred: {}",
            x[1]
        );
    }

    #[test]
    fn normalize_clips() {
        let mut rms = RunningMeanStd::new(1);
        rms.update(&[1.0, -1.0, 1.0, -1.0]);
        let mut x = [100.0f32, 0.5];
        rms.normalize(&mut x, 5.0);
        assert_eq!(x[0], 5.0);
        assert!((x[1] - 0.5).abs() < 1e-3);
    }
}
