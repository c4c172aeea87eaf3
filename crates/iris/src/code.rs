//! Binary iris codes and their comparison: masked fractional Hamming distance with rotation compensation, and the
//! paper's normalised XNOR score s = 1 − 2·HD.

use serde::{Deserialize, Serialize};

use crate::error::{IrisError, Result};

/// An iris code: `rows` × `cols` cells of `bits_per_cell` bits, each row stored as whole u64 words so that a
/// rotation of the eye (a shift of columns) is a rotation of each row's bits. `mask` has a 1 for every valid bit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IrisCode {
    rows: usize,
    cols: usize,
    bits_per_cell: usize,
    words_per_row: usize,
    code: Vec<u64>,
    mask: Vec<u64>,
}

impl IrisCode {
    /// An all-zero, all-masked code.
    pub fn new(rows: usize, cols: usize, bits_per_cell: usize) -> Self {
        let bits = cols * bits_per_cell;
        let words_per_row = bits.div_ceil(64);
        Self {
            rows,
            cols,
            bits_per_cell,
            words_per_row,
            code: vec![0; rows * words_per_row],
            mask: vec![0; rows * words_per_row],
        }
    }

    pub(crate) fn from_words(
        rows: usize,
        cols: usize,
        bits_per_cell: usize,
        code: Vec<u64>,
        mask: Vec<u64>,
    ) -> Result<Self> {
        let c = Self::new(rows, cols, bits_per_cell);
        if code.len() != c.code.len() || mask.len() != c.mask.len() {
            return Err(IrisError::Template(format!(
                "{} code and {} mask words for a {rows}×{cols}×{bits_per_cell} code",
                code.len(),
                mask.len()
            )));
        }
        Ok(Self { code, mask, ..c })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn bits_per_cell(&self) -> usize {
        self.bits_per_cell
    }

    /// Total number of bits (rows × cols × bits per cell).
    pub fn len_bits(&self) -> usize {
        self.rows * self.cols * self.bits_per_cell
    }

    pub fn code_words(&self) -> &[u64] {
        &self.code
    }

    pub fn mask_words(&self) -> &[u64] {
        &self.mask
    }

    #[inline]
    fn index(&self, row: usize, col: usize, bit: usize) -> (usize, u64) {
        let b = col * self.bits_per_cell + bit;
        (row * self.words_per_row + b / 64, 1u64 << (b % 64))
    }

    /// Sets one bit and whether it is valid.
    pub fn set(&mut self, row: usize, col: usize, bit: usize, value: bool, valid: bool) {
        let (w, m) = self.index(row, col, bit);
        if value {
            self.code[w] |= m;
        } else {
            self.code[w] &= !m;
        }
        if valid {
            self.mask[w] |= m;
        } else {
            self.mask[w] &= !m;
        }
    }

    pub fn get(&self, row: usize, col: usize, bit: usize) -> (bool, bool) {
        let (w, m) = self.index(row, col, bit);
        (self.code[w] & m != 0, self.mask[w] & m != 0)
    }

    /// Number of valid bits.
    pub fn valid_bits(&self) -> u32 {
        self.mask.iter().map(|w| w.count_ones()).sum()
    }

    /// The code of the same eye rotated by `shift` columns (cell c moves to c + shift, circularly).
    pub fn rotated(&self, shift: isize) -> IrisCode {
        let cols = self.cols as isize;
        let s = shift.rem_euclid(cols) as usize;
        if s == 0 {
            return self.clone();
        }
        let mut out = IrisCode::new(self.rows, self.cols, self.bits_per_cell);
        for row in 0..self.rows {
            for col in 0..self.cols {
                for bit in 0..self.bits_per_cell {
                    let (v, m) = self.get(row, col, bit);
                    out.set(row, (col + s) % self.cols, bit, v, m);
                }
            }
        }
        out
    }

    fn check_comparable(&self, other: &IrisCode) -> Result<()> {
        if (self.rows, self.cols, self.bits_per_cell)
            != (other.rows, other.cols, other.bits_per_cell)
        {
            return Err(IrisError::Incompatible(format!(
                "{}×{}×{} vs {}×{}×{}",
                self.rows,
                self.cols,
                self.bits_per_cell,
                other.rows,
                other.cols,
                other.bits_per_cell
            )));
        }
        Ok(())
    }
}

/// The raw counts of one comparison: differing valid bits and valid bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BitCounts {
    pub differing: u32,
    pub compared: u32,
}

/// Counts differing and commonly valid bits of two codes of the same layout (bit-parallel: XOR, AND, popcount).
#[inline]
pub fn compare_words(a: &[u64], am: &[u64], b: &[u64], bm: &[u64]) -> BitCounts {
    let (mut differing, mut compared) = (0u32, 0u32);
    for (((&a, &am), &b), &bm) in a.iter().zip(am).zip(b).zip(bm) {
        let m = am & bm;
        differing += ((a ^ b) & m).count_ones();
        compared += m.count_ones();
    }
    BitCounts {
        differing,
        compared,
    }
}

