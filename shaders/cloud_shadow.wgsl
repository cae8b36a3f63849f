// Cloud shadows: how much sunlight the cloud layer lets through to the ground, as a
// map over the area around the camera. Texel (u, v) is the point p0 on the plane
// y = 0; everything below the layer on the sun ray through p0 sees the same
// transmittance, so the mesh pass projects each surface point along the sun to y = 0
// and samples the map there. Recomputed every frame as the wind moves the clouds.

struct Shadow {
    // xy centre of the map on y = 0 (x, z), z extent (m), w steps through the layer.
    area: vec4<f32>,
    // xyz unit direction to the sun, w extinction per metre.
    sun_dir: vec4<f32>,
    // bottom, top (m), coverage, base noise tile (m).
    layer: vec4<f32>,
    // wind offset x, z (m), unused, unused.
    wind: vec4<f32>,
};

@group(0) @binding(0) var<uniform> s: Shadow;
@group(0) @binding(1) var base_noise: texture_3d<f32>;
@group(0) @binding(2) var repeat: sampler;

// Texels along each side of the map (src/render/passes/cloud_shadow.rs SHADOW_SIZE).
const SHADOW_SIZE: f32 = 128.0;

#include "common/fullscreen.wgsl"
#include "common/cloud_density.wgsl"

// The clouds' coarse density at `x`, moved by the wind as the cloud march moves it.
fn coarse(x: vec3<f32>) -> f32 {
    let q = vec3<f32>(x.x + s.wind.x, x.y, x.z + s.wind.y);
    return coarse_density(q, s.layer, s.layer.w);
}

@fragment
fn fs_shadow(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = pos.xy / vec2<f32>(SHADOW_SIZE);
    let p0 = vec3<f32>(s.area.x + (uv.x - 0.5) * s.area.z, 0.0, s.area.y + (uv.y - 0.5) * s.area.z);
    let sun = s.sun_dir.xyz;
    if sun.y < 0.01 {
        return vec4<f32>(1.0);
    }
    // The sun ray from p0 crosses the layer between these distances.
    let t0 = s.layer.x / sun.y;
    let t1 = s.layer.y / sun.y;
    let steps = max(u32(s.area.w), 1u);
    let dt = (t1 - t0) / f32(steps);
    var depth = 0.0;
    for (var i = 0u; i < steps; i++) {
        depth += coarse(p0 + sun * (t0 + (f32(i) + 0.5) * dt));
    }
    let transmittance = exp(-depth * dt * s.sun_dir.w);
    return vec4<f32>(transmittance, 0.0, 0.0, 1.0);
}
