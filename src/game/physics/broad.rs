//! Broad phase over static boxes: which boxes may touch a region, at a cost that grows
//! with the number of nearby boxes rather than all boxes.
//!
//! A uniform grid of 4 m cells was chosen by measurement (the table is in
//! `bench::broad`'s docs): for a player step's swept query at 1M boxes it takes ≈ 0.7 µs
//! against 1.4 µs for a median-split BVH, 28 µs for sweep-and-prune on x and 14.6 ms for
//! brute force; 2 m cells query alike but build 2.3× slower, 1 m and 8 m query ≈ 2× slower.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use glam::IVec3;

use super::aabb::Aabb;

/// Cell edge in metres used when [`BroadPhase::new`] gets a non-finite or non-positive size.
pub const DEFAULT_CELL_SIZE: f32 = 4.0;

/// Smallest accepted cell edge in metres; smaller requests are raised to it.
pub const MIN_CELL_SIZE: f32 = 0.01;

/// Largest accepted cell edge in metres; larger requests are lowered to it.
pub const MAX_CELL_SIZE: f32 = 1.0e6;

/// A box covering more cells than this goes to the "large" list that every query scans,
/// instead of being written into each cell. With 4 m cells a 0.3..3 m box covers 1–8
/// cells, while a 60 × 0.2 × 60 m floor covers ≥ 225 and a 10 km floor millions: large.
pub const LARGE_CELLS: u128 = 64;

/// Integer coordinates of one grid cell, hashed as a single mixed word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CellKey(IVec3);

