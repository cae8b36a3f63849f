// Bloom as a mip chain (Jimenez, "Next Generation Post Processing in Call of Duty:
// Advanced Warfare", SIGGRAPH 2014): above a 3:1 ratio, first an exact box reduction
// of the HDR image to twice mip 0's size (fs_reduce); then a 13-tap downsample into
// mip 0 (with sanitising, a Karis average against fireflies and the soft-knee bright
// pass), 13-tap downsamples mip by mip, then 3×3 tent upsamples added back up the
// chain, and mip 0 added onto the HDR image. Every filter's weights sum to 1, so each
// mip level holds the same energy; mip 0 ends as the sum of all levels and the
// composite divides by their count.

struct Params {
    // Bright pass: colour below `threshold` (by its brightest channel) is dropped,
    // with a quadratic knee `knee · threshold` wide around it.
    threshold: f32,
    knee: f32,
    // bloom_intensity / mip count: the composite's weight.
    weight: f32,
    // 1: the prefilter uses the Karis average (firefly reduction).
    karis: u32,
    // fs_reduce: HDR texels per reduced texel, x and y (≥ 3 where it runs).
    footprint: vec2<f32>,
};

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;
@group(0) @binding(2) var<uniform> params: Params;

#include "common/fullscreen.wgsl"

fn tap(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(source, linear_clamp, uv, 0.0).rgb;
}

fn is_nan3(c: vec3<f32>) -> vec3<bool> {
    // Bit test (an all-ones exponent and a mantissa that is not 0): `x != x` may be
    // folded away.
    return (bitcast<vec3<u32>>(c) & vec3<u32>(0x7fffffffu)) > vec3<u32>(0x7f800000u);
}

// One texel made safe to filter: NaN contributes nothing, negatives (−inf too) are
// 0, and anything brighter than the largest half-float, +inf too, is that: a +inf
// texel in a glow is the brightest texel there, not a hole. Applied per texel before
// any filtering, since a bilinear tap that touches +inf is itself inf (or NaN).
fn sanitise(c: vec3<f32>) -> vec3<f32> {
    return select(clamp(c, vec3<f32>(0.0), vec3<f32>(65504.0)), vec3<f32>(0.0), is_nan3(c));
}

fn sane_texel(at: vec2<i32>) -> vec3<f32> {
    return sanitise(textureLoad(source, at, 0).rgb);
}

