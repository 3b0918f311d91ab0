// The lighting model, per RGB channel, shared by every 3D shader of both
// raster paths:
//     I = Ka Ia + sum_i f(d_i) Il_i [Kd (N.L_i) + Ks (N.H_i)^ns]
// with f(d) = min(1, 1 / (a0 + a1 d + a2 d^2)), Warn spotlights
// Il (-L.F)^p inside a cutoff cone, and (R.V)^ns as the Phong option.
//
// Variants: the host derives from the scene which effects it needs and
// compiles with TRAZO_VARIANT plus one EFFECT_* define per effect; without
// TRAZO_VARIANT every effect is compiled in (the all-effects variant, which
// is what build.rs compiles ahead of time). Removing an effect only removes
// work that would add exactly zero or multiply by exactly one for the scene,
// so a specialised variant computes the same sums in the same order.
#ifndef TRAZO_VARIANT
#define EFFECT_DIRECTIONAL 1
#define EFFECT_POINT 1
#define EFFECT_SPOT 1
#define EFFECT_SPECULAR 1
#define EFFECT_ATTENUATION 1
#define EFFECT_TEXTURES 1
#define EFFECT_SHADOW_DIRECTIONAL 1
#define EFFECT_SHADOW_POINT 1
#define EFFECT_SHADOW_SPOT 1
#endif
#ifndef EFFECT_DIRECTIONAL
#define EFFECT_DIRECTIONAL 0
#endif
#ifndef EFFECT_POINT
#define EFFECT_POINT 0
#endif
#ifndef EFFECT_SPOT
#define EFFECT_SPOT 0
#endif
#ifndef EFFECT_SPECULAR
#define EFFECT_SPECULAR 0
#endif
#ifndef EFFECT_ATTENUATION
#define EFFECT_ATTENUATION 0
#endif
#ifndef EFFECT_TEXTURES
#define EFFECT_TEXTURES 0
#endif
#ifndef EFFECT_SHADOW_DIRECTIONAL
#define EFFECT_SHADOW_DIRECTIONAL 0
#endif
#ifndef EFFECT_SHADOW_POINT
#define EFFECT_SHADOW_POINT 0
#endif
#ifndef EFFECT_SHADOW_SPOT
#define EFFECT_SHADOW_SPOT 0
#endif
// Shadows: only shaders that light per pixel and bind the maps (they
// define SHADOWS_BINDING and include mesh_vertex.glsl first) look them up.
#if defined(SHADOWS_BINDING) && (EFFECT_SHADOW_DIRECTIONAL || EFFECT_SHADOW_POINT || EFFECT_SHADOW_SPOT)
#define TRAZO_SHADOWS 1
#else
#define TRAZO_SHADOWS 0
#endif
#ifndef SPECULAR_FORM
#define SPECULAR_FORM SPECULAR_BLINN
#endif

// Rust twins: `GpuLight`, `GpuMaterial`, `LightsHeader` in src/shade/pack.rs.
struct Light {
    vec4 position;    // xyz: position (point, spot); w: kind
    vec4 intensity;   // rgb: Il; w: spot exponent p
    vec4 direction;   // xyz: unit direction the light travels (directional)
                      // or spot axis F; w: cos(cutoff)
    vec4 attenuation; // a0, a1, a2
};

struct Material {
    vec4 ka;
    vec4 kd;
    vec4 ks; // w: ns
};

layout(std430, set = 0, binding = LIGHTS_BINDING) readonly buffer Lights {
    vec4 ambient; // rgb: Ia
    vec4 viewer;  // w = 1: xyz is the eye; w = 0: xyz is the unit direction
                  // toward the viewer (parallel projection)
    uvec4 counts; // x: number of lights
    Light lights[];
};

layout(std430, set = 0, binding = MATERIALS_BINDING) readonly buffer Materials {
    Material materials[];
};

#if EFFECT_TEXTURES
// The texel colour at the point light_point lights next: a shader that
// samples textures (texture.glsl) sets it first; it multiplies Ka and Kd.
// 1 elsewhere, which changes nothing (x * 1 = x exactly).
vec3 surface_texel = vec3(1.0);
#endif

