// Forward Blinn-Phong pass into the HDR target.
//
// Lights follow the seed's model: every light has ambient, diffuse and specular
// colours; point and spot lights fall off as 1 / (c + l·d + q·d²); spot lights fade
// smoothly from the inner to the outer cone.

struct Frame {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,
    // x: number of lights.
    counts: vec4<u32>,
};

struct Light {
    // xyz position, w kind: 0 directional, 1 point, 2 spot.
    position_kind: vec4<f32>,
    // xyz direction the light travels (unit), w cos(inner angle).
    direction_cos_inner: vec4<f32>,
    ambient_cos_outer: vec4<f32>,
    diffuse_constant: vec4<f32>,
    specular_linear: vec4<f32>,
    quadratic: vec4<f32>,
};

struct Material {
    base_color: vec4<f32>,
    specular_shininess: vec4<f32>,
    emissive_flags: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(1) @binding(0) var<uniform> material: Material;

struct Instance {
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
    // 1 / scale² per axis: M · (n / s²) is parallel to the inverse-transpose normal.
    @location(8) inv_scale_sq: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

fn transform_vertex(position: vec3<f32>, normal: vec3<f32>, color: vec4<f32>, inst: Instance) -> VertexOut {
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = model * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = (model * vec4<f32>(normal * inst.inv_scale_sq.xyz, 0.0)).xyz;
    out.color = color;
    return out;
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VertexOut {
    return transform_vertex(position, normal, vec4<f32>(1.0), inst);
}

@vertex
fn vs_colored(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    inst: Instance,
) -> VertexOut {
    return transform_vertex(position, normal, color, inst);
}

fn attenuation(light: Light, distance: f32) -> f32 {
    let denom = light.diffuse_constant.w + light.specular_linear.w * distance
        + light.quadratic.x * distance * distance;
    return 1.0 / max(denom, 1e-6);
}

// Smooth spot edge; an inner angle equal to the outer one gives a hard edge.
fn spot_intensity(light: Light, to_light: vec3<f32>) -> f32 {
    let cos_theta = dot(-to_light, light.direction_cos_inner.xyz);
    let cos_inner = light.direction_cos_inner.w;
    let cos_outer = light.ambient_cos_outer.w;
    if cos_inner - cos_outer < 1e-6 {
        return select(0.0, 1.0, cos_theta >= cos_outer);
    }
    return smoothstep(cos_outer, cos_inner, cos_theta);
}

fn shade_light(light: Light, n: vec3<f32>, v: vec3<f32>, p: vec3<f32>, albedo: vec3<f32>) -> vec3<f32> {
    let kind = u32(light.position_kind.w + 0.5);
    var l = -light.direction_cos_inner.xyz;
    var scale = 1.0;
    if kind != 0u {
        let d = light.position_kind.xyz - p;
        let distance = length(d);
        l = d / max(distance, 1e-6);
        scale = attenuation(light, distance);
        if kind == 2u {
            scale *= spot_intensity(light, l);
        }
    }
    let n_dot_l = max(dot(n, l), 0.0);
    let ambient = light.ambient_cos_outer.rgb * albedo;
    let diffuse = light.diffuse_constant.rgb * n_dot_l * albedo;
    let h = normalize(l + v);
    // No highlight on faces turned away from the light.
    let spec = pow(max(dot(n, h), 0.0), material.specular_shininess.w) * step(0.0, dot(n, l));
    let specular = light.specular_linear.rgb * spec * material.specular_shininess.rgb;
    return (ambient + diffuse + specular) * scale;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let v = normalize(frame.camera_pos.xyz - in.world_pos);
    let albedo = material.base_color.rgb * in.color.rgb;
    var color = material.emissive_flags.rgb;
    for (var i = 0u; i < frame.counts.x; i++) {
        color += shade_light(lights[i], n, v, in.world_pos, albedo);
    }
    return vec4<f32>(color, 1.0);
}
