# Unit and integration tests, registered with ctest. Labels:
#   concurrency  tests of thread-safe code; .ci/run runs them again under ThreadSanitizer
#   memory       tests of parsing/bounds code; .ci/run runs them again under AddressSanitizer
include(GoogleTest)

function(cellframe_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main cellframe_warnings)
  target_compile_definitions(${name} PRIVATE CELLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Tests are found in the sources at configure time, so their labels (a list) can be set here;
  # gtest_discover_tests cannot carry a list-valued property. TEST_P suites are not supported.
  gtest_add_tests(TARGET ${name} SOURCES ${T_SOURCES} TEST_LIST found)
  set_tests_properties(${found} PROPERTIES LABELS "${T_LABELS}")
endfunction()

cellframe_test(common_test
  SOURCES common/check_test.cpp common/error_test.cpp common/trace_test.cpp
  DEPS cellframe::common nlohmann_json::nlohmann_json
  LABELS "common;concurrency")

cellframe_test(cmdbuf_table_test
  SOURCES cmdbuf/table_test.cpp cmdbuf/bits_test.cpp
  DEPS cellframe::cmdbuf
  LABELS "cmdbuf")

cellframe_test(cmdbuf_codec_test
  SOURCES cmdbuf/writer_test.cpp cmdbuf/decoder_test.cpp cmdbuf/disasm_test.cpp cmdbuf/gcm_test.cpp
  DEPS cellframe::cmdbuf
  LABELS "cmdbuf;memory")

cellframe_test(gpu_emu_test
  SOURCES gpu_emu/memory_test.cpp gpu_emu/fifo_test.cpp gpu_emu/sync_test.cpp gpu_emu/hand_over_test.cpp
  DEPS cellframe::gpu_emu
  LABELS "gpu_emu;concurrency")

# PNG support for golden images: stb's implementation is Debian's libstb.
find_library(STB_LIBRARY stb REQUIRED)
add_library(cellframe_test_support STATIC support/png.cpp)
target_include_directories(cellframe_test_support PUBLIC ${STB_INCLUDE_DIR})
target_compile_definitions(cellframe_test_support PRIVATE CELLFRAME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(cellframe_test_support PUBLIC ${STB_LIBRARY})

cellframe_test(gpu_emu_raster_test
  SOURCES gpu_emu/raster_test.cpp
  DEPS cellframe::gpu_emu cellframe_test_support
  LABELS "gpu_emu;concurrency;memory")

cellframe_test(gpu_emu_random_test
  SOURCES gpu_emu/random_stream_test.cpp
  DEPS cellframe::gpu_emu
  LABELS "gpu_emu;memory")

cellframe_test(gpu_emu_texture_test
  SOURCES gpu_emu/texture_test.cpp gpu_emu/blit_test.cpp
  DEPS cellframe::gpu_emu
  LABELS "gpu_emu;memory")
target_include_directories(gpu_emu_texture_test PRIVATE ${PROJECT_SOURCE_DIR}/gpu_emu/src)

# The counter list (gpu_emu/counters.inc): every struct's add and diff cover its counters.
cellframe_test(gpu_emu_counters_test
  SOURCES gpu_emu/counters_test.cpp
  DEPS cellframe::gpu_emu
  LABELS "gpu_emu")
target_include_directories(gpu_emu_counters_test PRIVATE ${PROJECT_SOURCE_DIR}/gpu_emu/src)

cellframe_test(jobs_test
  SOURCES jobs/pool_test.cpp jobs/counter_test.cpp jobs/chain_test.cpp jobs/local_store_test.cpp jobs/trace_test.cpp
          jobs/watchdog.cpp
  DEPS cellframe::jobs nlohmann_json::nlohmann_json
  LABELS "jobs;concurrency")

cellframe_test(jobs_stress_test
  SOURCES jobs/stress_test.cpp jobs/watchdog.cpp
  DEPS cellframe::jobs
  LABELS "jobs;concurrency")

cellframe_test(app_test
  SOURCES app/disasm_command_test.cpp app/replay_command_test.cpp
  DEPS cellframe::app
  LABELS "app;memory")

# The installed binary, driven as a user would: exit codes and messages of DESIGN.md's contract.
function(cellframe_cli_test name)
  cmake_parse_arguments(C "" "EXIT;MATCH" "ARGS" ${ARGN})
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> "-DARGS=${C_ARGS}" -DEXIT=${C_EXIT}
                   "-DMATCH=${C_MATCH}" -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/app/run_cli.cmake)
  set_tests_properties(cli.${name} PROPERTIES LABELS "app;cli")
endfunction()

file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.bin "")
# 0x01010101: a new JUMP to 0x01010100, outside the replay's mapped MiB (CMake strings hold no NUL).
string(ASCII 1 one)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_jump.bin "${one}${one}${one}${one}")
cellframe_cli_test(version ARGS --version EXIT 0 MATCH "cellframe [0-9]+\\.[0-9]+\\.[0-9]+")
cellframe_cli_test(help ARGS --help EXIT 0 MATCH "disasm")
cellframe_cli_test(no_subcommand ARGS "" EXIT 2 MATCH "subcommand")
cellframe_cli_test(unknown_subcommand ARGS frobnicate EXIT 2 MATCH "frobnicate")
cellframe_cli_test(disasm_missing_file ARGS "disasm;--raw;does-not-exist.bin" EXIT 3 MATCH "does-not-exist.bin: cannot read file: No such file")
cellframe_cli_test(disasm_empty_file ARGS "disasm;--raw;empty.bin" EXIT 3 MATCH "empty.bin: not a raw RSX word file: file is empty")
cellframe_cli_test(disasm_directory ARGS "disasm;--raw;." EXIT 3 MATCH "it is a directory")
cellframe_cli_test(disasm_needs_raw ARGS "disasm;empty.bin" EXIT 2 MATCH "--raw")
cellframe_cli_test(replay_example ARGS "replay;--raw;--json;${PROJECT_BINARY_DIR}/examples/light_volume.rsx" EXIT 0
                   MATCH "\"fault\": null")
