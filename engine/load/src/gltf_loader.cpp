// glTF 2.0 and GLB into a Scene, with tinygltf for the JSON and every byte access checked here.
#include "gltf_accessor.hpp"
#include "gltf_compression.hpp"
#include "image_decode.hpp"
#include "scene_limits.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

namespace vantage::engine {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(ErrorCode::InvalidInput, message); }

// Real glTF nests about ten levels; extras may hold a little more.
constexpr size_t kMaxJsonNesting = 256;

// ---------------------------------------------------------------------------------------------
// GLB container: validated before tinygltf sees it, since a lying chunk length is the classic
// way to make a parser read past its input.

uint32_t readU32(std::span<const uint8_t> b, size_t at) {
    uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;  // GLB is little-endian, as is every machine Vantage runs on
}

/// Returns the length of the GLB prefix of `bytes` to hand to the parser.
size_t validateGlb(std::span<const uint8_t> bytes) {
    if (bytes.size() < 12) invalid("GLB: file of " + std::to_string(bytes.size()) + " bytes is shorter than its header");
    if (std::memcmp(bytes.data(), "glTF", 4) != 0) invalid("GLB: bad magic");
    uint32_t version = readU32(bytes, 4);
    if (version != 2) throw Error(ErrorCode::Unsupported, "GLB: version " + std::to_string(version) + " (only 2 is supported)");
    uint32_t length = readU32(bytes, 8);
    if (length > bytes.size())
        invalid("GLB: header length " + std::to_string(length) + " exceeds the file size " + std::to_string(bytes.size()));
    if (length < 20) invalid("GLB: no JSON chunk");
    uint32_t jsonLength = readU32(bytes, 12);
    if (std::memcmp(bytes.data() + 16, "JSON", 4) != 0) invalid("GLB: the first chunk is not JSON");
    if (jsonLength == 0 || uint64_t(jsonLength) + 20 > length)
        invalid("GLB: JSON chunk length " + std::to_string(jsonLength) + " exceeds the file length " + std::to_string(length));
    size_t at = 20 + size_t(jsonLength);
    at = (at + 3) & ~size_t(3);  // chunks start 4-byte aligned
    if (at + 8 <= length) {
        uint32_t binLength = readU32(bytes, at);
        if (uint64_t(at) + 8 + binLength > length)
            invalid("GLB: BIN chunk length " + std::to_string(binLength) + " exceeds the file length " + std::to_string(length));
    }
    return length;
}

/// JSON parsers (tinygltf's and nlohmann's) recurse per nesting level: a few hundred thousand
/// '[' overflow the stack. The nesting is measured here first, in one pass, without recursion.
void checkJsonNesting(std::string_view json, size_t maxDepth) {
    size_t depth = 0;
    bool inString = false;
    for (size_t i = 0; i < json.size(); ++i) {
        char c = json[i];
        if (inString) {
            if (c == '\\') ++i;
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            if (++depth > maxDepth) invalid("glTF: JSON nested deeper than " + std::to_string(maxDepth) + " levels");
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
}

/// The JSON chunk of a GLB already validated by validateGlb.
std::string_view glbJson(std::span<const uint8_t> glb) {
    return {reinterpret_cast<const char*>(glb.data()) + 20, readU32(glb, 12)};
}

/// The same GLB with another JSON chunk (padded with spaces) and the original BIN chunk.
std::vector<uint8_t> rebuildGlb(std::span<const uint8_t> glb, std::string json) {
    while (json.size() % 4) json += ' ';
    size_t length = readU32(glb, 8);
    size_t rest = (20 + size_t(readU32(glb, 12)) + 3) & ~size_t(3);
    std::vector<uint8_t> out(glb.begin(), glb.begin() + 12);
    auto le32 = [&](uint32_t v) {
        for (int s = 0; s < 32; s += 8) out.push_back(uint8_t(v >> s));
    };
    le32(uint32_t(json.size()));
    out.insert(out.end(), {'J', 'S', 'O', 'N'});
    out.insert(out.end(), json.begin(), json.end());
    if (rest < length) out.insert(out.end(), glb.begin() + std::ptrdiff_t(rest), glb.begin() + std::ptrdiff_t(length));
    uint32_t total = uint32_t(out.size());
    std::memcpy(out.data() + 8, &total, 4);
    return out;
}

// ---------------------------------------------------------------------------------------------
// File access for tinygltf: only the file set, only normalised relative names.

struct FsContext {
    const FileSet* files = nullptr;
    std::string baseDir;
    std::string firstError;  // the first refused or missing reference, reported after parsing
    tinygltf::Model* model = nullptr;
    std::map<int, std::vector<uint8_t>> imageBytes;  // encoded bytes of image i
};

std::optional<std::span<const uint8_t>> lookup(FsContext& ctx, const std::string& path) {
    try {
        std::string name = resolveReference(ctx.baseDir, path);
        auto found = ctx.files->find(name);
        if (!found && ctx.firstError.empty())
            ctx.firstError = "reference '" + path + "' names a file that was not supplied";
        return found;
    } catch (const Error& e) {
        if (ctx.firstError.empty()) ctx.firstError = e.what();
        return std::nullopt;
    }
}

bool fsFileExists(const std::string& path, void* user) {
    auto& ctx = *static_cast<FsContext*>(user);
    // tinygltf also tries "./" + path after the base directory; both normalise to one name.
    return lookup(ctx, path).has_value();
}

std::string fsExpand(const std::string& path, void*) { return path; }

bool fsRead(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    auto& ctx = *static_cast<FsContext*>(user);
    auto found = lookup(ctx, path);
    if (!found) {
        if (err) *err = "not supplied";
        return false;
    }
    out->assign(found->begin(), found->end());
    return true;
}

bool fsWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err = "writing is disabled";
    return false;
}

/// Keeps each image's encoded bytes; decoding happens later (decodeImages), after the limits.
bool keepImageBytes(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                    const unsigned char* bytes, int size, void* user) {
    auto& ctx = *static_cast<FsContext*>(user);
    if (image->bufferView >= 0) {
        // tinygltf passes &buffer[view.byteOffset] with view.byteLength unchecked: check here,
        // before reading a byte.
        const auto& view = ctx.model->bufferViews[size_t(image->bufferView)];
        const auto& buffer = ctx.model->buffers[size_t(view.buffer)].data;
        if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
            if (err)
                *err += "image " + std::to_string(index) + ": buffer view " + std::to_string(image->bufferView) +
                        " exceeds its buffer\n";
            return false;
        }
    }
    if (size < 0) return false;
    ctx.imageBytes[index].assign(bytes, bytes + size);
    return true;
}

