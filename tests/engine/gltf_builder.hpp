// Builds small glTF / GLB files in code, so tests know every byte of their input.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace vantage::test {

std::string base64(const std::vector<uint8_t>& bytes);
/// CRC-32 (ISO-HDLC), as PNG chunks need.
uint32_t crc32(const uint8_t* data, size_t n);
/// A PNG whose header claims width × height pixels (no image data follows).
std::vector<uint8_t> pngHeader(uint32_t width, uint32_t height);
/// A valid 2 × 2 RGBA PNG (stored, uncompressed deflate).
std::vector<uint8_t> tinyPng();

struct GltfBuilder {
    std::vector<uint8_t> bin;
    std::vector<std::string> bufferViews, accessors, meshes, nodes, materials, textures, images, samplers;
    std::string scenes = "";             // empty: one scene with every root node listed in `roots`
    std::vector<int> roots;
    std::string extensionsRequired = "";  // JSON array text, e.g. ["X"]
    std::string bufferUri = "";           // empty: data URI (gltf) or BIN chunk (glb)
    std::vector<std::string> extraBuffers;  // JSON of buffers 1, 2, …

    int addView(const void* data, size_t bytes, int stride = 0);
    int addAccessor(int view, int componentType, size_t count, const char* type, bool normalized = false,
                    size_t byteOffset = 0);
    int addFloats(const std::vector<float>& values, const char* type);
    int addIndices16(const std::vector<uint16_t>& values);
    int addMesh(const std::string& primitivesJson);
    int addNode(const std::string& nodeJson, bool root = true);

    std::string json(bool forGlb) const;
    std::vector<uint8_t> gltf() const;  // .gltf text with the buffer as a data URI (or bufferUri)
    std::vector<uint8_t> glb() const;
};

/// A unit quad in the XY plane (4 vertices, 2 triangles), as a primitive JSON over `b`.
std::string quadPrimitive(GltfBuilder& b, const std::string& extra = "");

}  // namespace vantage::test
