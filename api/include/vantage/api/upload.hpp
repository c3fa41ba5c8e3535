// What a request uploads becomes the loader's whole file set: a raw body with its content type,
// or multipart/form-data with one part per file. Names are checked here (no "..", no absolute
// paths), so nothing outside the upload can be named.
#pragma once

#include "vantage/engine/load/file_set.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace vantage::api {

struct UploadPart {
    std::string fieldName, fileName, contentType;
    std::string content;
};

struct Upload {
    engine::MemoryFileSet files;
    std::string entry;   // the model file among them
    std::string sha256;  // of the names and bytes of every file, in name order
    size_t bytes = 0;
};

/// A raw body: model/gltf-binary, model/gltf+json (embedded buffers), model/obj, or
/// application/octet-stream holding a GLB. Other types throw engine::Error(Unsupported).
Upload uploadFromBody(std::string_view contentType, std::string body);

/// multipart/form-data parts: each part is a file named by its filename (else its field name);
/// exactly one .glb, .gltf or .obj among them is the model.
Upload uploadFromParts(const std::vector<UploadPart>&);

/// Lower-case hex SHA-256 (OpenSSL).
std::string sha256Hex(std::string_view bytes);

}  // namespace vantage::api
