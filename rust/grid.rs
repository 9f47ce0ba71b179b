//! The cell list (spatial hashing) that makes a move cost O(1) in the number of disks.
//!
//! Square cells of the largest disk's diameter (one diameter for equal disks, the paper's
//! box), `ceil(width / cell)` columns. A query is a rectangle in lengths, so the cell's
//! size only sets how many disks a query visits, never which contacts it finds. Memory follows the disks, not
//! the box (`docs/reference/limits.md`):
//! - the bottom rows, where the disks of a pile are, are a dense array of cells (one
//!   index computation per cell visited, the fast path every move takes). It covers the
//!   rows up to two above the highest centre the grid is built for, as in a plain dense
//!   grid, but never more than [`DENSE_CELLS_PER_DISK`] cells per disk plus
//!   [`DENSE_CELLS_MIN`];
//! - every cell above the dense rows lives in a hash map keyed by (row, column), made
//!   when a disk enters it and dropped when the last one leaves, so an empty cell up
//!   there costs nothing. A disk far above the pile (a tall drop, a strong tap) or in a
//!   box much wider than its disks costs one map entry, whatever the height or width.
//!
//! Visits go row by row from the bottom and column by column from the left, and within a
//! cell in the order the disks entered it, in both parts; for a scene that fits in the
//! dense rows this is exactly the order of the dense grid it replaces.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::math::Point;

/// The cell of equal disks of diameter 1 (the paper's box).
const CELL: f64 = 1.0;

/// Dense cells allowed per disk (besides [`DENSE_CELLS_MIN`]). Every deposit from a
/// random placement at area fraction 0.35 (2.3 cells per disk) and every tap up to
/// Γ ≈ 2 (an expanded pile takes about 1.1 A cells per disk, A = 1 + Γ², plus the spread
/// of the Monte Carlo loops) stay in the dense rows; at most 192 bytes per disk.
pub const DENSE_CELLS_PER_DISK: usize = 8;
/// Dense cells allowed whatever the number of disks (1.5 MiB of empty cells at most).
pub const DENSE_CELLS_MIN: usize = 1 << 16;

/// Marks a disk that is in no cell (it left the box).
const ABSENT: Cell = Cell { row: u64::MAX, col: u64::MAX };

/// A cell's coordinates: row `floor(y)` (saturating) and column `floor(x)` (clamped to
/// the box). A query clamps the same way, so the grid stays correct for any coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Cell {
    row: u64,
    col: u64,
}

/// The multiply-rotate hash of rustc's `FxHasher`: cell keys are two small integers, so
/// std's DoS-resistant SipHash would only cost time (and its random keys would make the
/// map's layout differ between runs, which nothing here may depend on anyway).
#[derive(Clone, Copy, Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A grid of cells, each holding the indices of the disks whose centres are in it.
#[derive(Clone, Debug)]
pub struct CellGrid {
    /// `1 / cell`: a coordinate's cell is `floor(x * scale)` (exactly `floor(x)` for
    /// cells of one diameter, as before radii: `x * 1.0 == x`).
    scale: f64,
    ncols: u64,
    /// Rows `0..dense_rows` are in `dense`, row-major; the rows above in `sparse`.
    dense_rows: u64,
    dense: Vec<Vec<u32>>,
    sparse: HashMap<Cell, Vec<u32>, BuildHasherDefault<CellHasher>>,
    cell_of: Vec<Cell>,
}

impl CellGrid {
    /// A grid for a box `width` wide holding `positions` (disk `i` at `positions[i]`).
    pub fn new(width: f64, positions: &[Point]) -> CellGrid {
        CellGrid::with_cell(width, positions, CELL)
    }

    /// [`CellGrid::new`] with square cells of side `cell` (the largest disk's diameter:
    /// a disk then meets only disks in its own and the 8 neighbouring cells).
    pub fn with_cell(width: f64, positions: &[Point], cell: f64) -> CellGrid {
        let top = positions.iter().map(|p| p.y).fold(1.0, f64::max);
        let mut grid = CellGrid::empty_with_cell(width, top, positions.len(), cell);
        for (i, p) in positions.iter().enumerate() {
            grid.insert(i as u32, p);
        }
        grid
    }

    /// An empty grid for disks `0..n` with centres up to height `top` (mostly: a disk
    /// anywhere above is kept too, in the sparse rows).
    pub fn empty(width: f64, top: f64, n: usize) -> CellGrid {
        CellGrid::empty_with_cell(width, top, n, CELL)
    }

    /// [`CellGrid::empty`] with square cells of side `cell` (> 0).
    pub fn empty_with_cell(width: f64, top: f64, n: usize, cell: f64) -> CellGrid {
        // `as` saturates: a width beyond u64 (refused long before, `check_width`) would
        // only put the far right in the last column.
        let scale = 1.0 / cell;
        let ncols = ((width * scale).ceil() as u64).max(1);
        let rows_to_top = (top.max(1.0) * scale).ceil() + 2.0;
        let budget = DENSE_CELLS_PER_DISK.saturating_mul(n).saturating_add(DENSE_CELLS_MIN) as u64;
        let dense_rows = (rows_to_top.min((budget / ncols) as f64)) as u64;
        CellGrid {
            scale,
            ncols,
            dense_rows,
            dense: vec![Vec::new(); (dense_rows * ncols) as usize],
            sparse: HashMap::default(),
            cell_of: vec![ABSENT; n],
        }
    }

