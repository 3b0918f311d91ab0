// Shadow-map lookup, shared by both raster paths (shade_mesh.comp and
// mesh.frag), so that given the same maps they decide every pixel's
// shadow state identically. The shaded point's position for the test is
// not the interpolated one each path lights with: both recompute it here
// from the pixel, the visible triangle's vertices and exact integer edge
// functions (`shadow_position`), operation for operation (`precise`), so
// the test sees the same numbers on both paths.
//
// Layout (Rust twin: src/shadow/pack.rs), one array of vec4 words:
//   [0]                  uvec4: lights described, first face word, first depth word
//   [1 + 2i], [2 + 2i]   light i: uvec4 (first face, faces: 0 none, 1 or 6 (cube),
//                        pcf K); vec4 (constant bias, slope bias, light position xyz
//                        relative to the camera origin is in Lights)
//   face f at F + 7f:    mat4 relative world -> (x w, y w, -, w), x, y in texels;
//                        vec4 axis: distance along a parallel light's axis
//                        d = dot(axis.xyz, p) + axis.w; vec4 texel footprint
//                        t = x + y d (y > 0: perspective, where d is instead
//                        the distance from the light); uvec4 (first depth, N)
//   depths from D:       the map's nearest caster distance d per texel, row by
//                        row (f32 max where nothing is)
layout(std430, set = 0, binding = SHADOWS_BINDING) readonly buffer Shadows {
    vec4 shadow_words[];
};

// Most tan(angle) the slope-scaled bias is scaled by (grazing light).
#define SHADOW_MAX_SLOPE 16.0

uvec4 shadow_uword(uint i) {
    return floatBitsToUint(shadow_words[i]);
}

float shadow_depth(uint first, uint k) {
    uint i = first + k;
    return shadow_words[i >> 2][i & 3u];
}

int64_t shadow_edge(ivec2 a, ivec2 b, ivec2 p) {
    return int64_t(b.x - a.x) * int64_t(p.y - a.y) - int64_t(b.y - a.y) * int64_t(p.x - a.x);
}

// The point of the triangle (v0, v1, v2) seen at pixel px, from exact edge
// functions at the pixel centre and the vertices' 1/w.
vec3 shadow_position(ivec2 px, MeshVertex v0, MeshVertex v1, MeshVertex v2) {
    ivec2 p = px * FIXED_ONE + FIXED_ONE / 2;
    ivec2 a = ivec2(v0.pos.xy);
    ivec2 b = ivec2(v1.pos.xy);
    ivec2 c = ivec2(v2.pos.xy);
    precise float w0 = float(shadow_edge(b, c, p)) * v0.pos.w;
    precise float w1 = float(shadow_edge(c, a, p)) * v1.pos.w;
    precise float w2 = float(shadow_edge(a, b, p)) * v2.pos.w;
    precise float inv_sum = 1.0 / (w0 + w1 + w2);
    precise vec3 q = (w0 * inv_sum) * v0.world.xyz + (w1 * inv_sum) * v1.world.xyz
        + (w2 * inv_sum) * v2.world.xyz;
    return q;
}

// The fraction of the K x K texels around point sp's map position whose
// caster is not nearer the light than sp, less the bias: 1 lit, 0 shadowed.
// `face_n` is the triangle's unit face normal, `l` the unit direction to
// the light.
float shadow_visibility(uint light, uint kind, vec3 sp, vec3 face_n, vec3 l, vec3 light_pos) {
#if !EFFECT_SHADOW_DIRECTIONAL
    if (kind == LIGHT_DIRECTIONAL) {
        return 1.0;
    }
#endif
#if !EFFECT_SHADOW_POINT
    if (kind == LIGHT_POINT) {
        return 1.0;
    }
#endif
#if !EFFECT_SHADOW_SPOT
    if (kind == LIGHT_SPOT) {
        return 1.0;
    }
#endif
    uvec4 head = shadow_uword(0u);
    if (light >= head.x) {
        return 1.0;
    }
    uvec4 info = shadow_uword(1u + 2u * light);
    if (info.y == 0u) {
        return 1.0;
    }
    vec4 bias = shadow_words[2u + 2u * light];
    uint f = info.x;
#if EFFECT_SHADOW_POINT || EFFECT_SHADOW_SPOT
    if (info.y == 6u) {
        // Cube faces +X, -X, +Y, -Y, +Z, -Z: the major axis of sp - light.
        precise vec3 r = sp - light_pos;
        vec3 m = abs(r);
        uint axis = (m.x >= m.y && m.x >= m.z) ? 0u : (m.y >= m.z ? 1u : 2u);
        f += 2u * axis + (r[axis] < 0.0 ? 1u : 0u);
    }
#endif
    uint base = head.y + 7u * f;
    mat4 to_map = mat4(shadow_words[base], shadow_words[base + 1u], shadow_words[base + 2u],
                       shadow_words[base + 3u]);
    vec4 axis = shadow_words[base + 4u];
    vec4 texel = shadow_words[base + 5u];
    uvec4 where = shadow_uword(base + 6u);
    precise vec4 q = to_map * vec4(sp, 1.0);
    if (!(q.w > 0.0)) {
        return 1.0;
    }
    precise vec2 m = q.xy / q.w;
    // Distance from the light along the ray (perspective faces, whose
    // footprint grows with it), or along the axis (parallel ones).
    precise float d = texel.y > 0.0 ? length(sp - light_pos) : dot(axis.xyz, sp) + axis.w;
    float c = abs(dot(face_n, l));
    float slope = c > 0.0 ? min(sqrt(max(1.0 - c * c, 0.0)) / c, SHADOW_MAX_SLOPE) : SHADOW_MAX_SLOPE;
    int k = int(info.z);
    float footprint = texel.x + texel.y * d;
    precise float limit = d - footprint * (bias.x + bias.y * slope * (1.0 + 0.5 * float(k - 1)));
    int n = int(where.y);
    ivec2 t0 = ivec2(floor(m - 0.5 * float(k - 1)));
    uint lit = 0u;
    for (int dy = 0; dy < k; dy++) {
        for (int dx = 0; dx < k; dx++) {
            ivec2 t = t0 + ivec2(dx, dy);
            if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, ivec2(n)))) {
                lit++;
            } else if (shadow_depth(where.x, uint(t.y * n + t.x)) >= limit) {
                lit++;
            }
        }
    }
    return float(lit) / float(k * k);
}
