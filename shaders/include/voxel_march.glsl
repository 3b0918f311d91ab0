// Ray marching of voxelised CSG solids (Rust twins: src/ray/voxel.rs for
// the algorithms, src/raster/voxels.rs for the buffers): a 3D DDA through
// a one-bit grid, or a front-to-back walk of an octree that skips empty
// and full regions whole. Every operation is the host's, in its order and
// with `precise`, so a ray finds the host's voxel at the host's t.
// Include after ray_scene.glsl; VOXEL_BINDING is the first binding.

// One voxelised object: camera-relative to object space (columns of the
// inverse placement), the grid's low corner and cell, (side in cells,
// first word in voxel_data, VOXEL_GRID or VOXEL_OCTREE, object), and the
// normal matrix back to camera-relative space (columns).
struct VoxelObject {
    dvec4 inv0;
    dvec4 inv1;
    dvec4 inv2;
    dvec4 inv3;
    dvec4 lo_cell;
    uvec4 meta;
    vec4 normal0;
    vec4 normal1;
    vec4 normal2;
};

const uint VOXEL_GRID = 0u;
const uint VOXEL_OCTREE = 1u;
const uint OCTREE_FULL = 0xffffffffu;
// Loop steps the octree walk may take (a pop 1, a child's box 4, a sort
// shift or a push 1), charged whole by the cost model; a walk that would
// take more stops and reports VOXEL_TRUNCATED rather than a wrong miss
// going unnoticed.
const uint OCTREE_STEPS = 40000u;
const uint VOXEL_TRUNCATED = 0x80000000u;
const int OCTREE_STACK = 72;

layout(std430, set = 0, binding = VOXEL_BINDING) readonly buffer VoxelObjects {
    VoxelObject voxel_objects[];
};
layout(std430, set = 0, binding = VOXEL_BINDING + 1) readonly buffer VoxelData {
    uint voxel_data[];
};

// `r` in the object's own space (glam's transform_point3 / _vector3 order).
DRay voxel_ray(VoxelObject o, DRay r) {
    precise dvec3 org = o.inv0.xyz * r.origin.x;
    org = o.inv1.xyz * r.origin.y + org;
    org = o.inv2.xyz * r.origin.z + org;
    org = o.inv3.xyz + org;
    precise dvec3 dir = o.inv0.xyz * r.dir.x;
    dir = o.inv1.xyz * r.dir.y + dir;
    dir = o.inv2.xyz * r.dir.z + dir;
    return DRay(org, dir);
}

// The ray's parameter range inside [lo, hi] from 0 to t_max, and the axis
// it enters across (ray::voxel::clip_box).
bool voxel_clip(DRay r, dvec3 lo, dvec3 hi, double t_max, out double t0, out double t1, out int axis) {
    t0 = 0.0LF;
    t1 = t_max;
    axis = 0;
    for (int a = 0; a < 3; ++a) {
        double d = r.dir[a];
        double o = r.origin[a];
        if (d == 0.0LF) {
            if (o < lo[a] || o > hi[a]) {
                return false;
            }
            continue;
        }
        precise double ta = (lo[a] - o) / d;
        precise double tb = (hi[a] - o) / d;
        if (ta > tb) {
            double tmp = ta;
            ta = tb;
            tb = tmp;
        }
        if (ta > t0) {
            t0 = ta;
            axis = a;
        }
        t1 = min(t1, tb);
    }
    return t0 <= t1;
}

// The face entered across `axis`: 2 axis, plus 1 when its normal points
// down the axis (-signum of the direction, as on the host).
uint voxel_face(DRay r, int axis) {
    return uint(2 * axis) + (r.dir[axis] >= 0.0LF ? 1u : 0u);
}

bool voxel_full(uint first, uint i) {
    return ((voxel_data[first + i / 32u] >> (i % 32u)) & 1u) != 0u;
}

// The first full voxel by 3D DDA (ray::voxel::Voxels::first_hit).
bool grid_hit(VoxelObject o, DRay r, double t_max, out double t, out uint face) {
    t = 0.0LF;
    face = 0u;
    dvec3 lo = o.lo_cell.xyz;
    double cell = o.lo_cell.w;
    uint n = o.meta.x;
    precise dvec3 hi = lo + dvec3(cell * double(n));
    double t_enter;
    double t_exit;
    int axis;
    if (!voxel_clip(r, lo, hi, t_max, t_enter, t_exit, axis)) {
        return false;
    }
    precise dvec3 p = r.origin + r.dir * t_enter;
    ivec3 idx;
    ivec3 step = ivec3(0);
    dvec3 t_next = dvec3(RAY_INF);
    dvec3 t_delta = dvec3(RAY_INF);
    for (int a = 0; a < 3; ++a) {
        precise double f = floor((p[a] - lo[a]) / cell);
        idx[a] = int(clamp(f, 0.0LF, double(n - 1u)));
        double d = r.dir[a];
        if (d != 0.0LF) {
            step[a] = d > 0.0LF ? 1 : -1;
            precise double edge = lo[a] + double(idx[a] + (d > 0.0LF ? 1 : 0)) * cell;
            t_next[a] = (edge - r.origin[a]) / d;
            t_delta[a] = cell / abs(d);
        }
    }
    t = t_enter;
    // A ray crosses at most 3 n cells.
    for (uint s = 0u; s <= 3u * n; ++s) {
        uint i = (uint(idx.z) * n + uint(idx.y)) * n + uint(idx.x);
        if (voxel_full(o.meta.y, i)) {
            face = voxel_face(r, axis);
            return true;
        }
        int a = 0;
        if (t_next[1] < t_next[a]) {
            a = 1;
        }
        if (t_next[2] < t_next[a]) {
            a = 2;
        }
        if (t_next[a] > t_exit) {
            return false;
        }
        idx[a] += step[a];
        if (idx[a] < 0 || idx[a] >= int(n)) {
            return false;
        }
        t = t_next[a];
        axis = a;
        precise double next = t_next[a] + t_delta[a];
        t_next[a] = next;
    }
    return false;
}

