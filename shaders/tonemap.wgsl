// HDR → display: exposure, one of three tone curves, sRGB encoding and dithering.
//   0 exponential  1 − exp(−x), the seed's operator (the default)
//   1 aces         Narkowicz's fit of the ACES RRT + ODT (2015)
//   2 agx          AgX with Wrensch's 6th-order polynomial for the base contrast (2023)

struct Params {
    exposure: f32,
};

// Set per pipeline (src/render/passes/tonemap.rs `ToneVariant`): a CPU rasterizer runs
// both sides of every branch, so choices read from a uniform would cost every pixel
// all three curves; an override is compiled out.
// The curve, by the index above.
override TONE_CURVE: u32 = 0u;
// Add ±1 LSB triangular noise before the 8-bit write, against banding.
override DITHER: bool = true;

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

#include "common/fullscreen.wgsl"

fn is_nan(x: f32) -> bool {
    // Bit test: comparisons like x != x may be folded away by shader compilers.
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

fn aces_fitted(x: vec3<f32>) -> vec3<f32> {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn agx_contrast(x: vec3<f32>) -> vec3<f32> {
    let x2 = x * x;
    let x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2
        + 0.1191 * x - 0.00232;
}

fn agx(c: vec3<f32>) -> vec3<f32> {
    // Rows as WGSL columns: the inset matrix maps Rec.709 into AgX's working space.
    let inset = mat3x3<f32>(
        vec3<f32>(0.842479062253094, 0.0423282422610123, 0.0423756549057051),
        vec3<f32>(0.0784335999999992, 0.878468636469772, 0.0784336),
        vec3<f32>(0.0792237451477643, 0.0791661274605434, 0.879142973793104),
    );
    let outset = mat3x3<f32>(
        vec3<f32>(1.19687900512017, -0.0528968517574562, -0.0529716355144438),
        vec3<f32>(-0.0980208811401368, 1.15190312990417, -0.0980434501171241),
        vec3<f32>(-0.0990297440797205, -0.0989611768448433, 1.15107367264116),
    );
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    let encoded = clamp(
        (log2(max(inset * c, vec3<f32>(1e-10))) - min_ev) / (max_ev - min_ev),
        vec3<f32>(0.0),
        vec3<f32>(1.0),
    );
    let shaped = outset * agx_contrast(encoded);
    // The curve's output is display-encoded with a 2.2 power; undo it to linear.
    return pow(clamp(shaped, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(2.2));
}

fn tone_map(x: vec3<f32>) -> vec3<f32> {
    switch TONE_CURVE {
        case 1u: {
            return aces_fitted(x);
        }
        case 2u: {
            return agx(x);
        }
        default: {
            return vec3<f32>(1.0) - exp(-x);
        }
    }
}

// PCG hash (Jarzynski & Olano 2020): a well-mixed u32 from a u32.
fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform noise in [0, 1) for pixel `p`, stream `k`: independent between pixels and
// streams, so the difference of two streams is triangular (TPDF) and the dithered
// mean is the undithered value (interleaved gradient noise at two offsets is not
// independent enough: it moved a flat grey by half a code).
fn white(p: vec2<u32>, k: u32) -> f32 {
    return f32(pcg(p.x ^ pcg(p.y ^ pcg(k))) >> 8u) / 16777216.0;
}

@fragment
fn fs_tonemap(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let hdr_color = textureLoad(hdr, vec2<i32>(pos.xy), 0).rgb;
    if is_nan(hdr_color.r) || is_nan(hdr_color.g) || is_nan(hdr_color.b) {
        // A NaN pixel shows as magenta instead of passing silently; +inf saturates.
        return vec4<f32>(1.0, 0.0, 1.0, 1.0);
    }
    // Clamp to the f16 range so +inf · 0 exposure cannot make a NaN.
    let clamped = clamp(hdr_color, vec3<f32>(0.0), vec3<f32>(65504.0));
    let mapped = clamp(tone_map(clamped * params.exposure), vec3<f32>(0.0), vec3<f32>(1.0));
    var encoded = linear_to_srgb(mapped);
    if DITHER {
        // Triangular noise of ±1 LSB: two uniform samples, difference. Pure black and
        // pure white stay exact.
        let pixel = vec2<u32>(pos.xy);
        let n = white(pixel, 0u) - white(pixel, 1u);
        let inside = encoded > vec3<f32>(0.0) & encoded < vec3<f32>(1.0);
        encoded = select(encoded, clamp(encoded + n / 255.0, vec3<f32>(0.0), vec3<f32>(1.0)), inside);
    }
    // The target is viewed without sRGB encoding (src/render/passes `Output`): the
    // value written is the encoded one, rounded to 8 bits by the write.
    return vec4<f32>(encoded, 1.0);
}