std::string firstLine(const std::string& s) {
    size_t start = s.find_first_not_of(" \n\r\t");
    if (start == std::string::npos) return "";
    size_t end = s.find('\n', start);
    return s.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

void splitLines(const std::string& text, std::vector<std::string>& out) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) out.push_back("glTF: " + line);
}

// ---------------------------------------------------------------------------------------------
// Extension values.

const tinygltf::Value* extension(const tinygltf::ExtensionMap& map, const char* name) {
    auto it = map.find(name);
    return it == map.end() || !it->second.IsObject() ? nullptr : &it->second;
}

double number(const tinygltf::Value& object, const char* key, double fallback) {
    if (!object.Has(key)) return fallback;
    const auto& v = object.Get(key);
    if (!v.IsNumber()) return fallback;
    double d = v.GetNumberAsDouble();
    return std::isfinite(d) ? d : fallback;
}

std::vector<double> numbers(const tinygltf::Value& object, const char* key) {
    std::vector<double> out;
    if (!object.Has(key) || !object.Get(key).IsArray()) return out;
    const auto& a = object.Get(key);
    for (size_t i = 0; i < a.ArrayLen(); ++i)
        out.push_back(a.Get(int(i)).IsNumber() ? a.Get(int(i)).GetNumberAsDouble() : 0.0);
    return out;
}

int integer(const tinygltf::Value& object, const char* key, int fallback) {
    if (!object.Has(key) || !object.Get(key).IsNumber()) return fallback;
    double d = object.Get(key).GetNumberAsDouble();
    return d >= 0 && d < 2147483647.0 ? int(d) : fallback;
}

float finiteOr(double v, float fallback) { return std::isfinite(v) ? float(v) : fallback; }
float clamp01(double v, float fallback) { return std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : fallback; }

// ---------------------------------------------------------------------------------------------

class GltfConverter {
  public:
    GltfConverter(const tinygltf::Model& model, const LoadLimits& limits, Scene& scene, FsContext& fs)
        : model_(model), limits_(limits), scene_(scene), fs_(fs), counter_(limits) {}

    void run() {
        checkRequiredExtensions();
        convertImages();
        convertTextures();
        convertMaterials();
        convertMeshes();
        convertNodes();
    }

  private:
    void warn(std::string message) { scene_.warnings.push_back(std::move(message)); }

    void checkRequiredExtensions() {
        static const std::set<std::string> kSupported = {
            "KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_mesh_quantization",
            "EXT_mesh_gpu_instancing", "KHR_materials_unlit", "KHR_draco_mesh_compression",
            "EXT_meshopt_compression"};
        for (const auto& name : model_.extensionsRequired)
            if (!kSupported.count(name))
                throw Error(ErrorCode::Unsupported, "required glTF extension " + name + " is not supported");
    }

