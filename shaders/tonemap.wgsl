// HDR → display: 1 − exp(−hdr · exposure) (the seed's operator), then sRGB encoding.

struct Params {
    exposure: f32,
    // 1: the target is a plain UNORM format, so encode sRGB here.
    encode_srgb: u32,
    _pad: vec2<f32>,
};

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle that covers the screen: (-1,-1), (3,-1), (-1,3).
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

fn is_nan(x: f32) -> bool {
    // Bit test: comparisons like x != x may be folded away by shader compilers.
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_tonemap(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let hdr_color = textureLoad(hdr, vec2<i32>(pos.xy), 0).rgb;
    var mapped: vec3<f32>;
    if is_nan(hdr_color.r) || is_nan(hdr_color.g) || is_nan(hdr_color.b) {
        // A NaN pixel shows as magenta instead of passing silently; +inf saturates to white.
        mapped = vec3<f32>(1.0, 0.0, 1.0);
    } else {
        // Clamp to the f16 range so +inf · 0 exposure cannot make a NaN.
        let clamped = clamp(hdr_color, vec3<f32>(0.0), vec3<f32>(65504.0));
        mapped = vec3<f32>(1.0) - exp(-clamped * params.exposure);
    }
    if params.encode_srgb == 1u {
        mapped = linear_to_srgb(mapped);
    }
    return vec4<f32>(mapped, 1.0);
}
