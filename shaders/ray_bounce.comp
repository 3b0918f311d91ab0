// Ray caster with secondary rays, the shading pass of each wave (after the
// wave's cast and shadow rays): each pixel pops its current leg, adds the
// leg's weight times the light it brings (the background on a miss, else
// the local term at the hit) and pushes the legs the hit spawns, a mirror
// ray for Kr > 0 and a transmitted ray (refracted, totally reflected, or
// the same ray on past an interface of equal indices) for a refracting
// material, while the bounces last: ray::trace::Tracer::shade term for
// term, with the host's directions and offsets in f64 (`precise`, glam's
// order). It writes the pixel's sum so far; the last leg's write stays.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#ifdef RAY_SHADOWS
// Bit i: a shadow ray toward light i was blocked (ray_shadow.comp).
layout(std430, set = 0, binding = 11) readonly buffer Masks {
    uint masks[];
};
uint ray_mask = 0u;
float ray_lit(uint i) {
    return (ray_mask & (1u << i)) != 0u ? 0.0 : 1.0;
}
#define RAY_SHADOW_LIT ray_lit
#endif
// Secondary hits are lit as seen from where their ray came.
vec4 ray_seen = vec4(0.0);
#define RAY_SEEN_FROM ray_seen
#include "lighting.glsl"
#define RAY_TRACE 1
#define RAY_BINDING 2
#include "ray_scene.glsl"
#define RAY_TRACE_BINDING 13
#include "ray_trace.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 9) readonly buffer States {
    RayState states[];
};
layout(set = 0, binding = 10, rgba8) uniform writeonly image2D target;
// Per material, in f64: Kr, Kt, eta, 1 if it refracts (else 0).
layout(std430, set = 0, binding = 12) readonly buffer Optics {
    dvec4 optics[];
};

// ray::optics::reflect.
dvec3 reflect3(dvec3 i, dvec3 n) {
    precise double k = 2.0LF * dot3(i, n);
    precise dvec3 r = i - n * k;
    return r;
}

// ray::trace::facing: the shading normal turned against `dir`, or the
// face normal where they disagree about the side.
dvec3 facing(dvec3 normal, dvec3 face, dvec3 dir) {
    dvec3 n = dot3(normal, dir) > 0.0LF ? -normal : normal;
    if (dot3(n, dir) < 0.0LF) {
        return n;
    }
    return dot3(face, dir) > 0.0LF ? -face : face;
}

// ray::trace::Leg::from_surface, keeping `parent`'s media.
RayLeg from_surface(RayLeg parent, dvec3 p, dvec3 face, dvec3 dir) {
    RayLeg l = parent;
    l.origin = dvec4(offset_origin(p, face, dir), 0.0LF);
    l.dir = dvec4(dir, RAY_INF);
    l.primary = 0u;
    return l;
}

// The index of the medium a leg is in (1 outside everything).
double medium(RayLeg l) {
    return l.count == 0u ? 1.0LF : l.etas[l.count - 1u];
}

// ray::trace::Media::across: `l`'s media on the far side of `object`
// (index eta): leaving it if inside, else entering it.
RayLeg across(RayLeg l, uint object, double eta) {
    RayLeg b = l;
    int found = -1;
    for (int j = int(l.count) - 1; j >= 0; --j) {
        if (l.media[j] == object) {
            found = j;
            break;
        }
    }
    if (found >= 0) {
        for (uint j = uint(found); j + 1u < l.count; ++j) {
            b.media[j] = l.media[j + 1u];
            b.etas[j] = l.etas[j + 1u];
        }
        b.count = l.count - 1u;
    } else if (l.count < RAY_MEDIA) {
        b.media[l.count] = object;
        b.etas[l.count] = eta;
        b.count = l.count + 1u;
    }
    return b;
}

uint pending;
uint base;

void push(RayLeg l) {
    if (pending < pc.legs) {
        legs[base + pending] = l;
        pending += 1u;
    }
}

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    ivec2 px = ivec2(g.x, pc.slice_row0 + g.y);
    uint i = g.y * pc.width + g.x;
    pending = trace_pixels[i].pending;
    base = i * pc.legs;
    if (pending == 0u) {
        return;
    }
    pending -= 1u;
    RayLeg leg = legs[base + pending];
    RayState s = states[i];
    dvec3 accum = trace_pixels[i].accum.xyz;
    if (s.item == 0xffffffffu) {
        if (pc.wave == 0u) {
            // The primary ray missed: the background, as without effects.
            imageStore(target, px, unpackUnorm4x8(pc.background));
            trace_pixels[i].pending = 0u;
            return;
        }
        uint bg = pc.background;
        dvec3 c = dvec3(double(bg & 0xffu), double((bg >> 8) & 0xffu), double((bg >> 16) & 0xffu));
        accum += leg.weight * (c / 255.0LF);
    } else {
        DRay r = DRay(leg.origin.xyz, leg.dir.xyz);
        uvec4 it = items[s.item];
        dvec3 normal;
        dvec3 face;
        hit_normals(r, s, it, leg.origin.w, normal, face);
        dvec3 p = ray_at(r, s.t);
#ifdef RAY_SHADOWS
        ray_mask = masks[i];
#endif
        ray_seen = leg.primary != 0u ? vec4(0.0) : vec4(vec3(-r.dir), 1.0);
        vec3 local = light_point(vec3(p), vec3(normal), vec3(face), it.w);
        accum += leg.weight * dvec3(local);
        dvec4 o = optics[it.w];
        if (leg.depth < pc.depth) {
            RayLeg next = leg;
            next.depth = leg.depth + 1u;
            if (o.w != 0.0LF) {
                RayLeg beyond = across(next, it.z, o.z);
                beyond.weight = leg.weight * o.y;
                double ratio = medium(leg) / medium(beyond);
                if (ratio == 1.0LF) {
                    // No interface: the same ray on past the hit.
                    beyond.origin.w = s.t;
                    push(beyond);
                } else {
                    dvec3 d = glam_normalize(r.dir);
                    dvec3 n = facing(normal, face, d);
                    // ray::optics::refract.
                    precise double c = -dot3(n, d);
                    precise double k = (1.0LF - ratio * ratio) + ratio * ratio * c * c;
                    if (k < 0.0LF) {
                        // Total internal reflection, in the same medium.
                        RayLeg t = next;
                        t.weight = beyond.weight;
                        push(from_surface(t, p, face, reflect3(d, n)));
                    } else {
                        precise dvec3 tv = d * ratio + n * (ratio * c - sqrt(k));
                        push(from_surface(beyond, p, face, glam_normalize(tv)));
                    }
                }
            }
            if (o.x > 0.0LF) {
                next.weight = leg.weight * o.x;
                dvec3 d = glam_normalize(r.dir);
                push(from_surface(next, p, face, reflect3(d, facing(normal, face, d))));
            }
        }
    }
    trace_pixels[i].accum = dvec4(accum, 0.0LF);
    trace_pixels[i].pending = pending;
    imageStore(target, px, vec4(clamp(vec3(accum), 0.0, 1.0), 1.0));
}
