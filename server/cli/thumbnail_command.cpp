// `vantage thumbnail MODEL -o DIR`: the service's pipeline offline, into a folder.
#include "commands.hpp"
#include "model_files.hpp"

#include "pipeline.hpp"

#include "vantage/api/options.hpp"
#include "vantage/api/result.hpp"
#include "vantage/api/upload.hpp"
#include "vantage/engine/core/error.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace vantage::cli {
namespace {

struct ThumbnailCommand {
    std::string model, dir;
    std::string size, views, spp, format, background, minElevation, up;
    std::vector<std::string> directions;
    bool heatmap = false;

    /// The options as the service's query parameters: one parser, one set of checks.
    api::QueryParams params() const {
        api::QueryParams p;
        for (const auto& [name, value] : {std::pair{"size", size}, {"views", views}, {"spp", spp}, {"format", format},
                                          {"background", background}, {"min_elevation", minElevation}, {"up", up}})
            if (!value.empty()) p.emplace_back(name, value);
        if (heatmap) p.emplace_back("heatmap", "true");
        return p;
    }

    int run() const {
        api::ThumbnailOptions options = api::parseOptions(params());
        engine::LoadLimits limits;
        const ModelLocation at = locateModel(model);
        DirectoryFileSet files = modelFileSet(at, limits.maxUploadBytes);
        const std::string name = at.asked;
        std::string sha;
        if (auto bytes = files.find(name))
            sha = api::sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
        server::PipelineSettings settings;
        settings.load = limits;
        for (const auto& d : directions) settings.viewDirections.push_back(parseDirection(d, "--directions"));
        if (settings.viewDirections.size() > size_t(options.maxViews))
            throw engine::Error(engine::ErrorCode::InvalidInput, "--directions: more directions than --views allows");
        api::ThumbnailResult r = server::runPipeline(files, name, sha, options, settings);
        if (auto bytes = files.find(name)) r.files.push_back({name, bytes->size(), sha});  // the model file; what it references is read lazily
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        if (ec) throw engine::Error(engine::ErrorCode::InvalidInput, "cannot create '" + dir + "'");
        const std::string ext = options.format == render::ImageFormat::Jpeg ? ".jpg"
                                : options.format == render::ImageFormat::Webp ? ".webp"
                                : options.format == render::ImageFormat::Exr  ? ".exr"
                                                                              : ".png";
        const std::filesystem::path out(dir);
        for (const auto& v : r.views)
            writeOutput((out / ("view-" + std::to_string(v.rank) + ext)).string(),
                        std::string(v.image.bytes.begin(), v.image.bytes.end()));
        if (r.heatmap)
            writeOutput((out / ("heatmap" + ext)).string(), std::string(r.heatmap->bytes.begin(), r.heatmap->bytes.end()));
        writeOutput((out / "result.json").string(), api::resultJson(r) + "\n");
        return 0;
    }
};

}  // namespace

Command addThumbnailCommand(CLI::App& app) {
    auto s = std::make_shared<ThumbnailCommand>();
    auto* cmd = app.add_subcommand("thumbnail", "The service's pipeline offline: views, images and the result JSON into a folder");
    cmd->add_option("MODEL", s->model, "a .glb, .gltf, .obj, .stl, .ply, .off or .3mf file")->required();
    cmd->add_option("-o,--output", s->dir, "the folder for result.json and the images")->required();
    cmd->add_option("--size", s->size, "width and height in pixels");
    cmd->add_option("--views", s->views, "at most this many views");
    cmd->add_option("--spp", s->spp, "samples per pixel");
    cmd->add_option("--format", s->format, "png, jpeg, webp or exr");
    cmd->add_option("--background", s->background, "transparent or a colour RRGGBB");
    cmd->add_option("--min-elevation", s->minElevation, "lowest camera elevation, degrees");
    cmd->add_option("--up", s->up, "auto (the format's convention, overturned by the geometry when confident), x, -x, y, -y, z or -z");
    cmd->add_option("--directions", s->directions,
                    "X,Y,Z ...: render these directions (centre to camera) instead of the chosen views, which are still "
                    "selected (a bench's same cameras across builds)")
        ->delimiter(';');
    cmd->add_flag("--heatmap", s->heatmap, "also render the regions of interest");
    return {cmd, [s] { return s->run(); }};
}

}  // namespace vantage::cli
