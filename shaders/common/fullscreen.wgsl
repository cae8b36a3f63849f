// The vertex shader of every pass that draws one triangle over its whole target
// (bloom, cloud shadows, clouds, tonemap, and the bloom bench's seed and Gaussian):
// vertices 0, 1, 2 land on (-1,-1), (3,-1), (-1,3), which covers the screen, with no
// vertex buffer. `uv` is the texture coordinate, (0, 0) at the top left; a fragment
// shader that needs only the pixel reads `@builtin(position)` and leaves `uv` alone.

struct Fullscreen {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> Fullscreen {
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: Fullscreen;
    out.clip = vec4<f32>(x, y, 0.0, 1.0);
    out.uv = vec2<f32>(0.5 * x + 0.5, 0.5 - 0.5 * y);
    return out;
}