/// Matching settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MatchConfig {
    /// Rotations tried: −max_shift..=max_shift columns of the code.
    pub max_shift: usize,
    /// Accept when s = 1 − 2·HD ≥ threshold (the paper's 0.3).
    pub threshold: f64,
    /// Daugman's score normalisation for the number of bits compared: HD_n = ½ − (½ − HD)·√(n / reference_bits).
    pub normalise_bits: bool,
    pub reference_bits: f64,
    /// Refuse a comparison with fewer commonly valid bits than this (HD = 0.5, s = 0).
    pub min_compared_bits: u32,
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self {
            max_shift: 8,
            threshold: 0.3,
            normalise_bits: false,
            reference_bits: 911.0,
            min_compared_bits: 128,
        }
    }
}

/// The result of comparing a probe with one reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MatchScore {
    /// Fractional Hamming distance at the best rotation (normalised if asked).
    pub hamming_distance: f64,
    /// s = 1 − 2·HD.
    pub score: f64,
    /// The rotation, in code columns, that gave it.
    pub shift: isize,
    pub compared_bits: u32,
}

impl MatchScore {
    pub fn accepted(&self, cfg: &MatchConfig) -> bool {
        self.score >= cfg.threshold
    }
}

/// A probe prepared for many comparisons: its rotations computed once.
#[derive(Debug, Clone)]
pub struct Probe {
    shifts: Vec<(isize, IrisCode)>,
}

impl Probe {
    pub fn new(code: &IrisCode, max_shift: usize) -> Self {
        let m = max_shift.min(code.cols() / 2) as isize;
        // Zero first, so that ties go to the unrotated code.
        let mut shifts = vec![(0, code.clone())];
        for s in 1..=m {
            shifts.push((s, code.rotated(s)));
            shifts.push((-s, code.rotated(-s)));
        }
        Self { shifts }
    }

    /// Compares with `reference` at every rotation and keeps the best.
    pub fn compare(&self, reference: &IrisCode, cfg: &MatchConfig) -> Result<MatchScore> {
        let first = &self.shifts[0].1;
        first.check_comparable(reference)?;
        let mut best: Option<MatchScore> = None;
        for (shift, code) in &self.shifts {
            let c = compare_words(&code.code, &code.mask, &reference.code, &reference.mask);
            let hd = if c.compared < cfg.min_compared_bits {
                0.5
            } else {
                let raw = c.differing as f64 / c.compared as f64;
                if cfg.normalise_bits {
                    // A distance stays a distance: in [0, 1], so that a score stays in [−1, 1].
                    (0.5 - (0.5 - raw) * (c.compared as f64 / cfg.reference_bits).sqrt())
                        .clamp(0.0, 1.0)
                } else {
                    raw
                }
            };
            if best.is_none_or(|b| hd < b.hamming_distance) {
                best = Some(MatchScore {
                    hamming_distance: hd,
                    score: 1.0 - 2.0 * hd,
                    shift: *shift,
                    compared_bits: c.compared,
                });
            }
        }
        Ok(best.expect("a probe has at least the unrotated code"))
    }
}

/// Compares two codes with rotation compensation.
pub fn compare(probe: &IrisCode, reference: &IrisCode, cfg: &MatchConfig) -> Result<MatchScore> {
    Probe::new(probe, cfg.max_shift).compare(reference, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pseudo_random_code(seed: u64, rows: usize, cols: usize) -> IrisCode {
        let mut c = IrisCode::new(rows, cols, 2);
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        for r in 0..rows {
            for col in 0..cols {
                for b in 0..2 {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    c.set(r, col, b, x & 1 == 1, true);
                }
            }
        }
        c
    }

    #[test]
    fn identical_codes_score_one_and_independent_ones_about_zero() {
        let cfg = MatchConfig::default();
        let a = pseudo_random_code(1, 8, 128);
        let s = compare(&a, &a, &cfg).unwrap();
        assert_eq!(s.hamming_distance, 0.0);
        assert_eq!(s.score, 1.0);
        let b = pseudo_random_code(2, 8, 128);
        let s = compare(
            &a,
            &b,
            &MatchConfig {
                max_shift: 0,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert!((s.hamming_distance - 0.5).abs() < 0.05, "{s:?}");
        assert!(!s.accepted(&cfg));
    }

    #[test]
    fn rotation_is_found_and_undone() {
        let a = pseudo_random_code(3, 8, 128);
        let cfg = MatchConfig::default();
        for shift in [-5isize, 1, 7] {
            let s = compare(&a.rotated(shift), &a, &cfg).unwrap();
            assert_eq!(s.hamming_distance, 0.0);
            assert_eq!(s.shift, -shift);
        }
        assert_eq!(a.rotated(128), a);
        assert_eq!(a.rotated(3).rotated(-3), a);
    }

    #[test]
    fn masked_bits_do_not_count() {
        let a = pseudo_random_code(4, 4, 64);
        let mut b = a.clone();
        for col in 0..32 {
            b.set(0, col, 0, !a.get(0, col, 0).0, false);
        }
        let s = compare(
            &a,
            &b,
            &MatchConfig {
                max_shift: 0,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(s.hamming_distance, 0.0);
        assert_eq!(s.compared_bits, a.len_bits() as u32 - 32);
    }

    #[test]
    fn incompatible_codes_are_an_error() {
        let a = pseudo_random_code(5, 8, 128);
        let b = pseudo_random_code(5, 8, 64);
        assert!(matches!(
            compare(&a, &b, &MatchConfig::default()),
            Err(IrisError::Incompatible(_))
        ));
    }
}