    void convertImages() {
        scene_.images.resize(model_.images.size());
        imageOk_.assign(model_.images.size(), false);
        std::vector<size_t> order;  // glTF image of each source
        std::vector<ImageSource> sources;
        for (size_t i = 0; i < model_.images.size(); ++i) {
            const auto& src = model_.images[i];
            Image& dst = scene_.images[i];
            dst.name = !src.uri.empty() && src.uri.rfind("data:", 0) != 0 ? src.uri : "image " + std::to_string(i);
            dst.mimeType = src.mimeType;
            auto it = fs_.imageBytes.find(int(i));
            if (it == fs_.imageBytes.end()) {
                warn("image " + std::to_string(i) + " ('" + dst.name + "') has no data");
                continue;
            }
            sources.push_back({it->second, dst.name});
            order.push_back(i);
        }
        auto decoded = decodeImages(sources, limits_);
        for (size_t k = 0; k < decoded.size(); ++k) {
            size_t i = order[k];
            if (decoded[k].image) {
                std::string mime = scene_.images[i].mimeType;
                scene_.images[i] = std::move(*decoded[k].image);
                scene_.images[i].mimeType = mime;
                imageOk_[i] = true;
            } else {
                warn(decoded[k].problem + "; the texture is ignored");
            }
        }
    }

