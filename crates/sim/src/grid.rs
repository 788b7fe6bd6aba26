//! Uniform spatial grid (counting sort), used for agent neighbours and obstacle geometry.

use crate::geom::V2;

/// Points binned into square cells of side `cell`; a query visits the 3 x 3 cells around a point,
/// so it finds every item within `cell` of it (and some farther ones, which callers filter).
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    x0: f64,
    y0: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    /// `start[c]..start[c + 1]` indexes `items` for cell `c`.
    start: Vec<u32>,
    items: Vec<u32>,
}

/// `floor(x)` as an integer for finite `x` within i64's range, without the libm call that
/// `f64::floor` is on baseline x86-64 (no SSE4.1).
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from((t as f64) > x)
}

/// At most this many cells per item (plus a constant); sparse scenes get larger cells instead.
const CELLS_PER_ITEM: usize = 4;

impl Grid {
    /// Bin `ids` (indices into `pts`) with cells of at least `cell` metres.
    pub(crate) fn build(pts: &[V2], ids: &[u32], cell: f64) -> Grid {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &i in ids {
            let p = pts[i as usize];
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        if ids.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let mut cell = cell;
        let max_cells = ids.len() * CELLS_PER_ITEM + 1024;
        let (mut nx, mut ny);
        loop {
            nx = ((x1 - x0) / cell).floor() as usize + 1;
            ny = ((y1 - y0) / cell).floor() as usize + 1;
            if nx.saturating_mul(ny) <= max_cells {
                break;
            }
            cell *= 2.0;
        }
        let inv = 1.0 / cell;
        let mut count = vec![0u32; nx * ny + 1];
        let cell_of = |p: V2| -> usize {
            let cx = (((p[0] - x0) * inv) as usize).min(nx - 1);
            let cy = (((p[1] - y0) * inv) as usize).min(ny - 1);
            cy * nx + cx
        };
        let cells: Vec<u32> = ids
            .iter()
            .map(|&i| cell_of(pts[i as usize]) as u32)
            .collect();
        for &c in &cells {
            count[c as usize + 1] += 1;
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let start = count.clone();
        let mut fill = count;
        let mut items = vec![0u32; ids.len()];
        for (k, &i) in ids.iter().enumerate() {
            let c = cells[k] as usize;
            items[fill[c] as usize] = i;
            fill[c] += 1;
        }
        Grid {
            x0,
            y0,
            inv,
            nx,
            ny,
            start,
            items,
        }
    }

    /// The binned items, cell by cell.
    pub(crate) fn items(&self) -> &[u32] {
        &self.items
    }

    /// Index ranges into [`Grid::items`] covering every cell that meets the disc of radius
    /// `reach` around `p` (one range per row of cells, each cut to the disc's chord over that
    /// row). With cells a fraction of `reach` this visits far fewer items than the 3 x 3 cells
    /// around `p` with cells of `reach`.
    #[inline]
    pub(crate) fn disc_row_ranges(
        &self,
        p: V2,
        reach: f64,
    ) -> impl Iterator<Item = (usize, usize)> + '_ {
        let ok = p[0].is_finite() && p[1].is_finite() && reach.is_finite();
        let cell = 1.0 / self.inv;
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let row_of = |y: f64| floor_i64((y - self.y0) * self.inv);
        let (ya, yb) = if ok {
            (
                row_of(p[1] - reach).max(0),
                row_of(p[1] + reach).min(ny - 1),
            )
        } else {
            (0, -1)
        };
        (ya..=yb).filter_map(move |y| {
            // distance from p to the row's band of y values
            let (lo, hi) = (self.y0 + y as f64 * cell, self.y0 + (y + 1) as f64 * cell);
            let gap = (lo - p[1]).max(p[1] - hi).max(0.0);
            let half = (reach * reach - gap * gap).max(0.0).sqrt();
            let xa = floor_i64((p[0] - half - self.x0) * self.inv).max(0);
            let xb = floor_i64((p[0] + half - self.x0) * self.inv).min(nx - 1);
            (xa <= xb).then(|| {
                let row = y * nx;
                (
                    self.start[(row + xa) as usize] as usize,
                    self.start[(row + xb) as usize + 1] as usize,
                )
            })
        })
    }

    /// Call `f` with every item in the 3 x 3 cells around `p`.
    #[inline]
    pub(crate) fn for_each_near(&self, p: V2, mut f: impl FnMut(u32)) {
        let fx = ((p[0] - self.x0) * self.inv).floor();
        let fy = ((p[1] - self.y0) * self.inv).floor();
        if !(fx.is_finite() && fy.is_finite()) {
            return;
        }
        let (cx, cy) = (fx as i64, fy as i64);
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        for y in (cy - 1).max(0)..=(cy + 1).min(ny - 1) {
            let row = y * nx;
            let xa = (cx - 1).max(0);
            let xb = (cx + 1).min(nx - 1);
            if xa > xb {
                continue;
            }
            let a = self.start[(row + xa) as usize] as usize;
            let b = self.start[(row + xb) as usize + 1] as usize;
            for &it in &self.items[a..b] {
                f(it);
            }
        }
    }
}

/// Segments binned into cells by their bounding box grown by `reach`; a point query returns every
/// segment within `reach` of the point (possibly more, possibly duplicates-free).
#[derive(Debug, Clone)]
pub(crate) struct SegmentIndex {
    x0: f64,
    y0: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl SegmentIndex {
    pub(crate) fn build(segs: &[[f64; 4]], reach: f64) -> SegmentIndex {
        let bbox = |s: &[f64; 4]| {
            [
                s[0].min(s[2]) - reach,
                s[1].min(s[3]) - reach,
                s[0].max(s[2]) + reach,
                s[1].max(s[3]) + reach,
            ]
        };
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for s in segs {
            let b = bbox(s);
            x0 = x0.min(b[0]);
            y0 = y0.min(b[1]);
            x1 = x1.max(b[2]);
            y1 = y1.max(b[3]);
        }
        if segs.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 1.0, 1.0);
        }
        let mut cell = reach.max(1.0);
        let budget = 4096 + 64 * segs.len();
        let (mut nx, mut ny);
        loop {
            nx = ((x1 - x0) / cell).floor() as usize + 1;
            ny = ((y1 - y0) / cell).floor() as usize + 1;
            // estimate of total cell memberships
            let members: f64 = segs
                .iter()
                .map(|s| {
                    let b = bbox(s);
                    (((b[2] - b[0]) / cell).floor() + 2.0) * (((b[3] - b[1]) / cell).floor() + 2.0)
                })
                .sum();
            if nx.saturating_mul(ny) <= budget && members <= budget as f64 * 4.0 {
                break;
            }
            cell *= 2.0;
        }
        let inv = 1.0 / cell;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, s) in segs.iter().enumerate() {
            let b = bbox(s);
            let cx0 = (((b[0] - x0) * inv) as usize).min(nx - 1);
            let cy0 = (((b[1] - y0) * inv) as usize).min(ny - 1);
            let cx1 = (((b[2] - x0) * inv) as usize).min(nx - 1);
            let cy1 = (((b[3] - y0) * inv) as usize).min(ny - 1);
            for cy in cy0..=cy1 {
                for cx in cx0..=cx1 {
                    lists[cy * nx + cx].push(k as u32);
                }
            }
        }
        let mut start = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        start.push(0);
        for l in lists {
            items.extend_from_slice(&l);
            start.push(items.len() as u32);
        }
        SegmentIndex {
            x0,
            y0,
            inv,
            nx,
            ny,
            start,
            items,
        }
    }

    /// Segments that may lie within `reach` of `p`, in increasing index order.
    #[inline]
    pub(crate) fn near(&self, p: V2) -> &[u32] {
        let fx = ((p[0] - self.x0) * self.inv).floor();
        let fy = ((p[1] - self.y0) * self.inv).floor();
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64) {
            return &[];
        }
        let c = fy as usize * self.nx + fx as usize;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_finds_all_within_cell() {
        let pts: Vec<V2> = (0..400)
            .map(|k| [(k % 20) as f64 * 0.7, (k / 20) as f64 * 0.9])
            .collect();
        let ids: Vec<u32> = (0..400).collect();
        let g = Grid::build(&pts, &ids, 2.0);
        for (i, p) in pts.iter().enumerate() {
            let mut found = vec![];
            g.for_each_near(*p, |j| found.push(j));
            for (j, q) in pts.iter().enumerate() {
                let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                if d < 2.0 {
                    assert!(found.contains(&(j as u32)), "{i} {j}");
                }
            }
        }
    }

    #[test]
    fn disc_rows_find_all_within_reach() {
        let pts: Vec<V2> = (0..900)
            .map(|k| {
                [
                    (k % 30) as f64 * 0.7 + 0.01 * (k % 7) as f64,
                    (k / 30) as f64 * 0.9,
                ]
            })
            .collect();
        let ids: Vec<u32> = (0..900).collect();
        let reach = 4.0;
        let fine = Grid::build(&pts, &ids, reach / 4.0);
        let coarse = Grid::build(&pts, &ids, reach);
        let (mut visited_fine, mut visited_coarse) = (0, 0);
        for (i, p) in pts.iter().enumerate() {
            let mut found = vec![];
            for (a, b) in fine.disc_row_ranges(*p, reach) {
                found.extend_from_slice(&fine.items()[a..b]);
            }
            visited_fine += found.len();
            coarse.for_each_near(*p, |_| visited_coarse += 1);
            for (j, q) in pts.iter().enumerate() {
                let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                if d < reach {
                    assert!(found.contains(&(j as u32)), "{i} {j}");
                }
            }
        }
        assert!(
            (visited_fine as f64) < 0.6 * visited_coarse as f64,
            "{visited_fine} vs {visited_coarse}"
        );
    }

    #[test]
    fn segment_index_finds_near() {
        let segs = vec![[0.0, 0.0, 10.0, 0.0], [20.0, -5.0, 20.0, 5.0]];
        let idx = SegmentIndex::build(&segs, 3.0);
        assert!(idx.near([5.0, 2.9]).contains(&0));
        assert!(idx.near([18.0, 0.0]).contains(&1));
        assert!(idx.near([100.0, 0.0]).is_empty());
    }
}
