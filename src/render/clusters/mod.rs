//! Clustered light culling (Olsson, Billeter and Assarsson 2012): the view frustum cut
//! into `TILES_X × TILES_Y` screen tiles × `SLICES` depth slices, and for each cluster
//! the bounded lights that can reach into it. The mesh shader finds its pixel's
//! cluster and loops over that list only.
//!
//! The lists are built on the CPU whenever the view or the lights change: a light's
//! sphere (a spot light's: the sphere around its cone, then the cone itself) is
//! clipped to each slice it spans, and the clipped piece is tested against the tile
//! planes, so a cluster lists a light only if the light may reach into it.

mod buffer;

use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};

use super::extract::{CameraView, sane_aspect, view_basis};

pub use buffer::{ClusterBuffer, ClusterStats};

/// Screen tiles across.
pub const TILES_X: u32 = 32;
/// Screen tiles down.
pub const TILES_Y: u32 = 18;
/// Depth slices.
pub const SLICES: u32 = 48;
/// Clusters in all.
pub const CLUSTERS: usize = (TILES_X * TILES_Y * SLICES) as usize;
/// Far side of the first slice, metres: everything nearer shares slice 0, so the
/// exponential slices are not spent on the first metre in front of the eye.
pub const FIRST_SLICE_DEPTH: f32 = 1.0;
/// Deepest the slices reach, metres; farther pixels use the last slice.
pub const MAX_DEPTH: f32 = 10_000.0;
/// Most light indices the lists hold (16 MiB); a frame needing more is drawn with
/// every light at every pixel instead (as when every light covers the whole view).
pub const MAX_INDICES: usize = 4 << 20;

/// A spot light's cone, for the per-cluster test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// The light's position.
    pub apex: Vec3,
    /// Unit direction the cone points.
    pub axis: Vec3,
    /// Cosine of the outer half-angle.
    pub cos: f32,
    /// Sine of the outer half-angle.
    pub sin: f32,
    /// The light's range, metres.
    pub range: f32,
}

/// Where a bounded light can shine: a sphere, and for spot lights the cone in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    /// Centre, world space.
    pub center: Vec3,
    /// Radius, metres.
    pub radius: f32,
    /// The cone of a spot light.
    pub cone: Option<Cone>,
}

/// The camera as the clusters see it: its basis and its half-angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterView {
    /// Eye position.
    pub position: Vec3,
    /// Unit view direction (view depth is measured along it).
    pub forward: Vec3,
    /// Unit screen right.
    pub right: Vec3,
    /// Unit screen up.
    pub up: Vec3,
    /// `tan(fov_y / 2) · aspect`, `tan(fov_y / 2)`: NDC ±1 at depth 1.
    pub tan_half: Vec2,
    /// Near plane, metres.
    pub near: f32,
}

impl ClusterView {
    /// The view of `camera` at `aspect` (width / height), with the basis and aspect
    /// `extract::view_projection` uses.
    pub fn new(camera: &CameraView, aspect: f32) -> Self {
        let (forward, right, up) = view_basis(camera);
        let tan = (camera.fov_y * 0.5).tan();
        Self {
            position: camera.position,
            forward,
            right,
            up,
            tan_half: Vec2::new(tan * sane_aspect(aspect), tan),
            near: camera.near,
        }
    }

    /// `p` in view coordinates: right, up, depth.
    pub fn to_view(&self, p: Vec3) -> Vec3 {
        let d = p - self.position;
        Vec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }
}

/// How depth maps to slices: slice 0 holds everything nearer than `first`, slices
/// 1.. grow exponentially up to the farthest light's reach, the last one open-ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slicing {
    /// Depth where slice 1 starts, metres.
    pub first: f32,
    /// Slices per unit of `ln(depth / first)`.
    pub scale: f32,
}