cellframe_cli_test(replay_fault ARGS "replay;--raw;bad_jump.bin" EXIT 4
                   MATCH "RSX fault \\(bad_jump_target\\) at get=0x0, word 0x01010101")
cellframe_cli_test(replay_fault_json ARGS "replay;--raw;--json;bad_jump.bin" EXIT 4 MATCH "\"kind\": \"bad_jump_target\"")
cellframe_cli_test(replay_empty ARGS "replay;--raw;empty.bin" EXIT 3 MATCH "file is empty")
cellframe_cli_test(replay_bad_watchdog ARGS "replay;--raw;--watchdog-ms;0;empty.bin" EXIT 2 MATCH "watchdog")
cellframe_cli_test(bench_raster_quick ARGS "bench;raster;--json;--reps;1;--threads;2;--case;sun" EXIT 0
                   MATCH "\"ms_median\":[0-9.]+.*\"name\":\"sun\"")
cellframe_cli_test(bench_raster_unknown_case ARGS "bench;raster;--case;nope" EXIT 2 MATCH "unknown case")
cellframe_cli_test(bench_raster_unknown_peer ARGS "bench;raster;--peer;swiftshader;--case;sun" EXIT 2 MATCH "--peer")
# `bench raster --peer llvmpipe`: llvmpipe draws the same work in the same invocation (the sample
# counts agree). Registered whether or not the peer was built: without EGL/GL it fails, saying so.
add_test(NAME cli.bench_raster_peer_same_work
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> "-DCASES=sun;gbuffer-240k-f2b;lights-100"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/app/bench_raster_peer.cmake)
set_tests_properties(cli.bench_raster_peer_same_work PROPERTIES LABELS "app;cli;bench" TIMEOUT 600)
cellframe_cli_test(disasm_example ARGS "disasm;--raw;${PROJECT_BINARY_DIR}/examples/light_volume.rsx" EXIT 0
                   MATCH "NV4097_SET_RENDER_ENABLE conditional report=0x")

