#include "vantage/api/upload.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cstring>
#include <map>

namespace vantage::api {
namespace {

using engine::Error;
using engine::ErrorCode;

std::string mediaType(std::string_view contentType) {
    std::string t(contentType.substr(0, contentType.find(';')));
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return t;
}

std::string extensionOf(const std::string& name) {
    size_t dot = name.rfind('.');
    std::string e = dot == std::string::npos ? "" : name.substr(dot);
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

/// The file name an upload of this format gets ("model.stl", …).
std::string modelName(engine::ModelFormat f) { return std::string("model.") + engine::modelFormatName(f); }

std::span<const uint8_t> bytesOf(std::string_view s) { return {reinterpret_cast<const uint8_t*>(s.data()), s.size()}; }

/// The format a raw body's declared type names, when its content did not tell; nullopt for a
/// type that names no model format (application/octet-stream: the content must say).
std::optional<engine::ModelFormat> formatOfType(const std::string& type) {
    using engine::ModelFormat;
    if (type == "model/gltf-binary") return ModelFormat::Glb;
    if (type == "model/gltf+json") return ModelFormat::Gltf;
    if (type == "model/obj" || type == "text/plain") return ModelFormat::Obj;
    if (type == "model/stl" || type == "model/x.stl-ascii" || type == "model/x.stl-binary" || type == "application/sla")
        return ModelFormat::Stl;
    if (type == "model/3mf") return ModelFormat::ThreeMf;
    return std::nullopt;
}

bool acceptedType(const std::string& type) { return formatOfType(type) || type == "application/octet-stream"; }

/// Extensions of the model files a multipart upload may hold (one of them is the entry).
bool isModelExtension(const std::string& ext) {
    for (const char* e : {".glb", ".gltf", ".obj", ".stl", ".ply", ".off", ".3mf"})
        if (ext == e) return true;
    return false;
}

/// Extensions of the files a model references (buffers, materials, images): never the entry,
/// whatever their bytes look like.
bool isResourceExtension(const std::string& ext) {
    for (const char* e : {".bin", ".mtl", ".png", ".jpg", ".jpeg", ".webp", ".ktx2", ".dds", ".tga", ".bmp", ".gif",
                          ".tif", ".tiff", ".hdr", ".exr", ".txt", ".md", ".json"})
        if (ext == e) return true;
    return false;
}

/// SHA-256 over each file's name, length and bytes, in name order.
class SetHasher {
  public:
    SetHasher() : ctx_(EVP_MD_CTX_new()) {
        if (!ctx_ || EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) != 1) throw Error(ErrorCode::Internal, "SHA-256 unavailable");
    }
    ~SetHasher() { EVP_MD_CTX_free(ctx_); }
    void add(std::string_view name, std::string_view bytes) {
        uint64_t sizes[2] = {name.size(), bytes.size()};
        EVP_DigestUpdate(ctx_, sizes, sizeof sizes);
        EVP_DigestUpdate(ctx_, name.data(), name.size());
        EVP_DigestUpdate(ctx_, bytes.data(), bytes.size());
    }
    std::string hex() {
        unsigned char md[EVP_MAX_MD_SIZE];
        unsigned len = 0;
        EVP_DigestFinal_ex(ctx_, md, &len);
        static constexpr char digits[] = "0123456789abcdef";
        std::string out;
        for (unsigned i = 0; i < len; ++i) out += digits[md[i] >> 4], out += digits[md[i] & 15];
        return out;
    }

  private:
    EVP_MD_CTX* ctx_;
};

}  // namespace

std::string sha256Hex(std::string_view bytes) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned len = 0;
    if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1) throw Error(ErrorCode::Internal, "SHA-256 failed");
    static constexpr char digits[] = "0123456789abcdef";
    std::string out;
    for (unsigned i = 0; i < len; ++i) out += digits[md[i] >> 4], out += digits[md[i] & 15];
    return out;
}

Upload uploadFromBody(std::string_view contentType, std::string body) {
    const std::string type = mediaType(contentType);
    if (type.rfind("multipart/", 0) == 0) throw Error(ErrorCode::InvalidInput, "a multipart body without parts");
    if (!acceptedType(type))
        throw Error(ErrorCode::Unsupported, "content type '" + std::string(contentType) +
                                                "' is not model/gltf-binary, model/gltf+json, model/obj, model/stl, model/3mf, "
                                                "application/octet-stream or multipart/form-data");
    if (body.empty()) throw Error(ErrorCode::InvalidInput, "the request body is empty");
    // The content decides; the declared type is only a hint for what has no magic (OBJ, ASCII STL).
    auto format = engine::detectFormatByContent(bytesOf(body));
    if (!format) format = formatOfType(type);
    if (!format) format = engine::detectFormat("", bytesOf(body));  // "solid …", a JSON object
    if (!format)
        throw Error(ErrorCode::Unsupported, "the format of an application/octet-stream body cannot be told from its content "
                                            "(glTF, GLB, STL, PLY, OFF and 3MF can; OBJ needs model/obj)");
    const std::string name = modelName(*format);
    Upload u;
    SetHasher h;
    h.add(name, body);
    u.sha256 = h.hex();
    u.bytes = body.size();
    u.entry = name;
    u.files.add(name, std::string_view(body));
    return u;
}

Upload uploadFromParts(const std::vector<UploadPart>& parts) {
    std::map<std::string, const UploadPart*> byName;
    for (const auto& p : parts) {
        std::string raw = !p.fileName.empty() ? p.fileName : p.fieldName;
        if (raw.empty()) throw Error(ErrorCode::InvalidInput, "a multipart part has neither a filename nor a name");
        std::string name = engine::normalizeReference(raw);  // refuses "..", absolute paths, schemes
        if (!byName.emplace(name, &p).second) throw Error(ErrorCode::InvalidInput, "the file '" + name + "' is uploaded twice");
    }
    Upload u;
    SetHasher h;
    for (const auto& [name, part] : byName) {
        const std::string ext = extensionOf(name);
        // A model by its extension, or by its content when its name says nothing it is.
        const bool model = isModelExtension(ext) ||
                           (!isResourceExtension(ext) && engine::detectFormatByContent(bytesOf(part->content)).has_value());
        if (model) {
            if (!u.entry.empty())
                throw Error(ErrorCode::InvalidInput, "several models in one upload ('" + u.entry + "' and '" + name + "')");
            u.entry = name;
        }
        h.add(name, part->content);
        u.bytes += part->content.size();
        u.files.add(name, std::string_view(part->content));
    }
    if (u.entry.empty())
        throw Error(ErrorCode::Unsupported, "no model (.glb, .gltf, .obj, .stl, .ply, .off or .3mf, or a file whose content is one) "
                                            "among the uploaded parts");
    u.sha256 = h.hex();
    return u;
}

}  // namespace vantage::api
