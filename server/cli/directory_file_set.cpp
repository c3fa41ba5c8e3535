// Files beside a model, by normalised relative name, never outside the model's folder.
#include "directory_file_set.hpp"

#include "vantage/engine/core/error.hpp"

#include <fstream>

namespace vantage::cli {

DirectoryFileSet::DirectoryFileSet(std::filesystem::path root, size_t maxBytes)
    : root_(std::filesystem::weakly_canonical(root)), maxBytes_(maxBytes) {}

std::optional<std::span<const uint8_t>> DirectoryFileSet::find(const std::string& name) const {
    if (auto a = aliases_.find(name); a != aliases_.end() && a->second != name) return find(a->second);
    if (auto it = cache_.find(name); it != cache_.end())
        return it->second ? std::optional<std::span<const uint8_t>>(*it->second) : std::nullopt;
    auto& slot = cache_[name];
    std::error_code ec;
    auto path = std::filesystem::weakly_canonical(root_ / name, ec);
    // A symbolic link may still point elsewhere: the resolved path must stay under the root.
    auto rel = path.lexically_relative(root_);
    if (ec || rel.empty() || *rel.begin() == "..") return std::nullopt;
    if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
    auto size = std::filesystem::file_size(path, ec);
    if (ec) return std::nullopt;
    if (size > maxBytes_ - readBytes_)
        throw engine::Error(engine::ErrorCode::TooLarge, "'" + name + "' and the files before it exceed the upload limit");
    std::ifstream in(path, std::ios::binary);
    auto bytes = std::make_unique<std::vector<uint8_t>>(size);
    if (!in.read(reinterpret_cast<char*>(bytes->data()), std::streamsize(size))) return std::nullopt;
    readBytes_ += size;
    slot = std::move(bytes);
    return std::span<const uint8_t>(*slot);
}

}  // namespace vantage::cli
