cmake_minimum_required(VERSION 3.25)
project(cellframe VERSION 0.1.0 DESCRIPTION "PS3 RSX / SPU rendering-architecture simulator" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(cmake/CellframeOptions.cmake)

# Dependencies: Debian packages only, through their CMake configs.
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(GTest CONFIG REQUIRED)
find_package(benchmark CONFIG REQUIRED)
find_path(STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)

enable_testing()

# The module graph (docs/ARCHITECTURE.md). Each module links only what it may use,
# so an include across a forbidden edge fails to compile.
add_subdirectory(common)    # <- nothing
add_subdirectory(cmdbuf)    # <- common
add_subdirectory(jobs)      # <- common
add_subdirectory(allocator) # <- common, cmdbuf
add_subdirectory(gpu_emu)   # <- common, cmdbuf
add_subdirectory(display)   # <- common, cmdbuf, allocator, jobs, gpu_emu
add_subdirectory(renderer)  # <- common, cmdbuf, allocator, jobs, gpu_emu, display
add_subdirectory(app)       # <- everything
add_subdirectory(examples)
add_subdirectory(bench)
add_subdirectory(tests)
