//! Neighbour search: a cell-linked list that yields flat (CSR) neighbour lists.
//!
//! Particles are binned into square cells of side >= the search radius by a stable counting
//! sort; the neighbours of particle `i` are found in the 3 x 3 block of cells around it and
//! stored contiguously, in a fixed order (cells row by row, then by particle index inside a
//! cell), so that every sum over neighbours is evaluated in the same order whatever the
//! number of threads. The three cells of a row are contiguous in the sorted order, and the
//! grid keeps a copy of the positions in that order, so the candidates of a row are one
//! contiguous stream. The list is stored in blocks of consecutive particles, each built by
//! one parallel task into its own arrays. [`brute_force`] is the O(n^2) oracle the tests
//! compare against.

use rayon::prelude::*;

use crate::Vec2;

/// Particles per block of the list (a power of two): the unit of parallel work of the build.
/// 512 rather than 2048: a developed dam break of 14 275 particles had 7 blocks for 2 threads
/// (one thread built 4, the other 3); with 28 its rebuilds take 13 % less time, and the jittered
/// rebuild of 4.4 10^4 and 1.7 10^5 particles 9-20 % less.
const BLOCK: usize = 512;

/// Candidates whose distance test [`CellGrid::gather`] makes in one pass (at most one chunk per
/// row of cells in a flow, whose rows hold 30-40 particles).
const SELECT: usize = 64;

/// Neighbour lists in compressed sparse row form, in blocks of [`BLOCK`] consecutive
/// particles: the neighbours of `i` are `indices[offsets[k]..offsets[k + 1]]` of block
/// `i / BLOCK`, `k = i % BLOCK`. Each block is built by one task straight into its own
/// arrays, so a build neither concatenates nor keeps a second copy of the pairs. A particle is
/// never its own neighbour.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeighbourList {
    blocks: Vec<ListBlock>,
    len: usize,
}

/// The CSR arrays of one block of particles (offsets local to the block).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
struct ListBlock {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

impl NeighbourList {
    /// The neighbours of particle `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        let b = &self.blocks[i / BLOCK];
        let k = i % BLOCK;
        &b.indices[b.offsets[k] as usize..b.offsets[k + 1] as usize]
    }
    /// Number of particles the list covers.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when the list covers no particle.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Total number of (directed) neighbour pairs.
    pub fn pair_count(&self) -> usize {
        self.blocks.iter().map(|b| b.indices.len()).sum()
    }
    /// Bytes held by the list.
    pub fn heap_bytes(&self) -> usize {
        size_of::<ListBlock>() * self.blocks.capacity()
            + self
                .blocks
                .iter()
                .map(|b| 4 * (b.offsets.capacity() + b.indices.capacity()))
                .sum::<usize>()
    }
}