    static Wrap wrapOf(int mode) {
        if (mode == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return Wrap::ClampToEdge;
        if (mode == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return Wrap::MirroredRepeat;
        return Wrap::Repeat;
    }

    void convertTextures() {
        for (size_t i = 0; i < model_.textures.size(); ++i) {
            const auto& src = model_.textures[i];
            Texture dst;
            if (src.source >= 0 && size_t(src.source) < model_.images.size()) {
                if (imageOk_[size_t(src.source)]) dst.image = src.source;
            } else if (src.source != -1) {
                invalid("texture " + std::to_string(i) + ": image " + std::to_string(src.source) + " does not exist");
            }
            if (src.sampler >= 0) {
                if (size_t(src.sampler) >= model_.samplers.size())
                    invalid("texture " + std::to_string(i) + ": sampler " + std::to_string(src.sampler) +
                            " does not exist");
                const auto& s = model_.samplers[size_t(src.sampler)];
                dst.sampler.wrapS = wrapOf(s.wrapS);
                dst.sampler.wrapT = wrapOf(s.wrapT);
                dst.sampler.magFilter = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ? Filter::Nearest : Filter::Linear;
                dst.sampler.minFilter = (s.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ||
                                         s.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST ||
                                         s.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR)
                                            ? Filter::Nearest
                                            : Filter::Linear;
                dst.sampler.mipmaps = !(s.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ||
                                        s.minFilter == TINYGLTF_TEXTURE_FILTER_LINEAR);
            }
            scene_.textures.push_back(dst);
        }
    }

    TextureRef textureRef(int index, int texCoord, const tinygltf::ExtensionMap& extensions, const std::string& what) {
        TextureRef ref;
        if (index < 0) return ref;
        if (size_t(index) >= model_.textures.size())
            invalid(what + ": texture " + std::to_string(index) + " does not exist");
        ref.texture = index;
        ref.texCoord = texCoord;
        if (const auto* t = extension(extensions, "KHR_texture_transform")) {
            auto offset = numbers(*t, "offset");
            auto scale = numbers(*t, "scale");
            if (offset.size() == 2) ref.transform.offset = {finiteOr(offset[0], 0), finiteOr(offset[1], 0)};
            if (scale.size() == 2) ref.transform.scale = {finiteOr(scale[0], 1), finiteOr(scale[1], 1)};
            ref.transform.rotation = finiteOr(number(*t, "rotation", 0), 0);
            ref.texCoord = integer(*t, "texCoord", ref.texCoord);
        }
        if (ref.texCoord < 0 || ref.texCoord > 1) {
            warn(what + ": TEXCOORD_" + std::to_string(ref.texCoord) + " is not supported; TEXCOORD_0 is used");
            ref.texCoord = 0;
        }
        return ref;
    }

    void convertMaterials() {
        for (size_t i = 0; i < model_.materials.size(); ++i) {
            const auto& src = model_.materials[i];
            const std::string what = "material " + std::to_string(i);
            Material dst;
            dst.name = src.name;
            const auto& pbr = src.pbrMetallicRoughness;
            if (pbr.baseColorFactor.size() == 4)
                dst.baseColorFactor = {clamp01(pbr.baseColorFactor[0], 1), clamp01(pbr.baseColorFactor[1], 1),
                                       clamp01(pbr.baseColorFactor[2], 1), clamp01(pbr.baseColorFactor[3], 1)};
            dst.baseColorTexture = textureRef(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                                              pbr.baseColorTexture.extensions, what);
            dst.metallicFactor = clamp01(pbr.metallicFactor, 1);
            dst.roughnessFactor = clamp01(pbr.roughnessFactor, 1);
            dst.metallicRoughnessTexture = textureRef(pbr.metallicRoughnessTexture.index,
                                                      pbr.metallicRoughnessTexture.texCoord,
                                                      pbr.metallicRoughnessTexture.extensions, what);
            dst.normalTexture = textureRef(src.normalTexture.index, src.normalTexture.texCoord,
                                           src.normalTexture.extensions, what);
            dst.normalScale = finiteOr(src.normalTexture.scale, 1);
            dst.occlusionTexture = textureRef(src.occlusionTexture.index, src.occlusionTexture.texCoord,
                                              src.occlusionTexture.extensions, what);
            dst.occlusionStrength = clamp01(src.occlusionTexture.strength, 1);
            if (src.emissiveFactor.size() == 3)
                dst.emissiveFactor = {clamp01(src.emissiveFactor[0], 0), clamp01(src.emissiveFactor[1], 0),
                                      clamp01(src.emissiveFactor[2], 0)};
            dst.emissiveTexture = textureRef(src.emissiveTexture.index, src.emissiveTexture.texCoord,
                                             src.emissiveTexture.extensions, what);
            if (const auto* e = extension(src.extensions, "KHR_materials_emissive_strength"))
                dst.emissiveStrength = std::max(0.f, finiteOr(number(*e, "emissiveStrength", 1), 1));
            if (src.alphaMode == "MASK")
                dst.alphaMode = AlphaMode::Mask;
            else if (src.alphaMode == "BLEND")
                dst.alphaMode = AlphaMode::Blend;
            else if (src.alphaMode != "OPAQUE" && !src.alphaMode.empty())
                warn(what + ": unknown alphaMode '" + src.alphaMode + "', OPAQUE used");
            dst.alphaCutoff = std::max(0.f, finiteOr(src.alphaCutoff, 0.5f));
            dst.doubleSided = src.doubleSided;
            scene_.materials.push_back(std::move(dst));
        }
    }

    /// glTF's default material: white, metallic 1, roughness 1 (the spec's defaults).
    static Material specDefaultMaterial() {
        Material m;
        m.name = "default";
        return m;
    }

    /// The vertex indices of a primitive's triangles, for every triangle mode.
    std::vector<std::array<uint32_t, 3>> triangles(const tinygltf::Primitive& prim, size_t nVertices,
                                                   const std::string& what) {
        std::vector<uint32_t> idx;
        if (prim.indices >= 0) {
            idx = gltf::readUints(model_, prim.indices, {TINYGLTF_TYPE_SCALAR}, counter_.indexBudget(), what + " indices");
            for (uint32_t v : idx)
                if (v >= nVertices)
                    invalid(what + ": index " + std::to_string(v) + " is out of range for " + std::to_string(nVertices) +
                            " vertices");
        } else {
            idx.resize(nVertices);
            for (size_t i = 0; i < nVertices; ++i) idx[i] = uint32_t(i);
        }
        std::vector<std::array<uint32_t, 3>> tris;
        const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        auto add = [&](uint32_t a, uint32_t b, uint32_t c) {  // strips and fans restart with degenerates
            if (a != b && b != c && a != c) tris.push_back({a, b, c});
        };
        if (mode == TINYGLTF_MODE_TRIANGLES) {
            if (idx.size() % 3 != 0) warn(what + ": index count " + std::to_string(idx.size()) + " is not a multiple of 3");
            tris.reserve(idx.size() / 3);
            // Degenerate list triangles are kept as stored; prepare drops them from the surface.
            for (size_t i = 0; i + 2 < idx.size(); i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
        } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            for (size_t i = 0; i + 2 < idx.size(); ++i)
                if (i % 2 == 0)
                    add(idx[i], idx[i + 1], idx[i + 2]);
                else
                    add(idx[i + 1], idx[i], idx[i + 2]);
        } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
            for (size_t i = 1; i + 1 < idx.size(); ++i) add(idx[0], idx[i], idx[i + 1]);
        }
        return tris;
    }

    template <class T, int N>
    std::vector<T> attribute(const tinygltf::Primitive& prim, const char* name, std::initializer_list<int> types,
                             size_t nVertices, const std::string& what) {
        auto it = prim.attributes.find(name);
        if (it == prim.attributes.end()) return {};
        int nComp = gltf::componentsOf(model_, it->second);
        auto flat = gltf::readFloats(model_, it->second, types, nVertices, what + " " + name);
        if (flat.size() != nVertices * size_t(nComp))
            invalid(what + ": " + name + " has " + std::to_string(flat.size() / size_t(std::max(nComp, 1))) +
                    " elements but POSITION has " + std::to_string(nVertices));
        std::vector<T> out(nVertices);
        for (size_t v = 0; v < nVertices; ++v) {
            float c[4] = {0, 0, 0, 1};
            for (int k = 0; k < std::min(nComp, 4); ++k) c[k] = flat[v * size_t(nComp) + size_t(k)];
            if constexpr (N == 2) out[v] = T{c[0], c[1]};
            if constexpr (N == 3) out[v] = T{c[0], c[1], c[2]};
            if constexpr (N == 4) out[v] = T{c[0], c[1], c[2], c[3]};
        }
        return out;
    }

    std::optional<Primitive> convertPrimitive(const tinygltf::Primitive& prim, const std::string& what) {
        const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
            static const char* kNames[] = {"points", "lines", "line loop", "line strip"};
            warn(what + ": " + (mode >= 0 && mode < 4 ? kNames[mode] : "unknown mode") + " skipped");
            return std::nullopt;
        }
        auto pos = prim.attributes.find("POSITION");
        if (pos == prim.attributes.end()) {
            warn(what + ": no POSITION, skipped");
            return std::nullopt;
        }
        Primitive out;
        if (const auto* draco = extension(prim.extensions, "KHR_draco_mesh_compression")) {
            out = gltf::decodeDracoPrimitive(model_, prim, *draco, counter_, what);
            out.material = materialOf(prim, what);
            return out;
        }
        const size_t nVertices = gltf::accessorCount(model_, pos->second, what + " POSITION");
        counter_.addVertices(nVertices, what);
        out.positions = attribute<Vec3f, 3>(prim, "POSITION", {TINYGLTF_TYPE_VEC3}, nVertices, what);
        out.normals = attribute<Vec3f, 3>(prim, "NORMAL", {TINYGLTF_TYPE_VEC3}, nVertices, what);
        out.texcoords0 = attribute<Vec2f, 2>(prim, "TEXCOORD_0", {TINYGLTF_TYPE_VEC2}, nVertices, what);
        out.texcoords1 = attribute<Vec2f, 2>(prim, "TEXCOORD_1", {TINYGLTF_TYPE_VEC2}, nVertices, what);
        out.tangents = attribute<Vec4f, 4>(prim, "TANGENT", {TINYGLTF_TYPE_VEC4}, nVertices, what);
        out.colors = attribute<Vec4f, 4>(prim, "COLOR_0", {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, nVertices, what);
        out.triangles = triangles(prim, nVertices, what);
        counter_.addStoredTriangles(out.triangles.size(), what);
        out.material = materialOf(prim, what);
        return out;
    }

    int materialOf(const tinygltf::Primitive& prim, const std::string& what) {
        if (prim.material < 0) return defaultMaterial_.index(scene_);
        if (size_t(prim.material) >= model_.materials.size())
            invalid(what + ": material " + std::to_string(prim.material) + " does not exist");
        return prim.material;
    }

    void convertMeshes() {
        for (size_t m = 0; m < model_.meshes.size(); ++m) {
            Mesh mesh;
            mesh.name = model_.meshes[m].name;
            for (size_t p = 0; p < model_.meshes[m].primitives.size(); ++p) {
                auto prim = convertPrimitive(model_.meshes[m].primitives[p],
                                             "mesh " + std::to_string(m) + " primitive " + std::to_string(p));
                if (prim) mesh.primitives.push_back(std::move(*prim));
            }
            scene_.meshes.push_back(std::move(mesh));
        }
    }

    static Mat4f localTransform(const tinygltf::Node& node, size_t index) {
        const std::string what = "node " + std::to_string(index);
        Mat4f m;
        if (!node.matrix.empty()) {
            if (node.matrix.size() != 16) invalid(what + ": matrix has " + std::to_string(node.matrix.size()) + " values");
            for (int i = 0; i < 16; ++i) m.m[size_t(i)] = float(node.matrix[size_t(i)]);
        } else {
            Vec3f t{0, 0, 0}, s{1, 1, 1};
            Vec4f r{0, 0, 0, 1};
            if (!node.translation.empty()) {
                if (node.translation.size() != 3) invalid(what + ": translation needs 3 values");
                t = {float(node.translation[0]), float(node.translation[1]), float(node.translation[2])};
            }
            if (!node.rotation.empty()) {
                if (node.rotation.size() != 4) invalid(what + ": rotation needs 4 values");
                r = {float(node.rotation[0]), float(node.rotation[1]), float(node.rotation[2]), float(node.rotation[3])};
            }
            if (!node.scale.empty()) {
                if (node.scale.size() != 3) invalid(what + ": scale needs 3 values");
                s = {float(node.scale[0]), float(node.scale[1]), float(node.scale[2])};
            }
            m = composeTrs(t, r, s);
        }
        if (!isFinite(m)) invalid(what + ": transform is not finite");
        return m;
    }

    /// World transforms of every node, after checking that the hierarchy is a forest.
    std::vector<Mat4f> worldTransforms() {
        const size_t n = model_.nodes.size();
        if (n > limits_.maxNodes)
            throw Error(ErrorCode::TooLarge, std::to_string(n) + " nodes exceed the limit of " + std::to_string(limits_.maxNodes));
        std::vector<int> parent(n, -1);
        for (size_t i = 0; i < n; ++i)
            for (int c : model_.nodes[i].children) {
                if (c < 0 || size_t(c) >= n)
                    invalid("node " + std::to_string(i) + ": child " + std::to_string(c) + " does not exist");
                if (parent[size_t(c)] != -1 || size_t(c) == i)
                    invalid("node " + std::to_string(c) + " has more than one parent or is its own child (node cycle)");
                parent[size_t(c)] = int(i);
            }
        // Resolve from the roots down; a node never reached lies on a cycle.
        std::vector<Mat4f> world(n);
        std::vector<size_t> depth(n, 0);
        std::vector<char> done(n, 0);
        std::vector<size_t> stack;
        for (size_t i = 0; i < n; ++i)
            if (parent[i] == -1) {
                world[i] = localTransform(model_.nodes[i], i);
                done[i] = 1;
                stack.push_back(i);
            }
        while (!stack.empty()) {
            size_t i = stack.back();
            stack.pop_back();
            for (int c : model_.nodes[i].children) {
                size_t ci = size_t(c);
                depth[ci] = depth[i] + 1;
                if (depth[ci] >= limits_.maxNodeDepth)
                    throw Error(ErrorCode::TooLarge, "node hierarchy deeper than " + std::to_string(limits_.maxNodeDepth));
                world[ci] = world[i] * localTransform(model_.nodes[ci], ci);
                done[ci] = 1;
                stack.push_back(ci);
            }
        }
        for (size_t i = 0; i < n; ++i)
            if (!done[i]) invalid("node " + std::to_string(i) + " is part of a node cycle");
        return world;
    }

    std::vector<int> rootNodes() const {
        std::vector<int> roots;
        if (!model_.scenes.empty()) {
            int s = model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size() ? model_.defaultScene : 0;
            for (int r : model_.scenes[size_t(s)].nodes) {
                if (r < 0 || size_t(r) >= model_.nodes.size())
                    invalid("scene " + std::to_string(s) + ": node " + std::to_string(r) + " does not exist");
                roots.push_back(r);
            }
        } else {
            std::vector<char> isChild(model_.nodes.size(), 0);
            for (const auto& node : model_.nodes)
                for (int c : node.children) isChild[size_t(c)] = 1;
            for (size_t i = 0; i < model_.nodes.size(); ++i)
                if (!isChild[i]) roots.push_back(int(i));
        }
        return roots;
    }

    void addInstance(int mesh, const Mat4f& transform) {
        if (scene_.instances.size() >= limits_.maxInstances)
            throw Error(ErrorCode::TooLarge, "more than " + std::to_string(limits_.maxInstances) + " instances");
        counter_.addWorldTriangles(meshTriangles_[size_t(mesh)], "instances");
        scene_.instances.push_back({mesh, transform, determinant3x3(transform) < 0});
    }

    /// EXT_mesh_gpu_instancing: one instance per TRS row, under the node's transform.
    bool addGpuInstances(const tinygltf::Node& node, size_t index, int mesh, const Mat4f& world) {
        const auto* ext = extension(node.extensions, "EXT_mesh_gpu_instancing");
        if (!ext || !ext->Has("attributes") || !ext->Get("attributes").IsObject()) return false;
        const auto& attrs = ext->Get("attributes");
        const std::string what = "node " + std::to_string(index) + " EXT_mesh_gpu_instancing";
        const size_t maxCount = limits_.maxInstances;
        auto read = [&](const char* key, int type) -> std::vector<float> {
            int acc = integer(attrs, key, -1);
            if (acc < 0) return {};
            return gltf::readFloats(model_, acc, {type}, maxCount, what + " " + key);
        };
        auto t = read("TRANSLATION", TINYGLTF_TYPE_VEC3);
        auto r = read("ROTATION", TINYGLTF_TYPE_VEC4);
        auto s = read("SCALE", TINYGLTF_TYPE_VEC3);
        size_t count = std::max({t.size() / 3, r.size() / 4, s.size() / 3});
        if ((!t.empty() && t.size() / 3 != count) || (!r.empty() && r.size() / 4 != count) ||
            (!s.empty() && s.size() / 3 != count))
            invalid(what + ": attributes have different counts");
        for (size_t i = 0; i < count; ++i) {
            Vec3f ti = t.empty() ? Vec3f{0, 0, 0} : Vec3f{t[3 * i], t[3 * i + 1], t[3 * i + 2]};
            Vec4f ri = r.empty() ? Vec4f{0, 0, 0, 1} : Vec4f{r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]};
            Vec3f si = s.empty() ? Vec3f{1, 1, 1} : Vec3f{s[3 * i], s[3 * i + 1], s[3 * i + 2]};
            addInstance(mesh, world * composeTrs(ti, ri, si));
        }
        return true;
    }

