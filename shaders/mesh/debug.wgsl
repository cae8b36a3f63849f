// The mesh pass's debug views (part of mesh.wgsl), which a pipeline constant turns on:
// lights per pixel (LIGHT_DEBUG) and the sun's shadow and cascades (SHADOW_DEBUG).

#include "mesh/lighting.wgsl"
#include "mesh/shadows.wgsl"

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