// The bilinear tap `tap(uv)` built from four sanitised texels (clamped to the edge,
// like the sampler), so a broken texel counts with its own weight only.
fn sane_tap(uv: vec2<f32>) -> vec3<f32> {
    let size = vec2<i32>(textureDimensions(source));
    let p = uv * vec2<f32>(size) - 0.5;
    let f = p - floor(p);
    let i = vec2<i32>(floor(p));
    let last = size - vec2<i32>(1);
    let a = sane_texel(clamp(i, vec2<i32>(0), last));
    let b = sane_texel(clamp(i + vec2<i32>(1, 0), vec2<i32>(0), last));
    let c = sane_texel(clamp(i + vec2<i32>(0, 1), vec2<i32>(0), last));
    let d = sane_texel(clamp(i + vec2<i32>(1, 1), vec2<i32>(0), last));
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// How much of source texel `i` lies inside the footprint [lo, hi) (texel units).
fn overlap(i: f32, lo: f32, hi: f32) -> f32 {
    return max(min(i + 1.0, hi) - max(i, lo), 0.0);
}

// The exact mean of the HDR image over this texel's footprint: every texel it
// overlaps, weighted by the overlapping area, each sanitised. Its target is twice
// mip 0's size, so the prefilter after it runs at the 2:1 ratio its 13 taps are made
// for (on texel corners, where every texel counts the same). Why this reduction: it
// is exact at any ratio and reads the HDR image from memory once (its ≤ (r + 1)²
// loads per texel, 36 at 4K, overlap the neighbours' in the cache). A chain of 2:1
// bilinear steps fetches a quarter as often but is exact only for even sizes, mixes
// a +inf texel in before it can be clamped and writes a half-size image per step; a
// compute reduction in shared memory loads each texel once, but at 4K the ~17 M
// loads here are some tens of µs of GPU time (an estimate from texture rates).
@fragment
fn fs_reduce(in: Fullscreen) -> @location(0) vec4<f32> {
    let r = params.footprint;
    let size = vec2<f32>(textureDimensions(source));
    let lo = floor(in.clip.xy) * r;
    let hi = min(lo + r, size);
    var sum = vec3<f32>(0.0);
    var total = 0.0;
    for (var y = floor(lo.y); y < hi.y; y += 1.0) {
        let wy = overlap(y, lo.y, hi.y);
        for (var x = floor(lo.x); x < hi.x; x += 1.0) {
            let w = wy * overlap(x, lo.x, hi.x);
            sum += w * sane_texel(vec2<i32>(i32(x), i32(y)));
            total += w;
        }
    }
    return vec4<f32>(sum / max(total, 1e-6), 1.0);
}

fn luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// Soft-knee bright pass on the brightest channel b: 0 below t − k, (b − t + k)² / 4k
// across the knee, b − t above t + k; the colour keeps its hue.
fn bright_pass(c: vec3<f32>) -> vec3<f32> {
    let b = max(c.r, max(c.g, c.b));
    let k = max(params.knee * params.threshold, 1e-5);
    let soft = clamp(b - params.threshold + k, 0.0, 2.0 * k);
    let kept = max(soft * soft / (4.0 * k), b - params.threshold);
    return c * (max(kept, 0.0) / max(b, 1e-5));
}

struct Taps {
    // The 13 taps as five overlapping 2×2 boxes: the centre box (weight 1/2) and four
    // corner boxes (1/8 each), each the mean of its four taps.
    boxes: array<vec3<f32>, 5>,
};

const OFFSETS = array<vec2<f32>, 13>(
    vec2<f32>(-2.0, -2.0), vec2<f32>(0.0, -2.0), vec2<f32>(2.0, -2.0),
    vec2<f32>(-2.0, 0.0), vec2<f32>(0.0, 0.0), vec2<f32>(2.0, 0.0),
    vec2<f32>(-2.0, 2.0), vec2<f32>(0.0, 2.0), vec2<f32>(2.0, 2.0),
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
);

// `sane`: the source may hold broken texels (the prefilter), so each tap is built
// from sanitised texels; the chain's own mips are clean and use the sampler.
fn thirteen_taps(uv: vec2<f32>, sane: bool) -> Taps {
    let t = 1.0 / vec2<f32>(textureDimensions(source));
    var s: array<vec3<f32>, 13>;
    for (var i = 0; i < 13; i++) {
        let at = uv + t * OFFSETS[i];
        if sane {
            s[i] = sane_tap(at);
        } else {
            s[i] = tap(at);
        }
    }
    var out: Taps;
    out.boxes[0] = 0.25 * (s[9] + s[10] + s[11] + s[12]);
    out.boxes[1] = 0.25 * (s[0] + s[1] + s[3] + s[4]);
    out.boxes[2] = 0.25 * (s[1] + s[2] + s[4] + s[5]);
    out.boxes[3] = 0.25 * (s[3] + s[4] + s[6] + s[7]);
    out.boxes[4] = 0.25 * (s[4] + s[5] + s[7] + s[8]);
    return out;
}

const BOX_WEIGHTS = array<f32, 5>(0.5, 0.125, 0.125, 0.125, 0.125);

@fragment
fn fs_prefilter(in: Fullscreen) -> @location(0) vec4<f32> {
    let taps = thirteen_taps(in.uv, true);
    var sum = vec3<f32>(0.0);
    var total = 0.0;
    for (var i = 0; i < 5; i++) {
        // Karis average: a box's weight falls with its brightness, so a single
        // super-bright texel cannot turn into a flickering blob.
        var w = BOX_WEIGHTS[i];
        if params.karis == 1u {
            w = w / (1.0 + luma(taps.boxes[i]));
        }
        sum += w * taps.boxes[i];
        total += w;
    }
    return vec4<f32>(bright_pass(sum / total), 1.0);
}

@fragment
fn fs_downsample(in: Fullscreen) -> @location(0) vec4<f32> {
    let taps = thirteen_taps(in.uv, false);
    var sum = vec3<f32>(0.0);
    for (var i = 0; i < 5; i++) {
        sum += BOX_WEIGHTS[i] * taps.boxes[i];
    }
    return vec4<f32>(sum, 1.0);
}

// 3×3 tent (1 2 1 / 2 4 2 / 1 2 1, sum 16) one source texel wide.
fn tent(uv: vec2<f32>) -> vec3<f32> {
    let t = 1.0 / vec2<f32>(textureDimensions(source));
    var c = 4.0 * tap(uv);
    c += 2.0 * (tap(uv + vec2<f32>(t.x, 0.0)) + tap(uv - vec2<f32>(t.x, 0.0)));
    c += 2.0 * (tap(uv + vec2<f32>(0.0, t.y)) + tap(uv - vec2<f32>(0.0, t.y)));
    c += tap(uv + t) + tap(uv - t);
    c += tap(uv + vec2<f32>(t.x, -t.y)) + tap(uv + vec2<f32>(-t.x, t.y));
    return c / 16.0;
}

// Drawn with additive blending onto the next larger mip.
@fragment
fn fs_upsample(in: Fullscreen) -> @location(0) vec4<f32> {
    return vec4<f32>(tent(in.uv), 1.0);
}

// Drawn with additive blending onto the HDR image. Mip 0 is already tent-smoothed,
// so one bilinear tap per output pixel is enough (and 9× cheaper at full size).
@fragment
fn fs_composite(in: Fullscreen) -> @location(0) vec4<f32> {
    return vec4<f32>(params.weight * tap(in.uv), 0.0);
}
