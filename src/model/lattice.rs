//! Hexagonal close packing of one layer, its bonds and named elements (docs/model.md §1, §7).
//!
//! Rows are `d·√3/2` apart; even rows hold `columns` elements from x = R,
//! odd rows `columns − 1` from x = d. Elements are numbered row by row from
//! the bottom left; bonds join every pair that touches, listed in order of
//! their lower element (right neighbour, then upper-left, then upper-right).

/// Geometry of the initial packing, in float64 (the host's exact copy).
#[derive(Debug, Clone)]
pub struct Lattice {
    pub rows: usize,
    pub columns: usize,
    /// Element diameter d (m).
    pub d: f64,
    /// Initial centre of each element (m).
    pub pos: Vec<[f64; 2]>,
    /// `[row, column]` of each element.
    pub row_col: Vec<[u32; 2]>,
    /// Element pairs `[i, j]` with i < j.
    pub bonds: Vec<[u32; 2]>,
    /// Distance between the left and right walls at the start (m).
    pub width: f64,
    /// Distance between the bottom and top walls at the start (m).
    pub height: f64,
}

impl Lattice {
    pub fn build(rows: usize, columns: usize, d: f64) -> Lattice {
        let r = d / 2.0;
        let dy = d * 3f64.sqrt() / 2.0;
        let mut pos = Vec::new();
        let mut row_col = Vec::new();
        for row in 0..rows {
            let (n, x0) = if row.is_multiple_of(2) {
                (columns, r)
            } else {
                (columns - 1, d)
            };
            for col in 0..n {
                pos.push([x0 + col as f64 * d, r + row as f64 * dy]);
                row_col.push([row as u32, col as u32]);
            }
        }
        let mut lat = Lattice {
            rows,
            columns,
            d,
            pos,
            row_col,
            bonds: Vec::new(),
            width: columns as f64 * d,
            height: d + (rows.max(1) - 1) as f64 * dy,
        };
        let mut bonds = Vec::new();
        for i in 0..lat.pos.len() {
            let [row, col] = lat.row_col[i];
            let (row, col) = (row as usize, col as usize);
            if col + 1 < lat.row_len(row) {
                bonds.push([i as u32, (i + 1) as u32]);
            }
            if row + 1 < rows {
                // Upper neighbours: even rows see columns col−1 and col of the
                // odd row above, odd rows see col and col+1 of the even row above.
                let (left, right) = if row.is_multiple_of(2) {
                    (col.checked_sub(1), Some(col))
                } else {
                    (Some(col), Some(col + 1))
                };
                for c in [left, right].into_iter().flatten() {
                    if c < lat.row_len(row + 1) {
                        bonds.push([i as u32, lat.index(row + 1, c) as u32]);
                    }
                }
            }
        }
        lat.bonds = bonds;
        lat
    }

    /// Number of elements in row `row`.
    pub fn row_len(&self, row: usize) -> usize {
        if row.is_multiple_of(2) {
            self.columns
        } else {
            self.columns - 1
        }
    }

    /// Index of the element at `row`, `col`.
    pub fn index(&self, row: usize, col: usize) -> usize {
        (row / 2) * (2 * self.columns - 1) + (row % 2) * self.columns + col
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Gap between each element and each wall at the start (left, right,
    /// bottom, top), computed in float64 so that touching elements get exactly 0.
    pub fn wall_gaps(&self) -> Vec<[f64; 4]> {
        let r = self.d / 2.0;
        self.pos
            .iter()
            .map(|&[x, y]| {
                [
                    (x - r).max(0.0),
                    (self.width - x - r).max(0.0),
                    (y - r).max(0.0),
                    (self.height - y - r).max(0.0),
                ]
                .map(|g| if g < 1e-9 * self.d { 0.0 } else { g })
            })
            .collect()
    }

    /// How many elements touch each wall at the start (left, right, bottom, top): those of
    /// gap 0 in [`Lattice::wall_gaps`].
    pub fn touching_walls(&self) -> [usize; 4] {
        let gaps = self.wall_gaps();
        std::array::from_fn(|w| gaps.iter().filter(|g| g[w] == 0.0).count())
    }

    /// Bonds of each element as a compressed list: `start[i]..start[i+1]`
    /// indexes `entries`, each `bond << 1 | end` where `end` is 1 when the
    /// element is the bond's second element. Bonds appear in increasing
    /// order, the fixed order in which forces are gathered.
    pub fn adjacency(&self) -> (Vec<u32>, Vec<u32>) {
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); self.len()];
        for (b, &[i, j]) in self.bonds.iter().enumerate() {
            lists[i as usize].push((b as u32) << 1);
            lists[j as usize].push(((b as u32) << 1) | 1);
        }
        let mut start = Vec::with_capacity(self.len() + 1);
        let mut entries = Vec::with_capacity(2 * self.bonds.len());
        start.push(0);
        for l in lists {
            entries.extend(l);
            start.push(entries.len() as u32);
        }
        (start, entries)
    }

    /// Index of the vertical strip (of `n` equal strips across the width) holding element `i`.
    pub fn strip(&self, i: usize, n: usize) -> usize {
        ((self.pos[i][0] / self.width * n as f64) as usize).min(n - 1)
    }