    /// A skinned mesh in the pose its skeleton's nodes give (glTF ignores the mesh node's own
    /// transform): each vertex blended by Σ w · world(joint) · inverseBind.
    int skinnedMesh(int meshIndex, int skinIndex, const std::vector<Mat4f>& world, const std::string& what) {
        if (skinIndex < 0 || size_t(skinIndex) >= model_.skins.size())
            invalid(what + ": skin " + std::to_string(skinIndex) + " does not exist");
        const auto& skin = model_.skins[size_t(skinIndex)];
        std::vector<Mat4f> joint(skin.joints.size());
        std::vector<float> ibm;
        if (skin.inverseBindMatrices >= 0)
            ibm = gltf::readFloats(model_, skin.inverseBindMatrices, {TINYGLTF_TYPE_MAT4}, skin.joints.size(),
                                   what + " inverseBindMatrices");
        for (size_t j = 0; j < skin.joints.size(); ++j) {
            int node = skin.joints[j];
            if (node < 0 || size_t(node) >= world.size())
                invalid(what + ": joint node " + std::to_string(node) + " does not exist");
            Mat4f inv;
            if (ibm.size() >= 16 * (j + 1)) std::copy_n(ibm.begin() + std::ptrdiff_t(16 * j), 16, inv.m.begin());
            joint[j] = world[size_t(node)] * inv;
        }
        const auto& srcMesh = model_.meshes[size_t(meshIndex)];
        Mesh mesh = scene_.meshes[size_t(meshIndex)];
        size_t kept = 0;
        for (size_t p = 0; p < srcMesh.primitives.size(); ++p) {
            const auto& prim = srcMesh.primitives[p];
            if (prim.attributes.find("POSITION") == prim.attributes.end()) continue;
            int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
                continue;
            Primitive& dst = mesh.primitives[kept++];
            auto ji = prim.attributes.find("JOINTS_0");
            auto wi = prim.attributes.find("WEIGHTS_0");
            if (ji == prim.attributes.end() || wi == prim.attributes.end()) continue;
            if (extension(prim.extensions, "KHR_draco_mesh_compression")) {
                warn(what + ": skinning of Draco-compressed primitives is not supported; shown in bind pose");
                continue;
            }
            const size_t n = dst.positions.size();
            auto joints = gltf::readUints(model_, ji->second, {TINYGLTF_TYPE_VEC4}, n, what + " JOINTS_0");
            auto weights = gltf::readFloats(model_, wi->second, {TINYGLTF_TYPE_VEC4}, n, what + " WEIGHTS_0");
            if (joints.size() != 4 * n || weights.size() != 4 * n)
                invalid(what + ": JOINTS_0 or WEIGHTS_0 count differs from POSITION");
            for (size_t v = 0; v < n; ++v) {
                Mat4f blend;
                blend.m.fill(0);
                float total = 0;
                for (int k = 0; k < 4; ++k) {
                    uint32_t j = joints[4 * v + size_t(k)];
                    float w = weights[4 * v + size_t(k)];
                    if (w == 0) continue;
                    if (j >= joint.size())
                        invalid(what + ": joint " + std::to_string(j) + " out of range for " + std::to_string(joint.size()));
                    for (int e = 0; e < 16; ++e) blend.m[size_t(e)] += w * joint[j].m[size_t(e)];
                    total += w;
                }
                if (total <= 0) continue;
                dst.positions[v] = transformPoint(blend, dst.positions[v]);
                if (!dst.normals.empty()) dst.normals[v] = transformNormal(blend, dst.normals[v]);
            }
            dst.tangents.clear();  // skinned tangents would need re-orthogonalising; the renderer derives them
        }
        if (skinUses_[size_t(meshIndex)] == 1 && !plainUse_[size_t(meshIndex)]) {
            // The only use of this mesh: pose it in place rather than keep an unused bind-space copy.
            scene_.meshes[size_t(meshIndex)] = std::move(mesh);
            return meshIndex;
        }
        scene_.meshes.push_back(std::move(mesh));
        meshTriangles_.push_back(meshTriangles_[size_t(meshIndex)]);
        return int(scene_.meshes.size() - 1);
    }

