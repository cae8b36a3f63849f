//! The grid's storage: cell keys and their hasher, cell ranges, the per-cell listings
//! and box entries, and the cell lists (one block of listings per cell, blocks recycled
//! by size class).

use std::collections::HashMap;
use std::hash::{BuildHasher, BuildHasherDefault, Hash, Hasher};

use glam::{IVec3, Vec4};

use super::Aabb;

/// Integer coordinates of one grid cell and its level, hashed as one mixed word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct CellKey {
    pub(super) cell: IVec3,
    pub(super) level: u8,
}

impl Hash for CellKey {
    #[inline]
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
pub(super) struct CellHasher(u64);

impl Hasher for CellHasher {
    #[inline]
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

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = self.0.rotate_left(23) ^ v;
    }
}

/// The inclusive block of cells a box covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct CellRange {
    pub(super) lo: IVec3,
    pub(super) hi: IVec3,
}

impl CellRange {
    /// Number of cells, exact even for ranges spanning all of `i32` (0 when empty).
    #[inline]
    pub(super) fn count(&self) -> u128 {
        let span = |a: usize| (i64::from(self.hi[a]) - i64::from(self.lo[a]) + 1).max(0) as u128;
        span(0) * span(1) * span(2)
    }

    pub(super) fn contains(&self, cell: IVec3) -> bool {
        cell.cmpge(self.lo).all() && cell.cmple(self.hi).all()
    }

    /// Grows the range to hold `other` too.
    pub(super) fn grow(&mut self, other: CellRange) {
        self.lo = self.lo.min(other.lo);
        self.hi = self.hi.max(other.hi);
    }

    /// Calls `f` for every cell of the range.
    #[inline]
    pub(super) fn for_each(&self, mut f: impl FnMut(IVec3)) {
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
pub(super) const EMPTY_RANGE: CellRange = CellRange {
    lo: IVec3::MAX,
    hi: IVec3::MIN,
};

/// A box's copy in one cell, so a query reads candidates without another lookup. Its
/// first cell (where a query reports it) is recomputed from the bounds rather than
/// stored: 12 bytes less per copy is worth more than the multiply it saves.
#[derive(Clone, Copy, Debug)]
pub(super) struct Listed<K> {
    pub(super) id: K,
    pub(super) aabb: Aabb,
}

/// A listing's x and z faces as `[min.x, min.z, −max.x, −max.z]`: one 4-lane `≤`
/// against [`region_xz`] of a region is the exact closed-interval test on both axes
/// (negation is exact), and most listings a query reads fail it, so they cost 16 bytes.
pub(super) fn listed_xz(aabb: &Aabb) -> Vec4 {
    Vec4::new(aabb.min.x, aabb.min.z, -aabb.max.x, -aabb.max.z)
}

/// The region side of [`listed_xz`]'s test: `[max.x, max.z, −min.x, −min.z]`.
pub(super) fn region_xz(region: &Aabb) -> Vec4 {
    Vec4::new(region.max.x, region.max.z, -region.min.x, -region.min.z)
}

/// The rest of a listing, read only when its x–z test passes: `min.y`, `−max.y` and
/// the id.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tail<K> {
    pub(super) y: [f32; 2],
    pub(super) id: K,
}

impl<K: Copy> Listed<K> {
    pub(super) fn split(&self) -> (Vec4, Tail<K>) {
        let y = [self.aabb.min.y, -self.aabb.max.y];
        (listed_xz(&self.aabb), Tail { y, id: self.id })
    }
}

/// Where a stored box is: its level (`levels` means the list of boxes too big for every
/// level) and its slot in that level's box list, which holds the box. Eight bytes: the
/// bounds and cells are looked up or recomputed ([`BroadPhase::placed`]), and a small
/// entry makes bulk loads miss the cache less.
#[derive(Clone, Copy, Debug)]
pub(super) struct Entry {
    pub(super) level: u8,
    pub(super) slot: u32,
}

/// An [`Entry`] with its box.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placed {
    pub(super) aabb: Aabb,
    pub(super) level: u8,
    pub(super) slot: u32,
}

