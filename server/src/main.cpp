// The `vantage` executable: one binary, subcommands. Errors are one line on stderr.
#include "directory_file_set.hpp"
#include "inspect_command.hpp"
#include "roi_command.hpp"
#include "views_command.hpp"

#include "vantage/engine/error.hpp"
#include "vantage/engine/load.hpp"
#include "vantage/engine/prepare.hpp"
#include "vantage/engine/views.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace {

using namespace vantage;

/// Loads MODEL with the files beside it as its file set.
engine::Scene loadModelFile(const std::string& model, const engine::LoadLimits& limits) {
    std::filesystem::path path(model);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw engine::Error(engine::ErrorCode::InvalidInput, "'" + model + "' is not a readable file");
    server::DirectoryFileSet files(path.parent_path().empty() ? "." : path.parent_path(), limits.maxUploadBytes);
    return engine::loadScene(files, path.filename().string(), limits);
}

/// Writes `text` to `file` whole, or to stdout for "-" / empty.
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

int runInspect(const std::string& model, const std::string& json) {
    engine::Scene scene = loadModelFile(model, {});
    engine::Surface surface = engine::prepare(scene);
    writeOutput(json, server::inspectJson(scene, surface));
    return 0;
}

int runRoi(const std::string& model, const std::string& json, const std::string& ply, size_t workingVertices) {
    engine::Scene scene = loadModelFile(model, {});
    engine::Surface surface = engine::prepare(scene);
    engine::RoiOptions options;
    options.maxWorkingVertices = workingVertices;
    engine::RoiResult roi = engine::computeRoi(surface, options);
    if (!ply.empty()) writeOutput(ply, server::roiPly(surface, roi));
    writeOutput(json, server::roiJson(surface, roi));
    return 0;
}

int runViews(const std::string& model, const std::string& json, size_t workingVertices, const engine::ViewOptions& options) {
    engine::Scene scene = loadModelFile(model, {});
    auto start = std::chrono::steady_clock::now();
    engine::Surface surface = engine::prepare(scene);
    engine::RoiOptions roiOptions;
    roiOptions.maxWorkingVertices = workingVertices;
    engine::RoiResult roi = engine::computeRoi(surface, roiOptions);
    double roiMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    engine::ViewResult views = engine::selectViews(surface, roi, options);
    views.timingsMs["prepare_and_roi"] = roiMs;
    writeOutput(json, server::viewsJson(views));
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Vantage: thumbnails from the regions of interest of 3D models"};
    app.require_subcommand(1);
    // Bad options get the same one-line form as every other error.
    app.failure_message([](const CLI::App*, const CLI::Error& e) {
        return std::string("vantage: error: bad_option: ") + e.what() + "\n";
    });

    std::string model, json;
    auto* inspect = app.add_subcommand("inspect", "What a model loads into: meshes, triangles, materials, bounds");
    inspect->add_option("MODEL", model, "a .glb, .gltf or .obj file (its files are read from beside it)")->required();
    inspect->add_option("--json", json, "write the JSON here (default: stdout)");

    std::string ply;
    size_t workingVertices = engine::RoiOptions{}.maxWorkingVertices;
    auto* roi = app.add_subcommand("roi", "Interest per vertex (regions of interest, §2 of the paper)");
    roi->add_option("MODEL", model, "a .glb, .gltf or .obj file")->required();
    roi->add_option("--json", json, "write the JSON here (default: stdout)");
    roi->add_option("--ply", ply, "also write the welded mesh with interest as a property and a colour");
    roi->add_option("--working-vertices", workingVertices, "vertices of the finest working mesh")
        ->check(CLI::Range(size_t(64), size_t(50000)));

    engine::ViewOptions viewOptions;
    bool noSymmetry = false, noRefine = false;
    auto* views = app.add_subcommand("views", "The chosen viewpoints (viewpoint selection, §4 of the paper)");
    views->add_option("MODEL", model, "a .glb, .gltf or .obj file")->required();
    views->add_option("--json", json, "write the JSON here (default: stdout)");
    views->add_option("--working-vertices", workingVertices, "vertices of the finest working mesh")
        ->check(CLI::Range(size_t(64), size_t(50000)));
    views->add_option("--max-views", viewOptions.maxViews, "at most this many views")->check(CLI::Range(1, 64));
    views->add_option("--min-elevation", viewOptions.minElevationDeg, "lowest camera elevation, degrees (-90: the paper's)")
        ->check(CLI::Range(-90.f, 90.f));
    views->add_flag("--no-symmetry", noSymmetry, "keep the interest on both sides of symmetry planes");
    views->add_flag("--no-refine", noRefine, "skip the local refinement of each chosen view");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (*inspect) return runInspect(model, json);
        if (*roi) return runRoi(model, json, ply, workingVertices);
        if (*views) {
            viewOptions.symmetry.enabled = !noSymmetry;
            viewOptions.refine = !noRefine;
            return runViews(model, json, workingVertices, viewOptions);
        }
    } catch (const engine::Error& e) {
        std::cerr << "vantage: error: " << engine::errorCodeName(e.code()) << ": " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "vantage: error: internal: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
