#pragma once
// glTF materials, textures and samplers into Scene::materials and Scene::textures (the
// metallic-roughness inputs, their textures, KHR_texture_transform, KHR_materials_unlit and
// KHR_materials_emissive_strength; every other material extension is named in one warning).
// Part of the glTF loader (gltf_loader.cpp calls it before it walks the nodes).
#include <string>

namespace tinygltf {
class Model;
}

namespace obscura {
struct Scene;
// Appends one Material per glTF material, then the grey "default" material primitives without
// one use (index = the glTF material count).
void load_gltf_materials(const std::string& path, const tinygltf::Model& model, Scene& scene);
}  // namespace obscura
