# Benchmarks (Google Benchmark and the `cellframe bench` harness) arrive with the modules they
# measure; figures are recorded in docs/PERF.md.

# The emulated RSX's command processor (docs/PERF.md "RSX command processor").
add_executable(cellframe_rsx_bench rsx_fifo_bench.cpp)
target_link_libraries(cellframe_rsx_bench PRIVATE cellframe::gpu_emu benchmark::benchmark cellframe_warnings)

# `cellframe bench raster`: the rasterizer on llvmpipe's workloads (docs/PERF.md "Rasterizer").
add_library(cellframe_bench_raster STATIC raster_bench.cpp raster_peer.cpp)
target_include_directories(cellframe_bench_raster PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cellframe_bench_raster PUBLIC cellframe::gpu_emu cellframe::common PRIVATE glm::glm nlohmann_json::nlohmann_json cellframe_warnings)

# `bench raster --peer llvmpipe`: the same cases drawn by Mesa's llvmpipe through EGL surfaceless
# (desktop GL via glvnd's libOpenGL + libEGL). Without them the peer is compiled out and
# `--peer llvmpipe` says so.
option(CELLFRAME_GL_PEER "Build the llvmpipe peer of `bench raster` (needs EGL and OpenGL)" ON)
set(CELLFRAME_HAVE_GL_PEER OFF)
if(CELLFRAME_GL_PEER)
  set(OpenGL_GL_PREFERENCE GLVND)
  find_package(OpenGL COMPONENTS OpenGL EGL)
  include(CheckIncludeFileCXX)
  check_include_file_cxx(GL/glcorearb.h CELLFRAME_HAVE_GLCOREARB_H)
  if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND AND CELLFRAME_HAVE_GLCOREARB_H)
    set(CELLFRAME_HAVE_GL_PEER ON)
  endif()
endif()
if(CELLFRAME_HAVE_GL_PEER)
  message(STATUS "bench raster: llvmpipe peer built (EGL ${OPENGL_egl_LIBRARY}, GL ${OPENGL_opengl_LIBRARY})")
  target_sources(cellframe_bench_raster PRIVATE raster_peer_gl.cpp)
  target_compile_definitions(cellframe_bench_raster PRIVATE CELLFRAME_HAVE_GL_PEER=1)
  target_link_libraries(cellframe_bench_raster PRIVATE OpenGL::OpenGL OpenGL::EGL)
else()
  message(STATUS "bench raster: llvmpipe peer not built (EGL/OpenGL not found or CELLFRAME_GL_PEER=OFF)")
endif()
set(CELLFRAME_HAVE_GL_PEER ${CELLFRAME_HAVE_GL_PEER} PARENT_SCOPE)

# `cellframe bench jobs`: the SPU pool against oneTBB on the same workloads (docs/PERF.md "jobs").
# oneTBB is linked here only, never by the modules.
add_library(cellframe_bench_jobs STATIC jobs_bench.cpp)
target_include_directories(cellframe_bench_jobs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cellframe_bench_jobs PUBLIC cellframe::common
                      PRIVATE cellframe::jobs TBB::tbb nlohmann_json::nlohmann_json cellframe_warnings)

# `cellframe bench alloc`: the allocator's strategies on the display runner's synthetic workload
# (docs/PERF.md "Allocator").
add_library(cellframe_bench_alloc STATIC alloc_bench.cpp)
target_include_directories(cellframe_bench_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(cellframe_bench_alloc PRIVATE CELLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(cellframe_bench_alloc PUBLIC cellframe::common
                      PRIVATE cellframe::display cellframe::allocator nlohmann_json::nlohmann_json cellframe_warnings)

# `cellframe bench frame`: the built-in level through the whole frame (docs/PERF.md "Frame").
add_library(cellframe_bench_frame STATIC frame_bench.cpp)
target_include_directories(cellframe_bench_frame PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cellframe_bench_frame PUBLIC cellframe::common
                      PRIVATE cellframe::renderer nlohmann_json::nlohmann_json cellframe_warnings)