// The first full leaf, children front to back (ray::voxel::Octree::first_hit,
// its recursion as a stack: children pushed in reverse of their stable
// sort by entry, so the nearest is walked first and whole).
// On a miss `face` is VOXEL_TRUNCATED if the walk ran out of steps.
bool octree_hit(VoxelObject o, DRay r, double t_max, out double t, out uint face) {
    t = 0.0LF;
    face = 0u;
    dvec3 root_lo = o.lo_cell.xyz;
    double root_size = o.lo_cell.w * double(o.meta.x);
    double r0;
    double r1;
    int rax;
    if (!voxel_clip(r, root_lo, root_lo + dvec3(root_size), t_max, r0, r1, rax)) {
        return false;
    }
    uint s_node[OCTREE_STACK];
    dvec3 s_lo[OCTREE_STACK];
    double s_size[OCTREE_STACK];
    double s_t0[OCTREE_STACK];
    double s_t1[OCTREE_STACK];
    int s_axis[OCTREE_STACK];
    int top = 0;
    s_node[0] = 0u;
    s_lo[0] = root_lo;
    s_size[0] = root_size;
    s_t0[0] = r0;
    s_t1[0] = r1;
    s_axis[0] = rax;
    uint base = o.meta.y;
    uint spent = 0u;
    while (top >= 0) {
        if (spent >= OCTREE_STEPS) {
            face = VOXEL_TRUNCATED;
            return false;
        }
        spent += 1u;
        uint node = s_node[top];
        dvec3 lo = s_lo[top];
        double size = s_size[top];
        double t0 = s_t0[top];
        double t1 = s_t1[top];
        int axis = s_axis[top];
        top -= 1;
        uint code = voxel_data[base + node];
        if (code == 0u) {
            continue;
        }
        if (code == OCTREE_FULL) {
            t = t0;
            face = voxel_face(r, axis);
            return true;
        }
        double half_size = size / 2.0LF;
        // The children the ray meets, sorted by entry (insertion: stable).
        double c_a[8];
        double c_b[8];
        int c_ax[8];
        uint c_k[8];
        int count = 0;
        for (uint k = 0u; k < 8u; ++k) {
            spent += 4u;
            precise dvec3 off = dvec3(double(k & 1u), double((k >> 1) & 1u), double((k >> 2) & 1u)) * half_size;
            precise dvec3 clo = lo + off;
            precise dvec3 chi = clo + dvec3(half_size);
            double a;
            double b;
            int ax;
            if (voxel_clip(r, clo, chi, t1, a, b, ax) && b >= t0) {
                double entry = max(a, t0);
                int j = count;
                while (j > 0 && c_a[j - 1] > entry) {
                    spent += 1u;
                    c_a[j] = c_a[j - 1];
                    c_b[j] = c_b[j - 1];
                    c_ax[j] = c_ax[j - 1];
                    c_k[j] = c_k[j - 1];
                    j -= 1;
                }
                c_a[j] = entry;
                c_b[j] = b;
                // Entering at the parent's entry keeps the parent's axis.
                c_ax[j] = entry == t0 ? axis : ax;
                c_k[j] = k;
                count += 1;
            }
        }
        for (int j = count - 1; j >= 0 && top + 1 < OCTREE_STACK; --j) {
            uint k = c_k[j];
            spent += 1u;
            top += 1;
            s_node[top] = code + k;
            precise dvec3 off = dvec3(double(k & 1u), double((k >> 1) & 1u), double((k >> 2) & 1u)) * half_size;
            precise dvec3 clo = lo + off;
            s_lo[top] = clo;
            s_size[top] = half_size;
            s_t0[top] = c_a[j];
            s_t1[top] = c_b[j];
            s_axis[top] = c_ax[j];
        }
    }
    return false;
}

bool voxel_hit(VoxelObject o, DRay r, double t_max, out double t, out uint face) {
    DRay local = voxel_ray(o, r);
    if (o.meta.z == VOXEL_OCTREE) {
        return octree_hit(o, local, t_max, t, face);
    }
    return grid_hit(o, local, t_max, t, face);
}

// The camera-relative unit normal of face code `face`.
vec3 voxel_normal(VoxelObject o, uint face) {
    vec3 n = vec3(0.0);
    n[face / 2u] = (face & 1u) == 0u ? 1.0 : -1.0;
    vec3 m = mat3(o.normal0.xyz, o.normal1.xyz, o.normal2.xyz) * n;
    return length(m) > 0.0 ? normalize(m) : n;
}