impl Hash for CellKey {
    fn hash<H: Hasher>(&self, state: &mut H) {
        // Odd multipliers spread neighbouring cells; the hasher folds the result.
        let [x, y, z] = self.0.to_array().map(|v| v as u32 as u64);
        state.write_u64(
            x.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ y.wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
                ^ z.wrapping_mul(0x1656_67B1_9E37_79F9),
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
    /// Number of cells, exact even for ranges spanning all of `i32`.
    fn count(&self) -> u128 {
        let span = |a: usize| (i64::from(self.hi[a]) - i64::from(self.lo[a]) + 1) as u128;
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

/// A box's copy in one cell, so a query reads candidates without another lookup.
#[derive(Clone, Copy, Debug)]
struct Listed<K> {
    id: K,
    aabb: Aabb,
    /// First cell of the box: a query reports it only in `lo.max(query_lo)`.
    lo: IVec3,
}

/// Where a stored box is listed.
#[derive(Clone, Copy, Debug)]
struct Entry {
    aabb: Aabb,
    cells: CellRange,
    large: bool,
}

/// Uniform-grid broad phase over static boxes keyed by `K`.
///
/// Each box is listed (with a copy of its bounds) in every cell it covers, cells hashed
/// by integer coordinates, unless it covers more than [`LARGE_CELLS`] cells: those live
/// in one list that each query scans. A query probes the cells its region covers and
/// reports a box only in the first cell the box and region share, so no box is reported
/// twice and no scratch set is needed.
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
    inv_cell: f32,
    cells: HashMap<CellKey, Vec<Listed<K>>, BuildHasherDefault<CellHasher>>,
    entries: HashMap<K, Entry>,
    large: Vec<(K, Aabb)>,
}

impl<K: Copy + Eq + Hash + Ord> BroadPhase<K> {
    /// An empty broad phase with cells of `cell_size` metres. A non-finite or ≤ 0 size
    /// falls back to [`DEFAULT_CELL_SIZE`]; others are clamped to
    /// [`MIN_CELL_SIZE`]..=[`MAX_CELL_SIZE`].
    pub fn new(cell_size: f32) -> Self {
        let cell_size = if cell_size.is_finite() && cell_size > 0.0 {
            cell_size.clamp(MIN_CELL_SIZE, MAX_CELL_SIZE)
        } else {
            DEFAULT_CELL_SIZE
        };
        Self {
            cell_size,
            inv_cell: 1.0 / cell_size,
            cells: HashMap::default(),
            entries: HashMap::new(),
            large: Vec::new(),
        }
    }

    /// The cell edge in metres actually used (after validation).
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Inserts `id` with `aabb`, or moves it there if present (incrementally, as
    /// [`BroadPhase::update`]). A non-finite `aabb` removes `id` instead.
    pub fn insert(&mut self, id: K, aabb: Aabb) {
        if !aabb.is_finite() {
            self.remove(id);
            return;
        }
        let cells = self.range_of(&aabb);
        let new = Entry {
            aabb,
            cells,
            large: cells.count() > LARGE_CELLS,
        };
        // Cells in both the old and new range keep their listing and only refresh it.
        let keep = match self.entries.insert(id, new) {
            Some(old) if old.large == new.large => {
                if !new.large && old.cells != cells {
                    self.unlist(id, old, Some(cells));
                }
                Some(old.cells)
            }
            Some(old) => {
                self.unlist(id, old, None);
                None
            }
            None => None,
        };
        self.list(id, new, keep);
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
                self.unlist(id, old, None);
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
        self.entries.get(&id).map(|e| e.aabb)
    }

    /// Every id whose box intersects-or-touches `region`, sorted ascending, no duplicates.
    /// `out` is cleared first and reused, so a warm `out` makes the query allocation-free.
    pub fn query(&self, region: &Aabb, out: &mut Vec<K>) {
        out.clear();
        if !region.is_finite() || self.is_empty() {
            return;
        }
        let hit = |b: &Aabb| b.intersects_or_touches(region);
        out.extend(self.large.iter().filter(|(_, b)| hit(b)).map(|&(id, _)| id));
        let range = self.range_of(region);
        let small = self.entries.len() - self.large.len();
        if range.count() > small as u128 {
            // More cells to probe than boxes to test: testing every box is cheaper.
            let boxes = self
                .entries
                .iter()
                .filter(|(_, e)| !e.large && hit(&e.aabb));
            out.extend(boxes.map(|(&id, _)| id));
        } else {
            range.for_each(|cell| {
                let Some(list) = self.cells.get(&CellKey(cell)) else {
                    return;
                };
                let first_shared = |l: &&Listed<K>| l.lo.max(range.lo) == cell;
                let found = list.iter().filter(first_shared).filter(|l| hit(&l.aabb));
                out.extend(found.map(|l| l.id));
            });
        }
        out.sort_unstable();
    }

    /// The cells a finite box covers (see the type's doc for why f32 is enough).
    fn range_of(&self, aabb: &Aabb) -> CellRange {
        CellRange {
            lo: (aabb.min * self.inv_cell).floor().as_ivec3(),
            hi: (aabb.max * self.inv_cell).floor().as_ivec3(),
        }
    }

    /// Lists `id` where `entry` says; in cells of `keep` it is already listed and only
    /// its copy of the bounds is rewritten.
    fn list(&mut self, id: K, entry: Entry, keep: Option<CellRange>) {
        let aabb = entry.aabb;
        if entry.large {
            match self.large.iter_mut().find(|(k, _)| *k == id) {
                Some(listed) => listed.1 = aabb,
                None => self.large.push((id, aabb)),
            }
            return;
        }
        let (map, lo) = (&mut self.cells, entry.cells.lo);
        entry.cells.for_each(|cell| {
            let list = map.entry(CellKey(cell)).or_default();
            let old = keep.filter(|k| k.contains(cell));
            match old.and_then(|_| list.iter_mut().find(|l| l.id == id)) {
                Some(listed) => *listed = Listed { id, aabb, lo },
                None => list.push(Listed { id, aabb, lo }),
            }
        });
    }

    /// Undoes [`Self::list`] for `old`, except in the cells of `keep`; emptied cells are
    /// dropped so moving boxes leave no trail.
    fn unlist(&mut self, id: K, old: Entry, keep: Option<CellRange>) {
        if old.large {
            self.large.retain(|(k, _)| *k != id);
            return;
        }
        let map = &mut self.cells;
        old.cells.for_each(|cell| {
            if keep.is_some_and(|k| k.contains(cell)) {
                return;
            }
            let key = CellKey(cell);
            if let Some(list) = map.get_mut(&key) {
                list.retain(|l| l.id != id);
                if list.is_empty() {
                    map.remove(&key);
                }
            }
        });
    }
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
    use glam::Vec3;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    fn b(min: [f32; 3], max: [f32; 3]) -> Aabb {
        Aabb::new(Vec3::from(min), Vec3::from(max))
    }

    fn cube(min: f32, size: f32) -> Aabb {
        Aabb::new(Vec3::splat(min), Vec3::splat(min + size))
    }

    fn found(bp: &BroadPhase<u32>, region: &Aabb) -> Vec<u32> {
        let mut out = vec![99]; // stale content must be cleared
        bp.query(region, &mut out);
        out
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
    fn huge_boxes_go_to_the_large_list() {
        let mut bp = BroadPhase::new(4.0);
        let floor = b([-30.0, -0.2, -30.0], [30.0, 0.0, 30.0]);
        bp.insert(1, floor);
        bp.insert(2, b([-5e3, -1.0, -5e3], [5e3, -0.5, 5e3]));
        bp.insert(3, b([1.0, 0.0, 1.0], [2.0, 1.0, 2.0]));
        assert_eq!(bp.large.len(), 2);
        assert!(bp.cells.len() <= 8, "only the small box is in cells");
        let feet = b([0.5, 0.0, 0.5], [1.1, 1.8, 1.1]);
        assert_eq!(found(&bp, &feet), [1, 3]);
        assert_eq!(found(&bp, &b([4e3, -0.8, 4e3], [4e3, -0.7, 4e3])), [2]);
        // Shrinking the floor moves it into cells; growing it back moves it out.
        bp.update(1, cube(-1.0, 1.0));
        assert_eq!((bp.large.len(), found(&bp, &feet)), (1, vec![3]));
        bp.update(1, floor);
        assert_eq!((bp.large.len(), found(&bp, &feet)), (2, vec![1, 3]));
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

    /// Boxes of 0..4 m (some of zero or half-metre size), huge slabs up to 20 km, NaN.
    fn any_box() -> impl Strategy<Value = Aabb> {
        let extent = || prop_oneof![6 => 0.0f32..4.0, 1 => Just(0.0), 1 => Just(0.5)];
        let sized = (point(), extent(), extent(), extent())
            .prop_map(|(p, w, h, d)| Aabb::new(p, p + Vec3::new(w, h, d)));
        let slab = (point(), 0.0f32..1e4, 0.0f32..2.0)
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
            ops in prop::collection::vec(op(), 1..80),
        ) {
            let mut bp = BroadPhase::new(size);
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
