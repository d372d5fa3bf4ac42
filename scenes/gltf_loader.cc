#include "scenes/gltf_loader.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>

#include <tiny_gltf.h>

#include "core/common/error.h"

namespace panoptes::scenes {
namespace {

std::string Lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<unsigned char> ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(f.good(), path, "cannot open file");
  return std::vector<unsigned char>((std::istreambuf_iterator<char>(f)), {});
}

uint32_t U32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // glTF is little-endian, as is every supported host
}

// GLB container: 12-byte header, JSON chunk, optional BIN chunk (glTF 2.0 spec, "GLB File Format").
void CheckGlbContainer(const std::vector<unsigned char>& d, const std::string& path) {
  PANOPTES_INPUT_CHECK(d.size() >= 20, path, "GLB truncated: " << d.size() << " bytes, header needs 20");
  PANOPTES_INPUT_CHECK(std::memcmp(d.data(), "glTF", 4) == 0, path, "GLB magic is not 'glTF'");
  PANOPTES_INPUT_CHECK(U32(&d[4]) == 2, path, "GLB version " << U32(&d[4]) << " is not 2");
  const uint64_t length = U32(&d[8]);
  PANOPTES_INPUT_CHECK(length <= d.size(), path,
                       "GLB truncated: header length " << length << " > file size " << d.size());
  uint64_t pos = 12;
  int chunk = 0;
  while (pos < length) {
    PANOPTES_INPUT_CHECK(pos + 8 <= length, path, "GLB chunk " << chunk << " header truncated");
    const uint64_t clen = U32(&d[pos]);
    const uint32_t ctype = U32(&d[pos + 4]);
    PANOPTES_INPUT_CHECK(pos + 8 + clen <= length, path,
                         "GLB chunk " << chunk << " length " << clen << " runs past the end of the file");
    if (chunk == 0)
      PANOPTES_INPUT_CHECK(ctype == 0x4E4F534Au, path, "GLB first chunk is not JSON");
    pos += 8 + clen;
    ++chunk;
  }
}

struct Ctx {
  const tinygltf::Model& model;
  const std::string& path;
};

