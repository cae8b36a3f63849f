//! Broad phase over static boxes: which boxes may touch a region, at a cost that grows
//! with the number of nearby boxes rather than all boxes.
//!
//! A hierarchy of uniform grids: 4 m cells for ordinary boxes, and levels 8×, 64×, …
//! coarser for boxes that would cover too many fine cells (floors, long walls), so a
//! level made of large pieces is indexed as well as one made of crates.
//! `vidda bench physics` measures it against a BVH and a linear scan.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use glam::{IVec3, Vec3, Vec4};

use super::aabb::Aabb;

/// Cell edge in metres used when [`BroadPhase::new`] gets a non-finite or non-positive size.
pub const DEFAULT_CELL_SIZE: f32 = 4.0;

/// Smallest accepted cell edge in metres; smaller requests are raised to it.
pub const MIN_CELL_SIZE: f32 = 0.01;

/// Largest accepted cell edge in metres; larger requests are lowered to it.
pub const MAX_CELL_SIZE: f32 = 1.0e6;

/// A box covering more cells than this of one level goes to the next, coarser level
/// instead of being written into each cell. With 4 m cells a 0.3..3 m box covers 1–8
/// cells; a 60 × 0.2 × 60 m floor covers ≥ 225 (level 1, 32 m cells: 4–9), a 10 km
/// floor millions (level 3, 2 km cells: 25–36 > 16, so level 4, 16 km cells: 1–4).
/// 16 was measured (`vidda bench physics`, the large-piece world): 64 queried ≈ 25 %
/// faster there but built 2–3× slower than the BVH, 16 queries and builds as fast as it.
pub const LARGE_CELLS: u128 = 16;

/// How much coarser each grid level's cells are than the one below.
pub const LEVEL_RATIO: f32 = 8.0;

/// Integer coordinates of one grid cell and its level, hashed as one mixed word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CellKey {
    cell: IVec3,
    level: u8,
}

impl Hash for CellKey {
    fn hash<H: Hasher>(&self, state: &mut H) {
        // Odd multipliers spread neighbouring cells; the hasher folds the result.
        let [x, y, z] = self.cell.to_array().map(|v| v as u32 as u64);
        state.write_u64(
            x.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ y.wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
                ^ z.wrapping_mul(0x1656_67B1_9E37_79F9)
                ^ u64::from(self.level).wrapping_mul(0xD6E8_FEB8_6659_FD93),
        );
    }
}

/// Hasher for [`CellKey`]: one folded 64×64→128-bit multiply, so both the low bits
/// (bucket index) and the high bits (control byte) of the hash are well mixed.
#[derive(Clone, Copy, Debug, Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        let wide = u128::from(self.0) * 0x5851_F42D_4C95_7F2D_u128;
        (wide as u64) ^ ((wide >> 64) as u64)
    }

    fn write(&mut self, bytes: &[u8]) {
        // Only `write_u64` is used by `CellKey`; this keeps the trait complete.
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = self.0.rotate_left(23) ^ v;
    }
}

/// The inclusive block of cells a box covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CellRange {
    lo: IVec3,
    hi: IVec3,
}

impl CellRange {
    /// Number of cells, exact even for ranges spanning all of `i32` (0 when empty).
    fn count(&self) -> u128 {
        let span = |a: usize| (i64::from(self.hi[a]) - i64::from(self.lo[a]) + 1).max(0) as u128;
        span(0) * span(1) * span(2)
    }

    fn contains(&self, cell: IVec3) -> bool {
        cell.cmpge(self.lo).all() && cell.cmple(self.hi).all()
    }

    /// Calls `f` for every cell of the range.
    fn for_each(&self, mut f: impl FnMut(IVec3)) {
        for x in self.lo.x..=self.hi.x {
            for y in self.lo.y..=self.hi.y {
                for z in self.lo.z..=self.hi.z {
                    f(IVec3::new(x, y, z));
                }
            }
        }
    }
}

/// A block of no cells (and the identity of growing a block to hold another).
const EMPTY_RANGE: CellRange = CellRange {
    lo: IVec3::MAX,
    hi: IVec3::MIN,
};

/// A box's copy in one cell, so a query reads candidates without another lookup. Its
/// first cell (where a query reports it) is recomputed from the bounds rather than
/// stored: 12 bytes less per copy is worth more than the multiply it saves.
#[derive(Clone, Copy, Debug)]
struct Listed<K> {
    id: K,
    aabb: Aabb,
}

/// A listing's x and z faces as `[min.x, min.z, −max.x, −max.z]`: one 4-lane `≤`
/// against [`region_xz`] of a region is the exact closed-interval test on both axes
/// (negation is exact), and most listings a query reads fail it, so they cost 16 bytes.
fn listed_xz(aabb: &Aabb) -> Vec4 {
    Vec4::new(aabb.min.x, aabb.min.z, -aabb.max.x, -aabb.max.z)
}

/// The region side of [`listed_xz`]'s test: `[max.x, max.z, −min.x, −min.z]`.
fn region_xz(region: &Aabb) -> Vec4 {
    Vec4::new(region.max.x, region.max.z, -region.min.x, -region.min.z)
}

