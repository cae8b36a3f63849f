// The mesh pass's lights (part of mesh.wgsl): the seed's per-light Blinn-Phong with
// its falloff, range window and spot cone, and reading a light from `uniform_lights`
// or the `light_data` texture (UNIFORM_LIGHTS). Uses mesh.wgsl's `Light`, `frame`
// and `material`.

// Field `field` (0–5, in `Light`'s order) of light `i`.
fn light_field(i: u32, field: i32) -> vec4<f32> {
    if UNIFORM_LIGHTS {
        return uniform_lights[min(6u * i + u32(field), 767u)];
    }
    return textureLoad(light_data, vec2<i32>(field, i32(i)), 0);
}

fn light_at(i: u32) -> Light {
    return Light(
        light_field(i, 0), light_field(i, 1), light_field(i, 2),
        light_field(i, 3), light_field(i, 4), light_field(i, 5),
    );
}

// Karis' window at x = distance / range: 1 at the light, exactly 0 from the range on.
fn range_window(x: f32) -> f32 {
    let x2 = x * x;
    let w = saturate(1.0 - x2 * x2);
    return w * w;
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

// How much of a light's direct (diffuse and specular) term a surface receives, from
// the geometric normal `ng`: nothing once the face itself turns away from the light,
// whatever a normal map says, faded over the last ~6° so the terminator stays smooth.
fn facing_light(ng: vec3<f32>, l: vec3<f32>) -> f32 {
    return smoothstep(0.0, 0.1, dot(ng, l));
}

// The unit half vector of `l` and `v`, or zero when they cancel (l = −v: the light
// is straight behind the surface as seen from the eye), where normalize would be NaN.
fn half_vector(l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let h = l + v;
    let len_sq = dot(h, h);
    return select(vec3<f32>(0.0), h * inverseSqrt(len_sq), len_sq > 1e-12);
}

// The seed's per-light Blinn-Phong. `n` is the shading normal (normal-mapped), `ng`
// the geometric one; `spec_mask` scales the highlight (specular map), `ao` the
// ambient term (AO map).
fn shade_light(
    light: Light,
    n: vec3<f32>,
    ng: vec3<f32>,
    v: vec3<f32>,
    p: vec3<f32>,
    albedo: vec3<f32>,
    spec_mask: f32,
    ao: f32,
    shadow: f32,
) -> vec3<f32> {
    let kind = u32(light.position_kind.w + 0.5);
    var l = -light.direction_cos_inner.xyz;
    var scale = 1.0;
    if kind != 0u {
        let d = light.position_kind.xyz - p;
        let distance = length(d);
        let x = distance * light.quadratic.y;
        // Beyond its range a light adds exactly nothing: skip the rest.
        if x >= 1.0 {
            return vec3<f32>(0.0);
        }
        l = d / max(distance, 1e-6);
        scale = attenuation(light, distance) * range_window(x);
        if kind == 2u {
            scale *= spot_intensity(light, l);
        }
    }
    let facing = facing_light(ng, l);
    let n_dot_l = max(dot(n, l), 0.0);
    let ambient = light.ambient_cos_outer.rgb * albedo * ao;
    let diffuse = light.diffuse_constant.rgb * n_dot_l * albedo;
    let h = half_vector(l, v);
    // No highlight on faces turned away from the light.
    let spec = pow(max(dot(n, h), 0.0), material.specular_shininess.w) * step(0.0, dot(n, l));
    let specular = light.specular_linear.rgb * spec * material.specular_shininess.rgb * spec_mask;
    return (ambient + (diffuse + specular) * facing * shadow) * scale;
}

// What `shade_light` needs of a surface point besides the light.
struct Surface {
    n: vec3<f32>,
    ng: vec3<f32>,
    v: vec3<f32>,
    p: vec3<f32>,
    albedo: vec3<f32>,
    spec_mask: f32,
    ao: f32,
};

fn shade(light: u32, s: Surface, shadow: f32) -> vec3<f32> {
    return shade_light(light_at(light), s.n, s.ng, s.v, s.p, s.albedo, s.spec_mask, s.ao, shadow);
}

// Whether light `i` can reach `p`, from two of its fields: a light out of range costs
// this test, not the load of the whole light.
fn in_range(i: u32, p: vec3<f32>) -> bool {
    let d = (light_field(i, 0).xyz - p) * light_field(i, 5).y;
    return dot(d, d) < 1.0;
}
