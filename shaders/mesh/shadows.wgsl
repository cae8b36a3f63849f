// Shadows on the mesh pass's lights (part of mesh.wgsl): the clouds' on the sun, the
// sun's cascades and the spot lights' maps, filtered (PCF_GRID) and read a little off
// the surface. Uses mesh.wgsl's `frame`, `shadows` and the maps bound beside them.

#include "mesh/lighting.wgsl"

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
