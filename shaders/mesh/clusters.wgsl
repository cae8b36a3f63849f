// Which bounded lights a pixel computes (part of mesh.wgsl): its cluster, tiles ×
// exponential depth slices as src/render/clusters builds them, and the words of the
// cluster lists in `cluster_data`. Uses mesh.wgsl's `frame`.

// Word `i` of the cluster lists (src/render/clusters `ClusterLists::data`).
fn cluster_word(i: u32) -> u32 {
    let row = textureDimensions(cluster_data).x;
    return textureLoad(cluster_data, vec2<u32>(i % row, i / row), 0).r;
}

// The cluster of the pixel at `frag` (framebuffer pixels) whose surface is at `p`;
// src/render/clusters `ClusterLists::cluster_at` is the same on the CPU.
fn cluster_of(frag: vec2<f32>, p: vec3<f32>) -> u32 {
    let dims = frame.cluster_dims.xyz;
    let tile = min(vec2<u32>(frag / frame.cluster_params.xy * vec2<f32>(dims.xy)), dims.xy - 1u);
    let depth = dot(p - frame.camera_pos.xyz, frame.view_forward.xyz);
    var slice = 0u;
    if depth >= frame.cluster_params.z {
        let k = 1.0 + floor(log(depth / frame.cluster_params.z) * frame.cluster_params.w);
        slice = u32(min(k, f32(dims.z - 1u)));
    }
    return (slice * dims.y + tile.y) * dims.x + tile.x;
}
