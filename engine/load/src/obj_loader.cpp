// OBJ (+MTL) into a Scene with tinyobjloader. Faces are read untriangulated and every index
// is checked here; n-gons are ear-clipped; MTL (including the PBR extension) is mapped onto
// metallic-roughness. A missing MTL or texture is a warning, never a failure.
#include "image_decode.hpp"
#include "vantage/engine/mesh/polygon.hpp"
#include "scene_limits.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

namespace vantage::engine {
namespace {

std::string dirOf(const std::string& name) {
    size_t slash = name.rfind('/');
    return slash == std::string::npos ? std::string() : name.substr(0, slash);
}

std::string asText(std::span<const uint8_t> bytes) { return std::string(bytes.begin(), bytes.end()); }

/// Which materials of an MTL text set Pr / Pm: tinyobjloader defaults both to 0 and cannot tell.
std::map<std::string, std::set<std::string>> pbrKeysPerMaterial(const std::string& mtl) {
    std::map<std::string, std::set<std::string>> keys;
    std::istringstream in(mtl);
    std::string current;
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "newmtl") {
            words >> current;
        } else if (key == "Pr" || key == "Pm") {
            keys[current].insert(key);
        }
    }
    return keys;
}

/// Resolves `mtllib` names inside the file set only.
class FileSetMaterialReader : public tinyobj::MaterialReader {
  public:
    FileSetMaterialReader(const FileSet& files, std::string baseDir, std::vector<std::string>& warnings)
        : files_(files), baseDir_(std::move(baseDir)), warnings_(warnings) {}

    bool operator()(const std::string& matId, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* matMap, std::string* warn, std::string* err) override {
        std::string name;
        try {
            name = resolveReference(baseDir_, matId);
        } catch (const Error& e) {
            warnings_.push_back(std::string("OBJ: ") + e.what() + "; default material used");
            return false;
        }
        auto found = files_.find(name);
        if (!found) {
            warnings_.push_back("OBJ: material library '" + matId + "' was not supplied; default material used");
            return false;
        }
        std::string text = asText(*found);
        for (auto& [mat, keys] : pbrKeysPerMaterial(text)) pbrKeys[mat].insert(keys.begin(), keys.end());
        mtlDir = dirOf(name);
        std::istringstream in(text);
        tinyobj::LoadMtl(matMap, materials, &in, warn, err);
        return true;
    }

    std::map<std::string, std::set<std::string>> pbrKeys;
    std::string mtlDir;

  private:
    const FileSet& files_;
    std::string baseDir_;
    std::vector<std::string>& warnings_;
};

class ObjConverter {
  public:
    ObjConverter(const FileSet& files, const LoadLimits& limits, Scene& scene)
        : files_(files), limits_(limits), scene_(scene), counter_(limits) {}

    void convertMaterials(const std::vector<tinyobj::material_t>& src, const FileSetMaterialReader& reader) {
        for (const auto& m : src) {
            Material dst;
            dst.name = m.name;
            dst.baseColorFactor = {clamp01(m.diffuse[0]), clamp01(m.diffuse[1]), clamp01(m.diffuse[2]),
                                   clamp01(m.dissolve)};
            if (dst.baseColorFactor.w < 1) dst.alphaMode = AlphaMode::Blend;
            auto keys = reader.pbrKeys.count(m.name) ? reader.pbrKeys.at(m.name) : std::set<std::string>{};
            dst.metallicFactor = keys.count("Pm") ? clamp01(m.metallic) : 0.f;
            // Blinn-Phong exponent to GGX: alpha = sqrt(2 / (Ns + 2)), roughness = sqrt(alpha).
            float ns = std::isfinite(m.shininess) ? std::max(0.f, float(m.shininess)) : 0.f;
            dst.roughnessFactor = keys.count("Pr") ? clamp01(m.roughness) : std::sqrt(std::sqrt(2.f / (ns + 2.f)));
            float ke = std::max({m.emission[0], m.emission[1], m.emission[2]});
            if (std::isfinite(ke) && ke > 0) {
                float strength = std::max(1.f, ke);
                dst.emissiveFactor = {clamp01(m.emission[0] / strength), clamp01(m.emission[1] / strength),
                                      clamp01(m.emission[2] / strength)};
                dst.emissiveStrength = strength;
            }
            dst.doubleSided = true;  // OBJ says nothing about culling; most OBJ viewers draw both sides
            const std::string& dir = reader.mtlDir;
            dst.baseColorTexture = texture(m.diffuse_texname, m.diffuse_texopt, dir, m.name);
            dst.normalTexture = texture(m.normal_texname, m.normal_texopt, dir, m.name);
            dst.bumpTexture = texture(m.bump_texname, m.bump_texopt, dir, m.name);
            dst.bumpScale = std::isfinite(m.bump_texopt.bump_multiplier) ? float(m.bump_texopt.bump_multiplier) : 1.f;
            dst.roughnessTexture = texture(m.roughness_texname, m.roughness_texopt, dir, m.name);
            dst.metallicTexture = texture(m.metallic_texname, m.metallic_texopt, dir, m.name);
            dst.emissiveTexture = texture(m.emissive_texname, m.emissive_texopt, dir, m.name);
            if (!m.alpha_texname.empty())
                scene_.warnings.push_back("OBJ: material '" + m.name + "': map_d is not supported; ignored");
            scene_.materials.push_back(std::move(dst));
        }
    }

