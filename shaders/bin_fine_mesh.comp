// Binned strategy, pass 4 for 3D triangles (the visibility buffer that
// shade_mesh.comp reads): see include/bin_fine.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_atomic_int64 : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 4
#define FINE_MESH
#include "bin_common.glsl"
#include "bin_fine.glsl"
