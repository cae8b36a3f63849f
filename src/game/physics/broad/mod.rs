//! Broad phase over static boxes: which boxes may touch a region, at a cost that grows
//! with the number of nearby boxes rather than all boxes.
//!
//! A hierarchy of uniform grids: 4 m cells for ordinary boxes, and levels 8×, 64×, …
//! coarser for boxes that would cover too many fine cells (floors, long walls), so a
//! level made of large pieces is indexed as well as one made of crates.
//! `vidda bench physics` measures it against a BVH and a linear scan.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash};

use glam::{IVec3, Vec3};

use super::aabb::Aabb;

mod cells;
use cells::*;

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
        self.insert_with(id, aabb, true);
    }

    /// The same as [`BroadPhase::insert`] of each box in order. Into an empty broad
    /// phase (a level loading) the cells are filled in one go afterwards: every cell's
    /// listings are counted, then written once into a block of the right size, instead
    /// of growing each block listing by listing.
    pub fn extend(&mut self, boxes: impl IntoIterator<Item = (K, Aabb)>) {
        let bulk = self.is_empty();
        for (id, aabb) in boxes {
            self.insert_with(id, aabb, !bulk);
        }
        if bulk {
            self.list_all();
        }
    }

    /// [`BroadPhase::insert`]; with `listing` false the box goes into its level's list
    /// and the id map only, and [`Self::list_all`] lists its cells later. (While a bulk
    /// load lists nothing, the `unlist` of a replaced box finds no cell to change.)
    fn insert_with(&mut self, id: K, aabb: Aabb, listing: bool) {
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
                if listing {
                    self.list(id, &entry, cells, Some(old_cells));
                }
            }
            _ => {
                if let Some(old) = old {
                    self.unlist(id, &old, None);
                    self.unslot(&old);
                }
                self.lists[usize::from(level)].push((id, aabb));
                if listing {
                    self.list(id, &entry, cells, None);
                }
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
        self.occupied[usize::from(entry.level)].grow(range);
        let (aabb, level, cells) = (entry.aabb, entry.level, &mut self.cells);
        range.for_each(|cell| {
            let key = CellKey { cell, level };
            let listed = Listed { id, aabb };
            if !keep.is_some_and(|k| k.contains(cell)) || !cells.rewrite(key, listed) {
                cells.push(key, listed);
            }
        });
    }

    /// Lists every box of every grid level in its cells, into empty cell lists (see
    /// [`BroadPhase::extend`]).
    fn list_all(&mut self) {
        let boxes: usize = self.lists.iter().map(Vec::len).sum();
        // Small boxes cover 1–8 cells; most cover one or two.
        let mut fill = CellFill::new(&mut self.cells, boxes.saturating_mul(2));
        for (level, (list, &inv)) in self.lists.iter().zip(&self.inv_cell).enumerate() {
            for &(id, aabb) in list {
                let range = range_of(&aabb, inv);
                self.occupied[level].grow(range);
                let level = level as u8;
                range.for_each(|cell| fill.count(CellKey { cell, level }, Listed { id, aabb }));
            }
        }
        self.cells.fill(fill);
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
mod tests;
