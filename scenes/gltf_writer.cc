#include "scenes/gltf_writer.h"

#include <cstring>
#include <map>

#include <tiny_gltf.h>

#include "core/common/error.h"

namespace panoptes::scenes {
namespace {

template <typename T>
int AppendView(tinygltf::Model* model, const std::vector<T>& data, int target) {
  auto& buf = model->buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView v;
  v.buffer = 0;
  v.byteOffset = buf.size();
  v.byteLength = data.size() * sizeof(T);
  v.target = target;
  const auto* p = reinterpret_cast<const unsigned char*>(data.data());
  buf.insert(buf.end(), p, p + v.byteLength);
  model->bufferViews.push_back(v);
  return int(model->bufferViews.size()) - 1;
}

}  // namespace

void WriteGltf(const Scene& scene, const std::string& path) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "panoptes";
  model.buffers.resize(1);
  for (const auto& m : scene.materials) {
    tinygltf::Material gm;
    gm.name = m.name;
    gm.pbrMetallicRoughness.baseColorFactor = {m.vis_albedo.x(), m.vis_albedo.y(), m.vis_albedo.z(), 1.0};
    gm.pbrMetallicRoughness.metallicFactor = 0.0;
    gm.pbrMetallicRoughness.roughnessFactor = 1.0;
    gm.doubleSided = true;
    tinygltf::Value::Object p;
    p["vis_albedo"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(m.vis_albedo.x())),
                                                             tinygltf::Value(double(m.vis_albedo.y())),
                                                             tinygltf::Value(double(m.vis_albedo.z()))});
    p["swir_reflectance"] = tinygltf::Value(double(m.swir_reflectance));
    p["lwir_emissivity"] = tinygltf::Value(double(m.lwir_emissivity));
    if (!std::isnan(m.temperature_K)) p["temperature_K"] = tinygltf::Value(double(m.temperature_K));
    tinygltf::Value::Object extras;
    extras["panoptes"] = tinygltf::Value(p);
    gm.extras = tinygltf::Value(extras);
    model.materials.push_back(gm);
  }
  tinygltf::Scene gs;
  for (const auto& mesh : scene.meshes) {
    std::vector<float> pos;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
    for (const auto& p : mesh.positions) {
      pos.insert(pos.end(), {p.x(), p.y(), p.z()});
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    tinygltf::Accessor pa;
    pa.bufferView = AppendView(&model, pos, TINYGLTF_TARGET_ARRAY_BUFFER);
    pa.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    pa.type = TINYGLTF_TYPE_VEC3;
    pa.count = mesh.positions.size();
    pa.minValues = {lo.x(), lo.y(), lo.z()};
    pa.maxValues = {hi.x(), hi.y(), hi.z()};
    model.accessors.push_back(pa);
    tinygltf::Accessor ia;
    ia.bufferView = AppendView(&model, mesh.indices, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    ia.type = TINYGLTF_TYPE_SCALAR;
    ia.count = mesh.indices.size();
    model.accessors.push_back(ia);
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] = int(model.accessors.size()) - 2;
    prim.indices = int(model.accessors.size()) - 1;
    prim.material = mesh.material;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh gmesh;
    gmesh.name = mesh.name;
    gmesh.primitives.push_back(prim);
    model.meshes.push_back(gmesh);
    tinygltf::Node node;
    node.name = mesh.name;
    node.mesh = int(model.meshes.size()) - 1;
    model.nodes.push_back(node);
    gs.nodes.push_back(int(model.nodes.size()) - 1);
  }
  model.buffers[0].name = "geometry";
  model.scenes.push_back(gs);
  model.defaultScene = 0;
  const bool glb = path.size() > 4 && path.substr(path.size() - 4) == ".glb";
  tinygltf::TinyGLTF writer;
  PANOPTES_INPUT_CHECK(writer.WriteGltfSceneToFile(&model, path, true, true, !glb, glb), path,
                       "cannot write glTF file");
}

}  // namespace panoptes::scenes
