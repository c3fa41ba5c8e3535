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

/// A raw body: model/gltf-binary, model/gltf+json (embedded buffers), model/obj, model/stl,
/// model/3mf or application/octet-stream. The content decides the format where it can (GLB,
/// PLY, OFF, 3MF, binary STL, then ASCII STL and glTF JSON); the declared type only names what
/// has no magic (OBJ). Other types, and octet-streams of no telling content, throw
/// engine::Error(Unsupported).
Upload uploadFromBody(std::string_view contentType, std::string body);

/// multipart/form-data parts: each part is a file named by its filename (else its field name);
/// exactly one model among them (by extension: .glb .gltf .obj .stl .ply .off .3mf; or by
/// content, for a part whose extension is not a buffer's, material's or image's).
Upload uploadFromParts(const std::vector<UploadPart>&);

/// Lower-case hex SHA-256 (OpenSSL).
std::string sha256Hex(std::string_view bytes);

}  // namespace vantage::api
