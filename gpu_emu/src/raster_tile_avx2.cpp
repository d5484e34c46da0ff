// The tile rasterizer built for AVX2 (raster_tile.cpp with CF_RASTER_ISA = avx2: its code after the
// headers is compiled for AVX2; rasterizer.cpp calls it only on a CPU that has AVX2).
#define CF_RASTER_ISA avx2
#include "raster_tile.cpp"
