// Skybox: a cubemap behind everything, drawn at the far plane (depth 0 in reversed-Z)
// where nothing else was drawn, in HDR before tone mapping.

struct Sky {
    // Inverse of projection · view rotation: clip space → world directions.
    inv_view_proj: mat4x4<f32>,
    // x: radiance scale applied to the (sRGB-decoded) texels.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> sky: Sky;
@group(0) @binding(1) var sky_map: texture_cube<f32>;
@group(0) @binding(2) var sky_sampler: sampler;

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) index: u32) -> SkyOut {
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: SkyOut;
    // z = 0 is the far plane: only pixels no geometry covered pass the depth test.
    out.clip = vec4<f32>(x, y, 0.0, 1.0);
    out.ndc = vec2<f32>(x, y);
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    // A point on the near plane (z = 1 in reversed-Z), seen from the camera at the origin.
    let p = sky.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = normalize(p.xyz / p.w);
    // Implicit derivatives pick the mip level: `dir` is smooth over the full-screen triangle.
    let radiance = textureSample(sky_map, sky_sampler, dir).rgb * sky.params.x;
    return vec4<f32>(radiance, 1.0);
}