vec3 toward_viewer(vec3 p) {
#ifdef RAY_SEEN_FROM
    // Ray casters: a secondary ray's hit is lit as seen from where the ray
    // came from (w = 1: xyz is that unit direction; w = 0: the camera).
    if (RAY_SEEN_FROM.w != 0.0) {
        return RAY_SEEN_FROM.xyz;
    }
#endif
    if (viewer.w == 0.0) {
        return viewer.xyz;
    }
    vec3 v = viewer.xyz - p;
    float len = length(v);
    return len > 0.0 ? v / len : vec3(0.0, 0.0, 1.0);
}

// x^e for x in [0, 1] and e >= 0, defined everywhere: x^0 = 1 (0^0
// included), 0^e = 0 for e > 0.
float power(float x, float e) {
    if (e == 0.0) {
        return 1.0;
    }
    return x > 0.0 ? pow(x, e) : 0.0;
}

#if EFFECT_SPECULAR
float specular(vec3 n, vec3 l, vec3 v, float ns) {
#if SPECULAR_FORM == SPECULAR_BLINN
    vec3 h = l + v;
    float len = length(h);
    float c = len > 0.0 ? dot(n, h / len) : 0.0;
#else
    vec3 r = 2.0 * dot(n, l) * n - l;
    float c = dot(r, v);
#endif
    return power(min(c, 1.0), ns);
}
#endif

#if TRAZO_SHADOWS
#include "shadow.glsl"
#endif

// Intensity at world point p with shading normal n_in (face: the unit face
// normal, used where n_in vanishes) and material m. Two-sided: a normal
// facing away from the viewer is turned round. sp: the point the shadow
// maps are tested at (`shadow_position`; unused without shadows).
vec3 light_point_shadowed(vec3 p, vec3 n_in, vec3 face, uint m, vec3 sp) {
    Material mat = materials[m];
#if EFFECT_TEXTURES
    mat.ka.rgb *= surface_texel;
    mat.kd.rgb *= surface_texel;
#endif
    vec3 v = toward_viewer(p);
    float len = length(n_in);
    vec3 n = len > 0.0 ? n_in / len : face;
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    vec3 color = mat.ka.rgb * ambient.rgb;
    for (uint i = 0u; i < counts.x; i++) {
        Light li = lights[i];
        uint kind = uint(li.position.w);
        vec3 l = vec3(0.0);
        float f = 1.0;
        if (kind == LIGHT_DIRECTIONAL) {
#if EFFECT_DIRECTIONAL
            l = -li.direction.xyz;
#else
            continue;
#endif
        } else {
#if EFFECT_POINT || EFFECT_SPOT
            vec3 to = li.position.xyz - p;
            float d = length(to);
            // A light on the surface (d = 0) shines straight along n.
            l = d > 0.0 ? to / d : n;
#if EFFECT_ATTENUATION
            // min(1, 1 / q), without dividing where q <= 1 (q may be 0).
            vec3 a = li.attenuation.xyz;
            float q = a.x + a.y * d + a.z * d * d;
            f = q > 1.0 ? 1.0 / q : 1.0;
#endif
            if (kind == LIGHT_SPOT) {
#if EFFECT_SPOT
                float c = dot(-l, li.direction.xyz);
                if (c < li.direction.w) {
                    continue;
                }
                f *= power(c, li.intensity.w);
#else
                continue;
#endif
            }
#else
            continue;
#endif
        }
        float ndl = dot(n, l);
        if (ndl <= 0.0) {
            continue;
        }
#ifdef RAY_SHADOW_LIT
        // Ray casters: 0 where a shadow ray from the point met something.
        f *= RAY_SHADOW_LIT(i);
#endif
#if TRAZO_SHADOWS
        {
            vec3 sl = kind == LIGHT_DIRECTIONAL ? -li.direction.xyz : normalize(li.position.xyz - sp);
            f *= shadow_visibility(i, kind, sp, face, sl, li.position.xyz);
        }
#endif
        vec3 term = mat.kd.rgb * ndl;
#if EFFECT_SPECULAR
        term += mat.ks.rgb * specular(n, l, v, mat.ks.w);
#endif
        color += f * li.intensity.rgb * term;
    }
    return color;
}

vec3 light_point(vec3 p, vec3 n_in, vec3 face, uint m) {
    return light_point_shadowed(p, n_in, face, m, p);
}
