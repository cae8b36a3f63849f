// The clouds' coarse density, one function for the cloud march (clouds.wgsl) and the
// cloud shadow map (cloud_shadow.wgsl), so the shadow is cast by the cloud that is
// drawn; src/clouds/model.rs `coarse_density` is the f64 reference. Reads the
// including shader's `base_noise` (the Perlin-Worley texture) and `repeat` sampler.

const HEIGHT_PEAK: f32 = 0.7518817;

fn remap(v: f32, lo: f32, hi: f32) -> f32 {
    return clamp((v - lo) / max(hi - lo, 1e-6), 0.0, 1.0);
}

fn height_profile(h: f32) -> f32 {
    if h < 0.0 || h > 1.0 {
        return 0.0;
    }
    return (1.0 - exp(-50.0 * h)) * exp(-4.0 * h) / HEIGHT_PEAK;
}

// The coverage-shaped density at the noise point `q` (the wind already added) before
// detail erosion: 0 means empty for sure, so the march skips the detail sample and the
// light march there. `layer`: bottom, top (m), coverage; `tile`: the base noise's
// repeat (m).
fn coarse_density(q: vec3<f32>, layer: vec4<f32>, tile: f32) -> f32 {
    let h = (q.y - layer.x) / (layer.y - layer.x);
    let profile = height_profile(h);
    if profile <= 0.0 {
        return 0.0;
    }
    let b = textureSampleLevel(base_noise, repeat, q / tile, 0.0);
    // Perlin-Worley blobs, their edges eaten by the Worley FBM's cells.
    let worley = 0.625 * b.g + 0.25 * b.b + 0.125 * b.a;
    let shaped = remap(b.r, 0.3 * (1.0 - worley), 1.0) * profile;
    return remap(shaped, 1.0 - layer.z, 1.0) * layer.z;
}
