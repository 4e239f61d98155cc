//! Neighbour search: a cell grid (cells at least one cut-off wide) with periodic axes, used at
//! scene build and for the Verlet list of unbonded contacts.
//!
//! The Verlet logic lives in the simulation: candidate contacts are collected within
//! `contact distance + skin`, and the list is rebuilt only when the largest displacement since
//! the last build exceeds half the skin, so no contact can be missed in between.

use crate::dim::Dim;
use crate::dim::PeriodicAxis;

/// A reusable cell grid over points (m).
#[derive(Default, Clone, Debug)]
pub struct CellGrid {
    dims: [usize; 3],
    lo: [f64; 3],
    size: [f64; 3],
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// Sort `points` into cells at least `cutoff` (m) wide.
    pub fn build(
        &mut self,
        points: &[[f64; 3]],
        cutoff: f64,
        dim: usize,
        periodic: &[Option<PeriodicAxis>; 3],
    ) {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..dim {
            if let Some(p) = periodic[k] {
                lo[k] = p.origin;
                hi[k] = p.origin + p.length;
            } else {
                lo[k] = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
                hi[k] = points
                    .iter()
                    .map(|p| p[k])
                    .fold(f64::NEG_INFINITY, f64::max);
            }
        }
        let mut dims = [1usize; 3];
        let mut size = [1.0; 3];
        // Keep the grid to a bounded number of cells (about 2 per point at most).
        let max_cells = (2 * points.len()).max(27) as f64;
        let mut cs = cutoff;
        loop {
            let mut total = 1.0;
            for k in 0..dim {
                let ext = (hi[k] - lo[k]).max(0.0);
                let n = (ext / cs).floor().max(1.0);
                total *= n;
            }
            if total <= max_cells {
                break;
            }
            cs *= 1.26;
        }
        for k in 0..dim {
            let ext = (hi[k] - lo[k]).max(0.0);
            let mut n = (ext / cs).floor().max(1.0) as usize;
            if periodic[k].is_some() && n < 3 {
                n = 1;
            }
            dims[k] = n;
            size[k] = if n == 1 {
                f64::INFINITY
            } else {
                ext / n as f64 * (1.0 + 1e-12)
            };
            if periodic[k].is_none() && n > 1 {
                size[k] = (ext / n as f64).max(cs) * (1.0 + 1e-12);
            }
        }
        self.dims = dims;
        self.lo = lo;
        self.size = size;
        let ncell = dims[0] * dims[1] * dims[2];
        self.cell_of.clear();
        self.cell_of.reserve(points.len());
        let count = &mut self.start;
        count.clear();
        count.resize(ncell + 1, 0);
        for p in points {
            let mut c = [0usize; 3];
            for k in 0..dim {
                let mut x = p[k];
                if let Some(pa) = periodic[k] {
                    x = pa.origin + (x - pa.origin).rem_euclid(pa.length);
                }
                let idx = ((x - lo[k]) / size[k]).floor();
                c[k] = if idx.is_finite() {
                    (idx.max(0.0) as usize).min(dims[k] - 1)
                } else {
                    0
                };
            }
            let id = (c[2] * dims[1] + c[1]) * dims[0] + c[0];
            self.cell_of.push(id as u32);
            count[id + 1] += 1;
        }
        for k in 0..ncell {
            count[k + 1] += count[k];
        }
        self.items.clear();
        self.items.resize(points.len(), 0);
        // `start` is the fill cursor (each cell's cursor ends at the next cell's start), then
        // shifted back by one cell: no buffer, so a rebuild allocates nothing once sized.
        for (i, &c) in self.cell_of.iter().enumerate() {
            let c = c as usize;
            self.items[count[c] as usize] = i as u32;
            count[c] += 1;
        }
        for k in (1..=ncell).rev() {
            count[k] = count[k - 1];
        }
        count[0] = 0;
    }

    /// Bytes held by the grid.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.start.capacity() + self.items.capacity() + self.cell_of.capacity())
    }

    /// Call `f(j)` for every point `j` in the cells around point `i`'s cell (each cell once).
    pub fn for_each_near(
        &self,
        i: usize,
        dim: usize,
        periodic: &[Option<PeriodicAxis>; 3],
        mut f: impl FnMut(usize),
    ) {
        let id = self.cell_of[i] as usize;
        let d = self.dims;
        let c = [id % d[0], (id / d[0]) % d[1], id / (d[0] * d[1])];
        let mut offs: [[i64; 3]; 3] = [[0; 3]; 3];
        let mut noff = [1usize; 3];
        for k in 0..3 {
            if k < dim && d[k] > 1 {
                // The distinct neighbouring cells along k (a periodic axis of 2 cells has 2).
                let mut m = 0;
                for o in [-1i64, 0, 1] {
                    let mut x = c[k] as i64 + o;
                    if periodic[k].is_some() {
                        x = x.rem_euclid(d[k] as i64);
                    } else if x < 0 || x >= d[k] as i64 {
                        continue;
                    }
                    if !offs[k][..m].contains(&x) {
                        offs[k][m] = x;
                        m += 1;
                    }
                }
                noff[k] = m;
            } else {
                offs[k][0] = 0;
            }
        }
        for a in 0..noff[2] {
            for b in 0..noff[1] {
                for e in 0..noff[0] {
                    let cell = (offs[2][a] as usize * d[1] + offs[1][b] as usize) * d[0]
                        + offs[0][e] as usize;
                    for &j in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize]
                    {
                        f(j as usize);
                    }
                }
            }
        }
    }
}

/// Minimum-image difference `b − a` (m).
#[inline]
pub fn min_image3(a: &[f64; 3], b: &[f64; 3], periodic: &[Option<PeriodicAxis>; 3]) -> [f64; 3] {
    let mut d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    for k in 0..3 {
        if let Some(p) = periodic[k] {
            d[k] -= p.length * (d[k] / p.length).round();
        }
    }
    d
}

/// All pairs `(i, j)`, `i < j`, closer than `cutoff` (m), sorted.
pub fn all_pairs_within<D: Dim>(
    points: &[[f64; 3]],
    cutoff: f64,
    periodic: &[Option<PeriodicAxis>; 3],
) -> Vec<(u32, u32)> {
    let mut grid = CellGrid::default();
    grid.build(points, cutoff, D::N, periodic);
    let mut out = Vec::new();
    let mut row = Vec::new();
    for i in 0..points.len() {
        row.clear();
        grid.for_each_near(i, D::N, periodic, |j| {
            if j > i {
                let d = min_image3(&points[i], &points[j], periodic);
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cutoff * cutoff {
                    row.push(j as u32);
                }
            }
        });
        row.sort_unstable();
        out.extend(row.iter().map(|&j| (i as u32, j)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D3;

    #[test]
    fn grid_finds_the_same_pairs_as_brute_force() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..400 {
            pts.push([rnd() * 5.0, rnd() * 5.0, rnd() * 5.0]);
        }
        let per = [
            Some(PeriodicAxis {
                origin: 0.0,
                length: 5.0,
            }),
            None,
            None,
        ];
        let got = all_pairs_within::<D3>(&pts, 0.7, &per);
        let mut want = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let d = min_image3(&pts[i], &pts[j], &per);
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 0.49 {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(got, want);
    }
}

crate::codec_struct!([] CellGrid { dims, lo, size, start, items, cell_of });
