// Loading a model from bytes into a Scene: glTF 2.0 (.gltf, .glb) and OBJ (+MTL).
#pragma once

#include "vantage/engine/load/file_set.hpp"
#include "vantage/engine/load/limits.hpp"
#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace vantage::engine {

/// The format of a model from its first bytes, then its name: GLB by magic, glTF by a JSON
/// object, OBJ by extension. nullopt when neither says.
std::optional<ModelFormat> detectFormat(std::string_view name, std::span<const uint8_t> bytes);

/// Loads the file `mainName` of `files`; its references (buffers, images, MTL, textures) are
/// resolved relative to it inside `files` only. Throws Error (InvalidInput, Unsupported, TooLarge).
Scene loadScene(const FileSet& files, const std::string& mainName, const LoadLimits& = {});

Scene loadGltf(std::span<const uint8_t> bytes, bool binary, const FileSet& files,
               const std::string& baseDir, const LoadLimits& = {});
Scene loadObj(std::span<const uint8_t> bytes, const FileSet& files, const std::string& baseDir,
              const LoadLimits& = {});

}  // namespace vantage::engine