// Reads accessor `index` as `ncomp` floats per element (normalised integers scaled to 0..1 or
// -1..1 as the spec says), with sparse substitution. Every byte range is checked.
std::vector<float> ReadAccessor(const Ctx& ctx, int index, int ncomp, const std::string& what) {
  const auto& m = ctx.model;
  const std::string el = "accessors[" + std::to_string(index) + "] (" + what + ")";
  PANOPTES_INPUT_CHECK(index >= 0 && size_t(index) < m.accessors.size(), ctx.path,
                       el << ": index out of range (" << m.accessors.size() << " accessors)");
  const auto& a = m.accessors[index];
  const int comps = tinygltf::GetNumComponentsInType(a.type);
  PANOPTES_INPUT_CHECK(comps == ncomp, ctx.path, el << ": has " << comps << " components, expected " << ncomp);
  const int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
  PANOPTES_INPUT_CHECK(csize > 0, ctx.path, el << ": invalid componentType " << a.componentType);
  PANOPTES_INPUT_CHECK(a.count <= (size_t(1) << 31), ctx.path, el << ": count " << a.count << " is implausible");
  const size_t elem = size_t(csize) * comps;
  std::vector<float> out(a.count * ncomp, 0.0f);

  auto decode = [&](const unsigned char* p, int ctype, bool normalized) -> float {
    switch (ctype) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_DOUBLE: { double v; std::memcpy(&v, p, 8); return float(v); }
      case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(v / 127.0f, -1.0f) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { uint8_t v = *p; return normalized ? v / 255.0f : v; }
      case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0f, -1.0f) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0f : v; }
      case TINYGLTF_COMPONENT_TYPE_INT: { int32_t v; std::memcpy(&v, p, 4); return float(v); }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return float(v); }
    }
    return 0.0f;
  };

  // Checked view of `count` elements of `esize` bytes in bufferView `bv` at `offset`.
  auto view = [&](int bv, size_t offset, size_t count, size_t esize, const std::string& sub,
                  size_t* stride_out) -> const unsigned char* {
    PANOPTES_INPUT_CHECK(bv >= 0 && size_t(bv) < m.bufferViews.size(), ctx.path,
                         el << sub << ": bufferView " << bv << " out of range (" << m.bufferViews.size() << ")");
    const auto& v = m.bufferViews[bv];
    PANOPTES_INPUT_CHECK(v.buffer >= 0 && size_t(v.buffer) < m.buffers.size(), ctx.path,
                         "bufferViews[" << bv << "]: buffer " << v.buffer << " out of range");
    const auto& b = m.buffers[v.buffer];
    PANOPTES_INPUT_CHECK(v.byteOffset + v.byteLength <= b.data.size(), ctx.path,
                         "bufferViews[" << bv << "]: bytes [" << v.byteOffset << ", "
                                        << v.byteOffset + v.byteLength << ") exceed buffers["
                                        << v.buffer << "] of " << b.data.size() << " bytes");
    const size_t stride = v.byteStride ? v.byteStride : esize;
    PANOPTES_INPUT_CHECK(stride >= esize, ctx.path,
                         "bufferViews[" << bv << "]: byteStride " << stride << " < element size " << esize);
    if (count > 0) {
      const size_t need = offset + (count - 1) * stride + esize;
      PANOPTES_INPUT_CHECK(need <= v.byteLength, ctx.path,
                           el << sub << ": needs " << need << " bytes of bufferViews[" << bv
                              << "] which has " << v.byteLength);
    }
    *stride_out = stride;
    return b.data.data() + v.byteOffset + offset;
  };

  if (a.bufferView >= 0) {
    size_t stride;
    const unsigned char* base = view(a.bufferView, a.byteOffset, a.count, elem, "", &stride);
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < ncomp; ++c)
        out[i * ncomp + c] = decode(base + i * stride + size_t(c) * csize, a.componentType, a.normalized);
  }
  if (a.sparse.isSparse) {
    const size_t n = size_t(a.sparse.count);
    PANOPTES_INPUT_CHECK(a.sparse.count >= 0 && n <= a.count, ctx.path,
                         el << ": sparse count " << a.sparse.count << " exceeds accessor count " << a.count);
    const int itype = a.sparse.indices.componentType;
    const int isize = tinygltf::GetComponentSizeInBytes(itype);
    PANOPTES_INPUT_CHECK(itype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                             itype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                             itype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                         ctx.path, el << ": sparse indices componentType " << itype << " invalid");
    size_t istride, vstride;
    const unsigned char* ib = view(a.sparse.indices.bufferView, a.sparse.indices.byteOffset, n,
                                   size_t(isize), " sparse.indices", &istride);
    const unsigned char* vb = view(a.sparse.values.bufferView, a.sparse.values.byteOffset, n,
                                   elem, " sparse.values", &vstride);
    istride = isize;  // sparse data is tightly packed
    vstride = elem;
    for (size_t k = 0; k < n; ++k) {
      const size_t i = size_t(decode(ib + k * istride, itype, false));
      PANOPTES_INPUT_CHECK(i < a.count, ctx.path,
                           el << ": sparse index " << i << " >= count " << a.count);
      for (int c = 0; c < ncomp; ++c)
        out[i * ncomp + c] = decode(vb + k * vstride + size_t(c) * csize, a.componentType, a.normalized);
    }
  }
  return out;
}

std::vector<uint32_t> ReadIndices(const Ctx& ctx, int index, size_t vertex_count, const std::string& what) {
  const auto& a = ctx.model.accessors.at(size_t(index));
  PANOPTES_INPUT_CHECK(a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                           a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                           a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                       ctx.path, "accessors[" << index << "] (" << what << "): componentType "
                                              << a.componentType << " is not an unsigned integer");
  // Decode through float would lose precision above 2^24; re-read unsigned ints exactly.
  const auto f = ReadAccessor(ctx, index, 1, what);  // bounds checks
  std::vector<uint32_t> idx(f.size());
  const bool exact = a.bufferView >= 0 && !a.sparse.isSparse;
  const unsigned char* base = nullptr;
  size_t stride = 0;
  const int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
  if (exact) {
    const auto& v = ctx.model.bufferViews[a.bufferView];
    base = ctx.model.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset;
    stride = v.byteStride ? v.byteStride : csize;
  }
  for (size_t i = 0; i < idx.size(); ++i) {
    uint32_t x = 0;
    if (exact) std::memcpy(&x, base + i * stride, csize);
    else x = uint32_t(f[i]);
    idx[i] = x;
    PANOPTES_INPUT_CHECK(x < vertex_count, ctx.path,
                         "accessors[" << index << "] (" << what << "): index " << x << " at position "
                                      << i << " >= vertex count " << vertex_count);
  }
  return idx;
}

