// GPU geometry stage, pass 6: the emit pass of the triangles inside every
// clip plane (an indirect dispatch); see include/geometry_emit_main.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_CLIPPER 0
#include "geometry_emit_main.glsl"
