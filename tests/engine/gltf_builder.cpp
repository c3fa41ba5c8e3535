#include "gltf_builder.hpp"

namespace vantage::test {

std::string base64(const std::vector<uint8_t>& in) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        uint32_t v = uint32_t(in[i]) << 16 | uint32_t(in[i + 1]) << 8 | in[i + 2];
        out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += k[v & 63];
    }
    if (i + 1 == in.size()) {
        uint32_t v = uint32_t(in[i]) << 16;
        out += k[v >> 18], out += k[(v >> 12) & 63], out += "==";
    } else if (i + 2 == in.size()) {
        uint32_t v = uint32_t(in[i]) << 16 | uint32_t(in[i + 1]) << 8;
        out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += '=';
    }
    return out;
}

uint32_t crc32(const uint8_t* data, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        c ^= data[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

namespace {
void be32(std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
}
void chunk(std::vector<uint8_t>& png, const char* type, const std::vector<uint8_t>& data) {
    be32(png, uint32_t(data.size()));
    std::vector<uint8_t> body(type, type + 4);
    body.insert(body.end(), data.begin(), data.end());
    png.insert(png.end(), body.begin(), body.end());
    be32(png, crc32(body.data(), body.size()));
}
std::vector<uint8_t> ihdr(uint32_t w, uint32_t h) {
    std::vector<uint8_t> d;
    be32(d, w);
    be32(d, h);
    d.insert(d.end(), {8, 6, 0, 0, 0});  // 8-bit RGBA
    return d;
}
uint32_t adler32(const std::vector<uint8_t>& d) {
    uint32_t a = 1, b = 0;
    for (uint8_t x : d) a = (a + x) % 65521, b = (b + a) % 65521;
    return b << 16 | a;
}
}  // namespace

std::vector<uint8_t> pngHeader(uint32_t width, uint32_t height) {
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    chunk(png, "IHDR", ihdr(width, height));
    chunk(png, "IDAT", {0x78, 0x01, 0x01, 0x00, 0x00, 0xFF, 0xFF, 0, 0, 0, 1});
    chunk(png, "IEND", {});
    return png;
}

std::vector<uint8_t> tinyPng() {
    // Two rows: filter byte + 2 RGBA pixels. Red, green / blue, white.
    std::vector<uint8_t> raw = {0, 255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 0, 255, 255, 255, 255, 255, 255};
    std::vector<uint8_t> z = {0x78, 0x01, 0x01, uint8_t(raw.size()), 0, uint8_t(~raw.size()), 0xFF};
    z.insert(z.end(), raw.begin(), raw.end());
    be32(z, adler32(raw));
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    chunk(png, "IHDR", ihdr(2, 2));
    chunk(png, "IDAT", z);
    chunk(png, "IEND", {});
    return png;
}

int GltfBuilder::addView(const void* data, size_t bytes, int stride) {
    while (bin.size() % 4) bin.push_back(0);
    size_t offset = bin.size();
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + bytes);
    std::string v = "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) + ",\"byteLength\":" + std::to_string(bytes);
    if (stride) v += ",\"byteStride\":" + std::to_string(stride);
    bufferViews.push_back(v + "}");
    return int(bufferViews.size() - 1);
}

int GltfBuilder::addAccessor(int view, int componentType, size_t count, const char* type, bool normalized,
                             size_t byteOffset) {
    std::string a = "{\"bufferView\":" + std::to_string(view) + ",\"componentType\":" + std::to_string(componentType) +
                    ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"";
    if (byteOffset) a += ",\"byteOffset\":" + std::to_string(byteOffset);
    if (normalized) a += ",\"normalized\":true";
    accessors.push_back(a + "}");
    return int(accessors.size() - 1);
}

int GltfBuilder::addFloats(const std::vector<float>& values, const char* type) {
    int n = std::string(type) == "VEC2" ? 2 : std::string(type) == "VEC3" ? 3 : std::string(type) == "VEC4" ? 4 : 1;
    int view = addView(values.data(), values.size() * 4);
    return addAccessor(view, 5126, values.size() / size_t(n), type);
}

int GltfBuilder::addIndices16(const std::vector<uint16_t>& values) {
    int view = addView(values.data(), values.size() * 2);
    return addAccessor(view, 5123, values.size(), "SCALAR");
}

int GltfBuilder::addMesh(const std::string& primitivesJson) {
    meshes.push_back("{\"primitives\":[" + primitivesJson + "]}");
    return int(meshes.size() - 1);
}

int GltfBuilder::addNode(const std::string& nodeJson, bool root) {
    nodes.push_back(nodeJson);
    if (root) roots.push_back(int(nodes.size() - 1));
    return int(nodes.size() - 1);
}

namespace {
std::string join(const std::vector<std::string>& parts) {
    std::string s;
    for (size_t i = 0; i < parts.size(); ++i) s += (i ? "," : "") + parts[i];
    return s;
}
}  // namespace

std::string GltfBuilder::json(bool forGlb) const {
    std::string s = "{\"asset\":{\"version\":\"2.0\"}";
    if (!extensionsRequired.empty())
        s += ",\"extensionsRequired\":" + extensionsRequired + ",\"extensionsUsed\":" + extensionsRequired;
    std::string buffer = "{\"byteLength\":" + std::to_string(bin.size());
    std::string uri;
    for (char c : bufferUri) uri += c == '\\' ? std::string("\\\\") : std::string(1, c);
    if (!bufferUri.empty()) buffer += ",\"uri\":\"" + uri + "\"";
    else if (!forGlb) buffer += ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) + "\"";
    if (!bin.empty() || !bufferUri.empty()) {
        s += ",\"buffers\":[" + buffer + "}";
        for (const auto& b : extraBuffers) s += "," + b;
        s += "]";
    }
    auto section = [&](const char* name, const std::vector<std::string>& parts) {
        if (!parts.empty()) s += std::string(",\"") + name + "\":[" + join(parts) + "]";
    };
    section("bufferViews", bufferViews);
    section("accessors", accessors);
    section("meshes", meshes);
    section("nodes", nodes);
    section("materials", materials);
    section("textures", textures);
    section("images", images);
    section("samplers", samplers);
    if (!scenes.empty()) {
        s += ",\"scenes\":" + scenes + ",\"scene\":0";
    } else {
        std::vector<std::string> r;
        for (int i : roots) r.push_back(std::to_string(i));
        s += ",\"scenes\":[{\"nodes\":[" + join(r) + "]}],\"scene\":0";
    }
    return s + "}";
}

