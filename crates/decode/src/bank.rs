//! Filter banks: filters that each serve a set of object-distance ranges, the paper's three (Sec. 5.C), and the
//! rule that assigns a distance to the filters serving it.

use wfiris_capture::Detector;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{Camera, PsfEngine};

use crate::filter::{design, DecodingFilter, FilterDesign};

/// The paper's three ranges (Sec. 5.C), inches: near focus, middle, and the two ends.
pub const BANK3_RANGES_IN: [&[(f64, f64)]; 3] = [
    &[(19.5, 23.5)],
    &[(23.5, 26.5)],
    &[(18.0, 19.5), (26.5, 28.0)],
];

/// One range covering every distance: a single filter.
pub const SINGLE_RANGE_IN: [&[(f64, f64)]; 1] = [&[(f64::MIN, f64::MAX)]];

/// Ranges given in inches, one group per filter, in mm.
pub fn ranges_mm(ranges_in: &[&[(f64, f64)]]) -> Vec<Vec<(f64, f64)>> {
    ranges_in
        .iter()
        .map(|group| {
            group
                .iter()
                .map(|&(a, b)| (a * MM_PER_IN, b * MM_PER_IN))
                .collect()
        })
        .collect()
}

/// Distance from `d` to the nearest of `ranges` (0 inside one), mm: a bank's filter serves the distances for which
/// its gap is the smallest.
pub fn gap_mm(ranges: &[(f64, f64)], d: f64) -> f64 {
    ranges
        .iter()
        .map(|&(a, b)| {
            if d < a - 1e-6 {
                a - d
            } else if d > b + 1e-6 {
                d - b
            } else {
                0.0
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The groups that serve distance `d_mm`: those at the smallest gap from it (two at a shared boundary), so that a
/// distance outside every range is served by the nearest (a wider simulation extends the outer filters).
pub fn serving(groups_mm: &[Vec<(f64, f64)>], d_mm: f64) -> Vec<usize> {
    let best = groups_mm
        .iter()
        .map(|g| gap_mm(g, d_mm))
        .fold(f64::INFINITY, f64::min);
    (0..groups_mm.len())
        .filter(|&i| gap_mm(&groups_mm[i], d_mm) <= best + 1e-6)
        .collect()
}

/// The group nearest `d_mm` ([`gap_mm`]; the first of two at a shared boundary): the filter a bank applies there.
pub fn nearest_group(groups_mm: &[Vec<(f64, f64)>], d_mm: f64) -> usize {
    (0..groups_mm.len())
        .min_by(|&a, &b| gap_mm(&groups_mm[a], d_mm).total_cmp(&gap_mm(&groups_mm[b], d_mm)))
        .expect("a bank has filters")
}

/// Filters and the distance ranges they serve.
#[derive(Debug, Clone)]
pub struct FilterBank {
    /// The ranges filter i serves, mm.
    pub ranges_mm: Vec<Vec<(f64, f64)>>,
    pub filters: Vec<DecodingFilter>,
}

impl FilterBank {
    /// One filter per group of `ranges_in`, each designed over the distances of `distances_mm` it serves
    /// ([`serving`]); a group that serves none of them is designed at its first range's middle.
    pub fn from_ranges(
        camera: &Camera,
        engine: &PsfEngine,
        distances_mm: &[f64],
        ranges_in: &[&[(f64, f64)]],
        detector: &Detector,
        cfg: &FilterDesign,
    ) -> wfiris_optics::Result<Self> {
        let groups = ranges_mm(ranges_in);
        let filters = group_distances(&groups, distances_mm)
            .iter()
            .map(|ds| design(camera, engine, ds, detector, cfg))
            .collect::<wfiris_optics::Result<_>>()?;
        Ok(Self {
            ranges_mm: groups,
            filters,
        })
    }

    /// The filter whose ranges contain `distance_mm` (the nearest range otherwise).
    pub fn select(&self, distance_mm: f64) -> &DecodingFilter {
        &self.filters[nearest_group(&self.ranges_mm, distance_mm)]
    }
}

/// For each group, the distances of `distances_mm` it serves (or its first range's middle when it serves none).
pub(crate) fn group_distances(groups: &[Vec<(f64, f64)>], distances_mm: &[f64]) -> Vec<Vec<f64>> {
    (0..groups.len())
        .map(|g| {
            let served: Vec<f64> = distances_mm
                .iter()
                .copied()
                .filter(|&d| serving(groups, d).contains(&g))
                .collect();
            if served.is_empty() {
                vec![groups[g][0].0 * 0.5 + groups[g][0].1 * 0.5]
            } else {
                served
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_distance_is_served_by_the_range_holding_it_or_the_nearest() {
        let g = ranges_mm(&BANK3_RANGES_IN);
        assert_eq!(serving(&g, 21.0 * MM_PER_IN), vec![0]);
        assert_eq!(serving(&g, 25.0 * MM_PER_IN), vec![1]);
        assert_eq!(serving(&g, 18.5 * MM_PER_IN), vec![2]);
        // 23.5 in is the boundary of the first two ranges: both serve it.
        assert_eq!(serving(&g, 23.5 * MM_PER_IN), vec![0, 1]);
        // Beyond the bank's ends the "ends" filter is the nearest.
        assert_eq!(serving(&g, 35.0 * MM_PER_IN), vec![2]);
        assert_eq!(serving(&g, 12.0 * MM_PER_IN), vec![2]);
        let d: Vec<f64> = [18.0, 21.0, 25.0, 30.0]
            .iter()
            .map(|d| d * MM_PER_IN)
            .collect();
        let by_group = group_distances(&g, &d);
        assert_eq!(by_group[0], vec![d[1]]);
        assert_eq!(by_group[2], vec![d[0], d[3]]);
    }
}