impl Slicing {
    /// Slices from [`FIRST_SLICE_DEPTH`] to `far` (clamped to a sensible span).
    pub fn new(far: f32) -> Self {
        let far = if far.is_finite() { far } else { MAX_DEPTH };
        let far = far.clamp(2.0 * FIRST_SLICE_DEPTH, MAX_DEPTH);
        Self {
            first: FIRST_SLICE_DEPTH,
            scale: (SLICES - 1) as f32 / (far / FIRST_SLICE_DEPTH).ln(),
        }
    }

    /// The slice of view depth `z` (the shader's `cluster_of` computes the same).
    pub fn slice(&self, z: f32) -> u32 {
        // NaN lands in slice 0 too.
        if z.is_nan() || z < self.first {
            return 0;
        }
        let k = 1.0 + ((z / self.first).ln() * self.scale).floor();
        (k.min((SLICES - 1) as f32)) as u32
    }

    /// The depths slice `k` spans; the last one reaches to infinity.
    pub fn depths(&self, k: u32) -> (f32, f32) {
        if k == 0 {
            return (0.0, self.first);
        }
        let at = |k: u32| self.first * ((k as f32 - 1.0) / self.scale).exp();
        let far = if k + 1 >= SLICES {
            f32::INFINITY
        } else {
            at(k + 1)
        };
        (at(k), far)
    }
}

/// The index of the cluster at tile `(i, j)` (j from the top) in slice `k`.
pub fn cluster_index(i: u32, j: u32, k: u32) -> usize {
    ((k * TILES_Y + j) * TILES_X + i) as usize
}

/// The column (or row, with `y`) range of tiles that a cylinder around `c` of radius
/// `rr` between depths `za..=zb` (`za > 0`) can touch: tiles `m` of `n` span NDC
/// `−1 + 2m/n ..`; `t` is the tangent of the half-angle. The tile planes are tested
/// exactly against the cylinder: the largest and smallest `x − a·t·z` over it fall
/// with the plane's NDC `a`, so each end is where one of them crosses zero.
fn span(c: f32, rr: f32, (za, zb): (f32, f32), t: f32, n: u32) -> Option<(u32, u32)> {
    // The cylinder reaches right of the plane at `a` while a ≤ a_most …
    let top = c + rr;
    let a_most = top / (t * if top >= 0.0 { za } else { zb });
    // … and left of it while a ≥ a_least.
    let bottom = c - rr;
    let a_least = bottom / (t * if bottom <= 0.0 { za } else { zb });
    // Tile m is touched if its left edge is ≤ a_most and its right edge ≥ a_least;
    // the slack keeps a tile whose edge rounding lands on the crossing.
    let half = n as f32 * 0.5;
    let last = ((a_most + 1.0) * half + 1e-4).floor();
    let first = ((a_least + 1.0) * half - 1e-4).ceil() - 1.0;
    let (first, last) = (first.max(0.0), last.min(n as f32 - 1.0));
    (first <= last && last >= 0.0 && first <= n as f32 - 1.0).then_some((first as u32, last as u32))
}

/// Whether a spot's cone may reach into the sphere `s` (xyz centre, w radius, view
/// space): Wronski's test (2017), conservative for angles below 90°.
fn cone_hits(cone: &Cone, s: Vec4) -> bool {
    if !s.w.is_finite() {
        return true;
    }
    let v = s.xyz() - cone.apex;
    let len_sq = v.length_squared();
    let along = v.dot(cone.axis);
    let outside = cone.cos * (len_sq - along * along).max(0.0).sqrt() - along * cone.sin;
    let reach = cone.range + s.w;
    !(outside > s.w || along > reach || along < -s.w || len_sq > reach * reach)
}

/// The per-cluster light lists, rebuilt in place every time (no allocation once warm).
#[derive(Clone, Debug)]
pub struct ClusterLists {
    /// Per cluster its list's start in `data` and its length; then every list.
    data: Vec<u32>,
    slicing: Slicing,
    /// (cluster, light slot) pairs, in light order.
    pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
    /// Bounding spheres of the clusters in view space (for cones).
    spheres: Vec<Vec4>,
    /// Start depth of every slice, then infinity (the last one's end).
    starts: Vec<f32>,
    overflow: bool,
    max_count: u32,
}