# `cellframe bench jobs`: the quick run's JSON carries the benchmark's keys (not under the
# sanitizers: it measures), and bad options are usage errors.
add_test(NAME cli.bench_jobs_json
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -P ${CMAKE_CURRENT_SOURCE_DIR}/jobs/bench_json_smoke.cmake)
set_tests_properties(cli.bench_jobs_json PROPERTIES LABELS "app;cli;bench" TIMEOUT 120)
cellframe_cli_test(bench_needs_case ARGS "bench" EXIT 2 MATCH "subcommand")
cellframe_cli_test(bench_jobs_bad_spus ARGS "bench;jobs;--spus;0,7" EXIT 2 MATCH "--spus: bad SPU count: 0 is outside 1..6")
cellframe_cli_test(bench_jobs_bad_case ARGS "bench;jobs;--case;lifo" EXIT 2 MATCH "unknown case: 'lifo'")
cellframe_cli_test(bench_jobs_bad_csv ARGS "bench;jobs;--quick;--csv;no-such-dir/out.csv" EXIT 3 MATCH "cannot write CSV")

# The allocator: strategies and checker on their own, then the whole protocol with SPU jobs and
# the emulated RSX (determinism, reuse under pressure, the three injections caught). Brief runs,
# so the ThreadSanitizer pass stays short.
cellframe_test(allocator_test
  SOURCES allocator/allocator_test.cpp
  DEPS cellframe::allocator
  LABELS "allocator;concurrency;memory")
cellframe_test(allocator_frame_test
  SOURCES allocator/frame_test.cpp support/injected_race_suppressions.cpp
  DEPS cellframe::app cellframe::display
  LABELS "allocator;concurrency")
