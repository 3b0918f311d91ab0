// Binned strategy, pass 4 for 2D polygons: see include/bin_fine.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 4
#include "bin_common.glsl"
#include "bin_fine.glsl"