    // `as u64` truncates towards zero and saturates (0 for negative numbers and NaN), so
    // it equals `floor().max(0.0) as u64` for every input, without the call to `floor`
    // (a software routine on the baseline x86-64 target: 7 % of a discharge's
    // instructions, issue 13).
    #[inline]
    fn col(&self, x: f64) -> u64 {
        ((x * self.scale) as u64).min(self.ncols - 1)
    }

    #[inline]
    fn row(&self, y: f64) -> u64 {
        (y * self.scale) as u64
    }

    fn cell(&self, p: &Point) -> Cell {
        Cell { row: self.row(p.y), col: self.col(p.x) }
    }

    /// The disks of cell `c`, if any cell is there.
    fn cell_mut(&mut self, c: Cell) -> &mut Vec<u32> {
        if c.row < self.dense_rows {
            &mut self.dense[(c.row * self.ncols + c.col) as usize]
        } else {
            self.sparse.entry(c).or_default()
        }
    }

    /// `1 / cell`: a coordinate `v` is in row or column `floor(v * scale())` (1 for
    /// cells of one diameter).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The rows held densely: rows `0..dense_rows()`; the rows above live in a map.
    pub fn dense_rows(&self) -> u64 {
        self.dense_rows
    }

    /// Adds disk `i` at `p`.
    pub fn insert(&mut self, i: u32, p: &Point) {
        let c = self.cell(p);
        self.cell_mut(c).push(i);
        self.cell_of[i as usize] = c;
    }

    /// Removes disk `i` (a disk that left the box).
    pub fn remove(&mut self, i: u32) {
        let c = self.cell_of[i as usize];
        if c == ABSENT {
            return;
        }
        let cell = self.cell_mut(c);
        if let Some(at) = cell.iter().position(|&k| k == i) {
            cell.swap_remove(at);
        }
        let emptied = cell.is_empty();
        // An empty sparse cell is dropped: the map holds only occupied cells.
        if emptied && c.row >= self.dense_rows {
            self.sparse.remove(&c);
        }
        self.cell_of[i as usize] = ABSENT;
    }

    /// Records that disk `i` is now at `p`.
    pub fn update(&mut self, i: u32, p: &Point) {
        let c = self.cell(p);
        if c != self.cell_of[i as usize] {
            self.remove(i);
            self.insert(i, p);
        }
    }

    /// Calls `visit` with every disk whose cell meets the rectangle
    /// `[x0, x1] x [y0, y1]` (a superset of the disks with centres in it).
    #[inline]
    pub fn for_each_in(&self, x0: f64, x1: f64, y0: f64, y1: f64, mut visit: impl FnMut(u32)) {
        let (c0, c1) = (self.col(x0), self.col(x1));
        let (r0, r1) = (self.row(y0), self.row(y1));
        if r0 > r1 || c0 > c1 {
            return;
        }
        if r0 < self.dense_rows {
            for r in r0..=r1.min(self.dense_rows - 1) {
                let base = (r * self.ncols) as usize;
                for cell in &self.dense[base + c0 as usize..=base + c1 as usize] {
                    for &k in cell {
                        visit(k);
                    }
                }
            }
        }
        if r1 >= self.dense_rows && !self.sparse.is_empty() {
            self.visit_sparse(r0.max(self.dense_rows), r1, c0, c1, visit);
        }
    }

    /// The sparse part of [`CellGrid::for_each_in`]: rows `r0..=r1` (all sparse), columns
    /// `c0..=c1`, in the same order as the dense part.
    fn visit_sparse(&self, r0: u64, r1: u64, c0: u64, c1: u64, mut visit: impl FnMut(u32)) {
        let area = (u128::from(r1 - r0) + 1) * (u128::from(c1 - c0) + 1);
        if area <= self.sparse.len() as u128 {
            for row in r0..=r1 {
                for col in c0..=c1 {
                    if let Some(cell) = self.sparse.get(&Cell { row, col }) {
                        cell.iter().for_each(|&k| visit(k));
                    }
                }
            }
        } else {
            // A rectangle with more cells than there are occupied ones (a huge step, or
            // a query reaching far into empty space): go through the occupied cells
            // instead, in the same order, so the cost is bounded by the disks.
            let mut hits = self.sparse.iter().filter(|(c, _)| (r0..=r1).contains(&c.row) && (c0..=c1).contains(&c.col));
            // One occupied cell in reach (a lone disk falling from high up) is the common
            // case here: it needs no ordering, hence no allocation.
            let (Some(first), second) = (hits.next(), hits.next()) else { return };
            let Some(second) = second else {
                first.1.iter().for_each(|&k| visit(k));
                return;
            };
            let mut hit: Vec<(&Cell, &Vec<u32>)> = [first, second].into_iter().chain(hits).collect();
            hit.sort_unstable_by_key(|(c, _)| (c.row, c.col));
            for (_, cell) in hit {
                cell.iter().for_each(|&k| visit(k));
            }
        }
    }

