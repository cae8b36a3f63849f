//! The parallax bench's floor, as the mesh pass sees it: which pixels it covers, and
//! for a pixel, where its view ray enters the texture and the view vector in tangent
//! space.

use glam::{DMat3, DVec2, DVec3};

use super::parallax::{ParallaxBenchArgs, settings};
use crate::game::{Game, Shape};
use crate::render::Extractor;
use crate::render::texture::{self, ColorSpace};
use crate::scene::{SceneDesc, spawn_scene};

/// The floor's top face as the mesh pass sees it: where it is and how a point on it
/// maps to texture repeats, and its tangent frame.
struct FloorFace {
    centre: DVec3,
    scale: DVec3,
    /// Rows of `(1, x, z) → u` and `→ v` for the unit cube's top face.
    to_uv: [DVec3; 2],
    /// Texture repeats per unit of the cube's face (face size over tile size).
    repeats: DVec2,
    tangent: DVec3,
    bitangent: DVec3,
}

impl FloorFace {
    /// The bench scene's floor: its one mesh, an unrotated cube.
    fn of(scene: &SceneDesc) -> Result<Self, String> {
        let floor = scene
            .entities
            .iter()
            .find(|e| e.shape == Some(Shape::Cube))
            .ok_or("the bench scene has no floor")?;
        let material = scene.materials.first().ok_or("the floor has no material")?;
        let tile = f64::from(
            material
                .tile_size
                .ok_or("the floor material has no tile size")?,
        );
        let cube = Shape::Cube.build();
        let top: Vec<usize> = (0..cube.vertex_count())
            .filter(|&i| cube.normals[i] == [0.0, 1.0, 0.0])
            .collect();
        let [a, b, c, ..] = top[..] else {
            return Err("the cube has no top face".to_string());
        };
        let corner = |i: usize| cube.positions[i].map(f64::from);
        let (pa, pb, pc) = (corner(a), corner(b), corner(c));
        // Rows (1, x, z) of the three corners: rows · (c0, cx, cz) = their u (or v).
        let rows = DMat3::from_cols(
            DVec3::ONE,
            DVec3::new(pa[0], pb[0], pc[0]),
            DVec3::new(pa[2], pb[2], pc[2]),
        );
        let solve = |k: usize| {
            let uv = DVec3::new(
                f64::from(cube.uvs[a][k]),
                f64::from(cube.uvs[b][k]),
                f64::from(cube.uvs[c][k]),
            );
            rows.inverse() * uv
        };
        let scale = floor.transform.scale.as_dvec3();
        let t = cube.tangents[a];
        // Tangents transform with the model matrix (mesh.wgsl's vs_textured).
        let tangent = (DVec3::new(t[0].into(), t[1].into(), t[2].into()) * scale).normalize();
        Ok(Self {
            centre: floor.transform.translation.as_dvec3() + DVec3::Y * 0.5 * scale.y,
            scale,
            to_uv: [solve(0), solve(1)],
            repeats: DVec2::new(scale.x, scale.z) / tile,
            tangent,
            bitangent: DVec3::Y.cross(tangent) * f64::from(t[3]),
        })
    }

    /// Where the ray from `eye` along `dir` meets the face, if it does.
    fn hit(&self, eye: DVec3, dir: DVec3) -> Option<DVec3> {
        let t = (self.centre.y - eye.y) / dir.y;
        let p = eye + dir * t;
        let local = (p - self.centre) / self.scale;
        (t > 0.0 && local.x.abs() <= 0.5 && local.z.abs() <= 0.5).then_some(p)
    }

    /// Where the ray from `eye` along `dir` meets the face's plane, its bounds ignored.
    fn on_plane(&self, eye: DVec3, dir: DVec3) -> DVec3 {
        eye + dir * ((self.centre.y - eye.y) / dir.y)
    }