/// A query scans a level's box list instead of probing its cells when the list holds at
/// most this many boxes per cell the region covers: a contiguous box test costs a few
/// ns, a cell probe a hash and usually a cache miss.
pub(super) const SCAN_PER_CELL: u128 = 8;

/// Cells a query looks up before it reads their lists.
pub(super) const PROBE_BATCH: usize = 8;

/// A looked-up cell: its coordinates, its first listing's x–z faces (read at lookup, so
/// the cache miss starts early) and its listings.
pub(super) type Probed<'a, K> = (IVec3, Vec4, Slots<'a, K>);

/// One cell's listings: their x–z faces and, in the same order, the rest.
pub(super) type Slots<'a, K> = (&'a [Vec4], &'a [Tail<K>]);

/// Hasher for ids (entities, integers): the same folded multiply as [`CellHasher`].
/// Ids are not attacker-chosen, so SipHash's flood resistance buys nothing here.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct IdHasher(u64);

impl Hasher for IdHasher {
    #[inline]
    fn finish(&self) -> u64 {
        CellHasher(self.0).finish()
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    #[inline]
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = self.0.rotate_left(23) ^ v;
    }

    #[inline]
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// Where one cell's listings lie in [`CellLists`]'s arenas: a block of `cap` (a power
/// of two) slots from `start`, the first `len` in use.
#[derive(Clone, Copy, Debug)]
pub(super) struct Block {
    pub(super) start: u32,
    pub(super) len: u32,
    pub(super) cap: u32,
}

/// Bits of [`CellLists::marked`]: 64 KiB, which stays in the L2 cache.
const MARK_BITS: usize = 1 << 19;

/// Every cell's listings, in blocks of two parallel arenas (x–z faces, then the rest):
/// no allocation per cell, so building is cheaper and a hash bucket is 16 bytes smaller
/// than with a `Vec` each. A full block moves to one twice its size; freed blocks are
/// reused by size.
#[derive(Clone, Debug)]
pub(super) struct CellLists<K> {
    pub(super) blocks: HashMap<CellKey, Block, BuildHasherDefault<CellHasher>>,
    /// One bit per hash of every cell ever listed (a Bloom filter of one hash): most
    /// cells a query covers are empty, and a clear bit answers that from a small table
    /// where the block table would miss the cache. Bits are never cleared, so a cell
    /// emptied since only costs its lookup.
    marked: Vec<u64>,
    pub(super) xz: Vec<Vec4>,
    pub(super) tails: Vec<Tail<K>>,
    /// Starts of free blocks, by `log2(cap)`.
    pub(super) free: Vec<Vec<u32>>,
}

impl<K> Default for CellLists<K> {
    fn default() -> Self {
        Self {
            blocks: HashMap::default(),
            marked: Vec::new(),
            xz: Vec::new(),
            tails: Vec::new(),
            free: Vec::new(),
        }
    }
}

impl<K: Copy + Eq> CellLists<K> {
    /// Number of non-empty cells.
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.blocks.len()
    }

    #[cfg(test)]
    pub(super) fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    pub(super) fn reserve(&mut self, cells: usize, listings: usize) {
        self.blocks.reserve(cells);
        self.xz.reserve(listings);
        self.tails.reserve(listings);
    }

    /// Where `key`'s bit is in [`Self::marked`]: a word and a mask.
    #[inline]
    fn mark_of(&self, key: CellKey) -> (usize, u64) {
        let bit = (self.blocks.hasher().hash_one(key) >> 32) as usize & (MARK_BITS - 1);
        (bit / 64, 1 << (bit % 64))
    }

    /// Marks `key`'s cell as listed (see [`Self::marked`]).
    fn mark(&mut self, key: CellKey) {
        if self.marked.is_empty() {
            self.marked = vec![0; MARK_BITS / 64];
        }
        let (word, mask) = self.mark_of(key);
        self.marked[word] |= mask;
    }

