// Forward Blinn-Phong pass into the HDR target.
//
// Lights follow the seed's model: every light has ambient, diffuse and specular
// colours; point and spot lights fall off as 1 / (c + l·d + q·d²), windowed to exactly
// zero at their range; spot lights fade smoothly from the inner to the outer cone.
// `lights` holds the lights every pixel computes first (directional and unbounded
// ones), then the bounded ones; with clustering on, a pixel computes only the bounded
// lights its cluster lists (src/render/clusters: tiles × exponential depth slices).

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

// Field `field` (0–5, in `Light`'s order) of light `i`.
fn light_field(i: u32, field: i32) -> vec4<f32> {
    if UNIFORM_LIGHTS {
        return uniform_lights[min(6u * i + u32(field), 767u)];
    }
    return textureLoad(light_data, vec2<i32>(field, i32(i)), 0);
}

fn light_at(i: u32) -> Light {
    return Light(
        light_field(i, 0), light_field(i, 1), light_field(i, 2),
        light_field(i, 3), light_field(i, 4), light_field(i, 5),
    );
}

// Word `i` of the cluster lists (src/render/clusters `ClusterLists::data`).
fn cluster_word(i: u32) -> u32 {
    let row = textureDimensions(cluster_data).x;
    return textureLoad(cluster_data, vec2<u32>(i % row, i / row), 0).r;
}

// Sunlight the clouds let through to `p` (see shaders/cloud_shadow.wgsl): the map is
// indexed by where the sun ray through p meets y = 0.
fn cloud_shadow(p: vec3<f32>) -> f32 {
    let p0 = p.xz - frame.sun_slope.xy * p.y;
    let uv = (p0 - frame.shadow.xy) * frame.shadow.z + 0.5;
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) {
        return 1.0;
    }
    return textureSampleLevel(cloud_shadow_map, cloud_shadow_sampler, uv, 0.0).r;
}

// Percentage-closer filtering: grid² comparisons a texel apart around `uv`, each a
// bilinear 2×2 comparison by the sampler, so the edge is a smooth ramp.
fn filtered_shadow(uv: vec2<f32>, depth: f32, layer: u32) -> f32 {
    let grid = max(PCF_GRID, 1u);
    let texel = shadows.params.x;
    let centre = 0.5 * f32(grid - 1u);
    var lit = 0.0;
    for (var j = 0u; j < grid; j++) {
        for (var i = 0u; i < grid; i++) {
            let offset = (vec2<f32>(f32(i), f32(j)) - centre) * texel;
            lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + offset, layer, depth);
        }
    }
    return lit / f32(grid * grid);
}

// How much of the light the map of `layer` lets reach `p`; outside the map: all.
fn map_visibility(view_proj: mat4x4<f32>, p: vec3<f32>, layer: u32) -> f32 {
    let clip = view_proj * vec4<f32>(p, 1.0);
    if clip.w <= 0.0 {
        return 1.0;
    }
    let ndc = clip.xyz / clip.w;
    if any(abs(ndc.xy) > vec2<f32>(1.0)) || ndc.z > 1.0 {
        return 1.0;
    }
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    return filtered_shadow(uv, ndc.z, layer);
}

// Normal offset: the map is read a little off the surface, along its own normal, so a
// face lit at an angle does not shadow itself across the filter's footprint. The lift
// needed grows with the footprint (grid/2 + 1 texels) and with sin(angle to the light).
fn offset_for_shadow(p: vec3<f32>, ng: vec3<f32>, l: vec3<f32>, texel: f32) -> vec3<f32> {
    let cos_l = saturate(dot(ng, l));
    let sin_l = sqrt(1.0 - cos_l * cos_l);
    return p + ng * texel * (0.5 * shadows.params.y + 1.0) * sin_l;
}

// The cascade the point at view depth `depth` falls in.
fn cascade_of(depth: f32) -> u32 {
    var c = 0u;
    let last = shadows.counts.x - 1u;
    while c < last && depth > shadows.splits[c] {
        c++;
    }
    return c;
}