    /// OBJ without a material: a light grey dielectric, seen from both sides.
    static Material objDefaultMaterial() {
        Material m;
        m.name = "default";
        m.metallicFactor = 0;
        m.roughnessFactor = 0.6f;
        m.baseColorFactor = {0.8f, 0.8f, 0.8f, 1};
        m.doubleSided = true;
        return m;
    }

    void convertGeometry(const tinyobj::attrib_t& attrib, const std::vector<tinyobj::shape_t>& shapes) {
        const size_t nPositions = attrib.vertices.size() / 3;
        const size_t nNormals = attrib.normals.size() / 3;
        const size_t nTexcoords = attrib.texcoords.size() / 2;
        const bool hasColors = attrib.colors.size() == attrib.vertices.size() && !attrib.colors.empty();
        counter_.addVertices(nPositions, "OBJ");

        Mesh mesh;
        std::map<int, size_t> primitiveOfMaterial;
        struct Key {
            int v, vt, vn;
            bool operator==(const Key&) const = default;
        };
        struct KeyHash {
            size_t operator()(const Key& k) const {
                return size_t(k.v) * 73856093u ^ size_t(k.vt + 1) * 19349663u ^ size_t(k.vn + 1) * 83492791u;
            }
        };
        std::vector<std::unordered_map<Key, uint32_t, KeyHash>> vertexOf;

        auto checked = [](int index, size_t n, const char* what) {
            if (index < 0 || size_t(index) >= n)
                throw Error(ErrorCode::InvalidInput, std::string("OBJ: ") + what + " index " +
                                                         std::to_string(index < 0 ? index : index + 1) +
                                                         " is out of range (" + std::to_string(n) + " defined)");
            return size_t(index);
        };

        std::vector<Vec3f> corners;
        std::vector<uint32_t> cornerVertex;
        std::vector<char> used(nPositions, 0);
        size_t nFaces = 0;
        for (const auto& shape : shapes) {
            nFaces += shape.mesh.num_face_vertices.size();
            size_t offset = 0;
            const auto& idx = shape.mesh.indices;
            for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
                size_t arity = shape.mesh.num_face_vertices[f];
                if (offset + arity > idx.size()) throw Error(ErrorCode::InvalidInput, "OBJ: face list is inconsistent");
                int mat = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
                int matIndex = mat >= 0 && size_t(mat) < materialCount_ ? mat : defaultMaterial_.index(scene_);
                auto [it, added] = primitiveOfMaterial.try_emplace(matIndex, mesh.primitives.size());
                if (added) {
                    mesh.primitives.emplace_back();
                    mesh.primitives.back().material = matIndex;
                    vertexOf.emplace_back();
                }
                Primitive& prim = mesh.primitives[it->second];
                auto& map = vertexOf[it->second];
                corners.clear();
                cornerVertex.clear();
                for (size_t k = 0; k < arity; ++k) {
                    const auto& c = idx[offset + k];
                    size_t v = checked(c.vertex_index, nPositions, "vertex");
                    used[v] = 1;
                    int vt = c.texcoord_index >= 0 ? int(checked(c.texcoord_index, nTexcoords, "texture coordinate")) : -1;
                    int vn = c.normal_index >= 0 ? int(checked(c.normal_index, nNormals, "normal")) : -1;
                    Key key{int(v), vt, vn};
                    auto [vit, isNew] = map.try_emplace(key, uint32_t(prim.positions.size()));
                    if (isNew) addVertex(prim, attrib, key.v, key.vt, key.vn, hasColors);
                    corners.push_back(prim.positions[vit->second]);
                    cornerVertex.push_back(vit->second);
                }
                offset += arity;
                for (const auto& t : triangulatePolygon(corners)) {
                    uint32_t a = cornerVertex[t[0]], b = cornerVertex[t[1]], c = cornerVertex[t[2]];
                    if (a != b && b != c && a != c) prim.triangles.push_back({a, b, c});
                }
            }
        }
        // Attributes that only some corners had are dropped as a whole: partial arrays would lie.
        size_t nTriangles = 0;
        for (auto& prim : mesh.primitives) {
            nTriangles += prim.triangles.size();
            if (prim.normals.size() != prim.positions.size()) prim.normals.clear();
            if (prim.texcoords0.size() != prim.positions.size()) prim.texcoords0.clear();
        }
        counter_.addStoredTriangles(nTriangles, "OBJ");
        counter_.addWorldTriangles(nTriangles, "OBJ");
        std::erase_if(mesh.primitives, [](const Primitive& p) { return p.triangles.empty(); });
        if (nFaces == 0 && nPositions > 0) {
            mesh.primitives.push_back(pointSet(attrib, hasColors));
        } else if (nTriangles == 0) {
            scene_.warnings.push_back("OBJ: no faces");
        } else if (const size_t unused = size_t(std::count(used.begin(), used.end(), 0)); unused > 0) {
            scene_.warnings.push_back("OBJ: " + std::to_string(unused) + " vertices that no face uses were dropped");
        }
        scene_.meshes.push_back(std::move(mesh));
        scene_.instances.push_back({0, Mat4f::identity(), false});
    }

    size_t materialCount_ = 0;

    /// Decodes the textures the materials named, all at once (in parallel).
    void decodeTextures() {
        auto decoded = decodeImages(pending_, limits_);
        const size_t first = scene_.images.size() - pending_.size();
        for (size_t k = 0; k < decoded.size(); ++k) {
            if (decoded[k].image) {
                scene_.images[first + k] = std::move(*decoded[k].image);
            } else {
                scene_.warnings.push_back("OBJ: " + decoded[k].problem + "; ignored");
                for (auto& t : scene_.textures)
                    if (t.image == int(first + k)) t.image = -1;
            }
        }
        pending_.clear();
    }

  private:
    static float clamp01(double v) { return std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : 0.f; }

    /// An OBJ of vertices and no faces: every vertex a point (with its colour), one point set.
    Primitive pointSet(const tinyobj::attrib_t& a, bool hasColors) {
        Primitive prim;
        prim.points = true;
        prim.material = defaultMaterial_.index(scene_);
        const size_t n = a.vertices.size() / 3;
        prim.positions.reserve(n);
        for (size_t v = 0; v < n; ++v) addVertex(prim, a, int(v), -1, -1, hasColors);
        return prim;
    }

    void addVertex(Primitive& prim, const tinyobj::attrib_t& a, int v, int vt, int vn, bool hasColors) {
        size_t iv = size_t(v);
        Vec3f p{a.vertices[3 * iv], a.vertices[3 * iv + 1], a.vertices[3 * iv + 2]};
        if (!isFinite(p)) throw Error(ErrorCode::InvalidInput, "OBJ: vertex " + std::to_string(v + 1) + " is not finite");
        prim.positions.push_back(p);
        if (vn >= 0) {
            size_t i = size_t(vn);
            prim.normals.push_back({a.normals[3 * i], a.normals[3 * i + 1], a.normals[3 * i + 2]});
        }
        if (vt >= 0) {
            size_t i = size_t(vt);
            prim.texcoords0.push_back({a.texcoords[2 * i], 1.f - a.texcoords[2 * i + 1]});  // OBJ v points up
        }
        if (hasColors) prim.colors.push_back({a.colors[3 * iv], a.colors[3 * iv + 1], a.colors[3 * iv + 2], 1});
    }

    TextureRef texture(const std::string& texname, const tinyobj::texture_option_t& opt, const std::string& dir,
                       const std::string& material) {
        TextureRef ref;
        if (texname.empty()) return ref;
        const std::string where = "OBJ: material '" + material + "': texture '" + texname + "'";
        std::string name;
        try {
            name = resolveReference(dir, texname);
        } catch (const Error& e) {
            scene_.warnings.push_back(where + ": " + e.what() + "; ignored");
            return ref;
        }
        auto known = textureOfName_.find(name);
        if (known == textureOfName_.end()) {
            int index = -1;
            if (auto bytes = files_.find(name)) {
                // Decoded together later (decodeImages): the texture points at its image slot.
                pending_.push_back({*bytes, name});
                scene_.images.emplace_back();
                scene_.textures.push_back({int(scene_.images.size() - 1), Sampler{}});
                index = int(scene_.textures.size() - 1);
            } else {
                scene_.warnings.push_back(where + " was not supplied; ignored");
            }
            known = textureOfName_.emplace(name, index).first;
        }
        ref.texture = known->second;
        // -s / -o act on OBJ's v-up coordinates; expressed on the flipped v they become:
        float su = std::isfinite(opt.scale[0]) ? float(opt.scale[0]) : 1.f;
        float sv = std::isfinite(opt.scale[1]) ? float(opt.scale[1]) : 1.f;
        float ou = std::isfinite(opt.origin_offset[0]) ? float(opt.origin_offset[0]) : 0.f;
        float ov = std::isfinite(opt.origin_offset[1]) ? float(opt.origin_offset[1]) : 0.f;
        ref.transform.scale = {su, sv};
        ref.transform.offset = {ou, 1.f - sv - ov};
        return ref;
    }

    const FileSet& files_;
    const LoadLimits& limits_;
    Scene& scene_;
    SceneCounter counter_;
    std::vector<ImageSource> pending_;
    std::map<std::string, int> textureOfName_;
    DefaultMaterial defaultMaterial_{objDefaultMaterial()};
};

