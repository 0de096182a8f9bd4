#version 450
#extension GL_GOOGLE_include_directive : require
// 76 floats live across a loop (see live_values.inc): one rung of the occupancy ladder (VGPR limiter).
#define PER 19
#include "live_values.inc"
