// The overlay: egui's triangles over the tone-mapped output, blended in gamma space as
// egui specifies its colours (the target is a non-sRGB view). The maths is egui-wgpu's
// hardware-filtered path (its `fs_main_gamma_framebuffer` with dithering), so the
// overlay looks the same; what is left out is its software-filtering branch, chosen by
// a uniform, which a CPU rasterizer runs for every pixel under a mask.

struct Screen {
    size_in_points: vec2<f32>,
};

@group(0) @binding(0) var<uniform> screen: Screen;

// egui-wgpu's texture bind group: binding 2 (its texture flags) is only read by the
// software filter, so it is not declared here.
@group(1) @binding(0) var image: texture_2d<f32>;
@group(1) @binding(1) var image_sampler: sampler;

struct Varyings {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    // Premultiplied, in gamma space.
    @location(1) color: vec4<f32>,
};

// egui's `Color32`, four sRGB-encoded bytes with red lowest, as 0..1.
fn unpack_color(color: u32) -> vec4<f32> {
    return vec4<f32>(
        f32(color & 255u),
        f32((color >> 8u) & 255u),
        f32((color >> 16u) & 255u),
        f32((color >> 24u) & 255u),
    ) / 255.0;
}

@vertex
fn vs_ui(
    @location(0) position: vec2<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) color: u32,
) -> Varyings {
    var out: Varyings;
    // Points, y down, to clip space.
    out.position = vec4<f32>(
        2.0 * position.x / screen.size_in_points.x - 1.0,
        1.0 - 2.0 * position.y / screen.size_in_points.y,
        0.0,
        1.0,
    );
    out.uv = uv;
    out.color = unpack_color(color);
    return out;
}

// Interleaved gradient noise (Jimenez 2014) in [0, 1).
fn gradient_noise(pixel: vec2<f32>) -> f32 {
    let f = 0.06711056 * pixel.x + 0.00583715 * pixel.y;
    return fract(52.9829189 * fract(f));
}

@fragment
fn fs_ui(in: Varyings) -> @location(0) vec4<f32> {
    let color = in.color * textureSample(image, image_sampler, in.uv);
    // Just under ±½ of an 8-bit step, so flat colours stay flat and gradients do not band.
    let noise = (gradient_noise(in.position.xy) - 0.5) * 0.95;
    return vec4<f32>(color.rgb + noise / 255.0, color.a);
}
