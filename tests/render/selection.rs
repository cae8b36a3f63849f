//! The level editor's selection as drawn: a selected box is outlined and tinted while
//! pixels away from it keep their bytes, nothing selected with edit mode off is the
//! frame without the pass, a selection behind a wall does not show, and edit mode
//! shows a marker where a light without a mesh is.

use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4Swizzles};
use vidda::frame::Offscreen;
use vidda::game::{
    Attenuation, EditMode, Light, LightColors, LightKind, Mesh, Selected, Settings, Shape,
    Transform,
};
use vidda::render::culling::{WorldBox, screen_rect};
use vidda::render::extract::{InstanceRaw, view_projection};
use vidda::render::passes::selection::outline_width;
use vidda::scene::{EntityDesc, default_scene};

const SIZE: (u32, u32) = (320, 180);
/// The default scene's small blue box, on the tiled floor.
const BLUE_BOX: Vec3 = Vec3::new(2.2, 0.25, -1.0);
/// A box hidden behind the default scene's far stone wall (z = −14).
const HIDDEN_BOX: Vec3 = Vec3::new(0.0, 1.0, -16.0);
/// A green point light without a mesh, in front of the far wall.
const LAMP: Vec3 = Vec3::new(-1.0, 1.6, -6.0);

/// The default scene with the hidden box and the lamp added, drawn offscreen with the
/// frame-to-frame effects (clouds, dither) off so that frames can be compared by byte.
struct Shots {
    gpu: vidda::render::Gpu,
    offscreen: Offscreen,
}

impl Shots {
    fn new(size: (u32, u32)) -> Self {
        let gpu = vidda::render::Gpu::headless().expect("a GPU adapter");
        let mut scene = default_scene();
        scene
            .entities
            .push(EntityDesc::mesh(Shape::Cube, 1, HIDDEN_BOX, Vec3::ONE));
        let colors = LightColors {
            ambient: Vec3::ZERO,
            diffuse: Vec3::new(0.2, 1.0, 0.3),
            specular: Vec3::ZERO,
        };
        let attenuation = Attenuation {
            constant: 1.0,
            linear: 0.2,
            quadratic: 0.5,
        };
        let kind = LightKind::Point {
            attenuation,
            range: None,
        };
        scene
            .entities
            .push(EntityDesc::lamp(Light { kind, colors }, LAMP));
        let settings = Settings {
            clouds: false,
            dither: false,
            ..Settings::default()
        };
        let offscreen = Offscreen::new(&gpu, &scene, settings, size).expect("the scene");
        let mut shots = Self { gpu, offscreen };
        // The player settles onto the floor; later frames take no time, so they match.
        for _ in 0..3 {
            shots.offscreen.frame(1.0 / 60.0);
        }
        shots
    }

    fn world(&mut self) -> &mut World {
        &mut self.offscreen.game().world
    }

    /// A frame of no game time, read back.
    fn shot(&mut self) -> image::RgbaImage {
        self.offscreen.frame(0.0);
        self.offscreen.image(&self.gpu).expect("read back")
    }

    /// The drawn entity at `at`.
    fn entity_at(&mut self, at: Vec3) -> Entity {
        let world = self.world();
        let mut q = world.query_filtered::<(Entity, &Transform), With<Mesh>>();
        q.iter(world)
            .find(|(_, t)| t.translation.distance(at) < 1e-3)
            .map(|(e, _)| e)
            .expect("the entity")
    }

    /// The entity's screen rectangle `[x, y, w, h]`, widened by `pad` pixels.
    fn rect_of(&mut self, e: Entity, pad: f32) -> [u32; 4] {
        let t = *self.world().get::<Transform>(e).unwrap();
        let b = WorldBox::of(Shape::Cube, &InstanceRaw::from_transform(&t));
        let aspect = SIZE.0 as f32 / SIZE.1 as f32;
        let view_proj = view_projection(&self.offscreen.driver.scene().camera, aspect);
        screen_rect(view_proj, [b], SIZE, pad).expect("on screen")
    }

    /// Where `at` lands on the screen, in pixels.
    fn pixel_of(&self, at: Vec3) -> (u32, u32) {
        let aspect = SIZE.0 as f32 / SIZE.1 as f32;
        let view_proj = view_projection(&self.offscreen.driver.scene().camera, aspect);
        let clip = view_proj * at.extend(1.0);
        let ndc = clip.xy() / clip.w;
        let x = (0.5 + 0.5 * ndc.x) * SIZE.0 as f32;
        let y = (0.5 - 0.5 * ndc.y) * SIZE.1 as f32;
        (x as u32, y as u32)
    }
}

fn inside([x, y, w, h]: [u32; 4], px: u32, py: u32) -> bool {
    (x..x + w).contains(&px) && (y..y + h).contains(&py)
}

/// Pixels that differ, inside and outside `rect`.
fn changed(a: &image::RgbaImage, b: &image::RgbaImage, rect: [u32; 4]) -> (usize, usize) {
    let mut counts = (0, 0);
    for (x, y, p) in a.enumerate_pixels() {
        if p != b.get_pixel(x, y) {
            if inside(rect, x, y) {
                counts.0 += 1;
            } else {
                counts.1 += 1;
            }
        }
    }
    counts
}

fn save_on_failure(name: &str, images: &[&image::RgbaImage]) {
    let dir = crate::compare::output_dir();
    for (i, image) in images.iter().enumerate() {
        let _ = image.save(dir.join(format!("selection-{name}-{i}.png")));
    }
}

