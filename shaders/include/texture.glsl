// Texture sampling, shared by the compute shading pass and the graphics
// fragment shader. Both read the texels from a storage buffer and do every
// step themselves, with the same code: the texture coordinates from the
// triangle's exact edge functions at the pixel centre (not the rasterizer's
// varyings), the level of detail from their analytic screen derivatives,
// the texel choice and the bilinear weights. So the two paths pick the same
// texels with the same weights, bit for bit; the f64 twin is
// src/shade/texture.rs. Wrap mode: repeat.
//
// The including shader defines TEX_INFO_BINDING and TEXELS_BINDING and
// includes mesh_vertex.glsl first (and needs GL_EXT_shader_explicit_
// arithmetic_types_int64).

// Rust twin: `shade::texture::pack`. tex_info[m] for material m:
// x: its first level's entry (0xffffffffu: no texture), y: levels to use,
// z: mode (TEXTURE_BILINEAR | TEXTURE_MIPMAPS); after the materials, one
// entry per level: x: first texel, y: width, z: height.
layout(std430, set = 0, binding = TEX_INFO_BINDING) readonly buffer TexInfo {
    uvec4 tex_info[];
};
// RGBA8 texels, R in the low byte, rows from v = 0.
layout(std430, set = 0, binding = TEXELS_BINDING) readonly buffer Texels {
    uint texels[];
};

// Texture coordinates at a pixel and their derivatives per pixel step.
struct SurfaceUv {
    vec2 uv;
    vec2 ddx;
    vec2 ddy;
};

int64_t tex_edge(ivec2 a, ivec2 b, ivec2 p) {
    return int64_t(b.x - a.x) * int64_t(p.y - a.y) - int64_t(b.y - a.y) * int64_t(p.x - a.x);
}

// Perspective-correct uv at pixel px's centre: uv = sum(l_k q_k uv_k) /
// sum(l_k q_k), l_k the exact edge functions, q_k = 1/w. The derivatives
// follow from the edge functions' exact integer gradients.
SurfaceUv surface_uv(ivec2 px, MeshVertex v0, MeshVertex v1, MeshVertex v2) {
    ivec2 p = px * FIXED_ONE + FIXED_ONE / 2;
    ivec2 a = ivec2(v0.pos.xy);
    ivec2 b = ivec2(v1.pos.xy);
    ivec2 c = ivec2(v2.pos.xy);
    precise vec3 l = vec3(float(tex_edge(b, c, p)), float(tex_edge(c, a, p)), float(tex_edge(a, b, p)));
    // d l_k / dx and d l_k / dy, per fixed-point unit.
    precise vec3 gx = vec3(float(b.y - c.y), float(c.y - a.y), float(a.y - b.y));
    precise vec3 gy = vec3(float(c.x - b.x), float(a.x - c.x), float(b.x - a.x));
    precise vec3 q = vec3(v0.pos.w, v1.pos.w, v2.pos.w);
    precise vec3 us = vec3(v0.normal.w, v1.normal.w, v2.normal.w) * q;
    precise vec3 vs = vec3(v0.face.w, v1.face.w, v2.face.w) * q;
    precise float den = dot(l, q);
    SurfaceUv s;
    s.uv = vec2(dot(l, us), dot(l, vs)) / den;
    precise float dx = dot(gx, q);
    precise float dy = dot(gy, q);
    s.ddx = (vec2(dot(gx, us), dot(gx, vs)) - s.uv * dx) / den * float(FIXED_ONE);
    s.ddy = (vec2(dot(gy, us), dot(gy, vs)) - s.uv * dy) / den * float(FIXED_ONE);
    return s;
}

vec3 tex_fetch(uvec4 level, int i, int j) {
    int w = int(level.y);
    int h = int(level.z);
    i = clamp(i, 0, w - 1);
    j = clamp(j, 0, h - 1);
    return unpackUnorm4x8(texels[level.x + uint(j * w + i)]).rgb;
}

vec3 tex_lerp(vec3 a, vec3 b, float t) {
    precise vec3 r = a + (b - a) * t;
    return r;
}

// One level, repeat-wrapped: the texel holding uv, or the four around it.
vec3 sample_level(uvec4 level, vec2 uv, bool bilinear) {
    precise vec2 f = uv - floor(uv);
    vec2 size = vec2(float(level.y), float(level.z));
    int w = int(level.y);
    int h = int(level.z);
    if (!bilinear) {
        precise vec2 t = f * size;
        return tex_fetch(level, int(floor(t.x)), int(floor(t.y)));
    }
    precise vec2 t = f * size - 0.5;
    vec2 base = floor(t);
    precise vec2 wt = t - base;
    int i0 = int(base.x);
    int j0 = int(base.y);
    int i1 = i0 + 1;
    int j1 = j0 + 1;
    i0 = i0 < 0 ? w - 1 : i0;
    j0 = j0 < 0 ? h - 1 : j0;
    i1 = i1 >= w ? 0 : i1;
    j1 = j1 >= h ? 0 : j1;
    vec3 bottom = tex_lerp(tex_fetch(level, i0, j0), tex_fetch(level, i1, j0), wt.x);
    vec3 top = tex_lerp(tex_fetch(level, i0, j1), tex_fetch(level, i1, j1), wt.x);
    return tex_lerp(bottom, top, wt.y);
}

// The texel colour of material m at s; vec3(1) for a material without a
// texture. With mipmaps: the level of detail is log2 of the longer screen
// step in level-0 texels, and the two levels around it are blended.
vec3 sample_material(uint m, SurfaceUv s) {
    uvec4 info = tex_info[m];
    if (info.x == 0xffffffffu) {
        return vec3(1.0);
    }
    bool bilinear = (info.z & TEXTURE_BILINEAR) != 0u;
    uvec4 level0 = tex_info[info.x];
    if ((info.z & TEXTURE_MIPMAPS) == 0u || info.y < 2u) {
        return sample_level(level0, s.uv, bilinear);
    }
    vec2 size = vec2(float(level0.y), float(level0.z));
    precise float rho = max(length(s.ddx * size), length(s.ddy * size));
    // Magnified (or no footprint): level 0. NaN compares false, so lands here too.
    float lod = rho > 1.0 ? min(log2(rho), float(info.y - 1u)) : 0.0;
    float lo = floor(lod);
    float t = lod - lo;
    uint k = uint(lo);
    vec3 c = sample_level(tex_info[info.x + k], s.uv, bilinear);
    if (t > 0.0) {
        c = tex_lerp(c, sample_level(tex_info[info.x + k + 1u], s.uv, bilinear), t);
    }
    return c;
}