    /// Cells held: the dense ones (empty or not) and the occupied sparse ones.
    pub fn cells_held(&self) -> usize {
        self.dense.len() + self.sparse.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_by_cast_are_the_cells_by_floor() {
        let grid = CellGrid::empty(24.78, 50.0, 10);
        for x in [
            -1e300,
            -3.5,
            -1.0,
            -0.5,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            0.5,
            0.999_999_999_999_999_9,
            1.0,
            24.28,
            24.78,
            25.5,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_eq!(grid.col(x), ((x / CELL).floor().max(0.0) as u64).min(grid.ncols - 1), "col {x}");
            assert_eq!(grid.row(x), (x / CELL).floor().max(0.0) as u64, "row {x}");
        }
    }

    fn seen(g: &CellGrid, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<u32> {
        let mut seen = vec![];
        g.for_each_in(x0, x1, y0, y1, |k| seen.push(k));
        seen
    }

    #[test]
    fn finds_neighbours_and_follows_moves() {
        let pts = vec![Point::new(0.5, 0.5), Point::new(3.5, 0.5), Point::new(0.9, 40.0)];
        let mut g = CellGrid::new(5.0, &pts);
        assert_eq!(seen(&g, 0.0, 1.5, 0.0, 1.5), vec![0]);
        g.update(2, &Point::new(1.2, 1.0));
        let mut s = seen(&g, 0.0, 1.5, 0.0, 1.5);
        s.sort();
        assert_eq!(s, vec![0, 2]);
        g.remove(0);
        assert_eq!(seen(&g, 0.0, 1.5, 0.0, 1.5), vec![2]);
        // Far above the rows the grid was built for: in a sparse cell, still found.
        g.update(1, &Point::new(3.5, 1e6));
        assert_eq!(seen(&g, 3.0, 4.0, 1e6 - 1.0, 1e6 + 1.0), vec![1]);
        assert_eq!(seen(&g, 0.0, 5.0, 1e6 - 3.0, 1e6 - 2.0), Vec::<u32>::new());
    }

    #[test]
    fn memory_follows_the_disks_not_the_box() {
        // One disk a million diameters up, one in a box a million wide: a handful of
        // cells, not millions.
        let budget = |n: usize| DENSE_CELLS_MIN + DENSE_CELLS_PER_DISK * n + n;
        let g = CellGrid::new(10.0, &[Point::new(5.0, 1e6)]);
        assert!(g.cells_held() <= budget(1), "{}", g.cells_held());
        let g = CellGrid::new(1e6, &[Point::new(5.0, 0.5), Point::new(9e5, 3.0)]);
        assert!(g.cells_held() <= budget(2), "{}", g.cells_held());
        // A disk falling through the sparse rows leaves no cell behind.
        let mut g = CellGrid::new(10.0, &[Point::new(5.0, 1e6), Point::new(5.0, 0.5)]);
        let mut y = 1e6;
        while y > 1e6 - 1000.0 {
            y -= 0.3;
            g.update(0, &Point::new(5.0, y));
        }
        assert_eq!(g.sparse.len(), 1);
        g.remove(0);
        assert!(g.sparse.is_empty());
    }

    #[test]
    fn sparse_and_dense_rows_visit_in_the_same_order() {
        // The same disks in a grid that holds them all densely and in one that holds
        // them all sparsely (a wide box with no dense row): the same visits, in order.
        let pts: Vec<Point> =
            (0..200).map(|k| Point::new(0.5 + (k * 7 % 19) as f64 * 0.5, 0.5 + (k * 13 % 31) as f64 * 0.7)).collect();
        let dense = CellGrid::new(10.0, &pts);
        let mut sparse = CellGrid::empty(10.0, 30.0, pts.len());
        sparse.dense_rows = 0;
        sparse.dense.clear();
        for (i, p) in pts.iter().enumerate() {
            sparse.insert(i as u32, p);
        }
        for (x0, x1, y0, y1) in
            [(0.0, 3.0, 0.0, 2.0), (2.5, 7.1, 4.0, 9.9), (-5.0, 50.0, -1.0, 1e9), (4.0, 4.0, 12.2, 12.2)]
        {
            assert_eq!(seen(&dense, x0, x1, y0, y1), seen(&sparse, x0, x1, y0, y1));
        }
    }

    #[test]
    fn huge_rectangles_and_coordinates_cost_only_the_disks() {
        let mut g = CellGrid::new(10.0, &[Point::new(5.0, 0.5), Point::new(5.0, 1e300)]);
        // A rectangle of ~1e300 rows: answered from the two occupied cells.
        let mut s = seen(&g, 0.0, 10.0, 0.0, f64::MAX);
        s.sort();
        assert_eq!(s, vec![0, 1]);
        g.update(1, &Point::new(5.0, 3e19));
        assert_eq!(seen(&g, 0.0, 10.0, 2e19, 4e19), vec![1]);
    }
}
