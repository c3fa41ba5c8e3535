#include "model_files.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace vantage::cli {

ModelLocation locateModel(const std::string& model) {
    std::error_code ec;
    const std::filesystem::path path = std::filesystem::canonical(model, ec);  // through links
    if (ec || !std::filesystem::is_regular_file(path, ec))
        throw engine::Error(engine::ErrorCode::InvalidInput, "'" + model + "' is not a readable file");
    return {path.parent_path(), path.filename().string(), std::filesystem::path(model).filename().string()};
}

DirectoryFileSet modelFileSet(const ModelLocation& at, size_t maxBytes) {
    DirectoryFileSet files(at.folder, maxBytes);
    files.alias(at.asked, at.name);
    return files;
}

engine::Scene loadModelFile(const std::string& model, const engine::LoadLimits& limits) {
    const ModelLocation at = locateModel(model);
    DirectoryFileSet files = modelFileSet(at, limits.maxUploadBytes);
    return engine::loadScene(files, at.asked, limits);
}

engine::Vec3f parseDirection(const std::string& text, const std::string& option) {
    float x, y, z;
    char tail;
    if (std::sscanf(text.c_str(), "%f,%f,%f%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) ||
        !std::isfinite(z) || x * x + y * y + z * z == 0)
        throw engine::Error(engine::ErrorCode::InvalidInput, option + " wants three numbers X,Y,Z, not all zero; got '" + text + "'");
    return {x, y, z};
}

void writeOutput(const std::string& file, const std::string& text) {
    if (file.empty() || file == "-") {
        std::cout << text;
        return;
    }
    std::string tmp = file + ".part";
    {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        if (!out) throw engine::Error(engine::ErrorCode::InvalidInput, "cannot write '" + file + "'");
    }
    std::filesystem::rename(tmp, file);  // no partial output file on failure
}

render::ImageFormat formatOf(const std::string& file) {
    std::string ext = std::filesystem::path(file).extension().string();
    if (ext.empty()) throw engine::Error(engine::ErrorCode::InvalidInput, "'" + file + "' has no image extension (.png, .jpg, .webp, .exr)");
    return render::parseImageFormat(ext.substr(1));
}

void writeImage(const std::string& file, const render::FloatImage& image) {
    render::ImageFormat format = formatOf(file);
    std::vector<uint8_t> bytes = render::encodeImage(image, format);
    writeOutput(file, std::string(bytes.begin(), bytes.end()));
}

}  // namespace vantage::cli
