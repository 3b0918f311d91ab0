// Secondary rays (mirrors, refraction) for the ray caster: each pixel
// keeps a stack of pending legs, the rays still to follow with their
// weights and media, innermost medium last (ray::trace::Leg and Media).
// Each wave casts the top leg of every pixel, and ray_bounce.comp pops it,
// adds its weighted light and pushes the legs it spawns. Include after
// ray_scene.glsl with RAY_TRACE defined; RAY_TRACE_BINDING is the first of
// the two buffers.

// Most media a leg can be inside: a leg crosses at most one surface per
// bounce, and a scene has at most RAY_MAX_DEPTH bounces, so this never
// overflows.
const uint RAY_MEDIA = 8u;

struct RayLeg {
    dvec4 origin;  // w: t_min
    dvec4 dir;     // w: t_max, inclusive (RAY_INF: unbounded)
    double etas[RAY_MEDIA];
    uint media[RAY_MEDIA]; // the objects, innermost last
    uint depth;    // bounces before this leg
    uint primary;  // 1: still the camera's ray (lit from the camera)
    uint count;    // media in use
    double weight; // product of the Kr and Kt on the way
};

// Per pixel: the light gathered so far and how many legs are pending.
struct RayTracePixel {
    dvec4 accum;
    uint pending;
};

layout(std430, set = 0, binding = RAY_TRACE_BINDING) buffer RayTracePixels {
    RayTracePixel trace_pixels[];
};
layout(std430, set = 0, binding = RAY_TRACE_BINDING + 1) buffer RayLegs {
    RayLeg legs[];
};

// The pixel's leg to cast this wave (the top of its stack); `start`: set
// it up as the primary ray (the first cast dispatch of wave 0). False when
// the pixel has no leg left.
bool current_leg(uint i, uint x, uint y, bool start, out RayLeg leg) {
    if (start) {
        DRay r = primary_ray(double(x) + 0.5LF, double(y) + 0.5LF);
        leg.origin = dvec4(r.origin, 0.0LF);
        leg.dir = dvec4(r.dir, 1.0LF);
        leg.depth = 0u;
        leg.primary = 1u;
        leg.count = 0u;
        leg.weight = 1.0LF;
        legs[i * pc.legs] = leg;
        trace_pixels[i].accum = dvec4(0.0LF);
        trace_pixels[i].pending = 1u;
        return true;
    }
    uint n = trace_pixels[i].pending;
    if (n == 0u) {
        return false;
    }
    leg = legs[i * pc.legs + n - 1u];
    return true;
}
