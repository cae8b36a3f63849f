//! Lights as the renderer sees them, their range, and the light texture.
//!
//! [`RenderLight`] is plain render data: the extract step (`render::extract`) makes it
//! from the game's lights, so nothing here knows the game's types. The buffer packs
//! them for the shader with the lights every pixel loops over first (directional and
//! unbounded ones), then the lights the clusters cull (`render::clusters`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::clusters::{Cone, LightBounds};
use super::data_texture::DataTexture;

/// The brightest a light may still be at its derived range (HDR, exposure 1), before
/// the window takes its share: see [`WINDOW_LOSS`].
pub const RANGE_THRESHOLD: f32 = 1.0 / 256.0;

/// The most the range window `(1 − x⁴)²` takes from a light inside its range, as a
/// multiple of the light at the range: `max (1 − w(x)) / x²` over `0 < x ≤ 1`, which is
/// `2x² − x⁶` at `x⁴ = 2/3`, for a fall-off no steeper than `1/d²` (any `c + l·d + q·d²`
/// with terms ≥ 0). Derived ranges put the light at `RANGE_THRESHOLD / WINDOW_LOSS`, so
/// the window changes no pixel by more than `RANGE_THRESHOLD`, inside the range or out.
pub const WINDOW_LOSS: f32 = 1.088_662_1;

/// One light as the shader reads it (std430, 96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz position, w kind (0 directional, 1 point, 2 spot).
    pub position_kind: [f32; 4],
    /// xyz unit direction the light travels, w cos(inner angle).
    pub direction_cos_inner: [f32; 4],
    /// rgb ambient, a cos(outer angle).
    pub ambient_cos_outer: [f32; 4],
    /// rgb diffuse, a constant attenuation.
    pub diffuse_constant: [f32; 4],
    /// rgb specular, a linear attenuation.
    pub specular_linear: [f32; 4],
    /// x quadratic attenuation, y 1 / range (0: unbounded); zw unused.
    pub quadratic: [f32; 4],
}

/// Unused-light padding: a zeroed light contributes nothing.
pub const NO_LIGHT: GpuLight = GpuLight {
    position_kind: [0.0; 4],
    direction_cos_inner: [0.0; 4],
    ambient_cos_outer: [0.0; 4],
    diffuse_constant: [0.0; 4],
    specular_linear: [0.0; 4],
    quadratic: [0.0; 4],
};

/// What kind of light, with what only that kind has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RenderLightKind {
    /// Infinitely far away: lights everything from `direction`.
    Directional,
    /// Radiates in all directions from `position`.
    Point,
    /// A cone from `position` along `direction`, full inside the inner angle, zero
    /// outside the outer one.
    Spot {
        /// Cosine of the inner half-angle.
        cos_inner: f32,
        /// Cosine of the outer half-angle (≤ `cos_inner`).
        cos_outer: f32,
    },
}

/// One light as plain render data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderLight {
    /// Its kind.
    pub kind: RenderLightKind,
    /// World position, metres (unused for directional lights).
    pub position: Vec3,
    /// Unit direction the light travels (directional and spot lights).
    pub direction: Vec3,
    /// Ambient colour (linear HDR).
    pub ambient: Vec3,
    /// Diffuse colour.
    pub diffuse: Vec3,
    /// Specular colour.
    pub specular: Vec3,
    /// Fall-off `1 / (x + y·d + z·d²)`.
    pub attenuation: Vec3,
    /// Distance where the light is windowed to zero, metres; infinite for directional
    /// lights and lights that never fade below the threshold (constant fall-off).
    pub range: f32,
    /// Whether it may cast shadows (the sun's cascades, a spot light's map).
    pub shadows: bool,
}

impl RenderLight {
    /// The largest colour channel the light can add to a surface whose albedo and
    /// specular colour are ≤ 1, before fall-off: ambient + diffuse + specular.
    pub fn brightness(&self) -> f32 {
        (self.ambient + self.diffuse + self.specular).max_element()
    }

    /// Whether clusters cull it (a point or spot light with a finite range).
    pub fn is_bounded(&self) -> bool {
        !matches!(self.kind, RenderLightKind::Directional) && self.range.is_finite()
    }

