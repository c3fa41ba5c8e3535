// The scene model both loaders produce: meshes, materials in glTF metallic-roughness terms,
// decoded textures, instances with world transforms, and the model's own cameras.
#pragma once

#include "vantage/engine/core/math.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vantage::engine {

/// The file format a Scene was read from. Its up convention (ALGORITHM.md): glTF/GLB +Y, OBJ,
/// PLY and OFF +Y, STL and 3MF +Z.
enum class ModelFormat { Gltf, Glb, Obj, Stl, Ply, Off, ThreeMf };

/// "gltf", "glb", "obj", "stl", "ply", "off" or "3mf".
const char* modelFormatName(ModelFormat);

/// Decoded image, 8 bits per channel, rows top to bottom. #pixels = width * height * channels.
struct Image {
    std::string name;     // the URI, or "image N" for embedded data
    std::string mimeType;
    int width = 0, height = 0, channels = 0;
    std::vector<uint8_t> pixels;
};

enum class Wrap { Repeat, ClampToEdge, MirroredRepeat };
enum class Filter { Nearest, Linear };

/// glTF sampler settings. Minification keeps whether mipmaps are asked for.
struct Sampler {
    Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
    Filter magFilter = Filter::Linear, minFilter = Filter::Linear;
    bool mipmaps = true;
};

struct Texture {
    int image = -1;  // index into Scene::images; -1 when its image could not be used
    Sampler sampler;
};

/// KHR_texture_transform: uv' = T * R * S * uv.
struct TextureTransform {
    Vec2f offset{0, 0};
    float rotation = 0;  // radians, counter-clockwise
    Vec2f scale{1, 1};
    bool operator==(const TextureTransform&) const = default;
};

struct TextureRef {
    int texture = -1;  // index into Scene::textures; -1 = none
    int texCoord = 0;  // which TEXCOORD_n set (0 or 1)
    TextureTransform transform;
    bool present() const { return texture >= 0; }
};

enum class AlphaMode { Opaque, Mask, Blend };

/// glTF 2.0 metallic-roughness material; OBJ/MTL materials are mapped onto it.
struct Material {
    std::string name;
    Vec4f baseColorFactor{1, 1, 1, 1};  // linear RGB + alpha
    TextureRef baseColorTexture;        // sRGB
    float metallicFactor = 1, roughnessFactor = 1;
    TextureRef metallicRoughnessTexture;  // B = metal, G = roughness
    TextureRef normalTexture;
    float normalScale = 1;
    TextureRef occlusionTexture;
    float occlusionStrength = 1;
    Vec3f emissiveFactor{0, 0, 0};
    TextureRef emissiveTexture;  // sRGB
    float emissiveStrength = 1;  // KHR_materials_emissive_strength
    // From OBJ/MTL only (glTF leaves them empty): single-channel maps read from red.
    TextureRef roughnessTexture;  // map_Pr
    TextureRef metallicTexture;   // map_Pm
    TextureRef bumpTexture;       // bump / map_bump: a height map, not a normal map
    float bumpScale = 1;          // -bm
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;
    bool doubleSided = false;
};

/// One drawable piece: triangles sharing a material, or (`points`) a point set: a point cloud,
/// every position a point, `triangles` empty. Attribute arrays are empty or #V long.
struct Primitive {
    std::vector<Vec3f> positions;                    // #V
    std::vector<Vec3f> normals;                      // #V or empty
    std::vector<Vec2f> texcoords0, texcoords1;       // #V or empty
    std::vector<Vec4f> tangents;                     // #V or empty; w = bitangent sign
    std::vector<Vec4f> colors;                       // #V or empty; linear RGBA
    std::vector<std::array<uint32_t, 3>> triangles;  // #F, indices into positions
    int material = -1;                               // index into Scene::materials
    bool points = false;                             // a point set: drawn as points, no triangles
};

struct Mesh {
    std::string name;
    std::vector<Primitive> primitives;
};

/// One placement of a mesh in the world. Many instances may share a mesh.
struct Instance {
    int mesh = -1;
    Mat4f transform;          // mesh space → world space
    bool flipsWinding = false;  // negative determinant: front faces are reversed
};

struct Camera {
    std::string name;
    bool perspective = true;
    float yfov = 0.8f, aspectRatio = 0, znear = 0.01f, zfar = 0;  // perspective (zfar 0 = infinite)
    float xmag = 1, ymag = 1;                                     // orthographic
    Mat4f transform;                                              // camera → world
};

struct Scene {
    ModelFormat format = ModelFormat::Glb;
    std::vector<Mesh> meshes;
    std::vector<Material> materials;  // every primitive's material index is valid
    std::vector<Texture> textures;
    std::vector<Image> images;
    std::vector<Instance> instances;
    std::vector<Camera> cameras;
    std::vector<std::string> warnings;

    size_t primitiveCount() const;
    /// Triangles as stored, each mesh once.
    size_t storedTriangleCount() const;
    /// Triangles in the world, every instance expanded.
    size_t worldTriangleCount() const;
    size_t storedVertexCount() const;
    /// Points of the point-set primitives in the world, every instance expanded.
    size_t worldPointCount() const;
};

}  // namespace vantage::engine
