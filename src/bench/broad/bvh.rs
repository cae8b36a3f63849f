//! The bounding-volume hierarchy `vidda bench physics` measures the grid against (see
//! `bench/broad.rs`).

use crate::game::physics::aabb::Aabb;

/// A bounding-volume hierarchy over static boxes: binned surface-area-heuristic build
/// (16 bins per axis, at most 4 boxes per leaf), nodes in depth-first order (a left
/// child follows its parent), traversal with a fixed stack. The reference the grid is
/// measured against: the structure a physics engine would reach for.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<BvhNode>,
    items: Vec<(Aabb, u32)>,
}

/// 32 bytes: the bounds, then either the first item and a count (a leaf) or the index
/// of the right child and a count of 0.
#[derive(Clone, Copy, Debug)]
struct BvhNode {
    bounds: Aabb,
    first_or_right: u32,
    count: u32,
}

/// Items per leaf at most.
const LEAF_ITEMS: usize = 4;
/// SAH bins per axis.
const BINS: usize = 16;

impl Bvh {
    /// Builds the hierarchy over `boxes` (non-finite boxes are skipped).
    pub fn build(boxes: &[(u32, Aabb)]) -> Self {
        let mut items: Vec<(Aabb, u32)> = boxes
            .iter()
            .filter(|(_, b)| b.is_finite())
            .map(|&(id, b)| (b, id))
            .collect();
        let mut nodes = Vec::with_capacity(2 * items.len() / LEAF_ITEMS + 1);
        if !items.is_empty() {
            let n = items.len();
            build_node(&mut items, 0, n, &mut nodes);
        }
        Self { nodes, items }
    }

    /// Every id whose box intersects-or-touches `region` (order of the leaves).
    pub fn query(&self, region: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        if self.nodes.is_empty() || !region.is_finite() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 0;
        let mut at = 0usize;
        loop {
            let node = &self.nodes[at];
            if node.count > 0 {
                let first = node.first_or_right as usize;
                let leaf = &self.items[first..first + node.count as usize];
                out.extend(
                    leaf.iter()
                        .filter(|(b, _)| b.intersects_or_touches(region))
                        .map(|&(_, id)| id),
                );
            } else {
                let (left, right) = (at + 1, node.first_or_right as usize);
                let hit_left = self.nodes[left].bounds.intersects_or_touches(region);
                let hit_right = self.nodes[right].bounds.intersects_or_touches(region);
                match (hit_left, hit_right) {
                    (true, true) => {
                        stack[top] = right as u32;
                        top += 1;
                        at = left;
                        continue;
                    }
                    (true, false) => {
                        at = left;
                        continue;
                    }
                    (false, true) => {
                        at = right;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if top == 0 {
                return;
            }
            top -= 1;
            at = stack[top] as usize;
        }
    }
}

/// Builds the node for `items[lo..hi]` and its subtree; returns its index.
fn build_node(items: &mut [(Aabb, u32)], lo: usize, hi: usize, nodes: &mut Vec<BvhNode>) -> u32 {
    let slice = &items[lo..hi];
    let bounds = slice
        .iter()
        .skip(1)
        .fold(slice[0].0, |a, (b, _)| a.union(b));
    let index = nodes.len() as u32;
    nodes.push(BvhNode {
        bounds,
        first_or_right: lo as u32,
        count: (hi - lo) as u32,
    });
    if hi - lo <= LEAF_ITEMS {
        return index;
    }
    let mid = split(&mut items[lo..hi]).map_or((lo + hi) / 2, |m| lo + m);
    build_node(items, lo, mid, nodes);
    let right = build_node(items, mid, hi, nodes);
    nodes[index as usize].first_or_right = right;
    nodes[index as usize].count = 0;
    index
}

/// Reorders `items` about the cheapest binned-SAH plane; returns the split index, or
/// `None` when every centroid is in one place (the caller halves the list instead,
/// after ordering it along the longest axis).
fn split(items: &mut [(Aabb, u32)]) -> Option<usize> {
    let centroid = |b: &Aabb| b.min + b.max;
    let first = centroid(&items[0].0);
    let (lo, hi) = items.iter().fold((first, first), |(lo, hi), (b, _)| {
        (lo.min(centroid(b)), hi.max(centroid(b)))
    });
    let extent = hi - lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    if extent[axis] <= 0.0 {
        let half = items.len() / 2;
        return Some(half);
    }
    let scale = BINS as f32 / extent[axis];
    let bin_of = |b: &Aabb| (((centroid(b)[axis] - lo[axis]) * scale) as usize).min(BINS - 1);
    let mut bins = [(0usize, None::<Aabb>); BINS];
    for (b, _) in items.iter() {
        let slot = &mut bins[bin_of(b)];
        slot.0 += 1;
        slot.1 = Some(slot.1.map_or(*b, |a| a.union(b)));
    }
    let area = |b: Option<Aabb>| {
        b.map_or(0.0, |b| {
            let s = b.size();
            s.x * s.y + s.y * s.z + s.z * s.x
        })
    };
    // Cost of splitting after bin k: left and right area × count, swept both ways.
    let mut right_cost = [0.0f32; BINS];
    let (mut count, mut acc) = (0usize, None::<Aabb>);
    for k in (1..BINS).rev() {
        count += bins[k].0;
        acc = merge(acc, bins[k].1);
        right_cost[k] = area(acc) * count as f32;
    }
    let (mut best, mut best_cost) = (None, f32::INFINITY);
    let (mut count, mut acc) = (0usize, None::<Aabb>);
    for k in 0..BINS - 1 {
        count += bins[k].0;
        acc = merge(acc, bins[k].1);
        let cost = area(acc) * count as f32 + right_cost[k + 1];
        if count > 0 && count < items.len() && cost < best_cost {
            (best, best_cost) = (Some(k), cost);
        }
    }
    let k = best?;
    let mut mid = 0;
    for i in 0..items.len() {
        if bin_of(&items[i].0) <= k {
            items.swap(i, mid);
            mid += 1;
        }
    }
    Some(mid)
}

fn merge(a: Option<Aabb>, b: Option<Aabb>) -> Option<Aabb> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.union(&b)),
        (a, None) => a,
        (None, b) => b,
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    #[test]
    fn bvh_of_nothing_of_one_and_of_identical_boxes() {
        let mut out = vec![7];
        Bvh::build(&[]).query(&Aabb::new(Vec3::ZERO, Vec3::ONE), &mut out);
        assert!(out.is_empty());
        let one = [(5, Aabb::new(Vec3::ZERO, Vec3::ONE))];
        Bvh::build(&one).query(&Aabb::new(Vec3::ONE, Vec3::splat(2.0)), &mut out);
        assert_eq!(out, [5], "touching counts");
        let same: Vec<(u32, Aabb)> = (0..100).map(|i| (i, one[0].1)).collect();
        Bvh::build(&same).query(&Aabb::new(Vec3::splat(0.5), Vec3::splat(0.6)), &mut out);
        out.sort_unstable();
        assert_eq!(out, (0..100).collect::<Vec<_>>());
        let nan = [(1, Aabb::new(Vec3::splat(f32::NAN), Vec3::ONE))];
        Bvh::build(&nan).query(&Aabb::new(Vec3::ZERO, Vec3::ONE), &mut out);
        assert!(out.is_empty(), "non-finite boxes are skipped");
    }
}