    /// What a cluster is tested against: the light's sphere, or for a spot light the
    /// sphere around its cone and the cone itself. `None` for unbounded lights.
    pub fn bounds(&self) -> Option<LightBounds> {
        if !self.is_bounded() {
            return None;
        }
        let range = self.range.max(0.0);
        let RenderLightKind::Spot { cos_outer, .. } = self.kind else {
            return Some(LightBounds {
                center: self.position,
                radius: range,
                cone: None,
            });
        };
        let cos = cos_outer.clamp(0.0, 1.0);
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        // The smallest sphere around a spherical sector: through the apex and the rim
        // when the cone is narrow, around the rim alone when it is wider than 45°.
        let (offset, radius) = if cos > std::f32::consts::FRAC_1_SQRT_2 {
            let r = range / (2.0 * cos);
            (r, r)
        } else {
            (range * cos, range * sin)
        };
        Some(LightBounds {
            center: self.position + self.direction * offset,
            radius,
            cone: Some(Cone {
                apex: self.position,
                axis: self.direction,
                cos,
                sin,
                range,
            }),
        })
    }

    /// The light as the shader reads it.
    pub fn pack(&self) -> GpuLight {
        let (kind, cos_inner, cos_outer) = match self.kind {
            RenderLightKind::Directional => (0.0, 1.0, 1.0),
            RenderLightKind::Point => (1.0, 1.0, 1.0),
            RenderLightKind::Spot {
                cos_inner,
                cos_outer,
            } => (2.0, cos_inner, cos_outer),
        };
        // 0 turns the window off; a zero range still divides to a finite number.
        let inv_range = if self.is_bounded() {
            1.0 / self.range.max(1e-20)
        } else {
            0.0
        };
        let a = self.attenuation;
        GpuLight {
            position_kind: self.position.extend(kind).to_array(),
            direction_cos_inner: self.direction.extend(cos_inner).to_array(),
            ambient_cos_outer: self.ambient.extend(cos_outer).to_array(),
            diffuse_constant: self.diffuse.extend(a.x).to_array(),
            specular_linear: self.specular.extend(a.y).to_array(),
            quadratic: [a.z, inv_range, 0.0, 0.0],
        }
    }
}

/// The distance where a light of `brightness` (see [`RenderLight::brightness`]) with
/// fall-off `1 / (c + l·d + q·d²)` drops to `RANGE_THRESHOLD / WINDOW_LOSS`: 0 when it
/// is that dim at its centre, infinite when it never gets that dim (`l = q = 0`).
pub fn derived_range(attenuation: Vec3, brightness: f32) -> f32 {
    let (c, l, q) = (
        f64::from(attenuation.x),
        f64::from(attenuation.y),
        f64::from(attenuation.z),
    );
    let b = f64::from(brightness);
    if !(b.is_finite() && b > 0.0) {
        return if b.is_nan() { f32::INFINITY } else { 0.0 };
    }
    // Solve c + l·r + q·r² = k; this form has no cancellation when l ≫ q·r.
    let k = b * f64::from(WINDOW_LOSS) / f64::from(RANGE_THRESHOLD) - c;
    if k <= 0.0 {
        return 0.0;
    }
    let denominator = l + (l * l + 4.0 * q * k).sqrt();
    if denominator > 0.0 {
        (2.0 * k / denominator) as f32
    } else {
        f32::INFINITY
    }
}

/// The range window on the light at `x = d / range`: 1 at the light, exactly 0 from
/// the range on (Karis 2013). The shader's `range_window` is the same formula.
pub fn range_window(x: f32) -> f32 {
    let x2 = x * x;
    let w = (1.0 - x2 * x2).clamp(0.0, 1.0);
    w * w
}

/// The scene's lights in shader order: the lights every pixel loops over (directional
/// and unbounded) first, then the bounded ones the clusters list.
#[derive(Clone, Debug, Default)]
pub struct ShaderOrder {
    globals: u32,
    /// For each shader slot, the light's index in the scene's list.
    order: Vec<u32>,
    /// Bounds of the bounded lights, in shader order (slot = `globals` + index).
    bounds: Vec<LightBounds>,
    packed: Vec<GpuLight>,
}

