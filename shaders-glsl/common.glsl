// Everything the mesh passes (forward, G-buffer) declare: the frame set and the material set;
// their vertex shader reads each draw's transforms from the instance set (instance.glsl).
#ifndef COAL_COMMON_GLSL
#define COAL_COMMON_GLSL

#include "frame.glsl"
#include "material.glsl"

// The flat varying forward.vert passes from the draw's instance record: 1 when it receives
// shadows. Location 15 is the last one every device has (16 guaranteed), so the surface
// attributes can grow from 0 without renumbering it.
#define COAL_RECEIVES_SHADOWS_LOCATION 15

#endif
