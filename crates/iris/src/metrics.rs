//! Error rates of a biometric comparison from its genuine and impostor scores (ISO/IEC 19795-1 terms): false
//! match rate (FMR), false non-match rate (FNMR), the equal error rate, FNMR at a fixed FMR, the DET curve, d′.
//! Scores follow s = 1 − 2·HD: higher is more alike, a comparison is accepted when s ≥ t.

/// Mean and sample standard deviation (NaN for no values).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var =
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(2).saturating_sub(1) as f64;
    (m, var.sqrt())
}

/// Error rates as functions of the threshold t (accept when s ≥ t). Genuine comparisons that could not be made
/// count as false non-matches at every threshold.
#[derive(Debug, Clone)]
pub struct Roc {
    genuine: Vec<f64>,
    genuine_failed: usize,
    impostor: Vec<f64>,
}

impl Roc {
    pub fn new(genuine: &[f64], genuine_failed: usize, impostor: &[f64]) -> Self {
        let mut g = genuine.to_vec();
        let mut i = impostor.to_vec();
        g.sort_by(f64::total_cmp);
        i.sort_by(f64::total_cmp);
        Self {
            genuine: g,
            genuine_failed,
            impostor: i,
        }
    }

    /// Fraction of impostor scores ≥ t.
    pub fn fmr(&self, t: f64) -> f64 {
        let below = self.impostor.partition_point(|&s| s < t);
        (self.impostor.len() - below) as f64 / self.impostor.len().max(1) as f64
    }

    /// Fraction of genuine comparisons rejected at t (scores < t, plus failed comparisons).
    pub fn fnmr(&self, t: f64) -> f64 {
        let below = self.genuine.partition_point(|&s| s < t);
        (below + self.genuine_failed) as f64
            / (self.genuine.len() + self.genuine_failed).max(1) as f64
    }

    fn thresholds(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.genuine.iter().chain(&self.impostor).copied().collect();
        t.push(f64::INFINITY);
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    }

    /// Equal error rate and its threshold: where FMR and FNMR cross (the mean of the two at the closest threshold).
    pub fn eer(&self) -> (f64, f64) {
        let mut best = (f64::INFINITY, 0.5, 0.0);
        for t in self.thresholds() {
            let (a, b) = (self.fmr(t), self.fnmr(t));
            if (a - b).abs() < best.0 {
                best = ((a - b).abs(), (a + b) / 2.0, t);
            }
        }
        (best.1, best.2)
    }

    /// The operating point at false-match rate `fmr`: a threshold just above the (⌊fmr·N⌋ + 1)-th highest of the N
    /// impostor scores, so that at most ⌊fmr·N⌋ impostors are accepted (−∞ when all of them may be).
    pub fn threshold_at_fmr(&self, fmr: f64) -> f64 {
        let n = self.impostor.len();
        let allowed = (fmr * n as f64).floor() as usize;
        if allowed >= n {
            return f64::NEG_INFINITY;
        }
        // Scores are fractions of at most a few thousand bits: 1e-9 separates the next distinct score.
        self.impostor[n - 1 - allowed] + 1e-9
    }

    /// FNMR at [`Self::threshold_at_fmr`].
    pub fn fnmr_at_fmr(&self, fmr: f64) -> f64 {
        self.fnmr(self.threshold_at_fmr(fmr))
    }

    /// The DET curve: (FMR, FNMR) at every distinct threshold.
    pub fn det(&self) -> Vec<(f64, f64)> {
        self.thresholds()
            .into_iter()
            .map(|t| (self.fmr(t), self.fnmr(t)))
            .collect()
    }
}

/// d′ = |μ_g − μ_i| / √((σ_g² + σ_i²)/2) (Daugman, "Biometric decision landscapes", 2000).
pub fn d_prime(genuine: &[f64], impostor: &[f64]) -> f64 {
    let (gm, gs) = mean_std(genuine);
    let (im, is) = mean_std(impostor);
    (gm - im).abs() / ((gs * gs + is * is) / 2.0).sqrt().max(1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_at_an_fmr_accepts_at_most_that_share_of_impostors() {
        let imp: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let roc = Roc::new(&[0.5, 0.995], 0, &imp);
        let t = roc.threshold_at_fmr(0.01);
        assert_eq!(imp.iter().filter(|&&s| s >= t).count(), 10);
        assert!((roc.fmr(t) - 0.01).abs() < 1e-12);
        // The genuine 0.995 is above the ten highest impostors' cut (0.990), 0.5 is not.
        assert_eq!(roc.fnmr_at_fmr(0.01), 0.5);
        assert_eq!(roc.fmr(roc.threshold_at_fmr(0.0)), 0.0);
        assert_eq!(roc.threshold_at_fmr(1.0), f64::NEG_INFINITY);
    }

    #[test]
    fn d_prime_of_two_unit_gaussians_four_apart_is_four() {
        // Samples with mean 0 / 4 and sample standard deviation 1.
        let a = [-1.0, 1.0];
        let b = [3.0, 5.0];
        let sd = (2.0f64).sqrt(); // sample SD of {−1, 1}
        assert!((d_prime(&a, &b) - 4.0 / sd).abs() < 1e-12);
    }

    #[test]
    fn separated_scores_have_zero_error_and_overlap_is_measured() {
        let roc = Roc::new(&[0.6, 0.7, 0.8], 0, &[0.0, 0.1, 0.2]);
        assert_eq!(roc.eer().0, 0.0);
        assert_eq!(roc.fnmr_at_fmr(1e-3), 0.0);
        // One genuine below every impostor: FNMR 1/3 until the threshold passes all impostors.
        let roc = Roc::new(&[-0.1, 0.7, 0.8], 0, &[0.0, 0.1, 0.2]);
        assert!((roc.fnmr_at_fmr(1e-3) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(roc.fmr(0.15), 1.0 / 3.0);
        // Failed genuine comparisons count against FNMR at every threshold.
        let roc = Roc::new(&[0.9], 1, &[0.0]);
        assert_eq!(roc.fnmr(-10.0), 0.5);
    }
}
