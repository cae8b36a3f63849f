// The seed's bloom, for `vidda bench bloom` only: a bright pass into a full-size
// texture, ping-pong 9-tap Gaussian blurs (5 weights) at full size, alternating
// horizontal and vertical, and an additive composite — LearnOpenGL's scheme.

struct Params {
    threshold: f32,
    knee: f32,
    // 1: blur along x, 0: along y.
    horizontal: u32,
    _pad: u32,
};

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

#include "common/fullscreen.wgsl"

fn load(p: vec2<i32>) -> vec3<f32> {
    let size = vec2<i32>(textureDimensions(source)) - vec2<i32>(1);
    return textureLoad(source, clamp(p, vec2<i32>(0), size), 0).rgb;
}

// The same soft-knee curve as the shipped bloom, so both bloom the same light.
@fragment
fn fs_bright(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let c = max(load(vec2<i32>(pos.xy)), vec3<f32>(0.0));
    let b = max(c.r, max(c.g, c.b));
    let k = max(params.knee * params.threshold, 1e-5);
    let soft = clamp(b - params.threshold + k, 0.0, 2.0 * k);
    let kept = max(soft * soft / (4.0 * k), b - params.threshold);
    return vec4<f32>(c * (max(kept, 0.0) / max(b, 1e-5)), 1.0);
}

const WEIGHTS = array<f32, 5>(0.227027, 0.1945946, 0.1216216, 0.054054, 0.016216);

@fragment
fn fs_blur(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(pos.xy);
    let step = select(vec2<i32>(0, 1), vec2<i32>(1, 0), params.horizontal == 1u);
    var c = load(p) * WEIGHTS[0];
    for (var i = 1; i < 5; i++) {
        c += (load(p + step * i) + load(p - step * i)) * WEIGHTS[i];
    }
    return vec4<f32>(c, 1.0);
}

// Drawn with additive blending onto the HDR image.
@fragment
fn fs_composite(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(load(vec2<i32>(pos.xy)), 0.0);
}
