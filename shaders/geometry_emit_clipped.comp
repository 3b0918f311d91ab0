// GPU geometry stage, pass 7: the emit pass of the triangles that cross a
// clip plane (an indirect dispatch); see include/geometry_emit_main.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_CLIPPER 1
#include "geometry_emit_main.glsl"