    /// The listings of `key`'s cell; `None` when it is empty.
    #[inline]
    pub(super) fn get(&self, key: CellKey) -> Option<Slots<'_, K>> {
        let (word, mask) = self.mark_of(key);
        if self.marked.get(word)? & mask == 0 {
            return None;
        }
        let b = self.blocks.get(&key)?;
        let range = b.start as usize..(b.start + b.len) as usize;
        Some((self.xz.get(range.clone())?, self.tails.get(range)?))
    }

    /// Adds `listed` to `key`'s cell.
    pub(super) fn push(&mut self, key: CellKey, listed: Listed<K>) {
        self.mark(key);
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
    pub(super) fn find(&self, block: &Block, id: K) -> Option<usize> {
        let start = block.start as usize;
        let tails = &self.tails[start..start + block.len as usize];
        tails.iter().position(|t| t.id == id).map(|at| start + at)
    }

    /// Rewrites the copy of `listed.id` in `key`'s cell; false when it is not there.
    pub(super) fn rewrite(&mut self, key: CellKey, listed: Listed<K>) -> bool {
        let Some(at) = self.blocks.get(&key).and_then(|b| self.find(b, listed.id)) else {
            return false;
        };
        (self.xz[at], self.tails[at]) = listed.split();
        true
    }

    /// Takes `id` out of `key`'s cell; an emptied cell is dropped (and its block freed)
    /// so moving boxes leave no trail.
    pub(super) fn remove(&mut self, key: CellKey, id: K) {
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

/// Listings gathered for [`CellLists::fill`]: each cell's block holds its number (in
/// `start`) until the counts are known.
pub(super) struct CellFill<K> {
    blocks: HashMap<CellKey, Block, BuildHasherDefault<CellHasher>>,
    counts: Vec<u32>,
    listings: Vec<(u32, Listed<K>)>,
}

impl<K: Copy> CellFill<K> {
    /// Gathers into the (empty) block table of `cells`, keeping what
    /// [`CellLists::reserve`] made room for, with room for `listings`.
    pub(super) fn new(cells: &mut CellLists<K>, listings: usize) -> Self {
        let mut blocks = std::mem::take(&mut cells.blocks);
        blocks.clear();
        Self {
            blocks,
            counts: Vec::with_capacity(listings),
            listings: Vec::with_capacity(listings),
        }
    }

    /// Notes `listed` for `key`'s cell.
    pub(super) fn count(&mut self, key: CellKey, listed: Listed<K>) {
        let next = self.counts.len() as u32;
        let number = self
            .blocks
            .entry(key)
            .or_insert(Block {
                start: next,
                len: 0,
                cap: 0,
            })
            .start;
        if number == next {
            self.counts.push(0);
        }
        self.counts[number as usize] += 1;
        self.listings.push((number, listed));
    }
}

impl<K: Copy + Eq> CellLists<K> {
    /// Replaces empty cell lists by `fill`'s listings: one block per cell, its size the
    /// power of two at or above its count (what [`CellLists::push`] grows by).
    pub(super) fn fill(&mut self, fill: CellFill<K>) {
        let CellFill {
            mut blocks,
            counts,
            listings,
        } = fill;
        let Some(&(_, first)) = listings.first() else {
            return;
        };
        let mut starts = Vec::with_capacity(counts.len());
        let mut total = 0u32;
        for &count in &counts {
            starts.push(total);
            total = total.saturating_add(count.next_power_of_two());
        }
        for (&key, block) in blocks.iter_mut() {
            self.mark(key);
            let number = block.start as usize;
            (block.len, block.cap) = (counts[number], counts[number].next_power_of_two());
            block.start = starts[number];
        }
        let (_, filler) = first.split();
        self.xz = vec![Vec4::ZERO; total as usize];
        self.tails = vec![filler; total as usize];
        for (number, listed) in listings {
            let at = &mut starts[number as usize];
            (self.xz[*at as usize], self.tails[*at as usize]) = listed.split();
            *at += 1;
        }
        self.blocks = blocks;
        self.free.clear();
    }
}

/// A block of `cap` slots: a freed one of that size, or new ones at the arenas' end
/// (filled with `filler` until written).
pub(super) fn take_block<K: Copy>(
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
pub(super) fn free_block(free: &mut Vec<Vec<u32>>, start: u32, cap: u32) {
    let class = cap.trailing_zeros() as usize;
    if free.len() <= class {
        free.resize_with(class + 1, Vec::new);
    }
    free[class].push(start);
}