    /// How each mesh is used: by how many distinct skins, and whether also without one.
    void countMeshUses() {
        skinUses_.assign(model_.meshes.size(), 0);
        plainUse_.assign(model_.meshes.size(), false);
        std::set<std::pair<int, int>> seen;
        for (const auto& node : model_.nodes) {
            if (node.mesh < 0 || size_t(node.mesh) >= model_.meshes.size()) continue;
            if (node.skin < 0) plainUse_[size_t(node.mesh)] = true;
            else if (seen.insert({node.mesh, node.skin}).second) ++skinUses_[size_t(node.mesh)];
        }
    }

    void convertNodes() {
        for (const auto& mesh : scene_.meshes) {
            size_t n = 0;
            for (const auto& p : mesh.primitives) n += p.triangles.size();
            meshTriangles_.push_back(n);
        }
        std::vector<Mat4f> world = worldTransforms();
        countMeshUses();
        std::map<std::pair<int, int>, int> skinned;  // (mesh, skin) → posed copy
        std::vector<int> stack = rootNodes();
        std::reverse(stack.begin(), stack.end());
        while (!stack.empty()) {
            size_t i = size_t(stack.back());
            stack.pop_back();
            const auto& node = model_.nodes[i];
            const std::string what = "node " + std::to_string(i);
            if (node.mesh >= 0) {
                if (size_t(node.mesh) >= model_.meshes.size())
                    invalid(what + ": mesh " + std::to_string(node.mesh) + " does not exist");
                if (node.skin >= 0) {
                    auto key = std::make_pair(node.mesh, node.skin);
                    auto it = skinned.find(key);
                    int posed = it != skinned.end() ? it->second : skinnedMesh(node.mesh, node.skin, world, what);
                    skinned[key] = posed;
                    addInstance(posed, Mat4f::identity());
                } else if (!addGpuInstances(node, i, node.mesh, world[i])) {
                    addInstance(node.mesh, world[i]);
                }
            }
            if (node.camera >= 0) addCamera(node.camera, world[i], what);
            for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back(*c);
        }
    }

