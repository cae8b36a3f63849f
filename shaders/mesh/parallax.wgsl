// Parallax-occlusion mapping for the textured materials (part of mesh.wgsl): a march
// through the height map along the view ray. Uses mesh.wgsl's `frame`, `material`,
// `height_map` and `map_sampler`; `vidda bench parallax` runs these functions as they
// are against the f64 reference (src/bench/parallax_gpu.rs).

// The parallax march's slope: the UV offset per unit of relief depth along the view
// ray. Clamped so the offset stays bounded when the view grazes the surface.
fn parallax_slope(view_ts: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(view_ts.x, -view_ts.y) / max(view_ts.z, 0.15);
}

// How many layers the parallax march takes: `frame.counts.z` at grazing angles, a
// quarter of that head on, and no more than twice the pixels the ray's whole offset
// crosses on screen, so a layer moves the hit by at most half a pixel (Tatarchuk's LOD
// idea; distant floor needs one or two). `vidda bench parallax` measures it: 0.04 px
// mean error against the exact intersection at 32 layers, where every layer the angle
// allows costs the default scene pass 5–8 % more. `dx`, `dy` are the UV's screen
// derivatives; zero ones leave only the angle's count.
fn parallax_layers(view_ts: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    let most = f32(max(frame.counts.z, 1u));
    let by_angle = max(1.0, round(mix(most, most * 0.25, clamp(view_ts.z, 0.0, 1.0))));
    let reach = parallax_slope(view_ts) * material.maps.y;
    // The offset in pixels: the UV offset through the inverse of [dx dy].
    let det = dx.x * dy.y - dx.y * dy.x;
    let pixels = vec2<f32>(reach.x * dy.y - reach.y * dy.x, dx.x * reach.y - dx.y * reach.x) / det;
    let on_screen = max(1.0, ceil(2.0 * length(pixels)));
    return select(by_angle, min(by_angle, on_screen), abs(det) > 1e-20);
}

// Parallax-occlusion mapping: march the view ray through the height field in `steps`
// layers (see `parallax_layers`), then interpolate between the last two layers.
// `view_ts` is the unit view vector in tangent space (x along +u, y along −v, z out).
fn parallax_uv(
    uv: vec2<f32>,
    view_ts: vec3<f32>,
    dx: vec2<f32>,
    dy: vec2<f32>,
    steps: f32,
) -> vec2<f32> {
    let layer = 1.0 / steps;
    let delta = parallax_slope(view_ts) * material.maps.y / steps;
    var current_uv = uv;
    var depth = 0.0;
    var map_depth = 1.0 - textureSampleGrad(height_map, map_sampler, current_uv, dx, dy).r;
    for (var i = 0; i < 256; i++) {
        if depth >= map_depth || f32(i) >= steps {
            break;
        }
        current_uv -= delta;
        map_depth = 1.0 - textureSampleGrad(height_map, map_sampler, current_uv, dx, dy).r;
        depth += layer;
    }
    let previous_uv = current_uv + delta;
    let after = map_depth - depth;
    let before = 1.0 - textureSampleGrad(height_map, map_sampler, previous_uv, dx, dy).r - depth + layer;
    let denom = after - before;
    let w = select(0.0, after / denom, abs(denom) > 1e-6);
    return mix(current_uv, previous_uv, clamp(w, 0.0, 1.0));
}
