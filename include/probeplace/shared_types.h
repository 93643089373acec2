/* Structs that cross into the kernels, declared once for C++ and OpenCL C.
 * Only 4-byte scalars (no float3: it is 16 bytes in OpenCL C), so host and
 * device agree on the layout; the host checks it with static_asserts. */
#ifndef PROBEPLACE_SHARED_TYPES_H
#define PROBEPLACE_SHARED_TYPES_H

#ifdef __OPENCL_C_VERSION__
typedef uint pp_uint;
#else
#include <cstdint>
typedef std::uint32_t pp_uint;
#endif

/* Features of one probe image (DESIGN.md §3). Bin and coefficient counts are
 * compile-time (-D LUM_BINS, HUE_BINS, FFT_ORDER); these are the run-time rest. */
typedef struct PpFeatureParams {
    int width;            /* W, pixels per row */
    int height;           /* H, rows */
    int paddedWidth;      /* W rounded up to the kernel's vector width: the column tables' stride */
    pp_uint probeCount;   /* probes in this batch */
    float lumMinLog2;     /* lower end of the luminance histogram, stops */
    float lumInvBinWidth; /* LUM_BINS / (max - min) */
    float hueBinsPerUnit; /* HUE_BINS / 6: hue is computed in sextants [0, 6) */
    pp_uint imageStride;  /* floats from one probe's image to the next: 3 * W * H */
} PpFeatureParams;

/* The grid the particles move in: x fastest, then y, then z. */
typedef struct PpGridParams {
    int nx, ny, nz;
    pp_uint pointCount;
} PpGridParams;

/* RK2 advection (DESIGN.md §5). Positions are in grid cells. */
typedef struct PpAdvectParams {
    float step;              /* h, cells per step */
    float trapDistance;      /* 2h: moved less than this over the trap window -> trapped */
    float stagnationEpsilon; /* |interpolated g| below this (relative to the corner weights) -> stagnated */
    int maxSteps;            /* step cap; reaching it is "unterminated" */
    pp_uint particleCount;
} PpAdvectParams;

/* Termination reasons, as stored in the reason output. */
#define PP_STAGNATED 0
#define PP_TRAPPED 1
#define PP_BLOCKED 2
#define PP_UNTERMINATED 3

/* Particles compare their position with the one this many steps back. */
#define PP_TRAP_WINDOW 16

/* The features kernel handles this many pixels of a row at once (float8). */
#define PP_FEATURE_VECTOR_WIDTH 8

#endif
