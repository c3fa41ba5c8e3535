// The CLI's file set: the files beside the model on disk, read only when a model names them.
#pragma once

#include "vantage/engine/load/file_set.hpp"

#include <filesystem>
#include <map>
#include <memory>

namespace vantage::cli {

class DirectoryFileSet : public engine::FileSet {
  public:
    /// `maxBytes` bounds all files read together.
    DirectoryFileSet(std::filesystem::path root, size_t maxBytes);
    std::optional<std::span<const uint8_t>> find(const std::string& name) const override;
    /// `name` reads as `actual` (a model named through a link keeps the link's name).
    void alias(const std::string& name, const std::string& actual) { aliases_[name] = actual; }

  private:
    std::map<std::string, std::string> aliases_;
    std::filesystem::path root_;
    size_t maxBytes_;
    mutable size_t readBytes_ = 0;
    mutable std::map<std::string, std::unique_ptr<std::vector<uint8_t>>> cache_;
};

}  // namespace vantage::cli