// How much sunlight the cascades let reach `p` (`l` towards the sun, `ng` the face's
// normal), faded to fully lit at the shadow distance.
fn sun_visibility(p: vec3<f32>, ng: vec3<f32>, l: vec3<f32>) -> f32 {
    let depth = dot(p - frame.camera_pos.xyz, frame.view_forward.xyz);
    if depth >= shadows.params.w {
        return 1.0;
    }
    let c = cascade_of(depth);
    let q = offset_for_shadow(p, ng, l, shadows.texels[c]);
    let lit = map_visibility(shadows.cascades[c], q, c);
    return mix(lit, 1.0, smoothstep(shadows.params.z, shadows.params.w, depth));
}

// How much of spot light `i`, whose map is `k`, reaches the surface.
fn spot_shadow(k: u32, i: u32, s: Surface) -> f32 {
    let d = light_field(i, 0).xyz - s.p;
    let l = normalize(d);
    if dot(s.ng, l) <= 0.0 {
        return 1.0;
    }
    // A texel's size grows with the distance from the light.
    let texel = 2.0 * length(d) * shadows.spot_tans[k] * shadows.params.x;
    let q = offset_for_shadow(s.p, s.ng, l, texel);
    return map_visibility(shadows.spots[k], q, shadows.counts.x + k);
}

// Which spot maps belong to light `i` this frame, as bits (map k: bit k); such a
// light is shaded in a loop of its own.
fn spot_map_bits(i: u32) -> u32 {
    let used = vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(shadows.counts.z);
    let mine = used & (shadows.spot_slots == vec4<u32>(i));
    return dot(select(vec4<u32>(0u), vec4<u32>(1u, 2u, 4u, 8u), mine), vec4<u32>(1u));
}

// The shadow on global light `i` (the sun, other directional and unbounded lights):
// the clouds' and the cascades' on the sun, none on the others.
fn light_shadow(i: u32, s: Surface) -> f32 {
    var shadow = 1.0;
    if i == frame.counts.w {
        shadow = cloud_shadow(s.p);
    }
    if i == shadows.counts.y && shadows.counts.x > 0u {
        let l = -light_field(i, 1).xyz;
        if dot(s.ng, l) > 0.0 {
            shadow *= sun_visibility(s.p, s.ng, l);
        }
    }
    return shadow;
}

// The shadow debug view: red the sunlight the cascades let through, green the cascade
// (0, 1/3, 2/3, 1), blue the face turned towards the sun (n·l of the geometric normal).
fn shadow_debug_color(s: Surface) -> vec3<f32> {
    if shadows.counts.x == 0u {
        return vec3<f32>(1.0, 0.0, 0.0);
    }
    let l = -light_field(shadows.counts.y, 1).xyz;
    let facing = dot(s.ng, l);
    var lit = 1.0;
    if facing > 0.0 {
        lit = sun_visibility(s.p, s.ng, l);
    }
    let depth = dot(s.p - frame.camera_pos.xyz, frame.view_forward.xyz);
    let cascade = f32(cascade_of(depth)) / 3.0;
    return vec3<f32>(lit, cascade, max(facing, 0.0));
}

// Karis' window at x = distance / range: 1 at the light, exactly 0 from the range on.
fn range_window(x: f32) -> f32 {
    let x2 = x * x;
    let w = saturate(1.0 - x2 * x2);
    return w * w;
}

fn attenuation(light: Light, distance: f32) -> f32 {
    let denom = light.diffuse_constant.w + light.specular_linear.w * distance
        + light.quadratic.x * distance * distance;
    return 1.0 / max(denom, 1e-6);
}

// Smooth spot edge; an inner angle equal to the outer one gives a hard edge.
fn spot_intensity(light: Light, to_light: vec3<f32>) -> f32 {
    let cos_theta = dot(-to_light, light.direction_cos_inner.xyz);
    let cos_inner = light.direction_cos_inner.w;
    let cos_outer = light.ambient_cos_outer.w;
    if cos_inner - cos_outer < 1e-6 {
        return select(0.0, 1.0, cos_theta >= cos_outer);
    }
    return smoothstep(cos_outer, cos_inner, cos_theta);
}

