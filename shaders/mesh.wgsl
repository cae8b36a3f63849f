// Forward Blinn-Phong pass into the HDR target.
//
// Lights follow the seed's model: every light has ambient, diffuse and specular
// colours; point and spot lights fall off as 1 / (c + l·d + q·d²), windowed to exactly
// zero at their range; spot lights fade smoothly from the inner to the outer cone.
// `lights` holds the lights every pixel computes first (directional and unbounded
// ones), then the bounded ones; with clustering on, a pixel computes only the bounded
// lights its cluster lists (src/render/clusters: tiles × exponential depth slices).
//
// This file holds the bindings, the vertex stage and the fragment entry points; the
// lights, clusters, shadows, debug views and parallax march are parts in shaders/mesh/,
// put in by `#include` when the shader is composed (src/render/shaders/compose.rs).

struct Frame {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,
    // x: number of lights, y: map toggle bits, z: most parallax layers per pixel,
    // w: index of the sun among the lights when cloud shadows apply (else u32 max).
    counts: vec4<u32>,
    // Cloud shadow map: centre x, z on y = 0, 1 / extent, 1 when in use.
    shadow: vec4<f32>,
    // xy: sun.x / sun.y, sun.z / sun.y (projects a point along the sun onto y = 0).
    sun_slope: vec4<f32>,
    // x: lights every pixel computes (the first ones), y: 1 when the cluster lists are
    // used (else every light).
    light_mode: vec4<u32>,
    // xyz: tiles across, tiles down, depth slices.
    cluster_dims: vec4<u32>,
    // xy: framebuffer size in pixels, z: depth where slice 1 starts, w: slices per
    // unit of ln(depth / z).
    cluster_params: vec4<f32>,
    // xyz: unit view direction (view depth is measured along it).
    view_forward: vec4<f32>,
};

struct Light {
    // xyz position, w kind: 0 directional, 1 point, 2 spot.
    position_kind: vec4<f32>,
    // xyz direction the light travels (unit), w cos(inner angle).
    direction_cos_inner: vec4<f32>,
    ambient_cos_outer: vec4<f32>,
    diffuse_constant: vec4<f32>,
    specular_linear: vec4<f32>,
    // x: quadratic attenuation, y: 1 / range (0: unbounded).
    quadratic: vec4<f32>,
};

// Shadow maps (src/render/shadows.rs `ShadowUniform`): the sun's cascades fitted to
// the view, then one map per shadowed spot light, all layers of one depth array.
struct Shadows {
    cascades: array<mat4x4<f32>, 4>,
    spots: array<mat4x4<f32>, 4>,
    // View depth where each cascade ends.
    splits: vec4<f32>,
    // World size of a texel, per cascade.
    texels: vec4<f32>,
    // tan of half each spot map's field of view.
    spot_tans: vec4<f32>,
    // The light slot of each spot map (u32 max: none).
    spot_slots: vec4<u32>,
    // x: 1 / resolution, y: filter grid side, z: depth where the sun's shadow starts to
    // fade, w: depth where it is gone.
    params: vec4<f32>,
    // x: cascades (0: no sun shadow), y: the sun's slot, z: spot maps.
    counts: vec4<u32>,
};

struct Material {
    base_color: vec4<f32>,
    specular_shininess: vec4<f32>,
    emissive_flags: vec4<f32>,
    // x: metres per texture repeat (0: stretch over each face), y: parallax depth in
    // texture units, z: which maps exist (bits: 1 diffuse, 2 specular, 4 normal,
    // 8 height, 16 AO).
    maps: vec4<f32>,
};

// Set per pipeline (src/render/passes/mesh/pipelines.rs `MeshVariant`): a CPU
// rasterizer runs both sides of a branch, so code steered by a uniform would cost every
// pixel its price even when off; code an override turns off is compiled out.
// Pixels show how many lights they loop over (`light_debug`).
override LIGHT_DEBUG: bool = false;
// Every pixel loops over every light, with no cluster lookup compiled in
// (`light_culling = off`: brute force, the plain loop clustering is measured against).
override ALL_LIGHTS: bool = false;
// Pixels show the sun's shadow and cascades (`shadow_debug`).
override SHADOW_DEBUG: bool = false;
// Some spot light has a shadow map this frame.
override SPOT_MAPS: bool = true;
// Lookups along each side of the shadow filter grid (`shadow_pcf` rounded, 1..=4).
override PCF_GRID: u32 = 1u;
// The scene's lights fit in `uniform_lights` (src/render/lights.rs `UNIFORM_LIGHTS`),
// which llvmpipe reads more cheaply than the texture.
override UNIFORM_LIGHTS: bool = true;