/// The rest of a listing, read only when its x–z test passes: `min.y`, `−max.y` and
/// the id.
#[derive(Clone, Copy, Debug)]
struct Tail<K> {
    y: [f32; 2],
    id: K,
}

impl<K: Copy> Listed<K> {
    fn split(&self) -> (Vec4, Tail<K>) {
        let y = [self.aabb.min.y, -self.aabb.max.y];
        (listed_xz(&self.aabb), Tail { y, id: self.id })
    }
}

/// Where a stored box is: its level (`levels` means the list of boxes too big for every
/// level) and its slot in that level's box list, which holds the box. Eight bytes: the
/// bounds and cells are looked up or recomputed ([`BroadPhase::placed`]), and a small
/// entry makes bulk loads miss the cache less.
#[derive(Clone, Copy, Debug)]
struct Entry {
    level: u8,
    slot: u32,
}

/// An [`Entry`] with its box.
#[derive(Clone, Copy, Debug)]
struct Placed {
    aabb: Aabb,
    level: u8,
    slot: u32,
}

/// A query scans a level's box list instead of probing its cells when the list holds at
/// most this many boxes per cell the region covers: a contiguous box test costs a few
/// ns, a cell probe a hash and usually a cache miss.
const SCAN_PER_CELL: u128 = 8;

/// Cells a query looks up before it reads their lists.
const PROBE_BATCH: usize = 8;

/// A looked-up cell: its coordinates, its first listing's x–z faces (read at lookup, so
/// the cache miss starts early) and its listings.
type Probed<'a, K> = (IVec3, Vec4, Slots<'a, K>);

/// One cell's listings: their x–z faces and, in the same order, the rest.
type Slots<'a, K> = (&'a [Vec4], &'a [Tail<K>]);

/// Hasher for ids (entities, integers): the same folded multiply as [`CellHasher`].
/// Ids are not attacker-chosen, so SipHash's flood resistance buys nothing here.
#[derive(Clone, Copy, Debug, Default)]
struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        CellHasher(self.0).finish()
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = self.0.rotate_left(23) ^ v;
    }

    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// Where one cell's listings lie in [`CellLists`]'s arenas: a block of `cap` (a power
/// of two) slots from `start`, the first `len` in use.
#[derive(Clone, Copy, Debug)]
struct Block {
    start: u32,
    len: u32,
    cap: u32,
}

/// Every cell's listings, in blocks of two parallel arenas (x–z faces, then the rest):
/// no allocation per cell, so building is cheaper and a hash bucket is 16 bytes smaller
/// than with a `Vec` each. A full block moves to one twice its size; freed blocks are
/// reused by size.
#[derive(Clone, Debug)]
struct CellLists<K> {
    blocks: HashMap<CellKey, Block, BuildHasherDefault<CellHasher>>,
    xz: Vec<Vec4>,
    tails: Vec<Tail<K>>,
    /// Starts of free blocks, by `log2(cap)`.
    free: Vec<Vec<u32>>,
}

impl<K> Default for CellLists<K> {
    fn default() -> Self {
        Self {
            blocks: HashMap::default(),
            xz: Vec::new(),
            tails: Vec::new(),
            free: Vec::new(),
        }
    }
}

impl<K: Copy + Eq> CellLists<K> {
    /// Number of non-empty cells.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.blocks.len()
    }

    #[cfg(test)]
    fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    fn reserve(&mut self, cells: usize, listings: usize) {
        self.blocks.reserve(cells);
        self.xz.reserve(listings);
        self.tails.reserve(listings);
    }

    /// The listings of `key`'s cell; `None` when it is empty.
    #[inline]
    fn get(&self, key: CellKey) -> Option<Slots<'_, K>> {
        let b = self.blocks.get(&key)?;
        let range = b.start as usize..(b.start + b.len) as usize;
        Some((self.xz.get(range.clone())?, self.tails.get(range)?))
    }

    /// Adds `listed` to `key`'s cell.
    fn push(&mut self, key: CellKey, listed: Listed<K>) {
        let (xz, tail) = listed.split();
        let block = self.blocks.entry(key).or_insert(Block {
            start: 0,
            len: 0,
            cap: 0,
        });
        if block.len == block.cap {
            let cap = (block.cap * 2).max(1);
            let start = take_block(&mut self.xz, &mut self.tails, &mut self.free, cap, tail);
            let old = block.start as usize..(block.start + block.len) as usize;
            self.xz.copy_within(old.clone(), start as usize);
            self.tails.copy_within(old, start as usize);
            if block.cap > 0 {
                free_block(&mut self.free, block.start, block.cap);
            }
            (block.start, block.cap) = (start, cap);
        }
        let at = (block.start + block.len) as usize;
        (self.xz[at], self.tails[at]) = (xz, tail);
        block.len += 1;
    }

    /// Slot of `id` in `block`, if listed there.
    fn find(&self, block: &Block, id: K) -> Option<usize> {
        let start = block.start as usize;
        let tails = &self.tails[start..start + block.len as usize];
        tails.iter().position(|t| t.id == id).map(|at| start + at)
    }

    /// Rewrites the copy of `listed.id` in `key`'s cell; false when it is not there.
    fn rewrite(&mut self, key: CellKey, listed: Listed<K>) -> bool {
        let Some(at) = self.blocks.get(&key).and_then(|b| self.find(b, listed.id)) else {
            return false;
        };
        (self.xz[at], self.tails[at]) = listed.split();
        true
    }

    /// Takes `id` out of `key`'s cell; an emptied cell is dropped (and its block freed)
    /// so moving boxes leave no trail.
    fn remove(&mut self, key: CellKey, id: K) {
        let Some(&block) = self.blocks.get(&key) else {
            return;
        };
        let Some(at) = self.find(&block, id) else {
            return;
        };
        let last = (block.start + block.len - 1) as usize;
        self.xz.swap(at, last);
        self.tails.swap(at, last);
        if block.len == 1 {
            free_block(&mut self.free, block.start, block.cap);
            self.blocks.remove(&key);
        } else if let Some(b) = self.blocks.get_mut(&key) {
            b.len -= 1;
        }
    }
}

