# renderer: scenes (the built-in level, glTF), the bake, the Killzone 2 frame as display-list jobs,
# the programs the RSX runs, and image output (docs/RENDERER.md).
find_library(STB_LIBRARY stb REQUIRED)
cellframe_module(renderer
  SOURCES src/scene.cpp
          src/street.cpp src/street_buildings.cpp src/street_props.cpp src/street_lights.cpp
          src/street_mesh.cpp src/street_textures.cpp src/tangents.cpp src/bake.cpp
          src/gltf_loader.cpp src/gltf_source.cpp src/gltf_schema.cpp src/gltf_scene.cpp src/gltf_accessors.cpp
          src/gltf_meshes.cpp src/gltf_materials.cpp src/gltf_export.cpp src/image_io.cpp
          src/frame.cpp src/frame_view.cpp src/frame_resources.cpp src/frame_stats.cpp src/frame_images.cpp
          src/frame_graph.cpp
          src/frame_passes.cpp src/frame_post.cpp src/sun_cascades.cpp
          src/passes/commands.cpp src/passes/setup.cpp src/passes/geometry.cpp src/passes/sky.cpp
          src/passes/lights.cpp src/passes/shadow_maps.cpp src/passes/sun.cpp src/passes/resolve.cpp src/passes/tone_map.cpp src/passes/grain.cpp
          src/passes/exposure.cpp src/passes/grade.cpp src/color_lut.cpp src/passes/post_fx.cpp
          src/passes/transparent.cpp
          src/passes/particles.cpp src/passes/coronas.cpp src/particles.cpp
          src/frame_stress.cpp src/programs.cpp src/post_programs.cpp src/scene_spec.cpp
  DEPS cellframe::common cellframe::cmdbuf cellframe::allocator cellframe::jobs cellframe::gpu_emu cellframe::display glm::glm
  PRIVATE_DEPS TinyGLTF::TinyGLTF OpenEXR::OpenEXR ${STB_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(cellframe_renderer PRIVATE ${STB_INCLUDE_DIR})