// Toggle bits in frame.counts.y.
const USE_NORMAL_MAPS: u32 = 1u;
const USE_SPECULAR_MAPS: u32 = 2u;
const USE_PARALLAX: u32 = 4u;
const USE_AO_MAPS: u32 = 8u;

@group(0) @binding(0) var<uniform> frame: Frame;
// A light per row, six RGBA32F texels in the order of `Light`'s fields; the cluster
// lists a u32 per texel, row after row. Textures, not storage buffers: a CPU rasterizer
// gathers texels in SIMD but loads storage words lane by lane (src/render/data_texture.rs).
// While the lights fit, they are read from `uniform_lights` instead (UNIFORM_LIGHTS).
@group(0) @binding(1) var light_data: texture_2d<f32>;
@group(0) @binding(2) var cloud_shadow_map: texture_2d<f32>;
@group(0) @binding(3) var cloud_shadow_sampler: sampler;
// Per cluster (start, length) into this same array, then the lists of light indices.
@group(0) @binding(4) var cluster_data: texture_2d<u32>;
@group(0) @binding(5) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(6) var shadow_sampler: sampler_comparison;
@group(0) @binding(7) var<uniform> shadows: Shadows;
// The same lights as `light_data`, six vec4 per light, while there are at most 128.
@group(0) @binding(8) var<uniform> uniform_lights: array<vec4<f32>, 768>;
@group(1) @binding(0) var<uniform> material: Material;
@group(2) @binding(0) var diffuse_map: texture_2d<f32>;
@group(2) @binding(1) var specular_map: texture_2d<f32>;
@group(2) @binding(2) var normal_map: texture_2d<f32>;
@group(2) @binding(3) var height_map: texture_2d<f32>;
@group(2) @binding(4) var ao_map: texture_2d<f32>;
@group(2) @binding(5) var map_sampler: sampler;

struct Instance {
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
    // 1 / scale² per axis: M · (n / s²) is parallel to the inverse-transpose normal.
    @location(8) inv_scale_sq: vec4<f32>,
};

