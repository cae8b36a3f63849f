// The level editor's selection (src/render/passes/selection.rs), drawn over the
// tone-mapped output as an editor overlay, so its colours do not depend on exposure,
// the tone curve or bloom:
//
// 1. `vs_mask`/`fs_mask`: the selected meshes into a mask, depth-tested against the
//    scene's depth with ≥ (reversed-Z) and the scene pass's own arithmetic, so only
//    their visible pixels are marked: a selection behind a wall leaves the mask empty.
// 2. `fs_outline` (over the selection's screen rectangle): a marked pixel gets a light
//    tint, an unmarked pixel within `outline width` of a marked one the outline.
// 3. `vs_marker`/`fs_marker`: in edit mode, each light without a mesh as a shaded disc
//    facing the camera, ringed in the outline colour when selected.
//
// The output view is not sRGB (see `render::Output`): colours are written encoded.

#include "common/fullscreen.wgsl"

struct Selection {
    view_proj: mat4x4<f32>,
    // xyz: the camera's position; w: the markers' radius, metres.
    camera_pos: vec4<f32>,
    // xyz: the camera's unit right and up vectors.
    right: vec4<f32>,
    up: vec4<f32>,
    // rgb: outline colour (sRGB-encoded); a: the tint's opacity over selected pixels.
    color: vec4<f32>,
    // x: outline width in pixels (at most 4).
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> sel: Selection;
@group(0) @binding(1) var mask: texture_2d<f32>;

// The same arithmetic as mesh.wgsl's `vs_depth`, and `@invariant`, so the mask's depth
// equals the depth the scene pass wrote and passes ≥ exactly where the mesh is seen.
@vertex
fn vs_mask(
    @location(0) position: vec3<f32>,
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
) -> @builtin(position) @invariant vec4<f32> {
    let model = mat4x4<f32>(m0, m1, m2, m3);
    let world = model * vec4<f32>(position, 1.0);
    return sel.view_proj * world;
}

@fragment
fn fs_mask() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}

fn marked(p: vec2<i32>, size: vec2<i32>) -> bool {
    let q = clamp(p, vec2<i32>(0), size - 1);
    return textureLoad(mask, q, 0).r > 0.5;
}

@fragment
fn fs_outline(in: Fullscreen) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(mask));
    let p = vec2<i32>(in.clip.xy);
    if marked(p, size) {
        return vec4<f32>(sel.color.rgb, sel.color.a);
    }
    // The nearest marked pixel within the width; its distance softens the outer edge.
    let width = sel.params.x;
    let reach = i32(ceil(width));
    var nearest = 1e9;
    for (var y = -reach; y <= reach; y++) {
        for (var x = -reach; x <= reach; x++) {
            if marked(p + vec2<i32>(x, y), size) {
                nearest = min(nearest, length(vec2<f32>(f32(x), f32(y))));
            }
        }
    }
    let alpha = clamp(width + 0.5 - nearest, 0.0, 1.0);
    if alpha <= 0.0 {
        discard;
    }
    return vec4<f32>(sel.color.rgb, alpha);
}

struct Marker {
    @builtin(position) clip: vec4<f32>,
    // Position on the disc in units of its radius.
    @location(0) disc: vec2<f32>,
    @location(1) color: vec3<f32>,
    @location(2) selected: f32,
};

// How far the quad reaches past the disc, in radii: room for the selection ring.
const RING_OUTER: f32 = 1.45;

// Four vertices per marker (a strip). The disc sits a radius in front of the light,
// where a sphere of that radius would be nearest the camera, so a wall that the sphere
// would poke out of does not cut the disc in half.
@vertex
fn vs_marker(
    @builtin(vertex_index) index: u32,
    @location(0) center_selected: vec4<f32>,
    @location(1) color: vec4<f32>,
) -> Marker {
    let corner = vec2<f32>(f32(index & 1u), f32((index >> 1u) & 1u)) * 2.0 - 1.0;
    let radius = sel.camera_pos.w;
    let to_eye = normalize(sel.camera_pos.xyz - center_selected.xyz);
    let front = center_selected.xyz + to_eye * radius;
    let offset = (sel.right.xyz * corner.x + sel.up.xyz * corner.y) * radius * RING_OUTER;
    var out: Marker;
    out.clip = sel.view_proj * vec4<f32>(front + offset, 1.0);
    out.disc = corner * RING_OUTER;
    out.color = color.rgb;
    out.selected = center_selected.w;
    return out;
}

fn encode_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3<f32>(0.0031308));
}

@fragment
fn fs_marker(in: Marker) -> @location(0) vec4<f32> {
    let r = length(in.disc);
    if r <= 1.0 {
        // Lit like a ball from above the camera, with a dark rim that keeps a white
        // light's marker apart from a bright wall.
        let n = vec3<f32>(in.disc, sqrt(max(1.0 - r * r, 0.0)));
        let shade = 0.55 + 0.45 * max(dot(n, normalize(vec3<f32>(-0.3, 0.5, 0.8))), 0.0);
        let rim = select(1.0, 0.25, r > 0.82);
        return vec4<f32>(encode_srgb(in.color * shade * rim), 1.0);
    }
    if in.selected > 0.5 && r <= 1.35 {
        return vec4<f32>(sel.color.rgb, 1.0);
    }
    discard;
    return vec4<f32>(0.0);
}