impl ShaderOrder {
    /// Puts `lights` in shader order and packs them.
    pub fn sort(&mut self, lights: &[RenderLight]) {
        self.order.clear();
        self.bounds.clear();
        self.packed.clear();
        let (bounded, global): (Vec<_>, Vec<_>) =
            (0..lights.len() as u32).partition(|&i| lights[i as usize].is_bounded());
        self.globals = global.len() as u32;
        for i in global.into_iter().chain(bounded) {
            let light = &lights[i as usize];
            self.order.push(i);
            self.packed.push(light.pack());
            self.bounds.extend(light.bounds());
        }
    }

    /// Number of lights every pixel loops over (the first slots).
    pub fn globals(&self) -> u32 {
        self.globals
    }

    /// Bounds of the culled lights; the one at index `i` is in slot `globals() + i`.
    pub fn bounds(&self) -> &[LightBounds] {
        &self.bounds
    }

    /// The lights as the shader reads them, slot by slot.
    pub fn packed(&self) -> &[GpuLight] {
        &self.packed
    }

    /// The shader slot of the scene's light `index`.
    pub fn slot_of(&self, index: u32) -> Option<u32> {
        self.order
            .iter()
            .position(|&i| i == index)
            .map(|s| s as u32)
    }
}

/// Texels of one light in the light texture (`GpuLight` is six RGBA32F texels).
pub const LIGHT_TEXELS: u32 = (std::mem::size_of::<GpuLight>() / 16) as u32;

/// Lights the uniform copy holds: 12 KiB, inside the 16 KiB uniform binding the device
/// is asked for (wgpu's downlevel limit, which every adapter meets).
pub const UNIFORM_LIGHTS: usize = 128;

/// Whether a scene of `lights` lights is shaded from the uniform copy (see
/// [`LightBuffer`]); more go through the texture alone.
pub fn lights_fit_uniform(lights: usize) -> bool {
    lights <= UNIFORM_LIGHTS
}

/// GPU copy of the scene's lights, in [`ShaderOrder`]: a light per row of a texture
/// (see [`DataTexture`] for why not a storage buffer), and, while they fit, the same
/// lights in a uniform buffer. llvmpipe gathers a uniform array's words more cheaply
/// than texels (the default scene pass took 0.77–0.92× the time at 1280×720), so the
/// shader reads the uniform when a scene's lights fit in it (`UNIFORM_LIGHTS` in
/// `mesh.wgsl`, a pipeline constant) and the texture otherwise.
pub struct LightBuffer {
    texture: DataTexture,
    uniform: wgpu::Buffer,
    /// Rows the device allows: lights past it are not drawn.
    max_lights: usize,
    order: ShaderOrder,
    /// How many times lights were written (tests check that unchanged lights are not).
    pub uploads: u64,
}

impl LightBuffer {
    /// Room for `capacity` lights (at least one: empty bindings are invalid).
    pub fn new(device: &wgpu::Device, capacity: usize) -> Self {
        let format = wgpu::TextureFormat::Rgba32Float;
        let rows = u32::try_from(capacity).unwrap_or(u32::MAX);
        Self {
            texture: DataTexture::new(device, "lights", format, LIGHT_TEXELS, rows),
            uniform: crate::render::util::writable_buffer(
                device,
                "lights uniform",
                UNIFORM_LIGHTS * std::mem::size_of::<GpuLight>(),
                wgpu::BufferUsages::UNIFORM,
            ),
            max_lights: DataTexture::max_rows(device) as usize,
            order: ShaderOrder::default(),
            uploads: 0,
        }
    }