Eigen::Matrix4d LocalMatrix(const tinygltf::Node& n) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) M(r, c) = n.matrix[size_t(c) * 4 + r];  // column-major
    return M;
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3) T.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    T.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) T.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return T.matrix();
}

float NumberOr(const tinygltf::Value& obj, const char* key, float fallback, const std::string& path,
               const std::string& el) {
  if (!obj.Has(key)) return fallback;
  const auto& v = obj.Get(key);
  PANOPTES_INPUT_CHECK(v.IsNumber(), path, el << ": '" << key << "' must be a number");
  return float(v.GetNumberAsDouble());
}

Material ConvertMaterial(const tinygltf::Material& gm, int index, const tinygltf::Model& model,
                         const std::vector<int>& texture_of_image, const std::string& path) {
  const std::string el = "materials[" + std::to_string(index) + "]";
  Material m;
  m.name = gm.name;
  const auto& bc = gm.pbrMetallicRoughness.baseColorFactor;
  if (bc.size() >= 3) m.vis_albedo = Eigen::Vector3f(float(bc[0]), float(bc[1]), float(bc[2]));
  const int tex = gm.pbrMetallicRoughness.baseColorTexture.index;
  if (tex >= 0) {
    PANOPTES_INPUT_CHECK(size_t(tex) < model.textures.size(), path,
                         el << ": baseColorTexture " << tex << " out of range");
    const int src = model.textures[tex].source;
    if (src >= 0 && size_t(src) < texture_of_image.size()) m.vis_texture = texture_of_image[src];
  }
  m.swir_reflectance = m.vis_albedo.mean();
  if (gm.extras.Has("panoptes")) {
    const auto& p = gm.extras.Get("panoptes");
    PANOPTES_INPUT_CHECK(p.IsObject(), path, el << ".extras.panoptes must be an object");
    static const std::set<std::string> known = {"vis_albedo", "swir_reflectance", "lwir_emissivity",
                                                "temperature_K"};
    for (const auto& k : p.Keys())
      PANOPTES_INPUT_CHECK(known.count(k), path, el << ".extras.panoptes: unknown key '" << k << "'");
    if (p.Has("vis_albedo")) {
      const auto& v = p.Get("vis_albedo");
      if (v.IsNumber()) {
        m.vis_albedo.setConstant(float(v.GetNumberAsDouble()));
      } else {
        PANOPTES_INPUT_CHECK(v.IsArray() && v.ArrayLen() == 3, path,
                             el << ".extras.panoptes.vis_albedo must be a number or [r, g, b]");
        for (int i = 0; i < 3; ++i) m.vis_albedo[i] = float(v.Get(i).GetNumberAsDouble());
      }
    }
    m.swir_reflectance = NumberOr(p, "swir_reflectance", m.swir_reflectance, path, el + ".extras.panoptes");
    m.lwir_emissivity = NumberOr(p, "lwir_emissivity", m.lwir_emissivity, path, el + ".extras.panoptes");
    m.temperature_K = NumberOr(p, "temperature_K", m.temperature_K, path, el + ".extras.panoptes");
  }
  auto unit = [&](float v, const char* name) {
    PANOPTES_INPUT_CHECK(std::isfinite(v) && v >= 0 && v <= 1, path, el << ": " << name << " = " << v << " is not in [0, 1]");
  };
  for (int i = 0; i < 3; ++i) unit(m.vis_albedo[i], "vis_albedo");
  unit(m.swir_reflectance, "swir_reflectance");
  unit(m.lwir_emissivity, "lwir_emissivity");
  PANOPTES_INPUT_CHECK(std::isnan(m.temperature_K) || (m.temperature_K > 0 && m.temperature_K < 5000), path,
                       el << ": temperature_K = " << m.temperature_K << " is not a plausible temperature");
  return m;
}

float SrgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