    void addCamera(int index, const Mat4f& world, const std::string& what) {
        if (size_t(index) >= model_.cameras.size()) invalid(what + ": camera " + std::to_string(index) + " does not exist");
        const auto& src = model_.cameras[size_t(index)];
        Camera cam;
        cam.name = src.name;
        cam.transform = world;
        if (src.type == "orthographic") {
            cam.perspective = false;
            cam.xmag = finiteOr(src.orthographic.xmag, 1);
            cam.ymag = finiteOr(src.orthographic.ymag, 1);
            cam.znear = finiteOr(src.orthographic.znear, 0);
            cam.zfar = finiteOr(src.orthographic.zfar, 0);
        } else {
            cam.yfov = finiteOr(src.perspective.yfov, 0.8f);
            cam.aspectRatio = finiteOr(src.perspective.aspectRatio, 0);
            cam.znear = finiteOr(src.perspective.znear, 0.01f);
            cam.zfar = finiteOr(src.perspective.zfar, 0);
        }
        scene_.cameras.push_back(cam);
    }

    const tinygltf::Model& model_;
    const LoadLimits& limits_;
    Scene& scene_;
    FsContext& fs_;
    SceneCounter counter_;
    std::vector<bool> imageOk_;
    std::vector<size_t> meshTriangles_;
    std::vector<int> skinUses_;
    std::vector<bool> plainUse_;
    DefaultMaterial defaultMaterial_{specDefaultMaterial()};
};

}  // namespace