/// A block of `cap` slots: a freed one of that size, or new ones at the arenas' end
/// (filled with `filler` until written).
fn take_block<K: Copy>(
    xz: &mut Vec<Vec4>,
    tails: &mut Vec<Tail<K>>,
    free: &mut [Vec<u32>],
    cap: u32,
    filler: Tail<K>,
) -> u32 {
    if let Some(start) = free
        .get_mut(cap.trailing_zeros() as usize)
        .and_then(Vec::pop)
    {
        return start;
    }
    let start = xz.len();
    xz.resize(start + cap as usize, Vec4::ZERO);
    tails.resize(start + cap as usize, filler);
    // Four billion listings would need over 100 GB; indices stay 32-bit to keep
    // buckets small.
    u32::try_from(start).unwrap_or(u32::MAX)
}

/// Returns a block to the free lists.
fn free_block(free: &mut Vec<Vec<u32>>, start: u32, cap: u32) {
    let class = cap.trailing_zeros() as usize;
    if free.len() <= class {
        free.resize_with(class + 1, Vec::new);
    }
    free[class].push(start);
}

/// Hierarchical-grid broad phase over static boxes keyed by `K`.
///
/// Each box is listed (with a copy of its bounds) in every cell it covers on the finest
/// level where that is at most [`LARGE_CELLS`] cells; level `l` has cells
/// [`LEVEL_RATIO`]`^l` times the base size, cells are hashed by level and integer
/// coordinates. Each level also keeps a plain list of its boxes: a level holding few
/// boxes (the floor's, say) is scanned rather than probed, and a box too big even for
/// the coarsest level lives only in such a list. A query probes the cells its region
/// covers and reports a box only in the first cell the box and region share, so no box
/// is reported twice and no scratch set is needed.
///
/// Cell coordinates are `floor(x · (1 / cell_size))` in f32, saturated into `i32`. That
/// map is monotone, which is all correctness needs: closed intervals that intersect get
/// cell ranges that intersect, at any magnitude (a 5 cm box at 1e5 m is found); the
/// exact closed-interval test on the stored boxes then decides.
///
/// Non-finite boxes are rejected: inserting one stores nothing (and drops any box the id
/// had), so [`BroadPhase::get`] returns `None` for it. A non-finite query region finds
/// nothing.
#[derive(Clone, Debug)]
pub struct BroadPhase<K: Copy + Eq + Hash + Ord> {
    cell_size: f32,
    /// `1 / cell size` of each grid level, finest first.
    inv_cell: Vec<f32>,
    /// The boxes of each grid level, then those too big for any (scanned by every query).
    lists: Vec<Vec<(K, Aabb)>>,
    /// Per grid level, a block of cells holding every cell that was ever listed: a
    /// query skips the rest of its range without a probe (the empty layer under a
    /// ground floor, say). It only grows, so removals never make it wrong.
    occupied: Vec<CellRange>,
    cells: CellLists<K>,
    entries: HashMap<K, Entry, BuildHasherDefault<IdHasher>>,
}

impl<K: Copy + Eq + Hash + Ord> BroadPhase<K> {
    /// Grid levels [`BroadPhase::new`] uses: 4 m cells up to 4 · 8⁵ m ≈ 131 km, so
    /// only boxes wider than about 400 km go to the always-scanned list.
    pub const LEVELS: usize = 6;

    /// An empty broad phase with cells of `cell_size` metres and [`Self::LEVELS`]
    /// levels. A non-finite or ≤ 0 size falls back to [`DEFAULT_CELL_SIZE`]; others are
    /// clamped to [`MIN_CELL_SIZE`]..=[`MAX_CELL_SIZE`].
    pub fn new(cell_size: f32) -> Self {
        Self::with_levels(cell_size, Self::LEVELS)
    }