/// tinyobjloader reads face indices with atoi-like arithmetic that wraps silently: an index
/// past 32 bits becomes some other, valid-looking index. Every index of an f, l or p line is
/// checked here first: digits, an optional sign, at most 2^31 − 1.
void checkElementIndices(std::string_view text) {
    size_t lineNumber = 0;
    for (size_t start = 0; start < text.size();) {
        size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = text.substr(start, end - start);
        start = end + 1;
        ++lineNumber;
        size_t i = line.find_first_not_of(" \t");
        if (i == std::string_view::npos || (line[i] != 'f' && line[i] != 'l' && line[i] != 'p')) continue;
        if (i + 1 < line.size() && line[i + 1] != ' ' && line[i + 1] != '\t') continue;  // "fo", "lod": not elements
        for (i += 1; i < line.size();) {
            const size_t from = line.find_first_not_of(" \t\r", i);
            if (from == std::string_view::npos) break;
            size_t to = line.find_first_of(" \t\r", from);
            if (to == std::string_view::npos) to = line.size();
            const std::string_view token = line.substr(from, to - from);
            i = to;
            if (token[0] == '#') break;  // a comment to the end of the line
            for (size_t p = 0; p <= token.size();) {
                size_t q = token.find('/', p);
                if (q == std::string_view::npos) q = token.size();
                std::string_view part = token.substr(p, q - p);
                p = q + 1;
                if (part.empty()) continue;
                if (part[0] == '-' || part[0] == '+') part.remove_prefix(1);
                const bool digits = !part.empty() && part.find_first_not_of("0123456789") == std::string_view::npos;
                const size_t significant = digits ? part.size() - std::min(part.find_first_not_of('0'), part.size()) : 0;
                if (!digits || significant > 10 || (significant == 10 && part.substr(part.size() - 10) > "2147483647"))
                    throw Error(ErrorCode::InvalidInput, "OBJ line " + std::to_string(lineNumber) + ": index '" +
                                                             std::string(token.substr(0, 40)) + "' is not a 32-bit index");
            }
        }
    }
}

}  // namespace

Scene loadObj(std::span<const uint8_t> bytes, const FileSet& files, const std::string& baseDir,
              const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    Scene scene;
    scene.format = ModelFormat::Obj;
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    const std::string text = asText(bytes);
    checkElementIndices(text);
    std::istringstream in(text);
    FileSetMaterialReader reader(files, baseDir, scene.warnings);
    // Untriangulated: tinyobjloader's own triangulation reads positions by unchecked indices.
    bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, &reader, /*triangulate=*/false,
                               /*default_vcols_fallback=*/false);
    if (!ok) throw Error(ErrorCode::InvalidInput, "OBJ: " + (err.empty() ? std::string("cannot be parsed") : err.substr(0, err.find('\n'))));
    std::istringstream w(warn);
    for (std::string line; std::getline(w, line);)
        if (!line.empty()) scene.warnings.push_back("OBJ: " + line);

    ObjConverter converter(files, limits, scene);
    converter.materialCount_ = materials.size();
    converter.convertMaterials(materials, reader);
    converter.decodeTextures();
    converter.convertGeometry(attrib, shapes);
    return scene;
}

}  // namespace vantage::engine