// How much of a light's direct (diffuse and specular) term a surface receives, from
// the geometric normal `ng`: nothing once the face itself turns away from the light,
// whatever a normal map says, faded over the last ~6° so the terminator stays smooth.
fn facing_light(ng: vec3<f32>, l: vec3<f32>) -> f32 {
    return smoothstep(0.0, 0.1, dot(ng, l));
}

// The unit half vector of `l` and `v`, or zero when they cancel (l = −v: the light
// is straight behind the surface as seen from the eye), where normalize would be NaN.
fn half_vector(l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let h = l + v;
    let len_sq = dot(h, h);
    return select(vec3<f32>(0.0), h * inverseSqrt(len_sq), len_sq > 1e-12);
}

// The seed's per-light Blinn-Phong. `n` is the shading normal (normal-mapped), `ng`
// the geometric one; `spec_mask` scales the highlight (specular map), `ao` the
// ambient term (AO map).
fn shade_light(
    light: Light,
    n: vec3<f32>,
    ng: vec3<f32>,
    v: vec3<f32>,
    p: vec3<f32>,
    albedo: vec3<f32>,
    spec_mask: f32,
    ao: f32,
    shadow: f32,
) -> vec3<f32> {
    let kind = u32(light.position_kind.w + 0.5);
    var l = -light.direction_cos_inner.xyz;
    var scale = 1.0;
    if kind != 0u {
        let d = light.position_kind.xyz - p;
        let distance = length(d);
        let x = distance * light.quadratic.y;
        // Beyond its range a light adds exactly nothing: skip the rest.
        if x >= 1.0 {
            return vec3<f32>(0.0);
        }
        l = d / max(distance, 1e-6);
        scale = attenuation(light, distance) * range_window(x);
        if kind == 2u {
            scale *= spot_intensity(light, l);
        }
    }
    let facing = facing_light(ng, l);
    let n_dot_l = max(dot(n, l), 0.0);
    let ambient = light.ambient_cos_outer.rgb * albedo * ao;
    let diffuse = light.diffuse_constant.rgb * n_dot_l * albedo;
    let h = half_vector(l, v);
    // No highlight on faces turned away from the light.
    let spec = pow(max(dot(n, h), 0.0), material.specular_shininess.w) * step(0.0, dot(n, l));
    let specular = light.specular_linear.rgb * spec * material.specular_shininess.rgb * spec_mask;
    return (ambient + (diffuse + specular) * facing * shadow) * scale;
}

// What `shade_light` needs of a surface point besides the light.
struct Surface {
    n: vec3<f32>,
    ng: vec3<f32>,
    v: vec3<f32>,
    p: vec3<f32>,
    albedo: vec3<f32>,
    spec_mask: f32,
    ao: f32,
};

fn shade(light: u32, s: Surface, shadow: f32) -> vec3<f32> {
    return shade_light(light_at(light), s.n, s.ng, s.v, s.p, s.albedo, s.spec_mask, s.ao, shadow);
}

// Whether light `i` can reach `p`, from two of its fields: a light out of range costs
// this test, not the load of the whole light.
fn in_range(i: u32, p: vec3<f32>) -> bool {
    let d = (light_field(i, 0).xyz - p) * light_field(i, 5).y;
    return dot(d, d) < 1.0;
}

// The cluster of the pixel at `frag` (framebuffer pixels) whose surface is at `p`;
// src/render/clusters `ClusterLists::cluster_at` is the same on the CPU.
fn cluster_of(frag: vec2<f32>, p: vec3<f32>) -> u32 {
    let dims = frame.cluster_dims.xyz;
    let tile = min(vec2<u32>(frag / frame.cluster_params.xy * vec2<f32>(dims.xy)), dims.xy - 1u);
    let depth = dot(p - frame.camera_pos.xyz, frame.view_forward.xyz);
    var slice = 0u;
    if depth >= frame.cluster_params.z {
        let k = 1.0 + floor(log(depth / frame.cluster_params.z) * frame.cluster_params.w);
        slice = u32(min(k, f32(dims.z - 1u)));
    }
    return (slice * dims.y + tile.y) * dims.x + tile.x;
}