GltfLoadResult LoadGltf(const std::string& path) {
  const auto bytes = ReadFile(path);
  const std::string ext = Lower(path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.')));
  const bool glb = ext == ".glb" || (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0);
  if (glb) CheckGlbContainer(bytes, path);
  PANOPTES_INPUT_CHECK(glb || ext == ".gltf", path, "not a .gltf or .glb file");

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const std::string base_dir = path.find_last_of('/') == std::string::npos ? "." : path.substr(0, path.find_last_of('/'));
  const bool ok = glb ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                                    unsigned(bytes.size()), base_dir)
                      : loader.LoadASCIIFromString(&model, &err, &warn,
                                                   reinterpret_cast<const char*>(bytes.data()),
                                                   unsigned(bytes.size()), base_dir);
  if (!ok) {
    std::string msg = err.empty() ? warn : err;
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    for (auto& c : msg) if (c == '\n') c = ';';
    throw InputError(path, "glTF parse failed: " + msg);
  }
  for (size_t i = 0; i < model.buffers.size(); ++i)
    PANOPTES_INPUT_CHECK(model.buffers[i].data.size() > 0 || model.buffers[i].uri.empty(), path,
                         "buffers[" << i << "] ('" << model.buffers[i].uri << "') could not be read");

  GltfLoadResult result;
  Scene& scene = result.scene;
  const Ctx ctx{model, path};

  std::vector<int> texture_of_image(model.images.size(), -1);
  for (size_t i = 0; i < model.images.size(); ++i) {
    const auto& im = model.images[i];
    if (im.image.empty() || im.width <= 0 || im.height <= 0) {
      result.warnings.push_back("images[" + std::to_string(i) + "] not decoded; texture ignored");
      continue;
    }
    const int comp = im.component, bits = im.bits;
    PANOPTES_INPUT_CHECK(comp >= 1 && comp <= 4 && (bits == 8 || bits == 16) &&
                             im.image.size() >= size_t(im.width) * im.height * comp * (bits / 8),
                         path, "images[" << i << "]: pixel data does not match " << im.width << "x"
                                         << im.height << "x" << comp);
    Texture t;
    t.width = im.width;
    t.height = im.height;
    t.rgb.resize(size_t(t.width) * t.height);
    for (size_t p = 0; p < t.rgb.size(); ++p) {
      float c[3];
      for (int k = 0; k < 3; ++k) {
        const int ch = std::min(k, comp >= 3 ? 2 : 0);
        const size_t at = (p * comp + ch) * (bits / 8);
        const float v = bits == 8 ? im.image[at] / 255.0f
                                  : (im.image[at] | (im.image[at + 1] << 8)) / 65535.0f;
        c[k] = SrgbToLinear(v);
      }
      t.rgb[p] = Eigen::Vector3f(c[0], c[1], c[2]);
    }
    texture_of_image[i] = int(scene.textures.size());
    scene.textures.push_back(std::move(t));
  }
  for (size_t i = 0; i < model.materials.size(); ++i)
    scene.materials.push_back(ConvertMaterial(model.materials[i], int(i), model, texture_of_image, path));

  // Each mesh primitive read once, in local coordinates.
  struct LocalPrim {
    std::vector<Eigen::Vector3f> positions;
    std::vector<Eigen::Vector2f> texcoords;
    std::vector<uint32_t> triangles;
    int material = -1;
  };
  std::vector<std::vector<LocalPrim>> prims(model.meshes.size());
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
      const auto& gp = model.meshes[mi].primitives[pi];
      const std::string el = "meshes[" + std::to_string(mi) + "].primitives[" + std::to_string(pi) + "]";
      auto pos_it = gp.attributes.find("POSITION");
      PANOPTES_INPUT_CHECK(pos_it != gp.attributes.end(), path, el << ": no POSITION attribute");
      const auto pos = ReadAccessor(ctx, pos_it->second, 3, el + " POSITION");
      LocalPrim lp;
      GltfPrimitiveInfo info;
      info.mesh = int(mi);
      info.primitive = int(pi);
      info.mode = gp.mode < 0 ? 4 : gp.mode;
      info.vertex_count = pos.size() / 3;
      info.local_min.setConstant(std::numeric_limits<float>::infinity());
      info.local_max.setConstant(-std::numeric_limits<float>::infinity());
      for (size_t v = 0; v < info.vertex_count; ++v) {
        const Eigen::Vector3f p(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]);
        PANOPTES_INPUT_CHECK(p.allFinite(), path, el << " POSITION: vertex " << v << " is not finite (" << p.transpose() << ")");
        lp.positions.push_back(p);
        info.local_min = info.local_min.cwiseMin(p);
        info.local_max = info.local_max.cwiseMax(p);
      }
      auto uv_it = gp.attributes.find("TEXCOORD_0");
      if (uv_it != gp.attributes.end()) {
        const auto uv = ReadAccessor(ctx, uv_it->second, 2, el + " TEXCOORD_0");
        PANOPTES_INPUT_CHECK(uv.size() / 2 == info.vertex_count, path, el << ": TEXCOORD_0 count differs from POSITION count");
        for (size_t v = 0; v < info.vertex_count; ++v) lp.texcoords.emplace_back(uv[2 * v], uv[2 * v + 1]);
      }
      std::vector<uint32_t> idx;
      if (gp.indices >= 0) {
        idx = ReadIndices(ctx, gp.indices, info.vertex_count, el + " indices");
        info.index_count = idx.size();
      } else {
        idx.resize(info.vertex_count);
        for (size_t v = 0; v < idx.size(); ++v) idx[v] = uint32_t(v);
      }
      PANOPTES_INPUT_CHECK(gp.material < int(model.materials.size()), path,
                           el << ": material " << gp.material << " out of range");
      lp.material = gp.material;
      switch (info.mode) {
        case TINYGLTF_MODE_TRIANGLES:
          for (size_t k = 0; k + 2 < idx.size(); k += 3) lp.triangles.insert(lp.triangles.end(), {idx[k], idx[k + 1], idx[k + 2]});
          break;
        case TINYGLTF_MODE_TRIANGLE_STRIP:
          for (size_t k = 0; k + 2 < idx.size(); ++k)
            if (k % 2 == 0) lp.triangles.insert(lp.triangles.end(), {idx[k], idx[k + 1], idx[k + 2]});
            else lp.triangles.insert(lp.triangles.end(), {idx[k + 1], idx[k], idx[k + 2]});
          break;
        case TINYGLTF_MODE_TRIANGLE_FAN:
          for (size_t k = 1; k + 1 < idx.size(); ++k) lp.triangles.insert(lp.triangles.end(), {idx[0], idx[k], idx[k + 1]});
          break;
        default:
          result.warnings.push_back(el + ": mode " + std::to_string(info.mode) + " (points/lines) is not a surface; skipped");
      }
      result.primitives.push_back(info);
      prims[mi].push_back(std::move(lp));
    }
  }

  // Flatten the node hierarchy of the default scene (or every root when none is declared).
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
    PANOPTES_INPUT_CHECK(size_t(s) < model.scenes.size(), path, "scene " << s << " out of range");
    roots = model.scenes[s].nodes;
  } else {
    std::vector<bool> is_child(model.nodes.size(), false);
    for (const auto& n : model.nodes)
      for (int c : n.children) if (c >= 0 && size_t(c) < is_child.size()) is_child[c] = true;
    for (size_t i = 0; i < model.nodes.size(); ++i) if (!is_child[i]) roots.push_back(int(i));
  }
  std::vector<char> on_path(model.nodes.size(), 0);
  std::function<void(int, const Eigen::Matrix4d&)> visit = [&](int ni, const Eigen::Matrix4d& parent) {
    PANOPTES_INPUT_CHECK(ni >= 0 && size_t(ni) < model.nodes.size(), path, "node index " << ni << " out of range");
    PANOPTES_INPUT_CHECK(!on_path[ni], path, "nodes[" << ni << "]: the node hierarchy has a cycle");
    on_path[ni] = 1;
    ++scene.node_count;
    const auto& n = model.nodes[ni];
    const Eigen::Matrix4d M = parent * LocalMatrix(n);
    PANOPTES_INPUT_CHECK(M.allFinite(), path, "nodes[" << ni << "]: transform is not finite");
    if (n.mesh >= 0) {
      PANOPTES_INPUT_CHECK(size_t(n.mesh) < model.meshes.size(), path, "nodes[" << ni << "]: mesh " << n.mesh << " out of range");
      for (const auto& lp : prims[n.mesh]) {
        if (lp.triangles.empty()) continue;
        Mesh mesh;
        mesh.name = model.meshes[n.mesh].name;
        mesh.material = lp.material;
        mesh.texcoords = lp.texcoords;
        mesh.indices = lp.triangles;
        mesh.positions.reserve(lp.positions.size());
        for (const auto& p : lp.positions)
          mesh.positions.push_back((M * p.cast<double>().homogeneous()).hnormalized().cast<float>());
        scene.meshes.push_back(std::move(mesh));
      }
    }
    if (n.camera >= 0 && size_t(n.camera) < model.cameras.size()) {
      const auto& c = model.cameras[n.camera];
      SceneCamera sc;
      sc.name = c.name;
      sc.perspective = c.type == "perspective";
      sc.yfov_rad = sc.perspective ? c.perspective.yfov : 0;
      sc.T_world_node.matrix() = M;
      scene.cameras.push_back(sc);
    }
    for (int c : n.children) visit(c, M);
    on_path[ni] = 0;
  };
  for (int r : roots) visit(r, Eigen::Matrix4d::Identity());
  return result;
}

}  // namespace panoptes::scenes