// Positions are `@invariant`: the depth prepass (`vs_depth`) must compute exactly the
// depth the lit pass then tests against with ≥.
struct VertexOut {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

fn transform_vertex(position: vec3<f32>, normal: vec3<f32>, color: vec4<f32>, inst: Instance) -> VertexOut {
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = model * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = (model * vec4<f32>(normal * inst.inv_scale_sq.xyz, 0.0)).xyz;
    out.color = color;
    return out;
}

// The depth prepass: positions only, the same arithmetic as `transform_vertex`.
@vertex
fn vs_depth(@location(0) position: vec3<f32>, inst: Instance) -> @builtin(position) @invariant vec4<f32> {
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = model * vec4<f32>(position, 1.0);
    return frame.view_proj * world;
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VertexOut {
    return transform_vertex(position, normal, vec4<f32>(1.0), inst);
}

@vertex
fn vs_colored(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    inst: Instance,
) -> VertexOut {
    return transform_vertex(position, normal, color, inst);
}

// The fragment stage's parts; each is included once, whichever part asks for it too.
#include "mesh/lighting.wgsl"
#include "mesh/clusters.wgsl"
#include "mesh/shadows.wgsl"
#include "mesh/debug.wgsl"

// Emission plus every light that reaches the surface: the first `light_mode.x` lights
// everywhere, then the cluster's list (or, with culling off or lists over their budget,
// every other light).
fn shade_surface(s: Surface, frag: vec2<f32>, emission: vec3<f32>) -> vec3<f32> {
    var color = emission;
    let globals = min(frame.light_mode.x, frame.counts.x);
    for (var i = 0u; i < globals; i++) {
        color += shade(i, s, light_shadow(i, s));
    }
    // One loop for both ways of finding the bounded lights: a CPU rasterizer runs both
    // sides of a branch under a mask, so two loops would shade every light twice.
    // ALL_LIGHTS compiles the lists out: the loop below is then the plain one over
    // every light, with no per-pixel cluster lookup or per-light list read.
    let use_lists = !ALL_LIGHTS && frame.light_mode.y == 1u;
    var first = globals;
    var visited = frame.counts.x - globals;
    if use_lists {
        let cluster = cluster_of(frag, s.p);
        first = cluster_word(2u * cluster);
        visited = cluster_word(2u * cluster + 1u);
    }
    var spot_maps = 0u;
    for (var k = 0u; k < visited; k++) {
        var i = first + k;
        if use_lists {
            i = cluster_word(i);
        }
        // The few lights with a spot map are only noted here and shaded after the
        // list, so this loop holds no shadow lookup: a CPU rasterizer would run one,
        // masked, for every light of every list.
        var mapped = 0u;
        if SPOT_MAPS {
            mapped = spot_map_bits(i);
            spot_maps |= mapped;
        }
        if in_range(i, s.p) && mapped == 0u {
            color += shade(i, s, 1.0);
        }
    }
    // Only the spot maps this pixel's list names: a loop ends once no lane has work,
    // so pixels away from every shadowed spot (most of them) skip it, where an `if`
    // would cost them its full price.
    while SPOT_MAPS && spot_maps != 0u {
        let k = firstTrailingBit(spot_maps);
        spot_maps &= spot_maps - 1u;
        let i = shadows.spot_slots[k];
        if in_range(i, s.p) {
            color += shade(i, s, spot_shadow(k, i, s));
        }
    }
    if LIGHT_DEBUG {
        return light_count_color(visited, s);
    }
    if SHADOW_DEBUG {
        return shadow_debug_color(s);
    }
    return color;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let v = normalize(frame.camera_pos.xyz - in.world_pos);
    let albedo = material.base_color.rgb * in.color.rgb;
    let surface = Surface(n, n, v, in.world_pos, albedo, 1.0, 1.0);
    return vec4<f32>(shade_surface(surface, in.clip.xy, material.emissive_flags.rgb), 1.0);
}

// ---- Textured materials -------------------------------------------------------------

struct TexturedOut {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
};

// The object's size along the two axes a face spans, so a tile keeps its size on a long
// box (the seed's scaleTexture); the face is chosen by the local normal's main axis.
fn face_size(local_normal: vec3<f32>, scale: vec3<f32>) -> vec2<f32> {
    let a = abs(local_normal);
    if a.x >= a.y && a.x >= a.z {
        return scale.zy;
    }
    if a.y >= a.z {
        return scale.xz;
    }
    return scale.xy;
}

@vertex
fn vs_textured(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    inst: Instance,
) -> TexturedOut {
    let base = transform_vertex(position, normal, vec4<f32>(1.0), inst);
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    var out: TexturedOut;
    out.clip = base.clip;
    out.world_pos = base.world_pos;
    out.normal = base.normal;
    // Tangents lie in the surface: they transform with the model matrix itself.
    out.tangent = vec4<f32>((model * vec4<f32>(tangent.xyz, 0.0)).xyz, tangent.w);
    var scaled = uv;
    if material.maps.x > 0.0 {
        let scale = inverseSqrt(max(inst.inv_scale_sq.xyz, vec3<f32>(1e-12)));
        scaled = uv * face_size(normal, scale) / material.maps.x;
    }
    out.uv = scaled;
    return out;
}

fn has_map(bit: u32) -> bool {
    return (u32(material.maps.z + 0.5) & bit) != 0u;
}

fn toggled(bit: u32) -> bool {
    return (frame.counts.y & bit) != 0u;
}

#include "mesh/parallax.wgsl"

@fragment
fn fs_textured(in: TexturedOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    var t = in.tangent.xyz - n * dot(n, in.tangent.xyz);
    t = select(normalize(t), vec3<f32>(1.0, 0.0, 0.0), dot(t, t) < 1e-12);
    if !front {
        n = -n;
    }
    // The face's own normal: a normal map may tilt `n` towards a light the face is
    // turned away from, which must not light it.
    let ng = n;
    // MikkTSpace: the bitangent points towards decreasing v (up in the image).
    let b = cross(n, t) * in.tangent.w;
    let v = normalize(frame.camera_pos.xyz - in.world_pos);
    let dx = dpdx(in.uv);
    let dy = dpdy(in.uv);
    var uv = in.uv;
    if has_map(8u) && toggled(USE_PARALLAX) {
        let view_ts = vec3<f32>(dot(v, t), dot(v, b), dot(v, n));
        uv = parallax_uv(in.uv, view_ts, dx, dy, parallax_layers(view_ts, dx, dy));
    }
    var albedo = material.base_color.rgb;
    if has_map(1u) {
        albedo *= textureSampleGrad(diffuse_map, map_sampler, uv, dx, dy).rgb;
    }
    var spec_mask = 1.0;
    if has_map(2u) && toggled(USE_SPECULAR_MAPS) {
        spec_mask = textureSampleGrad(specular_map, map_sampler, uv, dx, dy).r;
    }
    if has_map(4u) && toggled(USE_NORMAL_MAPS) {
        let tn = textureSampleGrad(normal_map, map_sampler, uv, dx, dy).xyz * 2.0 - 1.0;
        n = normalize(t * tn.x + b * tn.y + n * tn.z);
    }
    var ao = 1.0;
    if has_map(16u) && toggled(USE_AO_MAPS) {
        ao = textureSampleGrad(ao_map, map_sampler, uv, dx, dy).r;
    }
    let surface = Surface(n, ng, v, in.world_pos, albedo, spec_mask, ao);
    return vec4<f32>(shade_surface(surface, in.clip.xy, material.emissive_flags.rgb), 1.0);
}
