// One vertex of the 3D triangle soup both raster paths read (the Rust twin
// is `GpuVertex` in src/raster/mesh.rs, 64 bytes). Triangle t is vertices
// 3t, 3t + 1, 3t + 2, already clipped, culled and mapped by the geometry
// stage on the host.
struct MeshVertex {
    // x, y: framebuffer position in fixed point (1/FIXED_ONE pixel, exact in
    // f32); z: depth in [0, 1]; w: 1 / w_clip for perspective-correct
    // interpolation.
    vec4 pos;
    // xyz: world position (flat shading: the face's centroid); w: material.
    vec4 world;
    // xyz: shading normal in world space (flat: the face normal); w: the
    // texture coordinate u (0 unless the material has a texture).
    vec4 normal;
    // xyz: unit geometric face normal, the fallback where an interpolated
    // normal vanishes; w: the texture coordinate v.
    vec4 face;
};
