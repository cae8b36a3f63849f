// Shadow maps: the depth of every shadow-casting instance as one light sees it (the
// sun's cascades, a spot light's cone). Depth only; the slope-scaled bias is the
// pipeline's, the normal offset is applied where the map is read (mesh.wgsl).

struct Layer {
    // World → clip of this map layer.
    view_proj: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> layer: Layer;

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
) -> @builtin(position) vec4<f32> {
    let model = mat4x4<f32>(m0, m1, m2, m3);
    return layer.view_proj * (model * vec4<f32>(position, 1.0));
}