cellframe_cli_test(stress_none ARGS "stress;--seconds;0.5;--blocks;8;--json" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(stress_early_free ARGS "stress;--seconds;0.5;--blocks;8;--inject;early-free" EXIT 5 MATCH "violations")
cellframe_cli_test(stress_skip_fence ARGS "stress;--seconds;0.5;--blocks;8;--inject;skip-fence" EXIT 5 MATCH "violations")
cellframe_cli_test(stress_reuse_unfenced ARGS "stress;--seconds;0.5;--blocks;8;--inject;reuse-unfenced" EXIT 5 MATCH "violations")
cellframe_cli_test(stress_bad_inject ARGS "stress;--inject;sometimes" EXIT 2 MATCH "unknown injection 'sometimes'")
cellframe_cli_test(stress_bad_spus ARGS "stress;--spus;0" EXIT 2 MATCH "--spus")
cellframe_cli_test(stress_two_small_blocks ARGS "stress;--seconds;1;--blocks;2;--block-size;512;--json" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(stress_ring ARGS "stress;--seconds;0.5;--allocator;ring;--json" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(stress_bad_workload ARGS "stress;--workload;game" EXIT 2 MATCH "unknown workload 'game'")
cellframe_cli_test(stress_frame ARGS "stress;--workload;frame;--seconds;1;--size;96x64;--detail;0.1;--json" EXIT 0 MATCH "\"differing_frames\": 0")
cellframe_cli_test(stress_frame_early_free ARGS "stress;--workload;frame;--seconds;1;--size;96x64;--detail;0.1;--blocks;8;--block-size;4096;--inject;early-free" EXIT 5 MATCH "violation")
cellframe_cli_test(stress_frame_skip_fence ARGS "stress;--workload;frame;--seconds;1;--size;96x64;--detail;0.1;--blocks;8;--block-size;4096;--inject;skip-fence" EXIT 5 MATCH "violation")
cellframe_cli_test(stress_frame_reuse_unfenced ARGS "stress;--workload;frame;--seconds;1;--size;96x64;--detail;0.1;--blocks;8;--block-size;4096;--inject;reuse-unfenced" EXIT 5 MATCH "violation")

# `cellframe bench alloc`: the quick run's JSON carries the benchmark's keys (not under the
# sanitizers: it measures), and bad options are usage errors naming the option.
add_test(NAME cli.bench_alloc_json
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -P ${CMAKE_CURRENT_SOURCE_DIR}/allocator/bench_alloc_smoke.cmake)
set_tests_properties(cli.bench_alloc_json PROPERTIES LABELS "app;cli;bench" TIMEOUT 60)
cellframe_cli_test(bench_alloc_bad_spus ARGS "bench;alloc;--spus;7" EXIT 2 MATCH "--spus: bad SPU count: 7 is outside 1..6")
cellframe_cli_test(bench_alloc_bad_strategy ARGS "bench;alloc;--strategy;heap" EXIT 2 MATCH "--strategy: unknown strategy: 'heap'")
cellframe_cli_test(bench_alloc_bad_block_size ARGS "bench;alloc;--block-size;100" EXIT 2 MATCH "--block-size: bad block size")
cellframe_cli_test(bench_alloc_bad_gpu ARGS "bench;alloc;--gpu;slow" EXIT 2 MATCH "--gpu: unknown GPU mode")

cellframe_test(renderer_frame_test
  SOURCES renderer/frame_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer;concurrency;memory")
target_include_directories(renderer_frame_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Film grain on the RSX and on the SPUs (the RSX <-> SPU handoff): the same bits for any SPU count
# and allocator, the runner's handoff jobs under one SPU, a stuck or failed handshake as an error.
cellframe_test(renderer_spu_post_test
  SOURCES renderer/spu_post_test.cpp
  DEPS cellframe::renderer cellframe_test_support
  LABELS "renderer;concurrency")
target_include_directories(renderer_spu_post_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The product's own frame with the reuse checker on (docs/ALLOCATOR.md): every allocator checked,
# every injection caught, no deadlock with two blocks or lists longer than the pool.
cellframe_test(renderer_display_safety_test
  SOURCES renderer/display_safety_test.cpp support/injected_race_suppressions.cpp
  DEPS cellframe::renderer
  LABELS "renderer;concurrency")
target_include_directories(renderer_display_safety_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# `cellframe render`: the built-in level (reduced size) is bit-identical for 1 and 6 SPUs and
# across runs, writes every output; bad input and options are clear errors with the contract's
# exit codes.
add_test(NAME cli.render_bit_identical_for_any_spu_count
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> "-DARGS=--size;320x180;--detail;0.25"
                 -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_determinism.cmake)
set_tests_properties(cli.render_bit_identical_for_any_spu_count PROPERTIES LABELS "app;cli;renderer" TIMEOUT 600)
# Over three frames of a moving camera: the exposure's persistent adaptation surface carries each
# frame's luminance to the next, and the last frame is still bit-identical for 1 and 6 SPUs.
add_test(NAME cli.render_bit_identical_over_frames
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe>
                 "-DARGS=--size;160x96;--detail;0.25;--frames;3;--camera-move;0,0,-2;--adaptation-rate;20"
                 -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/over_frames -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_determinism.cmake)
set_tests_properties(cli.render_bit_identical_over_frames PROPERTIES LABELS "app;cli;renderer" TIMEOUT 600)
add_test(NAME cli.render_5000_objects_with_the_default_blocks
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -DSRC=${PROJECT_SOURCE_DIR} -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_many_objects.cmake)
set_tests_properties(cli.render_5000_objects_with_the_default_blocks PROPERTIES LABELS "app;cli;renderer" TIMEOUT 300)
# `render --graph`: the pass graph as a dot file Graphviz accepts.
find_program(DOT_EXECUTABLE dot)
add_test(NAME cli.render_graph_dot
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -DDOT=${DOT_EXECUTABLE} -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_graph_dot.cmake)
set_tests_properties(cli.render_graph_dot PROPERTIES LABELS "app;cli;renderer" TIMEOUT 300)
add_test(NAME cli.render_camera_move
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_camera_move.cmake)
set_tests_properties(cli.render_camera_move PROPERTIES LABELS "app;cli;renderer" TIMEOUT 600)
# --no-transparent: the street's glass left out, said so in the stats.
cellframe_cli_test(render_no_transparent ARGS "render;--detail;0.1;--size;96x64;--no-transparent;--json;--quiet;--out;render_no_transparent"
                   EXIT 0 MATCH "\"transparent\": {[^}]*\"enabled\": false,[^}]*\"objects\": 0")
cellframe_cli_test(render_bad_camera_move ARGS "render;--camera-move;1,2;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--camera-move")
# A glTF directional light is the sun, with its cascades' shadows.
add_test(NAME cli.render_gltf_directional_light_casts_sun_shadows
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cellframe> -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/app/render_gltf_sun.cmake)
set_tests_properties(cli.render_gltf_directional_light_casts_sun_shadows PROPERTIES LABELS "app;cli;renderer" TIMEOUT 600)
cellframe_cli_test(render_gltf_box ARGS "render;--scene;/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf;--size;128x96;--out;render_box;--quiet" EXIT 0 MATCH "wrote render_box/frame.png")
cellframe_cli_test(render_bad_gltf ARGS "render;--scene;/usr/share/assimp/models/glTF2/IndexOutOfRange/IndexOutOfRange.gltf;--out;render_bad" EXIT 3 MATCH "IndexOutOfRange.gltf")
cellframe_cli_test(render_missing_scene ARGS "render;--scene;no-such-file.glb;--out;render_bad" EXIT 3 MATCH "no-such-file.glb")
cellframe_cli_test(render_not_a_scene ARGS "render;--scene;scene.obj;--out;render_bad" EXIT 3 MATCH "not a .gltf or .glb")
cellframe_cli_test(render_bad_msaa ARGS "render;--msaa;3;--detail;0.1;--out;render_bad" EXIT 2 MATCH "MSAA")
cellframe_cli_test(render_bad_size ARGS "render;--size;12;--out;render_bad" EXIT 2 MATCH "WIDTHxHEIGHT")
cellframe_cli_test(render_bad_camera ARGS "render;--camera;nope;--detail;0.1;--out;render_bad" EXIT 2 MATCH "nope")
cellframe_cli_test(render_bad_aperture ARGS "render;--aperture;100;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--aperture")
cellframe_cli_test(render_bad_bloom_threshold ARGS "render;--bloom-threshold;-1;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--bloom-threshold")
cellframe_cli_test(render_bad_motion_blur_scale ARGS "render;--motion-blur-scale;9;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--motion-blur-scale")
cellframe_cli_test(render_bad_allocator ARGS "render;--allocator;heap;--out;render_bad" EXIT 2 MATCH "heap")
cellframe_cli_test(render_check_reuse ARGS "render;--size;96x64;--detail;0.1;--check-reuse;--json;--quiet;--out;render_check" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(render_check_reuse_ring ARGS "render;--size;96x64;--detail;0.1;--allocator;ring;--check-reuse;--json;--quiet;--out;render_check_ring" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(render_check_reuse_double ARGS "render;--size;96x64;--detail;0.1;--allocator;double;--check-reuse;--json;--quiet;--out;render_check_double" EXIT 0 MATCH "\"violations\": 0")
cellframe_cli_test(render_inject_early_free ARGS "render;--size;96x64;--detail;0.1;--blocks;8;--inject;early-free;--quiet;--out;render_inject_early_free" EXIT 5 MATCH "violation")
cellframe_cli_test(render_inject_skip_fence ARGS "render;--size;96x64;--detail;0.1;--blocks;8;--inject;skip-fence;--quiet;--out;render_inject_skip_fence" EXIT 5 MATCH "violation")
cellframe_cli_test(render_inject_reuse_unfenced ARGS "render;--size;96x64;--detail;0.1;--blocks;8;--inject;reuse-unfenced;--quiet;--out;render_inject_reuse_unfenced" EXIT 5 MATCH "violation")
cellframe_cli_test(render_inject_needs_blocks ARGS "render;--allocator;ring;--inject;early-free;--detail;0.1;--out;render_bad" EXIT 2 MATCH "fenced blocks")
cellframe_cli_test(render_lightning_needs_a_sequence ARGS "render;--scene;/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf;--lightning;--out;render_bad" EXIT 2 MATCH "no flash sequence")
cellframe_cli_test(render_bad_sun_cascades ARGS "render;--sun-cascades;5;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--sun-cascades")
cellframe_cli_test(render_bad_sun_msaa ARGS "render;--sun-msaa;half;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--sun-msaa")
cellframe_cli_test(render_bad_sun_distance ARGS "render;--sun-distance;-3;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--sun-distance")
cellframe_cli_test(render_particles_half_res ARGS "render;--size;96x64;--detail;0.1;--particles-half-res;--json;--quiet;--out;render_particles_half" EXIT 0 MATCH "\"particles composite\"")
cellframe_cli_test(render_no_particles_no_coronas ARGS "render;--size;96x64;--detail;0.1;--no-particles;--no-coronas;--json;--quiet;--out;render_no_forward" EXIT 0 MATCH "\"vertex_bytes\": 0")
cellframe_cli_test(render_bad_grain_on ARGS "render;--grain-on;gpu;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--grain-on: bad grain unit: 'gpu' is not rsx or spu")
cellframe_cli_test(render_bad_grain_strength ARGS "render;--grain-strength;2;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--grain-strength")
cellframe_cli_test(render_grain_on_spus_one_spu ARGS "render;--size;96x64;--detail;0.1;--spus;1;--grain-on;spu;--json;--quiet;--out;render_grain_spu" EXIT 0 MATCH "\"tiles\": 2")
cellframe_cli_test(render_bad_blocks ARGS "render;--blocks;1;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--blocks")
cellframe_cli_test(bench_frame_quick ARGS "bench;frame;--quick;--json" EXIT 0 MATCH "\"passes\"")

# glTF load/export and image output: they parse untrusted files, so .ci/run repeats them under
# AddressSanitizer+UBSan ("memory"). The bad files come from Debian's assimp-testmodels.
cellframe_test(renderer_gltf_test
  SOURCES renderer/gltf_test.cpp
  DEPS cellframe::renderer ${STB_LIBRARY}
  LABELS "renderer;memory")
target_include_directories(renderer_gltf_test PRIVATE ${STB_INCLUDE_DIR} ${PROJECT_SOURCE_DIR}/renderer/src)
cellframe_test(renderer_image_io_test
  SOURCES renderer/image_io_test.cpp
  DEPS cellframe::renderer OpenEXR::OpenEXR ${STB_LIBRARY}
  LABELS "renderer;memory")
target_include_directories(renderer_image_io_test PRIVATE ${STB_INCLUDE_DIR})

# The built-in street and the bake (docs/STREET.md): determinism, budgets, known shadows and sky.
cellframe_test(renderer_street_test
  SOURCES renderer/street_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer")
cellframe_test(renderer_bake_test
  SOURCES renderer/bake_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer;concurrency")
cellframe_cli_test(render_gltf_engine_own_camera ARGS "render;--scene;/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb;--size;160x120;--out;render_engine;--quiet" EXIT 0 MATCH "camera camera0")
# The frame graph (renderer/src/frame_graph.h): placement, culling, read-before-write errors.
cellframe_test(renderer_frame_graph_test
  SOURCES renderer/frame_graph_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer;memory")
target_include_directories(renderer_frame_graph_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
# The per-pass counters (gpu_emu/counters.inc): the observer's sums and the stats JSON's keys.
cellframe_test(renderer_stats_json_test
  SOURCES renderer/stats_json_test.cpp
  DEPS cellframe::renderer nlohmann_json::nlohmann_json
  LABELS "renderer")
target_include_directories(renderer_stats_json_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)

# The sun's cascades (renderer/src/sun_cascades.h): the split, the fit, the stable fit's promises.
cellframe_test(renderer_sun_cascades_test
  SOURCES renderer/sun_cascades_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer")
target_include_directories(renderer_sun_cascades_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src)
cellframe_test(renderer_sun_test
  SOURCES renderer/sun_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer")
target_include_directories(renderer_sun_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src ${CMAKE_CURRENT_SOURCE_DIR})
# The forward pass's particles and coronas: determinism, where they change the image, the coronas'
# conditional rendering and fade, golden images.
cellframe_test(renderer_particles_test
  SOURCES renderer/particles_test.cpp
  DEPS cellframe::renderer cellframe_test_support
  LABELS "renderer")
target_include_directories(renderer_particles_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src ${CMAKE_CURRENT_SOURCE_DIR})
# The frame's state across frames: camera motion in RT2, per-frame probe light of dynamic objects.
cellframe_test(renderer_frame_history_test
  SOURCES renderer/frame_history_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer")
target_include_directories(renderer_frame_history_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The HDR post chain (docs/RENDERER.md "Post chain"): golden images, what each switch changes.
cellframe_test(renderer_post_fx_test
  SOURCES renderer/post_fx_test.cpp
  DEPS cellframe::renderer cellframe_test_support
  LABELS "renderer")
target_include_directories(renderer_post_fx_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

cellframe_test(renderer_lights_test
  SOURCES renderer/lights_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer;memory")
target_include_directories(renderer_lights_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The post chain after the HDR effects: exposure and adaptation, tone map, grading, vignette.
cellframe_test(renderer_exposure_test
  SOURCES renderer/exposure_test.cpp
  DEPS cellframe::renderer cellframe_test_support
  LABELS "renderer")
target_include_directories(renderer_exposure_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The .cube parser: untrusted input, so under AddressSanitizer too.
cellframe_test(renderer_color_lut_test
  SOURCES renderer/color_lut_test.cpp
  DEPS cellframe::renderer
  LABELS "renderer;memory")
target_include_directories(renderer_color_lut_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
cellframe_cli_test(render_lut_is_a_directory ARGS "render;--lut;.;--size;64x48;--detail;0.1;--out;render_bad" EXIT 3 MATCH "not a regular file")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/short.cube "TITLE \"short\"\nLUT_3D_SIZE 2\n0 0 0\n1 0 0\n")
cellframe_cli_test(render_bad_lut ARGS "render;--lut;short.cube;--size;64x48;--detail;0.1;--out;render_bad" EXIT 3
                   MATCH "short.cube:4: bad .cube LUT: 2 data lines where LUT_3D_SIZE 2 needs 8")
cellframe_cli_test(render_missing_lut ARGS "render;--lut;no-such.cube;--size;64x48;--detail;0.1;--out;render_bad" EXIT 3 MATCH "no-such.cube")
cellframe_cli_test(render_bad_white_point ARGS "render;--white-point;0;--size;64x48;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--white-point")
cellframe_cli_test(render_bad_exposure_key ARGS "render;--exposure-key;-1;--size;64x48;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--exposure-key")
cellframe_cli_test(render_bad_adaptation ARGS "render;--adaptation-rate;nan;--size;64x48;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--adaptation-rate")
cellframe_cli_test(render_bad_vignette ARGS "render;--vignette-strength;1.5;--size;64x48;--detail;0.1;--out;render_bad" EXIT 2 MATCH "--vignette-strength")
# The forward pass's transparent objects: glTF BLEND blended back to front, the switch, the
# uber-lights, determinism over SPUs and allocators, a golden image.
cellframe_test(renderer_forward_test
  SOURCES renderer/forward_test.cpp
  DEPS cellframe::renderer cellframe_test_support
  LABELS "renderer")
target_include_directories(renderer_forward_test PRIVATE ${PROJECT_SOURCE_DIR}/renderer/src ${CMAKE_CURRENT_SOURCE_DIR})
