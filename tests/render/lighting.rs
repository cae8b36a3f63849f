//! Light that must not leak: a normal map cannot light a face turned away from the
//! light, and a light straight behind a surface (l = −v) shades to a number, not NaN.

use glam::Vec3;
use vidda::game::{
    Light, LightColors, LightKind, MaterialDesc, MaterialMaps, Settings, Shape, Transform,
};
use vidda::headless::{RenderOptions, run};
use vidda::scene::{EntityDesc, SceneDesc};

/// Green channel at the centre of a wall facing the camera, normal-mapped with one
/// tilted normal, lit by a sun from direction `from` (towards the light).
fn wall_lit_from(from: Vec3) -> u8 {
    let scratch = tempfile::tempdir().expect("temporary folder");
    // Tilted about 75° towards +u (world +X on this face).
    let map = scratch.path().join("tilted.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([250, 128, 160]))
        .save(&map)
        .expect("write map");
    let mut material =
        MaterialDesc::flat("tilted", Vec3::splat(0.5)).with_specular(Vec3::ZERO, 1.0);
    material.maps = MaterialMaps {
        normal: Some(map.display().to_string()),
        ..Default::default()
    };
    let wall = EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::from_translation(Vec3::new(0.0, 1.7, -2.0))
            .with_scale(Vec3::splat(3.0)),
        shape: Some(Shape::Rectangle),
        material: Some(0),
        hitbox: None,
        light: None,
    };
    let sun = EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::default(),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light {
            kind: LightKind::Directional { direction: -from },
            colors: LightColors {
                ambient: Vec3::ZERO,
                diffuse: Vec3::splat(1.5),
                specular: Vec3::ZERO,
            },
        }),
    };
    let scene = SceneDesc {
        materials: vec![material],
        entities: vec![wall, sun],
        spawn: Vec3::ZERO,
        spawn_yaw: 0.0,
        spawn_pitch: 0.0,
    };
    let opts = RenderOptions {
        width: 32,
        height: 18,
        frames: 1,
        dt: 1.0 / 60.0,
        scene,
        input: None,
        settings: Settings {
            skybox: false,
            ..Settings::default()
        },
    };
    let (_, image) = run(&opts).unwrap_or_else(|e| panic!("headless render failed: {e}"));
    image.get_pixel(16, 9)[1]
}

#[test]
fn a_normal_map_cannot_light_a_face_turned_away() {
    // The light is to the right of the wall and 17° behind its plane: the wall faces
    // away from it, but the mapped normal (tilted right) would face it.
    let behind = wall_lit_from(Vec3::new(0.95, 0.0, -0.3).normalize());
    assert!(
        behind <= 3,
        "the wall's back is lit by no light but ambient: {behind}"
    );
    let in_front = wall_lit_from(Vec3::new(0.95, 0.0, 0.3).normalize());
    assert!(
        in_front > 60,
        "the same light in front of the wall lights it: {in_front}"
    );
}

/// A shading case: shading and geometric normals, the unit view vector and the unit
/// vector towards a white directional light (xyz; w unused).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Case {
    n: [f32; 4],
    ng: [f32; 4],
    v: [f32; 4],
    l: [f32; 4],
}

/// The entry point added to shaders/mesh.wgsl to run its `shade_light` on chosen
/// vectors: diffuse and specular colour 1, no ambient, specular exponent 16. It
/// returns the red channel and the half vector.
const SHADE_CASES: &str = r#"
struct Case { n: vec4<f32>, ng: vec4<f32>, v: vec4<f32>, l: vec4<f32> };
@group(0) @binding(9) var<storage, read> cases: array<Case>;
@group(0) @binding(10) var<storage, read_write> shaded: array<vec4<f32>>;

@compute @workgroup_size(1)
fn shade_cases(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = cases[id.x];
    var light: Light;
    light.position_kind = vec4<f32>(0.0);
    light.direction_cos_inner = vec4<f32>(-c.l.xyz, 1.0);
    light.ambient_cos_outer = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    light.diffuse_constant = vec4<f32>(1.0);
    light.specular_linear = vec4<f32>(1.0, 1.0, 1.0, 0.0);
    light.quadratic = vec4<f32>(0.0);
    let rgb = shade_light(light, c.n.xyz, c.ng.xyz, c.v.xyz, vec3<f32>(0.0), vec3<f32>(1.0), 1.0, 1.0, 1.0);
    shaded[id.x] = vec4<f32>(rgb.r, half_vector(c.l.xyz, c.v.xyz));
}
"#;

/// Runs mesh.wgsl's `shade_light` and `half_vector` on the GPU for every case: the
/// red channel of the colour, then the half vector.
fn shade(cases: &[Case]) -> Vec<[f32; 4]> {
    crate::mesh_cases::run(cases, SHADE_CASES, "shade_cases")
}

fn case(n: Vec3, ng: Vec3, v: Vec3, l: Vec3) -> Case {
    let w = |a: Vec3| a.normalize().extend(0.0).to_array();
    Case {
        n: w(n),
        ng: w(ng),
        v: w(v),
        l: w(l),
    }
}

#[test]
fn shading_stays_finite_and_dark_where_the_face_turns_away() {
    let z = Vec3::Z;
    let tilted = Vec3::new(0.96, 0.0, 0.25);
    let cases = [
        // l = −v: the light straight behind the surface as seen from the eye.
        case(z, z, z, -z),
        case(
            tilted,
            z,
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, -1.0),
        ),
        // The mapped normal faces the light, the face does not.
        case(tilted, z, z, Vec3::new(0.95, 0.0, -0.3)),
        // Head on: diffuse 1 + specular 1.
        case(z, z, z, z),
    ];
    let out = shade(&cases);
    assert!(
        out.iter().flatten().all(|c| c.is_finite()),
        "no NaN or inf: {out:?}"
    );
    // Lavapipe's max() drops a NaN operand, so only the half vector itself shows
    // the old normalize(0); drivers that propagate NaN drew magenta.
    assert_eq!(out[0][1..], [0.0; 3], "l = −v has no half vector");
    let red: Vec<f32> = out.iter().map(|p| p[0]).collect();
    assert_eq!(
        &red[..3],
        &[0.0, 0.0, 0.0],
        "faces turned away get no direct light"
    );
    assert!((red[3] - 2.0).abs() < 1e-3, "head on: {}", red[3]);
    let h = Vec3::from_slice(&out[3][1..]);
    assert!(h.abs_diff_eq(Vec3::Z, 1e-5), "head on: h = n, got {h}");
}