    /// The element that is the mirror image of `i` about the vertical centre line.
    pub fn mirror(&self, i: usize) -> usize {
        let [row, col] = self.row_col[i];
        self.index(row as usize, self.row_len(row as usize) - 1 - col as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_large_models_have_the_published_sizes() {
        let small = Lattice::build(13, 48, 1e-3);
        assert_eq!(small.len(), 618);
        assert!((small.width - 0.048).abs() < 1e-12);
        assert!((small.height - 11.392e-3).abs() < 1e-6, "{}", small.height);
        let large = Lattice::build(27, 96, 1e-3);
        assert_eq!(large.len(), 2579);
        assert!((large.height - 23.517e-3).abs() < 1e-6, "{}", large.height);
    }

    #[test]
    fn bonds_join_exactly_the_touching_pairs() {
        let lat = Lattice::build(13, 48, 1e-3);
        // 7 even rows of 47 and 6 odd rows of 46 horizontal bonds, 12 row pairs of 94 diagonals.
        assert_eq!(lat.bonds.len(), 7 * 47 + 6 * 46 + 12 * 94);
        for &[i, j] in &lat.bonds {
            let (a, b) = (lat.pos[i as usize], lat.pos[j as usize]);
            let dist = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            assert!((dist - 1e-3).abs() < 1e-12);
        }
        // Brute force: every touching pair is a bond.
        let mut touching = 0;
        for i in 0..lat.len() {
            for j in i + 1..lat.len() {
                let (a, b) = (lat.pos[i], lat.pos[j]);
                if ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() < 1.0001e-3 {
                    touching += 1;
                }
            }
        }
        assert_eq!(touching, lat.bonds.len());
    }

    #[test]
    fn interior_elements_have_six_bonds() {
        let lat = Lattice::build(13, 48, 1e-3);
        let (start, _) = lat.adjacency();
        let gaps = lat.wall_gaps();
        for i in 0..lat.len() {
            let degree = start[i + 1] - start[i];
            let [row, col] = lat.row_col[i];
            let edge =
                row == 0 || row == 12 || col == 0 || col as usize == lat.row_len(row as usize) - 1;
            if !edge {
                assert_eq!(degree, 6, "element {i}");
            }
            assert!((2..=6).contains(&degree));
            let touches = gaps[i].iter().filter(|&&g| g == 0.0).count();
            assert_eq!(
                touches > 0,
                row == 0 || row == 12 || (row % 2 == 0 && (col == 0 || col == 47))
            );
        }
    }

    #[test]
    fn paper_seeds_sit_on_the_centre_line() {
        let lat = Lattice::build(13, 48, 1e-3);
        let seeds = [[6, 23], [6, 24], [5, 23], [7, 23]].map(|[r, c]| lat.index(r, c));
        let xs: Vec<f64> = seeds.iter().map(|&i| lat.pos[i][0] * 1e3).collect();
        assert!((xs[0] - 23.5).abs() < 1e-9 && (xs[1] - 24.5).abs() < 1e-9);
        assert!((xs[2] - 24.0).abs() < 1e-9 && (xs[3] - 24.0).abs() < 1e-9);
        assert_eq!(lat.mirror(seeds[0]), seeds[1]);
        assert_eq!(lat.mirror(seeds[2]), seeds[2]);
        let large = Lattice::build(27, 96, 1e-3);
        let mid = large.index(13, 47);
        assert!((large.pos[mid][0] - 0.048).abs() < 1e-12);
        assert!((large.pos[mid][1] - large.height / 2.0).abs() < 1e-12);
    }
}

/// The rows of wall elements of reading `wall_stiffness = "wall_elements"`: their placement,
/// static like the lattice (the reading's contact law is [`crate::cpu::wall_elements`]).
pub mod wall_elements {
    /// Spacing of the wall elements along a wall, as a multiple of d (MatDEM's box builder).
    pub const SPACING: f64 = 0.8;

    /// The static geometry of element i against wall w's two nearest wall elements, in float64:
    /// `[δ0, δ1, h0, c0, c1]` with δk the element's offset along the wall from wall element k,
    /// h0 the initial distance from the element's centre to the row's line of centres (measured
    /// inwards), and ck = δk² + h0² − d² (exactly 0 for a touching pair).
    pub fn geometry(
        pos: &[[f64; 2]],
        gaps: &[[f64; 4]],
        size: [f64; 2],
        d: f64,
        exists: [bool; 4],
    ) -> Vec<[[f64; 5]; 4]> {
        let r = d / 2.0;
        let s = SPACING * d;
        let offsets = |w: usize, p: [f64; 2]| -> [f64; 2] {
            // Tangent coordinate: x on the bottom and top walls, y on the side walls.
            let (t, c) = if w >= 2 {
                (p[0], size[0] / 2.0)
            } else {
                (p[1], size[1] / 2.0)
            };
            let m0 = ((t - c) / s).round();
            let d0 = t - (c + m0 * s);
            let d1 = if d0 >= 0.0 { d0 - s } else { d0 + s };
            [d0, d1]
        };
        // The lift of each row beyond its plane: the touching elements nearest to a wall element
        // touch it.
        let lift: [f64; 4] = std::array::from_fn(|w| {
            let nearest = pos
                .iter()
                .zip(gaps)
                .filter(|(_, g)| g[w] == 0.0)
                .map(|(p, _)| offsets(w, *p)[0].abs())
                .fold(f64::INFINITY, f64::min);
            if nearest.is_finite() {
                (d * d - nearest * nearest).sqrt() - r
            } else {
                0.0
            }
        });
        pos.iter()
            .zip(gaps)
            .map(|(&p, g)| {
                std::array::from_fn(|w| {
                    let [d0, d1] = offsets(w, p);
                    let h0 = if exists[w] { r + g[w] + lift[w] } else { 1.0 };
                    let c = |dk: f64| {
                        let v = dk * dk + h0 * h0 - d * d;
                        if v.abs() < 1e-12 * d * d {
                            0.0
                        } else {
                            v
                        }
                    };
                    [d0, d1, h0, c(d0), c(d1)]
                })
            })
            .collect()
    }
}
