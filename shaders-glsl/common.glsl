// Everything the mesh passes (forward, G-buffer) declare: the frame set and the material set
// with the per-draw push constants.
#ifndef COAL_COMMON_GLSL
#define COAL_COMMON_GLSL

#include "frame.glsl"
#include "material.glsl"

#endif
