// Volumetric clouds: a ray march through a slab of Perlin-Worley noise shaped by the
// seed's height profile, lit by a short march towards the sun, at full, half or
// quarter resolution; then a depth-aware composite onto the HDR image.
// The model is the one in src/clouds/model.rs (the f64 reference), step for step.

struct Clouds {
    // Clip space → world directions (camera at the origin).
    inv_view_proj: mat4x4<f32>,
    // xyz camera position, w near plane (m).
    camera: vec4<f32>,
    // xyz unit view direction, w frame index (for the jitter).
    forward: vec4<f32>,
    // xyz unit direction to the sun, w HG g of the forward lobe.
    sun_dir: vec4<f32>,
    // rgb sun radiance, w HG g of the backward lobe.
    sun_color: vec4<f32>,
    // rgb ambient sky light, w weight of the backward lobe.
    ambient: vec4<f32>,
    // bottom, top (m), coverage, extinction per m.
    layer: vec4<f32>,
    // base tile (m), detail tile (m), detail strength, range (m).
    shape: vec4<f32>,
    // wind offset x, z (m), light march length (m), unused.
    wind: vec4<f32>,
    // primary steps, light steps, resolution divisor, 1 when a full-resolution
    // image is filtered (pixels narrow enough: src/render/passes/clouds.rs).
    counts: vec4<u32>,
    // Temporal mode: xy this frame's ray offset inside each block (pixels), z 1 when
    // the history is usable, w 1 when temporal accumulation is on.
    temporal: vec4<f32>,
    // Last frame's world → clip transform (camera translation included).
    prev_view_proj: mat4x4<f32>,
    // xy how far the wind carried the cloud since last frame (x, z in m), zw unused.
    motion: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Clouds;

// lavapipe (Mesa 22.3, the CPU adapter CI runs on) makes every branch or loop bound
// that depends on uniform values alone a constant, compiling a copy of the shader at
// draw time — on every draw, and never freeing it: the clouds grew the process by
// ~2.4 MB a frame. A condition that also depends on the pixel is left alone, so the
// uniform values that steer control flow pass through `steer`, which adds a zero the
// compiler cannot prove is zero. Each fragment entry point sets it first.
var<private> pixel_zero: u32;

fn start_pixel(pos: vec4<f32>) {
    pixel_zero = u32(pos.x < 0.0);
}

fn steer(x: f32) -> f32 {
    return x + f32(pixel_zero);
}

fn steer_u(x: u32) -> u32 {
    return x + pixel_zero;
}
@group(0) @binding(1) var scene_depth: texture_depth_2d;
@group(0) @binding(2) var base_noise: texture_3d<f32>;
@group(0) @binding(3) var detail_noise: texture_3d<f32>;
@group(0) @binding(4) var repeat: sampler;
// The march's output, read by the composite (not bound while marching).
@group(0) @binding(5) var cloud_color: texture_2d<f32>;
@group(0) @binding(6) var cloud_depth: texture_2d<f32>;
// Temporal mode: last frame's resolved clouds at full resolution, and its sampler.
@group(0) @binding(7) var history: texture_2d<f32>;
@group(0) @binding(8) var history_sampler: sampler;

const PI: f32 = 3.14159265;

#include "common/fullscreen.wgsl"
#include "common/cloud_density.wgsl"

fn henyey_greenstein(g: f32, cos_theta: f32) -> f32 {
    let gg = clamp(g, -0.9999, 0.9999);
    let denom = max(1.0 + gg * gg - 2.0 * gg * clamp(cos_theta, -1.0, 1.0), 1e-12);
    return (1.0 - gg * gg) / (4.0 * PI * denom * sqrt(denom));
}

fn noise_point(x: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(x.x + u.wind.x, x.y, x.z + u.wind.y);
}

// The coarse density (common/cloud_density.wgsl) with this pass's layer and tile.
fn coarse(q: vec3<f32>) -> f32 {
    return coarse_density(q, u.layer, u.shape.x);
}

fn density(x: vec3<f32>) -> f32 {
    let q = noise_point(x);
    let covered = coarse(q);
    if covered <= 0.0 {
        return 0.0;
    }
    let d = textureSampleLevel(detail_noise, repeat, q / u.shape.y, 0.0);
    let wisps = 0.625 * d.r + 0.25 * d.g + 0.125 * d.b;
    return remap(covered, wisps * u.shape.z, 1.0);
}

// [near, far] of t ≥ 0 inside the slab, far < near when the ray misses it.
fn slab_interval(origin: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    if steer(abs(dir.y)) < 1e-7 {
        let y = steer(origin.y);
        if y >= u.layer.x && y <= u.layer.y {
            return vec2<f32>(0.0, 1e30);
        }
        return vec2<f32>(1.0, 0.0);
    }
    let a = (u.layer.x - origin.y) / dir.y;
    let b = (u.layer.y - origin.y) / dir.y;
    return vec2<f32>(max(min(a, b), 0.0), max(a, b));
}

// Optical depth of the coarse density towards the sun, in steps whose lengths grow
// linearly (step j spans len·(j/n)² to len·((j+1)/n)²): the nearest cloud shades most.
// Each step is sampled at its midpoint, never jittered: the sun term is e^(−depth),
// and by Jensen's inequality the mean of e^(−noisy depth) is brighter than the truth
// (measured: jittered light samples averaged over frames drifted ~3 % too bright).
fn sun_optical_depth(x: vec3<f32>) -> f32 {
    let steps = steer_u(u.counts.y);
    if steps == 0u {
        return 0.0;
    }
    let len = min(slab_interval(x, u.sun_dir.xyz).y, u.wind.z);
    let n = f32(steps);
    var depth = 0.0;
    for (var j = 0u; j < steps; j++) {
        let a = len * (f32(j) / n) * (f32(j) / n);
        let b = len * (f32(j + 1u) / n) * (f32(j + 1u) / n);
        depth += coarse(noise_point(x + u.sun_dir.xyz * (0.5 * (a + b)))) * (b - a);
    }
    return depth * u.layer.w;
}

// Single scattering plus two octaves standing in for multiple scattering (Wrenninge
// 2013): octave i scatters 0.5^i as much, sees 0.5^i of the optical depth and a
// phase of 0.5^i · g.
fn sun_scattering(optical_depth: f32, cos_theta: f32) -> f32 {
    let w = clamp(u.ambient.w, 0.0, 1.0);
    var total = 0.0;
    var k = 1.0;
    for (var i = 0; i < 3; i++) {
        let lobes = (1.0 - w) * henyey_greenstein(k * u.sun_dir.w, cos_theta)
            + w * henyey_greenstein(k * u.sun_color.w, cos_theta);
        total += k * exp(-k * optical_depth) * lobes;
        k *= 0.5;
    }
    return total;
}

// Interleaved gradient noise (Jimenez 2014) in space, advanced by the golden ratio
// every frame: any one pixel's offsets stay evenly spread over 0..1 even when it is
// marched only every 16th frame (temporal mode), so its history averages them.
fn jitter(p: vec2<f32>) -> f32 {
    let ign = fract(52.9829189 * fract(dot(p, vec2<f32>(0.06711056, 0.00583715))));
    return fract(ign + 0.61803399 * f32(u32(u.forward.w) % 4096u));
}

// Distance along `dir` to the opaque scene at full-resolution pixel `pixel`
// (reversed-Z, infinite far: depth = near / view z; 0 is the sky).
fn scene_distance(pixel: vec2<i32>, dir: vec3<f32>) -> f32 {
    let d = textureLoad(scene_depth, pixel, 0);
    if d <= 0.0 {
        return 1e30;
    }
    return u.camera.w / d / max(dot(dir, u.forward.xyz), 1e-4);
}

struct MarchOut {
    // rgb in-scattered light, a transmittance.
    @location(0) color: vec4<f32>,
    // x: the scene distance this texel's ray stopped at (for the upsampling);
    // y: where it first met cloud (1e30 if never; for the temporal reprojection).
    @location(1) depth: vec4<f32>,
};

@fragment
fn fs_march(@builtin(position) pos: vec4<f32>) -> MarchOut {
    start_pixel(pos);
    let full = vec2<f32>(textureDimensions(scene_depth));
    var uv = pos.xy / size_from_counts(full);
    if steer(u.temporal.w) > 0.5 {
        // One pixel of each block, a different one every frame (see fs_resolve).
        let divisor = f32(max(u.counts.z, 1u));
        uv = (floor(pos.xy) * divisor + u.temporal.xy + 0.5) / full;
    }
    let ndc = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    let far_point = u.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    let dir = normalize(far_point.xyz / far_point.w);
    let origin = u.camera.xyz;
    let pixel = clamp(vec2<i32>(uv * full), vec2<i32>(0), vec2<i32>(full) - vec2<i32>(1));
    let scene_t = scene_distance(pixel, dir);

    var out: MarchOut;
    out.color = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    out.depth = vec4<f32>(scene_t, 1e30, 0.0, 0.0);
    let slab = slab_interval(origin, dir);
    let t0 = slab.x;
    let t1 = min(min(slab.y, u.shape.w), scene_t);
    let steps = steer_u(u.counts.x);
    if !(t1 > t0) || steps == 0u {
        return out;
    }
    // Two speeds (the sample budget goes where the cloud is): inside cloud, steps of
    // dt = L / (2·steps); through empty space, steps 4·dt long on the coarse density
    // alone. Meeting cloud on a long step backs up and walks that stretch finely; 6
    // empty fine steps in a row switch back to long ones.
    let dt = (t1 - t0) / f32(2u * steps);
    let long_dt = 4.0 * dt;
    let cos_theta = dot(dir, u.sun_dir.xyz);
    let fade_len = max(0.25 * u.shape.w, 1e-6);
    var t = t0 + jitter(pos.xy) * long_dt;
    var fine = false;
    var empty = 0u;
    var light = vec3<f32>(0.0);
    var transmittance = 1.0;
    for (var i = 0u; i < 8u * steps && t < t1; i++) {
        let x = origin + dir * t;
        if !fine {
            if coarse(noise_point(x)) <= 0.0 {
                t += long_dt;
                continue;
            }
            // Cloud somewhere in the last long step: walk it again, finely.
            fine = true;
            empty = 0u;
            t = max(t - long_dt + dt, t0 + 0.5 * dt);
            continue;
        }
        // The layer fades over the last quarter of the range (no ring where it ends).
        let fade = clamp((u.shape.w - t) / fade_len, 0.0, 1.0);
        let sigma = density(x) * u.layer.w * fade;
        if sigma > 0.0 {
            empty = 0u;
            out.depth.y = min(out.depth.y, t);
            let sun = u.sun_color.rgb * sun_scattering(sun_optical_depth(x), cos_theta);
            // Sky light arrives from every direction: ∫ L·p dω = L for any phase p.
            let scattered = (sun + u.ambient.rgb) * sigma;
            let step_t = exp(-sigma * dt);
            // Energy-conserving step (Hillaire 2016): ∫ S·e^(−σs) ds over the step.
            light += transmittance * scattered * (1.0 - step_t) / sigma;
            transmittance *= step_t;
            // What lies further would add less than 1 % of the light: stop.
            if transmittance < 0.01 {
                break;
            }
        } else {
            empty += 1u;
            fine = empty < 6u;
        }
        t += dt;
    }
    out.color = vec4<f32>(light, transmittance);
    return out;
}

// Temporal accumulation (Schneider, Horizon Zero Dawn): each frame marches one pixel
// of every divisor × divisor block; every other pixel reprojects last frame's result
// to where its cloud was then, undoing the camera's motion and the wind's. Rules: the
// freshly marched pixel is always fresh; a pixel whose scene surface lies in front of
// the layer has no cloud, nor has one that the block's ray reached or went past
// without meeting cloud; a history lookup that falls off the last frame (fast turns,
// the screen edge) or a history not yet valid (first frame, resize) takes the block's
// fresh value instead. A still camera thus converges to one jittered full-resolution
// ray per pixel in divisor² frames. (Blending fresh rays into the history as well was
// measured and dropped: under wind or a turn it cost more than the averaging gained,
// with a bilinear and with a Catmull-Rom history fetch alike.)
@fragment
fn fs_resolve(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    start_pixel(pos);
    let full = vec2<f32>(textureDimensions(scene_depth));
    let divisor = max(u.counts.z, 1u);
    let pixel = vec2<u32>(pos.xy);
    let block = vec2<i32>(pixel / divisor);
    let low = vec2<i32>(textureDimensions(cloud_color)) - vec2<i32>(1);
    let fresh = textureLoad(cloud_color, min(block, low), 0);
    let ray = textureLoad(cloud_depth, min(block, low), 0).xy;
    let cloud_t = ray.y;
    if all(pixel % divisor == vec2<u32>(u.temporal.xy)) {
        return fresh;
    }
    let ndc = vec2<f32>(pos.x / full.x * 2.0 - 1.0, 1.0 - pos.y / full.y * 2.0);
    let far_point = u.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    let dir = normalize(far_point.xyz / far_point.w);
    let entry = slab_interval(u.camera.xyz, dir);
    let here = scene_distance(vec2<i32>(pixel), dir);
    if here < entry.x || entry.y < entry.x {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    // The block's ray reached this surface, or ran on past it (a thin object it
    // missed), and met no cloud before it: none is drawn there (see unmatched_cloud),
    // neither that ray's cloud behind it nor history fetched where the wind took it.
    let reached = ray.x >= here || depth_weight(min(here, 1e6), min(ray.x, 1e6)) >= NO_MATCH;
    if reached && here < cloud_t {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    if steer(u.temporal.z) < 0.5 {
        return fresh;
    }
    let prev = reproject(dir, cloud_t);
    if prev.x < 0.0 {
        return fresh;
    }
    return textureSampleLevel(history, history_sampler, prev, 0.0);
}

// Where the cloud seen along `dir` at distance `cloud_t` (1e30: none met, so far
// away) was on last frame's screen, in uv; x < 0 when it was off screen.
fn reproject(dir: vec3<f32>, cloud_t: f32) -> vec2<f32> {
    let t = select(min(cloud_t, 1e5), 1e5, cloud_t >= 1e29);
    // The wind moved the noise by motion.xy: last frame that cloud stood further on.
    let point = u.camera.xyz + dir * t + vec3<f32>(u.motion.x, 0.0, u.motion.y);
    let clip = u.prev_view_proj * vec4<f32>(point, 1.0);
    if clip.w <= 0.0 {
        return vec2<f32>(-1.0);
    }
    let prev = vec2<f32>(0.5 + 0.5 * clip.x / clip.w, 0.5 - 0.5 * clip.y / clip.w);
    if any(prev < vec2<f32>(0.0)) || any(prev > vec2<f32>(1.0)) {
        return vec2<f32>(-1.0);
    }
    return prev;
}

// Temporal mode's composite: the resolved clouds are at full resolution already.
@fragment
fn fs_composite_resolved(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    start_pixel(pos);
    if steer_u(u.counts.w) == 1u {
        return filtered_cross(history, vec2<i32>(pos.xy));
    }
    return textureLoad(history, vec2<i32>(pos.xy), 0);
}

// The scene's view depth at `pixel` (reversed-Z, infinite far), 1e6 for the sky.
fn view_depth(pixel: vec2<i32>) -> f32 {
    let d = textureLoad(scene_depth, pixel, 0);
    return select(1e6, min(u.camera.w / d, 1e6), d > 0.0);
}

// How much a neighbour at depth `there` counts for a pixel at depth `here`: about 1 on
// the same surface, falling off across an object's edge.
fn depth_weight(here: f32, there: f32) -> f32 {
    return 1.0 / (1.0 + 50.0 * abs(there - here) / max(min(there, here), 1.0));
}

// A full-resolution cloud image filtered with its four edge neighbours (the pixel
// itself counts twice; each weight × depth similarity, so no cloud bleeds over an
// object's edge). The jitter's interleaved gradient noise gives neighbours well-spread
// march offsets, so this averages five of them: measured at 32 steps, 2.57 → 1.75 %
// RMSE for a fifth of the cost of 64 steps; a 3×3 tent reached 1.66 % at twice the
// filter's cost.
fn filtered_cross(image: texture_2d<f32>, pixel: vec2<i32>) -> vec4<f32> {
    let last = vec2<i32>(textureDimensions(image)) - vec2<i32>(1);
    let here = view_depth(pixel);
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    var offsets = array<vec2<i32>, 5>(
        vec2<i32>(0, 0), vec2<i32>(1, 0), vec2<i32>(-1, 0), vec2<i32>(0, 1), vec2<i32>(0, -1),
    );
    for (var k = 0; k < 5; k++) {
        let o = offsets[k];
        let q = clamp(pixel + o, vec2<i32>(0), last);
        let tent = select(1.0, 2.0, k == 0);
        let w = tent * depth_weight(here, view_depth(q)) + 1e-5;
        sum += w * textureLoad(image, q, 0);
        total += w;
    }
    return sum / total;
}

// What the composite knows of a pixel's 2×2 low-resolution rays for when none of
// them stopped at its surface: the most similar one (ties to the nearer by bilinear
// weight), and of those that ran on past the surface, how many and the nearest
// distance at which one of them first met cloud.
struct Unmatched {
    similar: f32,
    bilinear: f32,
    color: vec4<f32>,
    went_past: u32,
    first_cloud: f32,
};

// `ray`: the texel's stop (x) and first cloud (y) distances; `here`: the pixel's.
fn keep_nearest(
    n: Unmatched, here: f32, ray: vec2<f32>, bilinear: f32, color: vec4<f32>,
) -> Unmatched {
    let similar = depth_weight(here, min(ray.x, 1e6));
    var out = n;
    if min(ray.x, 1e6) >= here {
        out.went_past += 1u;
        out.first_cloud = min(n.first_cloud, ray.y);
    }
    if similar > n.similar || (similar == n.similar && bilinear > n.bilinear) {
        out.similar = similar;
        out.bilinear = bilinear;
        out.color = color;
    }
    return out;
}

// A pixel whose surface no low-resolution ray saw. The rays that ran on past it hold
// the cloud behind it as well as in front. Where each of them met its first cloud
// beyond this surface, nothing was found in front of it (within the march's own
// sampling, as a full-resolution ray would find): no cloud. Otherwise the ray of the
// most similar depth (nearest-depth upsampling), the least wrong of the four; only a
// full-resolution march of this pixel would be right, at a march's cost.
fn unmatched_cloud(n: Unmatched, here: f32) -> vec4<f32> {
    if n.went_past > 0u && here < n.first_cloud {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    return n.color;
}

fn size_from_counts(full: vec2<f32>) -> vec2<f32> {
    let divisor = f32(max(u.counts.z, 1u));
    return max(ceil(full / divisor), vec2<f32>(1.0));
}

// Below this depth similarity (the depths ~40 % apart) a low-resolution ray stopped
// at another surface than the pixel's.
const NO_MATCH: f32 = 0.05;

// Full resolution: the cross filter above where pixels are narrow, else the ray's own
// texel. Lower ones, depth-aware upsampling: of the 2×2 low-resolution texels around a
// pixel, those whose ray stopped at about this pixel's distance count (bilinear
// weights × a depth similarity), so a cloud never bleeds over the edge of an object in
// front of it. Where none did (an object thinner than the texels, which every ray went
// past), renormalising those weights would paint the cloud behind it over it; see
// unmatched_cloud.
@fragment
fn fs_composite(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    start_pixel(pos);
    let full = vec2<f32>(textureDimensions(scene_depth));
    let low = vec2<f32>(textureDimensions(cloud_color));
    let scale = low / full;
    let p = pos.xy * scale - 0.5;
    let base = floor(p);
    let f = p - base;
    let pixel = vec2<i32>(pos.xy);
    if all(low == full) {
        if steer_u(u.counts.w) == 1u {
            return filtered_cross(cloud_color, pixel);
        }
        return textureLoad(cloud_color, pixel, 0);
    }
    let near_point = u.inv_view_proj * vec4<f32>((pos.x / full.x) * 2.0 - 1.0, 1.0 - (pos.y / full.y) * 2.0, 1.0, 1.0);
    let dir = normalize(near_point.xyz / near_point.w);
    let scene_t = scene_distance(pixel, dir);
    // The march's own test at this pixel's depth: a surface in front of the layer (or
    // a ray that misses it, or meets it beyond the range) has no cloud, exactly.
    let slab = slab_interval(u.camera.xyz, dir);
    if !(min(min(slab.y, u.shape.w), scene_t) > slab.x) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let here = min(scene_t, 1e6);
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    var nearest = Unmatched(-1.0, -1.0, vec4<f32>(0.0, 0.0, 0.0, 1.0), 0u, 1e30);
    for (var k = 0; k < 4; k++) {
        let o = vec2<i32>(k & 1, k >> 1);
        let q = clamp(vec2<i32>(base) + o, vec2<i32>(0), vec2<i32>(low) - vec2<i32>(1));
        let bilinear = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
        let ray = textureLoad(cloud_depth, q, 0).rg;
        let color = textureLoad(cloud_color, q, 0);
        nearest = keep_nearest(nearest, here, ray, bilinear, color);
        let w = bilinear * depth_weight(here, min(ray.x, 1e6)) + 1e-5;
        sum += w * color;
        total += w;
    }
    if nearest.similar < NO_MATCH {
        return unmatched_cloud(nearest, here);
    }
    let c = sum / total;
    // Blended as hdr · a + rgb: the scene behind, dimmed by the cloud, plus its light.
    return vec4<f32>(c.rgb, c.a);
}