Scene loadGltf(std::span<const uint8_t> bytes, bool binary, const FileSet& files, const std::string& baseDir,
               const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    size_t length = binary ? validateGlb(bytes) : bytes.size();
    if (!binary && bytes.empty()) invalid("glTF: empty file");

    const std::string_view jsonText =
        binary ? glbJson(bytes) : std::string_view(reinterpret_cast<const char*>(bytes.data()), length);
    checkJsonNesting(jsonText, kMaxJsonNesting);
    std::vector<uint8_t> patched;
    if (auto json = gltf::patchJsonForTinygltf(jsonText)) {
        patched = binary ? rebuildGlb(bytes, *json) : std::vector<uint8_t>(json->begin(), json->end());
        bytes = patched;
        length = patched.size();
    }

    tinygltf::Model model;
    FsContext fs;
    fs.files = &files;
    fs.baseDir = baseDir;
    fs.model = &model;
    tinygltf::TinyGLTF parser;
    parser.SetFsCallbacks({&fsFileExists, &fsExpand, &fsRead, &fsWrite, &fs});
    parser.SetImageLoader(&keepImageBytes, &fs);
    std::string err, warn;
    bool ok = binary ? parser.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(length), "")
                     : parser.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                                  unsigned(length), "");
    if (!fs.firstError.empty()) invalid(fs.firstError);
    if (!ok) invalid("glTF: " + (firstLine(err).empty() ? std::string("cannot be parsed") : firstLine(err)));

    gltf::decodeMeshoptViews(model, limits);

    Scene scene;
    scene.format = binary ? ModelFormat::Glb : ModelFormat::Gltf;
    splitLines(warn, scene.warnings);
    GltfConverter(model, limits, scene, fs).run();
    return scene;
}

}  // namespace vantage::engine
