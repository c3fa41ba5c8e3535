// What the file-based subcommands share: a model read with the files beside it, and outputs
// written whole (no partial file on failure).
#pragma once

#include "directory_file_set.hpp"

#include "vantage/engine/core/scene.hpp"
#include "vantage/engine/load/limits.hpp"
#include "vantage/render/render.hpp"

#include <filesystem>
#include <string>

namespace vantage::cli {

/// Where a model file really is: a symbolic link named on the command line is followed (the
/// user named it), and the files beside it are the ones beside the file it points to.
struct ModelLocation {
    std::filesystem::path folder;
    std::string name;   // the file's own name within `folder`
    std::string asked;  // the name it was given (a link's), which format detection reads
};

/// MODEL located; throws InvalidInput when it is not a readable file.
ModelLocation locateModel(const std::string& model);

/// The files beside the located model as its file set, the model also under the name it was asked by.
DirectoryFileSet modelFileSet(const ModelLocation&, size_t maxBytes);

/// Loads MODEL with the files beside it as its file set.
engine::Scene loadModelFile(const std::string& model, const engine::LoadLimits& limits);

/// "X,Y,Z" as a direction; throws InvalidInput naming `option` unless three finite numbers, not all 0.
engine::Vec3f parseDirection(const std::string& text, const std::string& option);

/// Writes `text` to `file` whole, or to stdout for "-" / empty.
void writeOutput(const std::string& file, const std::string& text);

/// The image format named by a file's extension; throws InvalidInput when it names none.
render::ImageFormat formatOf(const std::string& file);

/// Encodes `image` in the format of `file`'s extension and writes it.
void writeImage(const std::string& file, const render::FloatImage& image);

}  // namespace vantage::cli