    /// The texture position (repeats) of a point of the face's plane.
    fn uv(&self, p: DVec3) -> DVec2 {
        let local = (p - self.centre) / self.scale;
        let basis = DVec3::new(1.0, local.x, local.z);
        DVec2::new(self.to_uv[0].dot(basis), self.to_uv[1].dot(basis)) * self.repeats
    }

    /// The point's unit view vector towards `eye` in tangent space, as `fs_textured`
    /// builds it.
    fn view(&self, p: DVec3, eye: DVec3) -> DVec3 {
        let v = (eye - p).normalize();
        DVec3::new(v.dot(self.tangent), v.dot(self.bitangent), v.y)
    }
}

/// One sample pixel's ray on the floor.
#[derive(Clone, Copy, Debug)]
pub(super) struct FloorRay {
    /// Where it enters the texture, repeats.
    pub uv: DVec2,
    /// The unit view vector in tangent space.
    pub view: DVec3,
    /// How `uv` changes to the next pixel right and down (the shader's `dpdx`, `dpdy`).
    pub dx: DVec2,
    pub dy: DVec2,
}

impl FloorRay {
    /// `offset` (repeats) in pixels on screen: through the inverse of `[dx dy]`.
    pub fn pixels(&self, offset: DVec2) -> f64 {
        glam::DMat2::from_cols(self.dx, self.dy)
            .inverse()
            .mul_vec2(offset)
            .length()
    }
}

/// The bench camera's pixel rays that meet the floor: every pixel counted, every
/// `stride`-th across and down kept as a sample.
pub(super) fn floor_rays(
    scene: &SceneDesc,
    args: &ParallaxBenchArgs,
) -> Result<(usize, Vec<FloorRay>), String> {
    let mut game = Game::new(settings(32));
    spawn_scene(&mut game.world, scene)?;
    game.frame(1.0 / 60.0);
    let camera = Extractor::new(&mut game.world).extract(&game.world).camera;
    let face = FloorFace::of(scene)?;
    let (w, h) = (args.width, args.height);
    let eye = camera.position.as_dvec3();
    let forward = camera.forward.as_dvec3().normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let up = right.cross(forward);
    let tan = (f64::from(camera.fov_y) * 0.5).tan();
    let aspect = f64::from(w) / f64::from(h);
    let stride = args.sample_stride.max(1);
    let (mut covered, mut samples) = (0, Vec::new());
    let dir = |x: f64, y: f64| {
        let ndc_x = (x + 0.5) / f64::from(w) * 2.0 - 1.0;
        let ndc_y = 1.0 - (y + 0.5) / f64::from(h) * 2.0;
        forward + right * (ndc_x * tan * aspect) + up * (ndc_y * tan)
    };
    for row in 0..h {
        for column in 0..w {
            let (x, y) = (f64::from(column), f64::from(row));
            let Some(p) = face.hit(eye, dir(x, y)) else {
                continue;
            };
            covered += 1;
            if column.is_multiple_of(stride) && row.is_multiple_of(stride) {
                let uv = face.uv(p);
                let next = |d: DVec3| face.uv(face.on_plane(eye, d)) - uv;
                samples.push(FloorRay {
                    uv,
                    view: face.view(p, eye),
                    dx: next(dir(x + 1.0, y)),
                    dy: next(dir(x, y + 1.0)),
                });
            }
        }
    }
    Ok((covered, samples))
}

/// The floor's height map, loaded as the renderer loads it.
pub(super) fn floor_height(scene: &SceneDesc) -> Result<texture::MipChain, String> {
    let file = scene
        .materials
        .first()
        .and_then(|m| m.maps.height.clone())
        .ok_or("the floor material has no height map")?;
    let path = crate::scene::assets_dir().join(file);
    let (chain, load) = texture::load_or_fallback(&path, ColorSpace::Linear, 8192);
    match load.fallback {
        Some(why) => Err(format!("the floor's height map did not load: {why}")),
        None => Ok(chain),
    }
}