#[test]
fn a_selected_box_is_outlined_and_tinted_and_nothing_else_changes() {
    let mut shots = Shots::new(SIZE);
    let plain = shots.shot();
    assert_eq!(
        shots.shot(),
        plain,
        "frames of no game time are the same bytes"
    );
    shots.world().insert_resource(EditMode(false));
    assert_eq!(
        shots.shot(),
        plain,
        "edit mode off with nothing selected: no pass"
    );

    let blue = shots.entity_at(BLUE_BOX);
    shots.world().entity_mut(blue).insert(Selected);
    let selected = shots.shot();
    let pad = outline_width(SIZE.1) + 1.0;
    let rect = shots.rect_of(blue, pad);
    let (near, far) = changed(&plain, &selected, rect);
    let box_pixels = rect[2] * rect[3];
    if far > 0 || (near as u32) < box_pixels / 4 {
        save_on_failure("box", &[&plain, &selected]);
    }
    assert_eq!(far, 0, "only the box and its outline change");
    assert!(
        near as u32 >= box_pixels / 4,
        "the box's tint and outline show: {near} of {box_pixels} pixels changed"
    );
    // The outline is orange: red well above blue where it lies over the floor.
    let orange = selected
        .enumerate_pixels()
        .filter(|(x, y, p)| inside(rect, *x, *y) && p != &plain.get_pixel(*x, *y))
        .filter(|(_, _, p)| p[0] > 200 && p[2] < 80)
        .count();
    assert!(orange >= 20, "{orange} orange outline pixels");

    shots.world().entity_mut(blue).remove::<Selected>();
    assert_eq!(shots.shot(), plain, "deselected: the frame is as before");
}

#[test]
fn a_selected_box_behind_a_wall_does_not_show_through() {
    let mut shots = Shots::new(SIZE);
    let plain = shots.shot();
    let hidden = shots.entity_at(HIDDEN_BOX);
    shots.world().entity_mut(hidden).insert(Selected);
    let selected = shots.shot();
    let differ = changed(&plain, &selected, [0, 0, 0, 0]).1;
    if differ > 0 {
        save_on_failure("hidden", &[&plain, &selected]);
    }
    assert_eq!(
        differ, 0,
        "the wall hides the whole selection, outline included"
    );
}

#[test]
fn edit_mode_marks_a_light_without_a_mesh_where_it_is() {
    let mut shots = Shots::new(SIZE);
    let plain = shots.shot();
    shots.world().insert_resource(EditMode(true));
    let marked = shots.shot();
    let (x, y) = shots.pixel_of(LAMP);
    let p = marked.get_pixel(x, y);
    if p == plain.get_pixel(x, y) {
        save_on_failure("marker", &[&plain, &marked]);
    }
    assert_ne!(
        p,
        plain.get_pixel(x, y),
        "a marker at the lamp's pixel ({x}, {y})"
    );
    assert!(p[1] > p[0] && p[1] > p[2], "in the lamp's green: {p:?}");
    // 0.15 m at 12 m and 70°: a disc about 3 px across; far from it nothing changes.
    let around = [x.saturating_sub(6), y.saturating_sub(6), 13, 13];
    let spot = shots.pixel_of(Vec3::new(-1.6, 6.0, -7.0));
    let spot_rect = [spot.0.saturating_sub(6), spot.1.saturating_sub(6), 13, 13];
    let stray = marked
        .enumerate_pixels()
        .filter(|(px, py, q)| {
            *q != plain.get_pixel(*px, *py)
                && !inside(around, *px, *py)
                && !inside(spot_rect, *px, *py)
        })
        .count();
    assert_eq!(
        stray, 0,
        "only the lamp's and the spot light's markers are drawn"
    );

    let lamp = {
        let world = shots.world();
        let mut q = world.query_filtered::<(Entity, &Transform), (With<Light>, Without<Mesh>)>();
        q.iter(world)
            .find(|(_, t)| t.translation == LAMP)
            .map(|(e, _)| e)
            .expect("the lamp")
    };
    shots.world().entity_mut(lamp).insert(Selected);
    let ringed = shots.shot();
    let orange = ringed
        .enumerate_pixels()
        .filter(|(px, py, q)| inside(around, *px, *py) && q[0] > 200 && q[2] < 80)
        .count();
    assert!(orange > 0, "a selected marker is ringed in orange");
}

/// With `VIDDA_LOOK=/some/dir`, writes the default scene with a box and the lamp
/// selected in edit mode at 320×180 and 960×540 there, and prints the pass's GPU
/// time, for a person to look at; without it, does nothing.
#[test]
fn look_at_the_selection_when_asked() {
    let Some(dir) = std::env::var_os("VIDDA_LOOK") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    for (w, h) in [(320, 180), (960, 540)] {
        let mut shots = Shots::new((w, h));
        shots.world().insert_resource(EditMode(true));
        for at in [BLUE_BOX, Vec3::new(-3.5, 1.5, -2.2)] {
            let e = shots.entity_at(at);
            shots.world().entity_mut(e).insert(Selected);
        }
        for _ in 0..4 {
            shots.shot();
        }
        let image = shots.shot();
        image
            .save(dir.join(format!("selection-{w}x{h}.png")))
            .expect("save");
        let passes = shots.offscreen.driver.renderer.gpu_pass_ms();
        println!("{w}x{h}: {passes:?}");
    }
}
