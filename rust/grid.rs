//! The cell list (spatial hashing) that makes a move cost O(1) in the number of disks.
//!
//! Square cells of one diameter over the box, `ceil(width)` columns and as many rows
//! as the highest disk needs. A disk above the top row is kept in the top row and a
//! query clamps the same way, so the grid is always correct; it is only slower for
//! disks far above the height it was built for (deposition only moves disks down, so
//! it never happens there).

use crate::math::Point;

const CELL: f64 = 1.0;
const ABSENT: u32 = u32::MAX;

/// A dense grid of cells, each holding the indices of the disks whose centres are in it.
#[derive(Clone, Debug)]
pub struct CellGrid {
    ncols: usize,
    nrows: usize,
    cells: Vec<Vec<u32>>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid for a box `width` wide holding `positions` (disk `i` at `positions[i]`).
    pub fn new(width: f64, positions: &[Point]) -> CellGrid {
        let top = positions.iter().map(|p| p.y).fold(1.0, f64::max);
        let mut grid = CellGrid::empty(width, top, positions.len());
        for (i, p) in positions.iter().enumerate() {
            grid.insert(i as u32, p);
        }
        grid
    }

    /// An empty grid for disks `0..n` with centres up to height `top`.
    pub fn empty(width: f64, top: f64, n: usize) -> CellGrid {
        let ncols = ((width / CELL).ceil() as usize).max(1);
        let nrows = (top.max(1.0) / CELL).ceil() as usize + 2;
        CellGrid { ncols, nrows, cells: vec![Vec::new(); ncols * nrows], cell_of: vec![ABSENT; n] }
    }

    fn col(&self, x: f64) -> usize {
        ((x / CELL).floor().max(0.0) as usize).min(self.ncols - 1)
    }

    fn row(&self, y: f64) -> usize {
        ((y / CELL).floor().max(0.0) as usize).min(self.nrows - 1)
    }

    fn cell_index(&self, p: &Point) -> usize {
        self.row(p.y) * self.ncols + self.col(p.x)
    }

    /// Adds disk `i` at `p`.
    pub fn insert(&mut self, i: u32, p: &Point) {
        let c = self.cell_index(p);
        self.cells[c].push(i);
        self.cell_of[i as usize] = c as u32;
    }

    /// Removes disk `i` (a disk that left the box).
    pub fn remove(&mut self, i: u32) {
        let c = self.cell_of[i as usize];
        if c != ABSENT {
            let cell = &mut self.cells[c as usize];
            if let Some(at) = cell.iter().position(|&k| k == i) {
                cell.swap_remove(at);
            }
            self.cell_of[i as usize] = ABSENT;
        }
    }

    /// Records that disk `i` is now at `p`.
    pub fn update(&mut self, i: u32, p: &Point) {
        let c = self.cell_index(p) as u32;
        if c != self.cell_of[i as usize] {
            self.remove(i);
            self.insert(i, p);
        }
    }

    /// Calls `visit` with every disk whose cell meets the rectangle
    /// `[x0, x1] x [y0, y1]` (a superset of the disks with centres in it).
    pub fn for_each_in(&self, x0: f64, x1: f64, y0: f64, y1: f64, mut visit: impl FnMut(u32)) {
        let (c0, c1) = (self.col(x0), self.col(x1));
        let (r0, r1) = (self.row(y0), self.row(y1));
        for r in r0..=r1 {
            let base = r * self.ncols;
            for cell in &self.cells[base + c0..=base + c1] {
                for &k in cell {
                    visit(k);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_neighbours_and_follows_moves() {
        let pts = vec![Point::new(0.5, 0.5), Point::new(3.5, 0.5), Point::new(0.9, 40.0)];
        let mut g = CellGrid::new(5.0, &pts);
        let mut seen = vec![];
        g.for_each_in(0.0, 1.5, 0.0, 1.5, |k| seen.push(k));
        assert_eq!(seen, vec![0]);
        g.update(2, &Point::new(1.2, 1.0));
        let mut seen = vec![];
        g.for_each_in(0.0, 1.5, 0.0, 1.5, |k| seen.push(k));
        seen.sort();
        assert_eq!(seen, vec![0, 2]);
        g.remove(0);
        let mut seen = vec![];
        g.for_each_in(0.0, 1.5, 0.0, 1.5, |k| seen.push(k));
        assert_eq!(seen, vec![2]);
        // Above the top row: clamped, still found.
        g.update(1, &Point::new(3.5, 1e6));
        let mut seen = vec![];
        g.for_each_in(3.0, 4.0, 1e6 - 1.0, 1e6 + 1.0, |k| seen.push(k));
        assert_eq!(seen, vec![1]);
    }
}
