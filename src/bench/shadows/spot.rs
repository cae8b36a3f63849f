//! The spot lights' share of `vidda bench shadows`: the first shadowed spot of a scene
//! as its only light, its map's visibility read from three frames of the same view
//! (with its map, with shadows off, without the light) against the ray test towards it.

use glam::DVec3;

use super::{ReadBack, Shot};
use crate::bench::shadow_reference::{Classes, Occluders, SpotFrames, classify, spot_samples};
use crate::game::{LightKind, Settings};
use crate::headless::RunError;
use crate::render::Gpu;
use crate::render::extract::CameraView;
use crate::scene::SceneDesc;

/// `scene` with its first shadowed spot as the only light (the other lights' meshes
/// kept, so what they emit stays), the same without that spot, and where the spot is.
pub fn spot_only(scene: &SceneDesc) -> Option<(SceneDesc, SceneDesc, DVec3)> {
    let spot = scene.entities.iter().position(|e| {
        e.light_shadows && matches!(e.light.map(|l| l.kind), Some(LightKind::Spot { .. }))
    })?;
    let mut with = scene.clone();
    with.entities = Vec::new();
    for (i, e) in scene.entities.iter().enumerate() {
        let mut e = e.clone();
        if i != spot {
            e.light = None;
        }
        if e.shape.is_some() || e.light.is_some() || e.hitbox.is_some() {
            with.entities.push(e);
        }
    }
    let light = scene.entities[spot].transform.translation.as_dvec3();
    let mut without = with.clone();
    without.entities.retain(|e| e.light.is_none());
    Some((with, without, light))
}

/// The settings of the spot frames: `settings`' maps, and nothing that adds to the HDR
/// target (clouds, bloom).
fn plain(settings: &Settings) -> Settings {
    Settings {
        clouds: false,
        bloom: false,
        ..settings.clone()
    }
}

/// Two frames of `shot` (the second after any pipeline or map change settled), read
/// back: the HDR target, the depth buffer and the camera.
fn settled(gpu: &Gpu, shot: &mut Shot) -> Result<ReadBack, RunError> {
    for _ in 0..2 {
        shot.frame(gpu, 0.0)?;
    }
    shot.read_back(gpu)
}

/// The spot frames of one view that stay the same from row to row, and a shot to draw
/// each row's maps with.
pub struct SpotCheck {
    shot: Shot,
    open: Vec<[f32; 3]>,
    dark: Vec<[f32; 3]>,
    depth: Vec<f32>,
    camera: CameraView,
    occluders: Occluders,
    light: DVec3,
}

impl SpotCheck {
    /// The check of `scene`'s first shadowed spot at `size` (`None`: it has none).
    pub fn new(gpu: &Gpu, scene: &SceneDesc, size: (u32, u32)) -> Result<Option<Self>, RunError> {
        let Some((with, without, light)) = spot_only(scene) else {
            return Ok(None);
        };
        let off = plain(&Settings {
            shadows: false,
            ..Settings::default()
        });
        let (open, depth, camera) = settled(gpu, &mut Shot::new(gpu, &with, off.clone(), size)?)?;
        let (dark, _, seen) = settled(gpu, &mut Shot::new(gpu, &without, off, size)?)?;
        if seen != camera {
            return Err(RunError::Io("the spot frames see different views".into()));
        }
        let shot = Shot::new(gpu, &with, plain(&Settings::default()), size)?;
        Ok(Some(Self {
            shot,
            open,
            dark,
            depth,
            camera,
            occluders: Occluders::of(&with),
            light,
        }))
    }

    /// The spot map's mistakes with the map size and filter of `settings`, at every
    /// second pixel each way, by class.
    pub fn mistakes(&mut self, gpu: &Gpu, settings: &Settings) -> Result<Classes, RunError> {
        *self.shot.game_mut().world.resource_mut::<Settings>() = plain(settings);
        let (shadowed, _, camera) = settled(gpu, &mut self.shot)?;
        if camera != self.camera {
            return Err(RunError::Io("the spot frames see different views".into()));
        }
        let frames = SpotFrames {
            shadowed: &shadowed,
            open: &self.open,
            dark: &self.dark,
            depth: &self.depth,
            camera: &self.camera,
            size: self.shot.size(),
        };
        let every_second = |x: u32, y: u32| x.is_multiple_of(2) && y.is_multiple_of(2);
        let samples = spot_samples(&frames, &self.occluders, self.light, every_second);
        Ok(classify(&samples, 2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_scene_keeps_its_spot_alone_and_its_meshes() {
        let scene = crate::scene::default_scene();
        let (with, without, light) = spot_only(&scene).expect("the default scene has a spot");
        let lights = |s: &SceneDesc| s.entities.iter().filter(|e| e.light.is_some()).count();
        assert_eq!((lights(&with), lights(&without)), (1, 0));
        let meshes = |s: &SceneDesc| s.entities.iter().filter(|e| e.shape.is_some()).count();
        let all = meshes(&scene);
        assert_eq!(
            (meshes(&with), meshes(&without)),
            (all, all),
            "every mesh stays"
        );
        assert!(
            light.distance(DVec3::new(-1.6, 6.0, -7.0)) < 1e-6,
            "{light}"
        );
    }
}
