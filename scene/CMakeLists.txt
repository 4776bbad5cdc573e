# scene: glTF, OBJ and builtin scenes into world-space triangles, materials, lights, cameras.
set(_scene_sources)
foreach(f scene.cpp texture.cpp uri_policy.cpp gltf_loader.cpp gltf_materials.cpp gltf_normalise.cpp data_uri.cpp glb.cpp obj_loader.cpp builtin_scenes.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND _scene_sources ${f})
  endif()
endforeach()
# The structural glTF validator (public header gltf_validator.h; its internals in gltf/validator.h).
list(APPEND _scene_sources gltf/container.cpp gltf/schema.cpp gltf/uris_images.cpp gltf/buffers_accessors.cpp
     gltf/materials.cpp gltf/meshes.cpp gltf/nodes_animations.cpp gltf/accessor_data.cpp)
add_library(obscura_scene STATIC ${_scene_sources})
add_library(obscura::scene ALIAS obscura_scene)
target_link_libraries(obscura_scene PUBLIC obscura::core PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json)