    /// Writes `lights` if `changed`; returns true when the texture was reallocated
    /// (bind groups that use it must be rebuilt).
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lights: &[RenderLight],
        changed: bool,
    ) -> bool {
        if !changed {
            return false;
        }
        if lights.len() > self.max_lights {
            log::warn!(
                "{} lights; this adapter draws the first {} (one texture row each)",
                lights.len(),
                self.max_lights
            );
        }
        self.order
            .sort(&lights[..lights.len().min(self.max_lights)]);
        let packed = self.order.packed();
        let bytes: &[u8] = if packed.is_empty() {
            bytemuck::bytes_of(&NO_LIGHT)
        } else {
            bytemuck::cast_slice(packed)
        };
        self.uploads += 1;
        if lights_fit_uniform(packed.len()) {
            queue.write_buffer(&self.uniform, 0, bytes);
        }
        self.texture.write(device, queue, bytes)
    }

    /// The uniform copy to bind (valid while the lights fit in it).
    pub fn uniform(&self) -> &wgpu::Buffer {
        &self.uniform
    }

    /// The texture to bind.
    pub fn view(&self) -> &wgpu::TextureView {
        self.texture.view()
    }

    /// Number of valid lights in it.
    pub fn count(&self) -> u32 {
        self.order.packed().len() as u32
    }

    /// The lights' order, bounds and slots.
    pub fn order(&self) -> &ShaderOrder {
        &self.order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(attenuation: Vec3, colour: f32, range: f32) -> RenderLight {
        RenderLight {
            shadows: true,
            kind: RenderLightKind::Point,
            position: Vec3::ZERO,
            direction: Vec3::NEG_Y,
            ambient: Vec3::ZERO,
            diffuse: Vec3::splat(colour),
            specular: Vec3::ZERO,
            attenuation,
            range,
        }
    }

    #[test]
    fn a_light_is_96_bytes_and_padding_is_dark() {
        assert_eq!(
            std::mem::size_of::<GpuLight>(),
            96,
            "std430 layout of the shader"
        );
        assert_eq!(bytemuck::bytes_of(&NO_LIGHT), &[0u8; 96][..]);
    }

    #[test]
    fn the_shaders_uniform_copy_holds_uniform_lights_and_fits_16_kib() {
        // The composed shader: the declarations may live in any of its parts.
        let mesh = crate::render::shaders::builtin("mesh.wgsl").expect("mesh.wgsl composes");
        let shader = mesh.text.as_str();
        let rows = UNIFORM_LIGHTS * LIGHT_TEXELS as usize;
        let declared = format!("var<uniform> uniform_lights: array<vec4<f32>, {rows}>;");
        assert!(shader.contains(&declared), "mesh.wgsl declares {declared}");
        let clamped = format!("min(6u * i + u32(field), {}u)", rows - 1);
        assert!(
            shader.contains(&clamped),
            "mesh.wgsl clamps its index: {clamped}"
        );
        let bytes = UNIFORM_LIGHTS * std::mem::size_of::<GpuLight>();
        let limit = wgpu::Limits::downlevel_defaults().max_uniform_buffer_binding_size;
        assert!(bytes as u64 <= limit, "{bytes} bytes within {limit}");
        assert!(lights_fit_uniform(UNIFORM_LIGHTS) && !lights_fit_uniform(UNIFORM_LIGHTS + 1));
    }

    #[test]
    fn the_window_loss_is_the_maximum_of_its_formula() {
        let worst = (1..=100_000)
            .map(|i| {
                let x = f64::from(i) / 100_000.0;
                (1.0 - f64::from(range_window(x as f32))) / (x * x)
            })
            .fold(0.0, f64::max);
        assert!(
            (worst - f64::from(WINDOW_LOSS)).abs() < 1e-4,
            "sampled maximum {worst}"
        );
        assert_eq!(range_window(1.0), 0.0, "exactly zero at the range");
        assert_eq!(range_window(2.0), 0.0, "and beyond");
        assert_eq!(range_window(0.0), 1.0);
    }

    /// The exact light of brightness `b` at `d` and what the window leaves of it, f64.
    fn lit(a: Vec3, b: f64, d: f64, range: f64) -> (f64, f64) {
        let exact = b / (f64::from(a.x) + f64::from(a.y) * d + f64::from(a.z) * d * d);
        let x = d / range;
        let w = (1.0 - x.powi(4)).clamp(0.0, 1.0).powi(2);
        (exact, exact * w)
    }

    #[test]
    fn derived_ranges_keep_the_window_within_the_threshold() {
        let cases = [
            (Vec3::new(1.0, 0.09, 0.032), 1.0),
            (Vec3::new(1.0, 0.09, 0.032), 40.0),
            (Vec3::new(0.0, 0.0, 1.0), 3.0),
            (Vec3::new(1.0, 0.5, 0.0), 2.0),
            (Vec3::new(0.2, 0.0, 0.0001), 0.5),
            (Vec3::new(1.0, 0.7, 1.8), 0.01),
        ];
        for (a, b) in cases {
            let r = f64::from(derived_range(a, b));
            assert!(r.is_finite() && r > 0.0, "{a} × {b}: range {r}");
            let (at_range, _) = lit(a, f64::from(b), r, r);
            let want = f64::from(RANGE_THRESHOLD / WINDOW_LOSS);
            assert!(
                (at_range - want).abs() < 1e-4 * want,
                "{a} × {b}: {at_range} at the range, want {want}"
            );
            let worst = (0..=4000)
                .map(|i| {
                    let (exact, windowed) =
                        lit(a, f64::from(b), r * 2.0 * f64::from(i) / 4000.0, r);
                    exact - windowed
                })
                .fold(0.0, f64::max);
            assert!(
                worst <= f64::from(RANGE_THRESHOLD) * 1.0001,
                "{a} × {b}: the window takes up to {worst}, more than 1/256"
            );
        }
    }

    #[test]
    fn degenerate_ranges_are_zero_or_unbounded() {
        assert_eq!(derived_range(Vec3::new(1.0, 0.0, 0.0), 1.0), f32::INFINITY);
        assert_eq!(derived_range(Vec3::new(1.0, 0.1, 0.1), 0.0), 0.0, "off");
        assert_eq!(
            derived_range(Vec3::new(1000.0, 0.1, 0.1), 1.0),
            0.0,
            "dimmer than the threshold at its centre"
        );
        let light = point(Vec3::X, 1.0, f32::INFINITY);
        assert!(!light.is_bounded() && light.bounds().is_none());
        assert_eq!(light.pack().quadratic[1], 0.0, "no window");
        assert_eq!(point(Vec3::X, 1.0, 4.0).pack().quadratic[1], 0.25);
    }

    #[test]
    fn a_spot_sphere_holds_its_whole_cone() {
        for degrees in [1.0f32, 20.0, 44.0, 46.0, 70.0, 89.0] {
            let (cos, sin) = (degrees.to_radians().cos(), degrees.to_radians().sin());
            let light = RenderLight {
                shadows: true,
                kind: RenderLightKind::Spot {
                    cos_inner: 1.0,
                    cos_outer: cos,
                },
                direction: Vec3::new(1.0, -2.0, 0.5).normalize(),
                position: Vec3::new(3.0, 2.0, 1.0),
                ..point(Vec3::Z, 1.0, 5.0)
            };
            let b = light.bounds().expect("bounded");
            let side = light.direction.any_orthonormal_vector();
            let rim = light.position + (light.direction * cos + side * sin) * 5.0;
            for p in [light.position, light.position + light.direction * 5.0, rim] {
                assert!(
                    p.distance(b.center) <= b.radius * 1.0001,
                    "{degrees}°: {p} outside the sphere"
                );
            }
        }
    }

    #[test]
    fn globals_come_first_and_slots_map_back() {
        let sun = RenderLight {
            shadows: true,
            kind: RenderLightKind::Directional,
            ..point(Vec3::X, 1.0, f32::INFINITY)
        };
        let near = point(Vec3::new(1.0, 0.0, 1.0), 1.0, 4.0);
        let unbounded = point(Vec3::X, 1.0, f32::INFINITY);
        let mut order = ShaderOrder::default();
        order.sort(&[near, sun, near, unbounded]);
        assert_eq!(order.globals(), 2);
        assert_eq!(order.order, vec![1, 3, 0, 2], "stable within each group");
        assert_eq!(order.slot_of(1), Some(0), "the sun is in slot 0");
        assert_eq!(order.bounds().len(), 2);
        assert_eq!(order.packed()[2], near.pack());
    }
}