impl Default for ClusterLists {
    fn default() -> Self {
        Self {
            data: vec![0; 2 * CLUSTERS],
            slicing: Slicing::new(MAX_DEPTH),
            pairs: Vec::new(),
            cursor: Vec::new(),
            spheres: Vec::new(),
            starts: Vec::new(),
            overflow: false,
            max_count: 0,
        }
    }
}

impl ClusterLists {
    /// Lists `lights` (shader slots `first_slot..`) per cluster of `view`. Stops, and
    /// reports [`ClusterLists::overflowed`], past `max_indices` entries.
    pub fn build(
        &mut self,
        view: &ClusterView,
        lights: &[LightBounds],
        first_slot: u32,
        max_indices: usize,
    ) {
        self.pairs.clear();
        self.overflow = false;
        let far = lights
            .iter()
            .map(|l| view.to_view(l.center).z + l.radius)
            .fold(0.0, f32::max);
        self.slicing = Slicing::new(far);
        self.starts.clear();
        self.starts
            .extend((0..SLICES).map(|k| self.slicing.depths(k).0));
        self.starts.push(f32::INFINITY);
        if lights.iter().any(|l| l.cone.is_some()) {
            self.cluster_spheres(view);
        }
        for (i, light) in lights.iter().enumerate() {
            self.assign(view, light, first_slot + i as u32);
            if self.pairs.len() > max_indices {
                self.overflow = true;
                self.pairs.clear();
                break;
            }
        }
        self.fill();
    }

    /// Adds `slot` to every cluster `light` may reach into.
    fn assign(&mut self, view: &ClusterView, light: &LightBounds, slot: u32) {
        let c = view.to_view(light.center);
        // A little slack, so rounding never drops a light at a cluster's edge.
        let r = light.radius * (1.0 + 1e-5) + 1e-5;
        if !(c.is_finite() && r.is_finite()) || c.z + r < view.near {
            return;
        }
        let cone = light.cone.map(|cone| Cone {
            apex: view.to_view(cone.apex),
            axis: Vec3::new(
                cone.axis.dot(view.right),
                cone.axis.dot(view.up),
                cone.axis.dot(view.forward),
            ),
            ..cone
        });
        let k0 = self.slicing.slice((c.z - r).max(view.near));
        let k1 = self.slicing.slice(c.z + r);
        for k in k0..=k1 {
            let (za, zb) = (self.starts[k as usize], self.starts[k as usize + 1]);
            let za = (za * (1.0 - 1e-4)).max(c.z - r).max(view.near);
            let zb = (zb * (1.0 + 1e-4)).min(c.z + r);
            if za > zb {
                continue;
            }
            // The sphere inside the slab lies in a cylinder of this radius.
            let dz = (za - c.z).max(c.z - zb).max(0.0);
            let rr = (r * r - dz * dz).max(0.0).sqrt();
            self.assign_slab(view, (k, za, zb), (c, rr), cone.as_ref(), slot);
        }
    }

    /// Adds `slot` to the clusters of slice `k` that a cylinder of radius `rr` around
    /// `c` between depths `za..=zb` touches (and, for a spot, its cone too).
    fn assign_slab(
        &mut self,
        view: &ClusterView,
        (k, za, zb): (u32, f32, f32),
        (c, rr): (Vec3, f32),
        cone: Option<&Cone>,
        slot: u32,
    ) {
        let t = view.tan_half;
        let Some((j0, j1)) = span(c.y, rr, (za, zb), t.y, TILES_Y) else {
            return;
        };
        let Some((i0, i1)) = span(c.x, rr, (za, zb), t.x, TILES_X) else {
            return;
        };
        // `span` counts rows from the bottom; clusters count them from the top.
        for row in (TILES_Y - 1 - j1)..=(TILES_Y - 1 - j0) {
            for i in i0..=i1 {
                let id = cluster_index(i, row, k);
                if cone.is_none_or(|cone| cone_hits(cone, self.spheres[id])) {
                    self.pairs.push((id as u32, slot));
                }
            }
        }
    }