    /// As [`BroadPhase::new`] with `levels` grid levels (clamped to 1..=[`Self::LEVELS`]).
    /// One level is the flat grid with every large box in the scanned list (what the
    /// benchmark compares against).
    pub fn with_levels(cell_size: f32, levels: usize) -> Self {
        let cell_size = if cell_size.is_finite() && cell_size > 0.0 {
            cell_size.clamp(MIN_CELL_SIZE, MAX_CELL_SIZE)
        } else {
            DEFAULT_CELL_SIZE
        };
        let levels = levels.clamp(1, Self::LEVELS);
        let inv_cell = (0..levels)
            .map(|l| 1.0 / (cell_size * LEVEL_RATIO.powi(l as i32)))
            .collect();
        Self {
            cell_size,
            inv_cell,
            lists: vec![Vec::new(); levels + 1],
            occupied: vec![EMPTY_RANGE; levels],
            cells: CellLists::default(),
            entries: HashMap::default(),
        }
    }

    /// The finest cell edge in metres actually used (after validation).
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Makes room for `boxes` more boxes of a few cells each, so a bulk load rehashes
    /// less as it grows. Cells are reserved for 1.5 per box (a sparse world of small
    /// boxes needs about 1.4), not one per listing: where boxes share cells (a dense
    /// level) a larger table is mostly empty buckets that a bulk load scatters its
    /// writes over (three per box cost the 100k-box builds 25–40 % more page faults).
    pub fn reserve(&mut self, boxes: usize) {
        self.entries.reserve(boxes);
        let cells = boxes.saturating_add(boxes / 2);
        self.cells.reserve(cells, boxes.saturating_mul(2));
        self.lists[0].reserve(boxes);
    }

    /// Inserts `id` with `aabb`, or moves it there if present (incrementally, as
    /// [`BroadPhase::update`]). A non-finite `aabb` removes `id` instead.
    pub fn insert(&mut self, id: K, aabb: Aabb) {
        if !aabb.is_finite() {
            self.remove(id);
            return;
        }
        let (level, cells) = self.place(&aabb);
        let mut entry = Entry {
            level,
            slot: self.lists[usize::from(level)].len() as u32,
        };
        // One hash lookup whether `id` is new or moves.
        let old = match self.entries.entry(id) {
            std::collections::hash_map::Entry::Occupied(mut slot) => {
                let old = *slot.get();
                if old.level == level {
                    entry.slot = old.slot;
                }
                slot.insert(entry);
                Some(old)
            }
            std::collections::hash_map::Entry::Vacant(slot) => {
                slot.insert(entry);
                None
            }
        };
        // The old box is still in its list slot: nothing below has moved it yet.
        let old = old.map(|old| self.placed(old));
        let entry = Placed {
            aabb,
            level,
            slot: entry.slot,
        };
        match old {
            Some(old) if old.level == level => {
                // Cells in both ranges keep their listing and only refresh the copy.
                let old_cells = self.cells_of(&old);
                if old_cells != cells {
                    self.unlist(id, &old, Some(cells));
                }
                self.lists[usize::from(level)][old.slot as usize].1 = aabb;
                self.list(id, &entry, cells, Some(old_cells));
            }
            _ => {
                if let Some(old) = old {
                    self.unlist(id, &old, None);
                    self.unslot(&old);
                }
                self.lists[usize::from(level)].push((id, aabb));
                self.list(id, &entry, cells, None);
            }
        }
    }

    /// Moves or resizes `id` (inserting it when absent, removing it when `aabb` is not
    /// finite). When the covered cells do not change it only rewrites the box's copies;
    /// otherwise only the cells left and entered change their lists.
    pub fn update(&mut self, id: K, aabb: Aabb) {
        self.insert(id, aabb);
    }

    /// Removes `id`; false when it was not present.
    pub fn remove(&mut self, id: K) -> bool {
        match self.entries.remove(&id) {
            Some(old) => {
                let old = self.placed(old);
                self.unlist(id, &old, None);
                self.unslot(&old);
                true
            }
            None => false,
        }
    }

    /// Number of boxes stored.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no box is stored.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The box stored for `id`; `None` when absent (or rejected as non-finite).
    pub fn get(&self, id: K) -> Option<Aabb> {
        let e = self.entries.get(&id)?;
        let list = self.lists.get(usize::from(e.level))?;
        list.get(e.slot as usize).map(|&(_, aabb)| aabb)
    }