/// A uniform grid of square cells with the particles sorted by cell (counting sort).
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: Vec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` indexes `sorted` for cell `c = iy * nx + ix`.
    cell_start: Vec<u32>,
    /// Particle indices sorted by cell, stable (ascending index inside a cell).
    sorted: Vec<u32>,
    /// `rank[i]`: the position of particle `i` in `sorted` (the inverse permutation), which
    /// [`gather`](Self::gather) skips to leave a particle out of its own list.
    rank: Vec<u32>,
    /// `sorted_x[k], sorted_y[k]` = `positions[sorted[k]]`: the candidates of a row of cells,
    /// contiguous (two arrays, so that the distance test vectorises).
    sorted_x: Vec<f64>,
    sorted_y: Vec<f64>,
    cell_of: Vec<u32>,
    /// The counting sort's running cursor per cell (kept to avoid an allocation per build).
    cursor: Vec<u32>,
}

impl CellGrid {
    /// Bins `positions` into cells of side `cell_size` (m), reusing this grid's buffers.
    ///
    /// A stable counting sort, sequential:
    /// 1. the bounding box of the positions: the grid's origin and size;
    /// 2. the cell of every particle, counted in its cell;
    /// 3. an exclusive prefix sum of the counts: `cell_start`;
    /// 4. the scatter: particle `i` goes to the next free slot of its cell, in ascending `i`,
    ///    with its position (`sorted_x`, `sorted_y`) and its `rank`.
    ///
    /// The binning is about 7 % of a list build (1.2 10^4 to 4.1 10^5 particles). Computing
    /// the cells and copying the positions in two parallel loops, between the sequential
    /// counts, took 1.35-2.5 times as long as these fused passes on 2 threads: the extra passes
    /// over the arrays, and the start of each parallel loop, cost more than the parallel work
    /// saved.
    pub fn rebuild(&mut self, positions: &[Vec2], cell_size: f64) {
        assert!(
            cell_size > 0.0 && cell_size.is_finite(),
            "cell size must be positive"
        );
        assert!(
            positions.len() < u32::MAX as usize,
            "too many particles for u32 indices"
        );
        let n = positions.len();
        let (lo, hi) = bounding_box(positions);
        self.origin = lo;
        self.inv_cell = 1.0 / cell_size;
        let ext = hi - lo;
        self.nx = ((ext.x * self.inv_cell).floor() as usize + 1).max(1);
        self.ny = ((ext.y * self.inv_cell).floor() as usize + 1).max(1);
        let (nx, ny, origin, inv) = (self.nx, self.ny, self.origin, self.inv_cell);
        let ncell = nx * ny;
        // Headroom, so that a bounding box that grows (a splash, a melt pool's rim rising)
        // does not reallocate the cell arrays at each rebuild that it grows.
        if self.cell_start.capacity() < ncell + 1 {
            let cells = ncell + ncell / 4 + 1;
            self.cell_start.reserve(cells - self.cell_start.len());
            self.cursor.reserve(cells - self.cursor.len());
        }
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.resize(n, 0);
        for (c, p) in self.cell_of.iter_mut().zip(positions) {
            let (ix, iy) = cell_coords(*p, origin, inv, nx, ny);
            *c = (iy * nx + ix) as u32;
            self.cell_start[*c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.cell_start[..ncell]);
        self.sorted.resize(n, 0);
        self.rank.resize(n, 0);
        self.sorted_x.resize(n, 0.0);
        self.sorted_y.resize(n, 0.0);
        for (i, (&c, p)) in self.cell_of.iter().zip(positions).enumerate() {
            let slot = &mut self.cursor[c as usize];
            let k = *slot as usize;
            *slot += 1;
            self.sorted[k] = i as u32;
            self.sorted_x[k] = p.x;
            self.sorted_y[k] = p.y;
            self.rank[i] = k as u32;
        }
    }

    /// Particle indices in cell order: applying this permutation sorts particles by cell.
    pub fn order(&self) -> &[u32] {
        &self.sorted
    }

    /// Number of cells along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The rows of the 3 x 3 block of cells around `p`: for each row from the bottom, the
    /// range of the sorted order its (up to) three cells cover.
    #[inline]
    fn block_rows(&self, p: Vec2) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let (ix, iy) = cell_coords(p, self.origin, self.inv_cell, self.nx, self.ny);
        let x0 = ix.saturating_sub(1);
        let x1 = (ix + 1).min(self.nx - 1);
        let y0 = iy.saturating_sub(1);
        let y1 = (iy + 1).min(self.ny - 1);
        (y0..=y1).map(move |cy| {
            let row = cy * self.nx;
            self.cell_start[row + x0] as usize..self.cell_start[row + x1 + 1] as usize
        })
    }

    /// Writes the particles within `radius` of `p = positions[i]` (excluding `i`) to
    /// `out[len..]` and returns the new length: cells row by row from the lower left,
    /// ascending index inside each cell, because the cells of a row are one contiguous sorted
    /// range. `out` is grown as needed and may be left longer than the returned length (the
    /// caller truncates it); `flags` is scratch.
    ///
    /// The candidates of a row are taken [`SELECT`] at a time, in two branch-free passes (in a
    /// disordered flow about a third of them are accepted in no predictable pattern, and a
    /// branch per candidate mispredicts often):
    /// 1. the distance test of every candidate into `flags` (1 accepted, 0 not), a loop
    ///    without dependences between candidates, which vectorises;
    /// 2. the compaction: every candidate is written to the next free place of `out`, which
    ///    advances only when the candidate is accepted.
    ///
    /// `i` itself is left out by clearing the flag of its place in the sorted order,
    /// `rank[i]`, rather than by a test per candidate. With one loop that tested and selected
    /// each candidate in turn, the search took 1.55-1.75 times as long (a developed dam break
    /// of 1.2 10^4 and 4.4 10^4 particles, a jittered tank of 4.1 10^5).
    #[inline]
    fn gather(
        &self,
        p: Vec2,
        i: usize,
        radius2: f64,
        out: &mut Vec<u32>,
        mut len: usize,
        flags: &mut [u32; SELECT],
    ) -> usize {
        let own = self.rank[i] as usize;
        for rows in self.block_rows(p) {
            for start in rows.clone().step_by(SELECT) {
                let end = (start + SELECT).min(rows.end);
                let flags = &mut flags[..end - start];
                let xs = &self.sorted_x[start..end];
                let ys = &self.sorted_y[start..end];
                for ((f, &x), &y) in flags.iter_mut().zip(xs).zip(ys) {
                    let (dx, dy) = (x - p.x, y - p.y);
                    *f = u32::from(dx * dx + dy * dy < radius2);
                }
                if (start..end).contains(&own) {
                    flags[own - start] = 0;
                }
                if out.len() < len + SELECT {
                    out.resize(len + SELECT, 0);
                }
                let dst = &mut out[len..len + SELECT];
                let mut accepted = 0;
                for (&f, &j) in flags.iter().zip(&self.sorted[start..end]) {
                    // accepted < SELECT: at most one write per candidate of a chunk.
                    dst[accepted % SELECT] = j;
                    accepted += f as usize;
                }
                len += accepted;
            }
        }
        len
    }
}

/// The cell of `p`, clamped to the grid. The offset is clamped to >= 0 before the cast, and a
/// cast of a non-negative float truncates, so this is the floor (a NaN lands in cell 0)
/// without a call to `floor` (which x86-64 before SSE4.1 has no instruction for).
#[inline]
fn cell_coords(p: Vec2, origin: Vec2, inv: f64, nx: usize, ny: usize) -> (usize, usize) {
    let ix = ((((p.x - origin.x) * inv).max(0.0)) as usize).min(nx - 1);
    let iy = ((((p.y - origin.y) * inv).max(0.0)) as usize).min(ny - 1);
    (ix, iy)
}

fn bounding_box(positions: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
    let mut hi = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if positions.is_empty() {
        (Vec2::zeros(), Vec2::zeros())
    } else {
        (lo, hi)
    }
}

/// The cell-list neighbour search, with buffers kept between rebuilds.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    grid: CellGrid,
}

impl CellList {
    /// A search with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The grid of the last build (its [`CellGrid::order`] sorts particles by cell).
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Bins `positions` into cells of side `radius` (m) without building a list, and returns
    /// the cell order ([`CellGrid::order`]) that a re-ordering of the particles applies.
    pub fn cell_order(&mut self, positions: &[Vec2], radius: f64) -> &[u32] {
        self.grid.rebuild(positions, radius);
        self.grid.order()
    }

    /// Rebuilds `list` with every pair closer than `radius` (m), one block of particles per
    /// parallel task. Each block's arrays keep their length from the previous build, so that
    /// the search writes its pairs into storage that is already there; they are truncated to
    /// the pairs found at the end.
    pub fn build(&mut self, positions: &[Vec2], radius: f64, list: &mut NeighbourList) {
        let n = positions.len();
        self.grid.rebuild(positions, radius);
        let grid = &self.grid;
        let r2 = radius * radius;
        list.len = n;
        list.blocks.resize_with(n.div_ceil(BLOCK), Default::default);
        list.blocks
            .par_iter_mut()
            .zip(positions.par_chunks(BLOCK))
            .enumerate()
            .for_each(|(b, (block, points))| {
                let mut flags = [0; SELECT];
                let mut len = 0;
                block.offsets.clear();
                block.offsets.push(0);
                for (k, &p) in points.iter().enumerate() {
                    len = grid.gather(p, b * BLOCK + k, r2, &mut block.indices, len, &mut flags);
                    assert!(
                        len < u32::MAX as usize,
                        "too many neighbour pairs for u32 offsets"
                    );
                    block.offsets.push(len as u32);
                }
                block.indices.truncate(len);
                // Headroom, so that the steps of a flow whose pairs grow (a compressed front,
                // a melt pool filling with liquid) write into storage already there: a block
                // reallocates only when its pairs outgrow the last reservation by a quarter.
                if block.indices.capacity() < len + len / 4 + SELECT {
                    block.indices.reserve(len / 2 + SELECT);
                }
            });
    }

    /// Bytes held by the search's buffers.
    pub fn heap_bytes(&self) -> usize {
        let g = &self.grid;
        4 * (g.cell_start.capacity()
            + g.sorted.capacity()
            + g.rank.capacity()
            + g.cell_of.capacity()
            + g.cursor.capacity())
            + 8 * (g.sorted_x.capacity() + g.sorted_y.capacity())
    }
}

/// O(n^2) reference search (the oracle of the tests): neighbours in ascending index order.
pub fn brute_force(positions: &[Vec2], radius: f64) -> NeighbourList {
    let r2 = radius * radius;
    let mut list = NeighbourList {
        blocks: Vec::new(),
        len: positions.len(),
    };
    for (i, p) in positions.iter().enumerate() {
        if i % BLOCK == 0 {
            list.blocks.push(ListBlock {
                offsets: vec![0],
                indices: Vec::new(),
            });
        }
        let block = list.blocks.last_mut().expect("a block was pushed");
        for (j, q) in positions.iter().enumerate() {
            if i != j && (q - p).norm_squared() < r2 {
                block.indices.push(j as u32);
            }
        }
        block.offsets.push(block.indices.len() as u32);
    }
    list
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (SplitMix64) so the tests need no extra crate.
    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn assert_same_sets(a: &NeighbourList, b: &NeighbourList) {
        assert_eq!(a.len(), b.len());
        for i in 0..a.len() {
            let mut x = a.of(i).to_vec();
            let mut y = b.of(i).to_vec();
            x.sort_unstable();
            y.sort_unstable();
            assert_eq!(x, y, "neighbours of {i} differ");
        }
    }

    /// The storage of every block, as (pointer, capacity) of its indices and of the grid's cell
    /// starts: equal before and after a rebuild when it allocated nothing.
    fn storage(search: &CellList, list: &NeighbourList) -> Vec<(usize, usize)> {
        let mut v: Vec<(usize, usize)> = list
            .blocks
            .iter()
            .map(|b| (b.indices.as_ptr() as usize, b.indices.capacity()))
            .collect();
        let g = &search.grid;
        v.push((g.cell_start.as_ptr() as usize, g.cell_start.capacity()));
        v.push((g.cursor.as_ptr() as usize, g.cursor.capacity()));
        v
    }

    #[test]
    fn a_rebuild_with_more_pairs_or_a_larger_box_keeps_its_storage() {
        // 2000 particles at random in a box (four blocks; on a lattice a compression adds
        // whole shells of pairs at once), then the same cloud compressed
        // towards its centre by 5 % (about 1.1 times the pairs) and one particle moved to
        // 10 dx left of the box (a fifth more cells): the headroom of the first build (a
        // quarter at least) takes both.
        let mut next = rng(11);
        let dx = 1.0;
        let mut pos: Vec<Vec2> = (0..2000)
            .map(|_| Vec2::new(50.0 * dx * next(), 40.0 * dx * next()))
            .collect();
        let radius = 2.2 * dx;
        let mut search = CellList::new();
        let mut list = NeighbourList::default();
        search.build(&pos, radius, &mut list);
        let pairs: usize = (0..pos.len()).map(|i| list.of(i).len()).sum();
        let before = storage(&search, &list);
        let centre = Vec2::new(25.0, 20.0);
        for p in &mut pos {
            *p = centre + (*p - centre) * 0.95;
        }
        pos[0].x = -10.0 * dx;
        search.build(&pos, radius, &mut list);
        let grown: usize = (0..pos.len()).map(|i| list.of(i).len()).sum();
        assert!(
            grown as f64 > 1.08 * pairs as f64,
            "the compression must add pairs: {pairs} -> {grown}"
        );
        assert_eq!(storage(&search, &list), before, "a rebuild reallocated");
        assert_same_sets(&list, &brute_force(&pos, radius));
    }

    #[test]
    fn matches_brute_force_on_random_clouds() {
        let mut next = rng(7);
        for (n, radius) in [
            (1usize, 0.1),
            (2, 0.5),
            (50, 0.2),
            (700, 0.05),
            (3000, 0.031),
        ] {
            // Clustered cloud: two blobs far apart leave many empty cells in between.
            let pts: Vec<Vec2> = (0..n)
                .map(|k| {
                    let off = if k % 2 == 0 { 0.0 } else { 3.0 };
                    Vec2::new(next() + off, next() * 0.7 - 0.2)
                })
                .collect();
            let mut cl = CellList::new();
            let mut list = NeighbourList::default();
            cl.build(&pts, radius, &mut list);
            assert_same_sets(&list, &brute_force(&pts, radius));
        }
    }

    #[test]
    fn matches_brute_force_on_lattice_with_points_on_cell_boundaries() {
        // A lattice whose spacing divides the cell size exactly: many pairs sit exactly at
        // the search radius and many particles on cell faces and on the domain boundary.
        let dx = 0.1;
        let pts: Vec<Vec2> = (0..30)
            .flat_map(|i| (0..17).map(move |j| Vec2::new(i as f64 * dx, j as f64 * dx)))
            .collect();
        for radius in [0.3, 0.30000001, 0.15, 1.0] {
            let mut cl = CellList::new();
            let mut list = NeighbourList::default();
            cl.build(&pts, radius, &mut list);
            assert_same_sets(&list, &brute_force(&pts, radius));
        }
    }

    #[test]
    fn empty_and_degenerate_inputs() {
        let mut cl = CellList::new();
        let mut list = NeighbourList::default();
        cl.build(&[], 0.1, &mut list);
        assert!(list.is_empty());
        // All particles on one line (zero height bounding box) and coincident particles.
        let pts = vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(0.05, 1.0),
            Vec2::new(0.05, 1.0),
            Vec2::new(10.0, 1.0),
        ];
        cl.build(&pts, 0.1, &mut list);
        assert_same_sets(&list, &brute_force(&pts, 0.1));
        assert_eq!(list.of(3).len(), 0);
        assert_eq!(list.of(1), &[0, 2]);
    }

    #[test]
    fn neighbours_are_ordered_by_cell_then_index() {
        // The order the pair sums depend on: the brute-force neighbours sorted by cell (rows
        // from the bottom, cells from the left) and by index inside a cell. The dense lattice
        // has rows of 300 candidates, several selection chunks each.
        let mut next = rng(5);
        let cloud: Vec<Vec2> = (0..4000).map(|_| Vec2::new(next(), next())).collect();
        let lattice: Vec<Vec2> = (0..40)
            .flat_map(|i| (0..30).map(move |j| Vec2::new(i as f64 * 0.1, j as f64 * 0.1)))
            .collect();
        for (pts, radius) in [(&cloud, 0.04), (&lattice, 1.0), (&lattice, 0.25)] {
            let mut cl = CellList::new();
            let mut list = NeighbourList::default();
            cl.build(pts, radius, &mut list);
            let oracle = brute_force(pts, radius);
            let cell_of = &cl.grid.cell_of;
            for i in 0..pts.len() {
                let mut expected = oracle.of(i).to_vec();
                expected.sort_by_key(|&j| (cell_of[j as usize], j));
                assert_eq!(list.of(i), expected.as_slice(), "neighbours of {i}");
            }
        }
    }

    #[test]
    fn order_is_fixed_and_independent_of_thread_count() {
        let mut next = rng(11);
        let pts: Vec<Vec2> = (0..20_000).map(|_| Vec2::new(next(), next())).collect();
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut cl = CellList::new();
                let mut list = NeighbourList::default();
                cl.build(&pts, 0.02, &mut list);
                (list, cl.grid.sorted)
            })
        };
        assert_eq!(build(1), build(2));
    }

    #[test]
    fn cell_order_is_a_stable_permutation() {
        let mut next = rng(3);
        let pts: Vec<Vec2> = (0..5000).map(|_| Vec2::new(next(), next())).collect();
        let mut grid = CellGrid::default();
        grid.rebuild(&pts, 0.05);
        let mut seen = vec![false; pts.len()];
        let mut last_cell = 0;
        let mut last_idx = None;
        for (k, &i) in grid.order().iter().enumerate() {
            assert_eq!(
                grid.rank[i as usize] as usize, k,
                "rank is the inverse of the order"
            );
            assert!(!seen[i as usize]);
            seen[i as usize] = true;
            let c = grid.cell_of[i as usize];
            assert!(c >= last_cell);
            if c == last_cell
                && let Some(l) = last_idx
            {
                assert!(i > l);
            }
            last_cell = c;
            last_idx = Some(i);
        }
    }
}
