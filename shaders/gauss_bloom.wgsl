// The best simple alternative to the bloom mip chain, for `vidda bench bloom` only
// (src/bench/gauss_bloom.rs): the chain's soft-knee bright pass on every HDR texel and a
// tent downsample by `factor` along x (fs_down_x), the same tent along y (fs_down_y), a
// separable Gaussian on the reduced image whose taps are merged in pairs into bilinear
// fetches (fs_blur_x, fs_blur_y), and a bilinear upsample added onto the HDR image
// (fs_composite). Every step's weights sum to 1, so the added light is the light above
// the threshold, away from the edges.

struct Params {
    // The chain's bright pass: colour below `threshold` (by its brightest channel) is
    // dropped, with a quadratic knee `knee · threshold` wide around it.
    threshold: f32,
    knee: f32,
    // Full-size pixels per reduced texel along each axis (a whole number).
    factor: f32,
    // Fetches used in `taps`, the centre first.
    count: u32,
    // x: offset in texels, y: weight; every fetch but the centre is made on both sides.
    taps: array<vec4<f32>, 16>,
};

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;
@group(0) @binding(2) var<uniform> params: Params;

#include "common/fullscreen.wgsl"

// The chain's curve (shaders/bloom.wgsl's bright_pass), so both bloom the same light;
// negative colour counts as 0, as the chain's sanitising makes it.
fn bright_pass(c_in: vec3<f32>) -> vec3<f32> {
    let c = max(c_in, vec3<f32>(0.0));
    let b = max(c.r, max(c.g, c.b));
    let k = max(params.knee * params.threshold, 1e-5);
    let soft = clamp(b - params.threshold + k, 0.0, 2.0 * k);
    let kept = max(soft * soft / (4.0 * k), b - params.threshold);
    return c * (max(kept, 0.0) / max(b, 1e-5));
}

// The reduced texel at `p` along `axis` (1, 0 or 0, 1): source texels within `factor`
// of its centre, weighted by a tent of half-width `factor` (whose samples sum to
// `factor`, hence the division). Texels past the edge are not there and add nothing.
fn tent_down(p: vec2<i32>, axis: vec2<i32>, bright: bool) -> vec3<f32> {
    let f = params.factor;
    let along = dot(p, axis);
    let size = dot(vec2<i32>(textureDimensions(source)), axis);
    let centre = (f32(along) + 0.5) * f;
    let first = max(i32(floor(centre - f)), 0);
    let last = min(i32(ceil(centre + f)), size - 1);
    let across = p * (vec2<i32>(1) - axis);
    var sum = vec3<f32>(0.0);
    for (var x = first; x <= last; x++) {
        let w = max(1.0 - abs(f32(x) + 0.5 - centre) / f, 0.0) / f;
        var c = textureLoad(source, across + axis * x, 0).rgb;
        if bright {
            c = bright_pass(c);
        }
        sum += w * c;
    }
    return sum;
}

@fragment
fn fs_down_x(in: Fullscreen) -> @location(0) vec4<f32> {
    return vec4<f32>(tent_down(vec2<i32>(in.clip.xy), vec2<i32>(1, 0), true), 1.0);
}

@fragment
fn fs_down_y(in: Fullscreen) -> @location(0) vec4<f32> {
    return vec4<f32>(tent_down(vec2<i32>(in.clip.xy), vec2<i32>(0, 1), false), 1.0);
}

fn tap(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(source, linear_clamp, uv, 0.0).rgb;
}

// One axis of the Gaussian: `step` is one texel along it in uv.
fn blur(uv: vec2<f32>, step: vec2<f32>) -> vec3<f32> {
    var c = params.taps[0].y * tap(uv);
    for (var i = 1u; i < params.count; i++) {
        let t = params.taps[i];
        c += t.y * (tap(uv + step * t.x) + tap(uv - step * t.x));
    }
    return c;
}

@fragment
fn fs_blur_x(in: Fullscreen) -> @location(0) vec4<f32> {
    let texel = 1.0 / vec2<f32>(textureDimensions(source));
    return vec4<f32>(blur(in.uv, vec2<f32>(texel.x, 0.0)), 1.0);
}

@fragment
fn fs_blur_y(in: Fullscreen) -> @location(0) vec4<f32> {
    let texel = 1.0 / vec2<f32>(textureDimensions(source));
    return vec4<f32>(blur(in.uv, vec2<f32>(0.0, texel.y)), 1.0);
}

// Drawn with additive blending onto the HDR image: reduced texel i's centre is at
// full-size (i + 0.5) · factor, which the bilinear tap interpolates between.
@fragment
fn fs_composite(in: Fullscreen) -> @location(0) vec4<f32> {
    let uv = in.clip.xy / (params.factor * vec2<f32>(textureDimensions(source)));
    return vec4<f32>(tap(uv), 0.0);
}