    /// A sphere around each cluster, view space (the last slice's is infinite).
    fn cluster_spheres(&mut self, view: &ClusterView) {
        self.spheres.clear();
        for k in 0..SLICES {
            let (za, zb) = self.slicing.depths(k);
            for j in 0..TILES_Y {
                for i in 0..TILES_X {
                    let x = [i, i + 1].map(|m| -1.0 + 2.0 * m as f32 / TILES_X as f32);
                    let y = [j, j + 1].map(|m| 1.0 - 2.0 * m as f32 / TILES_Y as f32);
                    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                    for z in [za.max(view.near), zb] {
                        for (x, y) in [(x[0], y[0]), (x[0], y[1]), (x[1], y[0]), (x[1], y[1])] {
                            let p = Vec3::new(x * view.tan_half.x * z, y * view.tan_half.y * z, z);
                            (lo, hi) = (lo.min(p), hi.max(p));
                        }
                    }
                    self.spheres.push(if zb.is_finite() {
                        ((lo + hi) * 0.5).extend((hi - lo).length() * 0.5)
                    } else {
                        Vec4::new(0.0, 0.0, 0.0, f32::INFINITY)
                    });
                }
            }
        }
    }

    /// Counting sort of the pairs into per-cluster lists (light order kept).
    fn fill(&mut self) {
        let header = 2 * CLUSTERS;
        self.data.clear();
        self.data.resize(header, 0);
        for &(c, _) in &self.pairs {
            self.data[2 * c as usize + 1] += 1;
        }
        let mut next = header as u32;
        self.cursor.clear();
        self.max_count = 0;
        for c in 0..CLUSTERS {
            let count = self.data[2 * c + 1];
            self.data[2 * c] = next;
            self.cursor.push(next);
            self.max_count = self.max_count.max(count);
            next += count;
        }
        self.data.resize(next as usize, 0);
        for &(c, slot) in &self.pairs {
            let at = &mut self.cursor[c as usize];
            self.data[*at as usize] = slot;
            *at += 1;
        }
    }

    /// What the shader reads: per cluster (start, length), then the lists.
    pub fn data(&self) -> &[u32] {
        &self.data
    }

    /// The depth slicing of the last build.
    pub fn slicing(&self) -> Slicing {
        self.slicing
    }

    /// Whether the last build needed more than its index budget (the lists are
    /// then empty and the frame must use every light).
    pub fn overflowed(&self) -> bool {
        self.overflow
    }

    /// The light slots of cluster `id`.
    pub fn list(&self, id: usize) -> &[u32] {
        let start = self.data[2 * id] as usize;
        &self.data[start..start + self.data[2 * id + 1] as usize]
    }

    /// Light indices in all lists together.
    pub fn total(&self) -> usize {
        self.data.len() - 2 * CLUSTERS
    }

    /// The longest list.
    pub fn max_count(&self) -> u32 {
        self.max_count
    }

    /// The cluster of a pixel at `ndc` (x right, y up) whose surface is at view depth
    /// `depth`: the shader's `cluster_of`, for tests.
    pub fn cluster_at(&self, ndc: Vec2, depth: f32) -> usize {
        let u = ((ndc.x + 1.0) * 0.5 * TILES_X as f32).floor();
        let v = ((1.0 - ndc.y) * 0.5 * TILES_Y as f32).floor();
        let i = u.clamp(0.0, (TILES_X - 1) as f32) as u32;
        let j = v.clamp(0.0, (TILES_Y - 1) as f32) as u32;
        cluster_index(i, j, self.slicing.slice(depth))
    }
}

#[cfg(test)]
mod tests;
