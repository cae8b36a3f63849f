//! parry3d's BVH as a structure of the broad-phase bench: the crate a user would pick
//! for one, built with its default (binned SAH) strategy over the same boxes and asked
//! the same queries with its own AABB test, which is closed like ours.

use parry3d::bounding_volume::Aabb as ParryAabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};

use crate::game::physics::aabb::Aabb;

/// parry3d's BVH over a box list whose ids are their indices.
pub struct ParryBvh(Bvh);

/// Our box as parry3d's (it has its own glam, so through plain numbers).
fn to_parry(b: &Aabb) -> ParryAabb {
    let v = |p: glam::Vec3| Vector::new(p.x, p.y, p.z);
    ParryAabb::new(v(b.min), v(b.max))
}

impl ParryBvh {
    /// Builds it over `boxes`, each box's leaf index being its position in the list
    /// (the bench's ids are their positions).
    pub fn build(boxes: &[(u32, Aabb)]) -> Self {
        let leaves: Vec<ParryAabb> = boxes.iter().map(|(_, b)| to_parry(b)).collect();
        Self(Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves))
    }

    /// The ids of the boxes that touch or overlap `region`, in the tree's order.
    pub fn query(&self, region: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        out.extend(self.0.intersect_aabb(&to_parry(region)));
    }
}