    /// Every id whose box intersects-or-touches `region`, sorted ascending, no duplicates.
    /// `out` is cleared first and reused, so a warm `out` makes the query allocation-free.
    pub fn query(&self, region: &Aabb, out: &mut Vec<K>) {
        out.clear();
        if !region.is_finite() || self.is_empty() {
            return;
        }
        let hit = |b: &Aabb| b.intersects_or_touches(region);
        let query_xz = region_xz(region);
        for (level, list) in self.lists.iter().enumerate() {
            if list.is_empty() {
                continue;
            }
            let Some(&inv) = self.inv_cell.get(level) else {
                // The boxes too big for any level.
                out.extend(list.iter().filter(|(_, b)| hit(b)).map(|&(id, _)| id));
                continue;
            };
            let range = range_of(region, inv);
            if list.len() as u128 <= SCAN_PER_CELL.saturating_mul(range.count()) {
                out.extend(list.iter().filter(|(_, b)| hit(b)).map(|&(id, _)| id));
                continue;
            }
            let occupied = self.occupied[level];
            let probed = CellRange {
                lo: range.lo.max(occupied.lo),
                hi: range.hi.min(occupied.hi),
            };
            let level = level as u8;
            // All lookups first (each reading its cell's first listing), then all lists:
            // the lookups do not depend on each other, so their cache misses overlap
            // instead of queueing behind the previous cell's list.
            let mut found: [Option<Probed<K>>; PROBE_BATCH] = [None; PROBE_BATCH];
            let mut batch = 0;
            let drain = |found: &[Option<Probed<K>>], out: &mut Vec<K>| {
                for &(cell, _, (xz, tails)) in found.iter().flatten() {
                    for (faces, tail) in xz.iter().zip(tails) {
                        if !faces.cmple(query_xz).all()
                            || tail.y[0] > region.max.y
                            || tail.y[1] > -region.min.y
                        {
                            continue;
                        }
                        // Reported in the first cell the box and the region share only.
                        let min = Vec3::new(faces.x, tail.y[0], faces.y);
                        if floor_to_cells(min * inv).max(range.lo) == cell {
                            out.push(tail.id);
                        }
                    }
                }
            };
            probed.for_each(|cell| {
                let listed = self.cells.get(CellKey { cell, level });
                if let Some(slots @ (&[first, ..], _)) = listed {
                    found[batch] = Some((cell, first, slots));
                    batch += 1;
                    if batch == PROBE_BATCH {
                        drain(&found, out);
                        batch = 0;
                    }
                }
            });
            drain(&found[..batch], out);
        }
        out.sort_unstable();
    }

    /// The level a finite box goes to, the finest where it covers few enough cells
    /// (`levels` when none), and its cells there.
    fn place(&self, aabb: &Aabb) -> (u8, CellRange) {
        for (level, &inv) in self.inv_cell.iter().enumerate() {
            let cells = range_of(aabb, inv);
            if cells.count() <= LARGE_CELLS {
                return (level as u8, cells);
            }
        }
        (self.inv_cell.len() as u8, EMPTY_RANGE)
    }

    /// `entry` with its box, from its level's list.
    fn placed(&self, entry: Entry) -> Placed {
        let (level, slot) = (entry.level, entry.slot);
        let aabb = self.lists[usize::from(level)][slot as usize].1;
        Placed { aabb, level, slot }
    }

    /// The cells `entry`'s box covers on its level (none for the list of giants).
    fn cells_of(&self, entry: &Placed) -> CellRange {
        self.inv_cell
            .get(usize::from(entry.level))
            .map_or(EMPTY_RANGE, |&inv| range_of(&entry.aabb, inv))
    }

    /// Lists `id` in `range`, the cells of `entry`; in cells of `keep` it is already
    /// listed and only its copy of the bounds is rewritten.
    fn list(&mut self, id: K, entry: &Placed, range: CellRange, keep: Option<CellRange>) {
        if usize::from(entry.level) >= self.inv_cell.len() {
            return;
        }
        let occupied = &mut self.occupied[usize::from(entry.level)];
        *occupied = CellRange {
            lo: occupied.lo.min(range.lo),
            hi: occupied.hi.max(range.hi),
        };
        let (aabb, level, cells) = (entry.aabb, entry.level, &mut self.cells);
        range.for_each(|cell| {
            let key = CellKey { cell, level };
            let listed = Listed { id, aabb };
            if !keep.is_some_and(|k| k.contains(cell)) || !cells.rewrite(key, listed) {
                cells.push(key, listed);
            }
        });
    }

    /// Undoes [`Self::list`] for `old`, except in the cells of `keep`; emptied cells are
    /// dropped so moving boxes leave no trail.
    fn unlist(&mut self, id: K, old: &Placed, keep: Option<CellRange>) {
        if usize::from(old.level) >= self.inv_cell.len() {
            return;
        }
        let range = self.cells_of(old);
        let (level, cells) = (old.level, &mut self.cells);
        range.for_each(|cell| {
            if !keep.is_some_and(|k| k.contains(cell)) {
                cells.remove(CellKey { cell, level }, id);
            }
        });
    }

    /// Takes `old`'s box out of its level's list; the box moved into its slot gets the
    /// slot recorded.
    fn unslot(&mut self, old: &Placed) {
        let list = &mut self.lists[usize::from(old.level)];
        let slot = old.slot as usize;
        list.swap_remove(slot);
        if let Some(&(moved, _)) = list.get(slot)
            && let Some(e) = self.entries.get_mut(&moved)
        {
            e.slot = old.slot;
        }
    }
}

/// The cells a finite box covers with cells of `1 / inv` metres (see [`BroadPhase`]'s
/// doc for why f32 is enough).
#[inline]
fn range_of(aabb: &Aabb, inv: f32) -> CellRange {
    CellRange {
        lo: floor_to_cells(aabb.min * inv),
        hi: floor_to_cells(aabb.max * inv),
    }
}

