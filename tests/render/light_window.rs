//! The range window in mesh.wgsl's own `shade_light`, on the GPU: with derived
//! ranges it takes at most 1/256 from any channel, at any distance, in the worst
//! case (the surface facing the light and mirroring it into the eye).

use glam::Vec3;
use vidda::game::{Attenuation, Light, LightColors, LightKind};
use vidda::render::extract::render_light;
use vidda::render::lights::{GpuLight, RANGE_THRESHOLD};

/// A light and where it is evaluated: point, normal and view vector (xyz; w unused).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Case {
    light: GpuLight,
    p: [f32; 4],
    n: [f32; 4],
}

/// Runs `shade_light` with the window (the light as packed) and without it (1/range
/// set to 0): the largest channel of each and of their difference.
const WINDOW_CASES: &str = r#"
struct Case { light: Light, p: vec4<f32>, n: vec4<f32> };
@group(0) @binding(9) var<storage, read> cases: array<Case>;
@group(0) @binding(10) var<storage, read_write> shaded: array<vec4<f32>>;

fn max3(c: vec3<f32>) -> f32 {
    return max(c.x, max(c.y, c.z));
}

@compute @workgroup_size(1)
fn window_cases(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = cases[id.x];
    var light = c.light;
    let n = c.n.xyz;
    let windowed = shade_light(light, n, n, n, c.p.xyz, vec3<f32>(1.0), 1.0, 1.0, 1.0);
    light.quadratic.y = 0.0;
    let exact = shade_light(light, n, n, n, c.p.xyz, vec3<f32>(1.0), 1.0, 1.0, 1.0);
    shaded[id.x] = vec4<f32>(max3(exact), max3(windowed), max3(abs(exact - windowed)), 0.0);
}
"#;

fn run(cases: &[Case]) -> Vec<[f32; 4]> {
    crate::mesh_cases::run(cases, WINDOW_CASES, "window_cases")
}

/// Lights of every fall-off shape (pure 1/d², linear, nearly constant, the seed's),
/// as points and as spots, dim and bright.
fn lights() -> Vec<Light> {
    let falloffs = [
        (0.0, 0.0, 1.0),
        (1.0, 0.7, 1.8),
        (1.0, 0.5, 0.0),
        (1.0, 0.09, 0.032),
    ];
    let mut out = Vec::new();
    for (c, l, q) in falloffs.into_iter().chain([(2.0, 0.01, 0.001)]) {
        for brightness in [0.05, 1.0, 6.0] {
            let attenuation = Attenuation {
                constant: c,
                linear: l,
                quadratic: q,
            };
            let colors = LightColors {
                ambient: Vec3::new(0.1, 0.0, 0.05) * brightness,
                diffuse: Vec3::new(0.5, 0.2, 0.3) * brightness,
                specular: Vec3::new(0.4, 0.1, 0.2) * brightness,
            };
            let spot = LightKind::Spot {
                direction: Vec3::new(0.3, -1.0, 0.2),
                attenuation,
                inner_angle: 0.3,
                outer_angle: 0.5,
                range: None,
            };
            let point = LightKind::Point {
                attenuation,
                range: None,
            };
            out.extend([point, spot].map(|kind| Light { kind, colors }));
        }
    }
    out
}

#[test]
fn the_window_takes_at_most_1_256_from_any_pixel() {
    let mut cases = Vec::new();
    for light in lights() {
        let packed = render_light(&light, Vec3::new(1.0, 2.0, 3.0));
        let axis = packed.direction;
        // From the light out to 1.5 ranges, finely where the window takes most.
        let fractions = (1..=150)
            .map(|i| i as f32 / 100.0)
            .chain((0..40).map(|i| 0.85 + i as f32 / 400.0));
        for x in fractions {
            let p = packed.position + axis * packed.range * x;
            cases.push(Case {
                light: packed.pack(),
                p: p.extend(1.0).to_array(),
                n: (-axis).extend(0.0).to_array(),
            });
        }
    }
    let out = run(&cases);
    let largest = out.iter().map(|o| o[2]).fold(0.0, f32::max);
    // f32 shading of values near 1/256 rounds at about 1e-9.
    assert!(
        largest <= RANGE_THRESHOLD + 1e-6,
        "the window takes {largest}, more than 1/256"
    );
    assert!(
        largest > 0.95 * RANGE_THRESHOLD,
        "the worst case comes close to the bound ({largest}): ranges are not too long"
    );
    let beyond: Vec<_> = cases
        .iter()
        .zip(&out)
        .filter(|(c, _)| {
            let light = Vec3::from_slice(&c.light.position_kind[..3]);
            light.distance(Vec3::from_slice(&c.p[..3])) * c.light.quadratic[1] >= 1.0
        })
        .collect();
    assert!(!beyond.is_empty());
    assert!(
        beyond
            .iter()
            .all(|(_, o)| o[1] == 0.0 && o[0] <= RANGE_THRESHOLD),
        "beyond the range: exactly dark, and the light was below 1/256 anyway"
    );
}
