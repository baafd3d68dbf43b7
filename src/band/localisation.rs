//! How localised the compaction is, beside the band's angles: whether the compacted elements
//! sit next to one another (a band) or apart (distributed compaction), measured against what a
//! random scatter of as many compacted elements would give on the same lattice
//! (docs/model.md §6, "Localisation").
//!
//! For each compacted element, whether one of its lattice neighbours (the elements it was
//! bonded to at the start, broken or not) compacted too: the share of compacted elements that
//! have such a neighbour is `clustered`. A random scatter of `n` compacted elements among `N`
//! gives element i such a neighbour with probability 1 − (1 − p)^zᵢ, p = (n − 1)/(N − 1), zᵢ
//! its neighbour count: their mean is `clustered_random`. The localisation index is
//! `(clustered − clustered_random) / (1 − clustered_random)`: 1 when every compacted element
//! touches another (a band of any thickness, straight or not), about 0 for a random scatter,
//! negative for compaction spread more evenly than random.

use serde::Serialize;

use crate::model::lattice::Lattice;

#[derive(Debug, Clone, Copy, Serialize, Default, PartialEq)]
pub struct Localisation {
    /// Elements compacted at least once.
    pub compacted: usize,
    /// Share of them in the seed-connected band ([`super::run_band::band_elements`]); the rest
    /// compacted elsewhere (at the walls, or scattered).
    pub band_share: f64,
    /// Share of the compacted elements with a compacted neighbour.
    pub clustered: f64,
    /// The same share expected of a random scatter of as many compacted elements.
    pub clustered_random: f64,
    /// `(clustered − clustered_random) / (1 − clustered_random)`; `None` with fewer than two
    /// compacted elements, or when a random scatter would be clustered as surely (all compacted).
    pub index: Option<f64>,
}

/// The localisation of `compactions` (per element) on `lattice`, `band_elements` of them in
/// the seed-connected band.
pub fn localisation(lattice: &Lattice, compactions: &[u32], band_elements: usize) -> Localisation {
    let n_all = compactions.len();
    let compacted: Vec<bool> = compactions.iter().map(|&c| c > 0).collect();
    let n = compacted.iter().filter(|&&c| c).count();
    let mut degree = vec![0u32; n_all];
    let mut touched = vec![false; n_all];
    for &[a, b] in &lattice.bonds {
        let (a, b) = (a as usize, b as usize);
        degree[a] += 1;
        degree[b] += 1;
        if compacted[a] && compacted[b] {
            touched[a] = true;
            touched[b] = true;
        }
    }
    let share = |k: usize| k as f64 / n.max(1) as f64;
    let clustered = share((0..n_all).filter(|&i| compacted[i] && touched[i]).count());
    let p = n.saturating_sub(1) as f64 / n_all.saturating_sub(1).max(1) as f64;
    let clustered_random = (0..n_all)
        .filter(|&i| compacted[i])
        .map(|i| 1.0 - (1.0 - p).powi(degree[i] as i32))
        .sum::<f64>()
        / n.max(1) as f64;
    let index = (n >= 2 && clustered_random < 1.0)
        .then(|| (clustered - clustered_random) / (1.0 - clustered_random));
    Localisation {
        compacted: n,
        band_share: share(band_elements),
        clustered,
        clustered_random,
        index,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(rows: usize, columns: usize) -> Lattice {
        Lattice::build(rows, columns, 1e-3)
    }

    #[test]
    fn a_one_element_thick_straight_band_is_fully_localised() {
        let lat = lattice(31, 60);
        let mut c = vec![0u32; lat.len()];
        // A full row near the middle, end to end.
        for col in 0..60 {
            c[lat.index(14, col)] = 1;
        }
        let l = localisation(&lat, &c, 60);
        eprintln!("straight band: {l:?}");
        assert_eq!(l.compacted, 60);
        assert_eq!(l.clustered, 1.0);
        // 60 of 1845 elements: a random scatter touches another 17.4 % of the time.
        assert!((l.clustered_random - 0.1744).abs() < 1e-3, "{l:?}");
        assert_eq!(l.index, Some(1.0));
        assert_eq!(l.band_share, 1.0);
    }

    #[test]
    fn a_random_scatter_is_not_localised() {
        let lat = lattice(61, 120);
        // A fixed pseudo-random scatter (splitmix64) at 8 % of the elements.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let c: Vec<u32> = (0..lat.len())
            .map(|_| u32::from(next() % 100 < 8))
            .collect();
        let l = localisation(&lat, &c, 0);
        eprintln!("random scatter: {l:?}");
        // Measured: index 0.0055 (clustered 0.377 against 0.374 expected) over 559 elements.
        let index = l.index.unwrap();
        assert!(index.abs() < 0.055, "{l:?}");
        assert!(l.compacted > 500 && l.band_share == 0.0, "{l:?}");
    }

    #[test]
    fn too_few_or_all_compacted_have_no_index() {
        let lat = lattice(5, 8);
        let mut c = vec![0u32; lat.len()];
        assert_eq!(localisation(&lat, &c, 0).index, None);
        c[3] = 1;
        assert_eq!(localisation(&lat, &c, 0).index, None);
        let all = vec![1u32; lat.len()];
        assert_eq!(localisation(&lat, &all, 0).index, None);
    }
}