std::vector<uint8_t> GltfBuilder::gltf() const {
    std::string j = json(false);
    return {j.begin(), j.end()};
}

std::vector<uint8_t> GltfBuilder::glb() const {
    std::string j = json(true);
    while (j.size() % 4) j += ' ';
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> out;
    auto le32 = [&](uint32_t v) {
        for (int s = 0; s < 32; s += 8) out.push_back(uint8_t(v >> s));
    };
    uint32_t total = 12 + 8 + uint32_t(j.size()) + (b.empty() ? 0 : 8 + uint32_t(b.size()));
    out.insert(out.end(), {'g', 'l', 'T', 'F'});
    le32(2);
    le32(total);
    le32(uint32_t(j.size()));
    out.insert(out.end(), {'J', 'S', 'O', 'N'});
    out.insert(out.end(), j.begin(), j.end());
    if (!b.empty()) {
        le32(uint32_t(b.size()));
        out.insert(out.end(), {'B', 'I', 'N', 0});
        out.insert(out.end(), b.begin(), b.end());
    }
    return out;
}

std::string quadPrimitive(GltfBuilder& b, const std::string& extra) {
    int pos = b.addFloats({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, "VEC3");
    int idx = b.addIndices16({0, 1, 2, 0, 2, 3});
    return "{\"attributes\":{\"POSITION\":" + std::to_string(pos) + "},\"indices\":" + std::to_string(idx) + extra + "}";
}

}  // namespace vantage::test