/// `floor(v)` per axis as integers, saturated into `i32` (NaN gives 0), as
/// `v.floor().as_ivec3()` does; without SSE4.1 `f32::floor` is a library call per axis,
/// and this runs on every query and every reported hit.
#[inline]
fn floor_to_cells(v: Vec3) -> IVec3 {
    let truncated = v.as_ivec3();
    // Truncation rounds negative non-integers up: step those down one.
    let rounded_up = truncated.as_vec3().cmpgt(v);
    truncated.saturating_sub(IVec3::select(rounded_up, IVec3::ONE, IVec3::ZERO))
}

/// The oracle: the same answer by checking every box. Like [`BroadPhase::query`] it
/// clears `out`, skips non-finite boxes, finds nothing for a non-finite region, and
/// returns the ids sorted ascending without duplicates.
pub fn brute_force_query<K: Copy + Ord>(boxes: &[(K, Aabb)], region: &Aabb, out: &mut Vec<K>) {
    out.clear();
    if !region.is_finite() {
        return;
    }
    let hit = |b: &Aabb| b.is_finite() && b.intersects_or_touches(region);
    out.extend(boxes.iter().filter(|(_, b)| hit(b)).map(|&(id, _)| id));
    out.sort_unstable();
    out.dedup();
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    fn b(min: [f32; 3], max: [f32; 3]) -> Aabb {
        Aabb::new(Vec3::from(min), Vec3::from(max))
    }

    fn cube(min: f32, size: f32) -> Aabb {
        Aabb::new(Vec3::splat(min), Vec3::splat(min + size))
    }

    /// Boxes on each level, then in the list of boxes too big for any.
    fn counts(bp: &BroadPhase<u32>) -> Vec<usize> {
        bp.lists.iter().map(Vec::len).collect()
    }

    fn found(bp: &BroadPhase<u32>, region: &Aabb) -> Vec<u32> {
        let mut out = vec![99]; // stale content must be cleared
        bp.query(region, &mut out);
        out
    }

    #[test]
    fn floor_to_cells_matches_floor_everywhere() {
        let values = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.999_999_8,
            -2.999_999_8,
            1e-30,
            -1e-30,
            8_388_607.5,
            -8_388_607.5,
            2.1e9,
            -2.1e9,
            3e9,
            -3e9,
            1e38,
            -1e38,
            f32::MAX,
            f32::MIN,
            f32::NAN,
        ];
        for v in values {
            let want = Vec3::splat(v).floor().as_ivec3();
            assert_eq!(floor_to_cells(Vec3::splat(v)), want, "{v}");
        }
    }

    #[test]
    fn cell_size_is_validated() {
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(BroadPhase::<u32>::new(bad).cell_size(), DEFAULT_CELL_SIZE);
        }
        let sizes = [1e-9, 1e9, 2.5].map(|s| BroadPhase::<u32>::new(s).cell_size());
        assert_eq!(sizes, [MIN_CELL_SIZE, MAX_CELL_SIZE, 2.5]);
    }

    #[test]
    fn empty_zero_size_and_non_finite_regions() {
        let mut bp = BroadPhase::new(4.0);
        let point = cube(1.0, 0.0);
        assert!(found(&bp, &point).is_empty(), "empty structure");
        bp.insert(1, cube(0.0, 2.0));
        assert_eq!(found(&bp, &point), [1], "a zero-size region inside a box");
        assert_eq!(
            found(&bp, &cube(2.0, 0.0)),
            [1],
            "a point on the corner touches"
        );
        assert!(found(&bp, &b([f32::NAN, 0.0, 0.0], [1.0; 3])).is_empty());
        let everything = Aabb::new(Vec3::NEG_INFINITY, Vec3::INFINITY);
        assert!(
            found(&bp, &everything).is_empty(),
            "infinite region rejected"
        );
    }

    #[test]
    fn touching_across_a_cell_boundary_is_found() {
        let mut bp = BroadPhase::new(4.0);
        // The box ends exactly on the x = 4 cell boundary; the region starts there.
        bp.insert(7, b([2.0, 0.0, 0.0], [4.0, 1.0, 1.0]));
        assert_eq!(found(&bp, &b([4.0, 0.0, 0.0], [5.0, 1.0, 1.0])), [7]);
        assert!(found(&bp, &b([4.001, 0.0, 0.0], [5.0, 1.0, 1.0])).is_empty());
        // Negative coordinates floor towards −∞: −4.5 is in cell −2, −4 in cell −1.
        bp.insert(8, cube(-4.5, 0.5));
        assert_eq!(found(&bp, &cube(-4.0, 0.1)), [8]);
    }

    #[test]
    fn faces_stored_negated_still_touch_exactly() {
        // Listings keep −max.x, −max.z: a face at 0 against a region face at −0 (and
        // the reverse) must still touch, and a gap of one ulp must not.
        let mut bp = BroadPhase::new(4.0);
        bp.insert(1, b([-1.0, 0.0, -1.0], [0.0, 1.0, 0.0]));
        bp.insert(2, b([-0.0, 0.0, -0.0], [1.0, 1.0, 1.0]));
        assert_eq!(found(&bp, &b([-0.0, 0.5, -0.0], [0.5, 0.6, 0.5])), [1, 2]);
        assert_eq!(found(&bp, &b([-0.5, 0.5, -0.5], [0.0, 0.6, 0.0])), [1, 2]);
        let ulp = f32::from_bits(1);
        assert_eq!(found(&bp, &b([ulp, 0.5, ulp], [0.5, 0.6, 0.5])), [2]);
        assert_eq!(found(&bp, &b([-0.5, 0.5, -0.5], [-ulp, 0.6, -ulp])), [1]);
    }

    #[test]
    fn large_boxes_go_to_coarser_levels_and_only_giants_to_the_list() {
        let mut bp = BroadPhase::new(4.0);
        let floor = b([-30.0, -0.2, -30.0], [30.0, 0.0, 30.0]);
        bp.insert(1, floor);
        bp.insert(2, b([-5e3, -1.0, -5e3], [5e3, -0.5, 5e3]));
        bp.insert(3, b([1.0, 0.0, 1.0], [2.0, 1.0, 2.0]));
        bp.insert(4, b([-1e6, -1.0, -1e6], [1e6, 0.0, 1e6]));
        assert_eq!(
            counts(&bp),
            [1, 1, 0, 0, 1, 0, 1],
            "crate, floor, 10 km, 2000 km"
        );
        assert!(
            bp.cells.len() <= 1 + 8 + 4,
            "no box is listed in thousands of cells"
        );
        let feet = b([0.5, 0.0, 0.5], [1.1, 1.8, 1.1]);
        assert_eq!(found(&bp, &feet), [1, 3, 4]);
        assert_eq!(found(&bp, &b([4e3, -0.8, 4e3], [4e3, -0.7, 4e3])), [2, 4]);
        // Shrinking the floor moves it to the finest level; growing it moves it back.
        bp.update(1, cube(-1.0, 1.0));
        assert_eq!((counts(&bp)[1], found(&bp, &feet)), (0, vec![3, 4]));
        bp.update(1, floor);
        assert_eq!((counts(&bp)[1], found(&bp, &feet)), (1, vec![1, 3, 4]));
        assert!(bp.remove(2) && bp.remove(4));
        assert_eq!(counts(&bp), [1, 1, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn one_level_keeps_large_boxes_in_the_scanned_list() {
        let mut bp = BroadPhase::with_levels(4.0, 1);
        bp.insert(1, b([-30.0, -0.2, -30.0], [30.0, 0.0, 30.0]));
        bp.insert(3, b([1.0, 0.0, 1.0], [2.0, 1.0, 2.0]));
        assert_eq!(counts(&bp), [1, 1], "the floor is in the scanned list");
        assert_eq!(found(&bp, &b([0.5, 0.0, 0.5], [1.1, 1.8, 1.1])), [1, 3]);
        assert_eq!(counts(&BroadPhase::<u32>::with_levels(4.0, 99)).len(), 7);
        assert_eq!(counts(&BroadPhase::<u32>::with_levels(4.0, 0)).len(), 2);
    }

    #[test]
    fn non_finite_boxes_are_rejected() {
        let mut bp = BroadPhase::new(4.0);
        bp.insert(1, b([0.0, f32::NAN, 0.0], [1.0; 3]));
        assert_eq!((bp.len(), bp.get(1)), (0, None));
        bp.insert(2, cube(0.0, 1.0));
        bp.insert(2, Aabb::new(Vec3::ZERO, Vec3::splat(f32::INFINITY)));
        assert_eq!(
            bp.get(2),
            None,
            "a non-finite replacement drops the old box"
        );
        assert!(bp.is_empty() && bp.cells.is_empty());
    }

    #[test]
    fn small_box_at_one_hundred_kilometres() {
        let mut bp = BroadPhase::new(4.0);
        let at = Vec3::new(1e5, 3.0, -1e5);
        bp.insert(5, Aabb::new(at, at + Vec3::splat(0.05)));
        let player = Aabb::new(at - Vec3::new(0.6, 0.0, 0.6), at + Vec3::Y * 1.8);
        assert_eq!(found(&bp, &player), [5]);
        let far_corner = Aabb::new(at + Vec3::splat(0.05), at + Vec3::splat(0.05));
        assert_eq!(found(&bp, &far_corner), [5]);
        assert_eq!(found(&bp, &player.swept(Vec3::X * -2.0)), [5]);
    }

    #[test]
    fn insert_replace_update_remove() {
        let mut bp = BroadPhase::new(1.0);
        bp.insert(1, cube(0.0, 0.5));
        bp.insert(1, cube(10.0, 0.5));
        assert_eq!(bp.len(), 1);
        assert!(found(&bp, &cube(0.0, 0.5)).is_empty(), "old cells emptied");
        let cells_before = bp.cells.len();
        bp.update(1, cube(10.1, 0.5));
        assert_eq!(bp.cells.len(), cells_before, "same cells: nothing relinked");
        assert_eq!(bp.get(1), Some(cube(10.1, 0.5)));
        assert!(found(&bp, &cube(10.0, 0.05)).is_empty(), "copies moved");
        bp.update(1, cube(10.7, 0.5));
        assert_eq!(found(&bp, &cube(11.0, 0.1)), [1]);
        assert!(bp.remove(1) && !bp.remove(1));
        assert!(bp.is_empty() && bp.cells.is_empty() && bp.get(1).is_none());
    }

    #[test]
    fn boxes_spanning_many_cells_are_reported_once() {
        let mut bp = BroadPhase::new(1.0);
        bp.insert(3, cube(-1.5, 3.0));
        bp.insert(1, cube(-0.2, 0.4));
        assert_eq!(found(&bp, &cube(-2.0, 4.0)), [1, 3]);
        // A region of a billion cells takes the test-every-box path: same answer.
        assert_eq!(found(&bp, &cube(-500.0, 1000.0)), [1, 3]);
    }

    /// Offsets within a cluster; some on half-metre grid lines, so faces touch exactly
    /// and land on cell boundaries.
    fn offset() -> impl Strategy<Value = f32> {
        prop_oneof![2 => -4.0f32..4.0, 1 => (-8i32..8).prop_map(|v| v as f32 * 0.5)]
    }

    /// A point near the origin or near ±1e5 m.
    fn point() -> impl Strategy<Value = Vec3> {
        let c = prop_oneof![3 => Just(Vec3::ZERO), 1 => Just(Vec3::new(1e5, 0.0, -1e5)),
            1 => Just(Vec3::new(-1e5, 1e5, 1e5))];
        (c, offset(), offset(), offset()).prop_map(|(c, x, y, z)| c + Vec3::new(x, y, z))
    }

    /// Boxes of 0..4 m (some of zero or half-metre size), slabs up to 20 km, giant
    /// slabs up to 4000 km (too big for every level), NaN.
    fn any_box() -> impl Strategy<Value = Aabb> {
        let extent = || prop_oneof![6 => 0.0f32..4.0, 1 => Just(0.0), 1 => Just(0.5)];
        let sized = (point(), extent(), extent(), extent())
            .prop_map(|(p, w, h, d)| Aabb::new(p, p + Vec3::new(w, h, d)));
        let reach = prop_oneof![8 => 0.0f32..1e4, 1 => 1e5f32..2e6];
        let slab = (point(), reach, 0.0f32..2.0)
            .prop_map(|(p, r, t)| Aabb::from_center_half_extents(p, Vec3::new(r, t, r)));
        let broken = Just(b([0.0, f32::NAN, 0.0], [1.0; 3]));
        prop_oneof![24 => sized, 3 => slab, 1 => broken]
    }

    #[derive(Clone, Debug)]
    enum Op {
        Insert(u16, Aabb),
        Update(u16, Aabb),
        Remove(u16),
        Query(Aabb),
    }

    fn op() -> impl Strategy<Value = Op> {
        let wide = (point(), 0.0f32..12.0)
            .prop_map(|(p, r)| Op::Query(Aabb::from_center_half_extents(p, Vec3::splat(r))));
        prop_oneof![
            4 => (0u16..40, any_box()).prop_map(|(i, b)| Op::Insert(i, b)),
            2 => (0u16..40, any_box()).prop_map(|(i, b)| Op::Update(i, b)),
            1 => (0u16..40).prop_map(Op::Remove),
            3 => any_box().prop_map(Op::Query),
            1 => wide,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 192,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Random worlds and edits: every query equals the brute-force oracle.
        #[test]
        fn query_matches_brute_force(
            size in prop_oneof![Just(4.0f32), Just(0.5), Just(1.0), Just(37.0), Just(f32::NAN)],
            levels in 1usize..=6,
            ops in prop::collection::vec(op(), 1..80),
        ) {
            let mut bp = BroadPhase::with_levels(size, levels);
            let mut model: BTreeMap<u16, Aabb> = BTreeMap::new();
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for op in ops {
                match op {
                    Op::Insert(id, b) | Op::Update(id, b) => {
                        if matches!(op, Op::Insert(..)) { bp.insert(id, b) } else { bp.update(id, b) }
                        if b.is_finite() { model.insert(id, b); } else { model.remove(&id); }
                    }
                    Op::Remove(id) => prop_assert_eq!(bp.remove(id), model.remove(&id).is_some()),
                    Op::Query(region) => {
                        let boxes: Vec<(u16, Aabb)> = model.iter().map(|(&k, &b)| (k, b)).collect();
                        bp.query(&region, &mut got);
                        brute_force_query(&boxes, &region, &mut want);
                        prop_assert_eq!(&got, &want, "region {:?}", region);
                    }
                }
                prop_assert_eq!(bp.len(), model.len());
            }
            for id in 0..40 {
                prop_assert_eq!(bp.get(id), model.get(&id).copied());
            }
        }
    }
}