// The light-count view: bands by powers of two (see `light_debug` in settings.rs),
// shaded a little by the surface so the geometry stays readable.
fn light_count_color(count: u32, s: Surface) -> vec3<f32> {
    var bands = array<vec3<f32>, 9>(
        vec3<f32>(0.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 1.0, 1.0),
        vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(1.0, 1.0, 0.0), vec3<f32>(1.0, 0.5, 0.0),
        vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(1.0, 0.0, 1.0), vec3<f32>(1.0, 1.0, 1.0),
    );
    var band = 0u;
    if count > 0u {
        band = min(firstLeadingBit(count) + 1u, 8u);
    }
    return bands[band] * (0.5 + 0.7 * abs(dot(s.n, s.v)));
}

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

// The parallax march's slope: the UV offset per unit of relief depth along the view
// ray. Clamped so the offset stays bounded when the view grazes the surface.
fn parallax_slope(view_ts: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(view_ts.x, -view_ts.y) / max(view_ts.z, 0.15);
}

// How many layers the parallax march takes: `frame.counts.z` at grazing angles, a
// quarter of that head on, and no more than twice the pixels the ray's whole offset
// crosses on screen, so a layer moves the hit by at most half a pixel (Tatarchuk's LOD
// idea; distant floor needs one or two). `vidda bench parallax` measures it: 0.04 px
// mean error against the exact intersection at 32 layers, where every layer the angle
// allows costs the default scene pass 5–8 % more. `dx`, `dy` are the UV's screen
// derivatives; zero ones leave only the angle's count.
fn parallax_layers(view_ts: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    let most = f32(max(frame.counts.z, 1u));
    let by_angle = max(1.0, round(mix(most, most * 0.25, clamp(view_ts.z, 0.0, 1.0))));
    let reach = parallax_slope(view_ts) * material.maps.y;
    // The offset in pixels: the UV offset through the inverse of [dx dy].
    let det = dx.x * dy.y - dx.y * dy.x;
    let pixels = vec2<f32>(reach.x * dy.y - reach.y * dy.x, dx.x * reach.y - dx.y * reach.x) / det;
    let on_screen = max(1.0, ceil(2.0 * length(pixels)));
    return select(by_angle, min(by_angle, on_screen), abs(det) > 1e-20);
}

// Parallax-occlusion mapping: march the view ray through the height field in `steps`
// layers (see `parallax_layers`), then interpolate between the last two layers.
// `view_ts` is the unit view vector in tangent space (x along +u, y along −v, z out).
fn parallax_uv(
    uv: vec2<f32>,
    view_ts: vec3<f32>,
    dx: vec2<f32>,
    dy: vec2<f32>,
    steps: f32,
) -> vec2<f32> {
    let layer = 1.0 / steps;
    let delta = parallax_slope(view_ts) * material.maps.y / steps;
    var current_uv = uv;
    var depth = 0.0;
    var map_depth = 1.0 - textureSampleGrad(height_map, map_sampler, current_uv, dx, dy).r;
    for (var i = 0; i < 256; i++) {
        if depth >= map_depth || f32(i) >= steps {
            break;
        }
        current_uv -= delta;
        map_depth = 1.0 - textureSampleGrad(height_map, map_sampler, current_uv, dx, dy).r;
        depth += layer;
    }
    let previous_uv = current_uv + delta;
    let after = map_depth - depth;
    let before = 1.0 - textureSampleGrad(height_map, map_sampler, previous_uv, dx, dy).r - depth + layer;
    let denom = after - before;
    let w = select(0.0, after / denom, abs(denom) > 1e-6);
    return mix(current_uv, previous_uv, clamp(w, 0.0, 1.0));
}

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
