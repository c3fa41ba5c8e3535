// Loading a model from bytes into a Scene: glTF 2.0 (.gltf, .glb), OBJ (+MTL), STL, PLY, OFF, 3MF.
#pragma once

#include "vantage/engine/load/file_set.hpp"
#include "vantage/engine/load/limits.hpp"
#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace vantage::engine {

/// The format of a model from its content first, then its name. Content: GLB by its magic,
/// PLY by "ply" on the first line, OFF by its keyword ([ST][C][N]OFF), 3MF by a zip holding
/// "[Content_Types].xml", binary STL by its size (84 + 50 × its triangle count). Then the
/// extension (.glb .gltf .obj .stl .ply .off .3mf, any case); then ASCII STL by "solid" and
/// glTF by a JSON object. nullopt when nothing says.
std::optional<ModelFormat> detectFormat(std::string_view name, std::span<const uint8_t> bytes);

/// The format detectFormat can tell from the bytes alone (no name), or nullopt.
std::optional<ModelFormat> detectFormatByContent(std::span<const uint8_t> bytes);

/// Loads the file `mainName` of `files`; its references (buffers, images, MTL, textures) are
/// resolved relative to it inside `files` only. Throws Error (InvalidInput, Unsupported, TooLarge).
Scene loadScene(const FileSet& files, const std::string& mainName, const LoadLimits& = {});

Scene loadGltf(std::span<const uint8_t> bytes, bool binary, const FileSet& files,
               const std::string& baseDir, const LoadLimits& = {});
Scene loadObj(std::span<const uint8_t> bytes, const FileSet& files, const std::string& baseDir,
              const LoadLimits& = {});
/// STL, ASCII or binary (decided by content); binary facet colours (VisCAM/SolidView, Magics).
Scene loadStl(std::span<const uint8_t> bytes, const LoadLimits& = {});
/// PLY, ASCII or binary of either endianness: vertices (positions, normals, colours), faces.
Scene loadPly(std::span<const uint8_t> bytes, const LoadLimits& = {});
/// OFF and its COFF / NOFF / STOFF variants, n-gons, vertex and face colours.
Scene loadOff(std::span<const uint8_t> bytes, const LoadLimits& = {});
/// 3MF through lib3mf: build items, components, base materials and colour groups.
Scene load3mf(std::span<const uint8_t> bytes, const LoadLimits& = {});

}  // namespace vantage::engine
