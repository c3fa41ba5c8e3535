// The files a load may read: the uploaded ones, by name. Nothing else is ever opened.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::engine {

/// Turns a relative reference found in a model (a glTF URI, which tinygltf percent-decodes, or an OBJ
/// path) into the name it has in a file set: '\' → '/', "./" and empty components dropped.
/// Absolute paths, drive letters, any scheme ("file:", "http:", …) and ".." are refused with
/// InvalidInput naming the reference.
std::string normalizeReference(std::string_view reference);

/// Joins a directory of the file set ("" or "sub") with a relative reference and normalises it.
std::string resolveReference(std::string_view baseDir, std::string_view reference);

/// A set of named files. Names are normalised relative paths ("model.bin", "tex/a.png").
class FileSet {
  public:
    virtual ~FileSet() = default;
    /// The bytes of a file, or nullopt when the set has no such file.
    virtual std::optional<std::span<const uint8_t>> find(const std::string& name) const = 0;
};

/// The file set of an upload: name → bytes, held in memory.
class MemoryFileSet : public FileSet {
  public:
    void add(std::string name, std::vector<uint8_t> bytes);
    void add(std::string name, std::string_view bytes);
    std::optional<std::span<const uint8_t>> find(const std::string& name) const override;
    size_t totalBytes() const { return totalBytes_; }
    /// Every file's name, in order.
    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const auto& [name, bytes] : files_) out.push_back(name);
        return out;
    }

  private:
    std::map<std::string, std::vector<uint8_t>, std::less<>> files_;
    size_t totalBytes_ = 0;
};

}  // namespace vantage::engine
