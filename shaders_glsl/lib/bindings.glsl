// The binding convention: descriptor sets grouped by how often they change. The reflection tool
// rejects any other set, so a shader edit never renumbers anything by hand.
#ifndef VKRT_BINDINGS_GLSL
#define VKRT_BINDINGS_GLSL

#define SET_FRAME 0 // frame constants, TLAS, scene geometry and materials
#define SET_VIEW  1 // camera and view-sized images
#define SET_PASS  2 // the pass's own images and buffers

#endif
