// The `vantage` executable: one binary, subcommands. Errors are one line on stderr.
#include <spdlog/spdlog.h>  // before OpenImageIO-including headers (DEPENDENCIES.md trap 7)

#include "config.hpp"
#include "directory_file_set.hpp"
#include "gallery_command.hpp"
#include "http_service.hpp"
#include "pipeline.hpp"
#include "inspect_command.hpp"
#include "roi_command.hpp"
#include "views_command.hpp"

#include "vantage/api/options.hpp"
#include "vantage/api/result.hpp"
#include "vantage/api/upload.hpp"
#include "vantage/engine/error.hpp"
#include "vantage/engine/load.hpp"
#include "vantage/engine/prepare.hpp"
#include "vantage/engine/views.hpp"
#include "vantage/render/heatmap.hpp"
#include "vantage/render/render.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <filesystem>
#include <thread>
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

/// The image format named by a file's extension.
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

int runRoi(const std::string& model, const std::string& json, const std::string& ply, const std::string& heatmap,
           const std::string& field, size_t workingVertices) {
    engine::Scene scene = loadModelFile(model, {});
    engine::Surface surface = engine::prepare(scene);
    engine::RoiOptions options;
    options.maxWorkingVertices = workingVertices;
    engine::RoiResult roi = engine::computeRoi(surface, options);
    if (!heatmap.empty()) {
        formatOf(heatmap);  // a bad name fails before the work
        engine::ViewResult views = engine::selectViews(surface, roi);
        const std::map<std::string, const std::vector<float>*> fields = {
            {"interest", &roi.interest}, {"distinctness", &roi.distinctness},
            {"association", &roi.association}, {"extremity", &roi.extremity}};
        engine::Scene painted = render::heatmapScene(surface, *fields.at(field));
        render::Renderer renderer(painted);
        render::RenderOptions o;
        o.width = o.height = 512;
        writeImage(heatmap, renderer.render(renderer.frame(views.views.at(0).direction, o), o).image);
    }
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

engine::Vec3f parseDirection(const std::string& text) {
    float x, y, z;
    char tail;
    if (std::sscanf(text.c_str(), "%f,%f,%f%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) ||
        !std::isfinite(z) || x * x + y * y + z * z == 0)
        throw engine::Error(engine::ErrorCode::InvalidInput, "--dir wants three numbers X,Y,Z, not all zero; got '" + text + "'");
    return {x, y, z};
}

int runRender(const std::string& model, const std::string& out, const std::string& dir, render::RenderOptions o) {
    formatOf(out);
    engine::Vec3f direction = parseDirection(dir);
    engine::Scene scene = loadModelFile(model, {});
    render::Renderer renderer(scene);
    render::RenderResult r = renderer.render(renderer.frame(direction, o), o);
    writeImage(out, r.image);
    std::fprintf(stderr, "rendered %dx%d, %d spp, %.0f ms, %.2f Mrays/s\n", o.width, o.height, r.stats.samplesPerPixel,
                 r.stats.milliseconds, double(r.stats.rays) / (r.stats.milliseconds * 1e3));
    return 0;
}

int runServe(const std::vector<std::string>& args) {
    server::Config config = server::loadConfig(args);
    spdlog::set_level(spdlog::level::from_str(config.logLevel));
    if (config.logJson) spdlog::set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%e","level":"%l","msg":%v})");
    else spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %l %v");
    // SIGTERM and SIGINT are taken by sigwait below: blocked before any thread starts, so that
    // every thread inherits the mask and none of them is interrupted.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    auto say = [&](const std::string& text) { spdlog::info("{}", server::logText(config.logJson, text)); };
    say("effective config " + server::describeConfig(config));
    server::HttpService service(config);
    if (config.warmUp) {
        // Only an optimisation: a failure (a config whose limits refuse the warm-up model, say)
        // is logged, and the service starts anyway.
        try {
            say("warm-up: a built-in model through the pipeline in " + std::to_string(std::lround(service.warmUp())) + " ms");
        } catch (const std::exception& e) {
            spdlog::warn("{}", server::logText(config.logJson, std::string("warm-up skipped: ") + e.what()));
        }
    }
    int port = service.bind();
    say("listening on " + config.host + ":" + std::to_string(port));
    std::fflush(stdout);
    std::thread serving([&] { service.run(); });
    int signal = 0;
    sigwait(&signals, &signal);
    say("signal " + std::to_string(signal) + ": draining");
    service.shutdown();
    serving.join();
    say("stopped");
    return 0;
}

int runThumbnail(const std::string& model, const std::string& dir, const api::QueryParams& params) {
    api::ThumbnailOptions options = api::parseOptions(params);
    std::filesystem::path path(model);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw engine::Error(engine::ErrorCode::InvalidInput, "'" + model + "' is not a readable file");
    engine::LoadLimits limits;
    server::DirectoryFileSet files(path.parent_path().empty() ? "." : path.parent_path(), limits.maxUploadBytes);
    std::string sha;
    if (auto bytes = files.find(path.filename().string()))
        sha = api::sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
    server::PipelineSettings settings;
    settings.load = limits;
    api::ThumbnailResult r = server::runPipeline(files, path.filename().string(), sha, options, settings);
    std::filesystem::create_directories(dir, ec);
    if (ec) throw engine::Error(engine::ErrorCode::InvalidInput, "cannot create '" + dir + "'");
    const std::string ext = options.format == render::ImageFormat::Jpeg ? ".jpg" : options.format == render::ImageFormat::Webp ? ".webp"
                            : options.format == render::ImageFormat::Exr ? ".exr" : ".png";
    for (const auto& v : r.views)
        writeOutput((std::filesystem::path(dir) / ("view-" + std::to_string(v.rank) + ext)).string(),
                    std::string(v.image.bytes.begin(), v.image.bytes.end()));
    if (r.heatmap) writeOutput((std::filesystem::path(dir) / ("heatmap" + ext)).string(), std::string(r.heatmap->bytes.begin(), r.heatmap->bytes.end()));
    writeOutput((std::filesystem::path(dir) / "result.json").string(), api::resultJson(r) + "\n");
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

    std::string ply, heatmap;
    size_t workingVertices = engine::RoiOptions{}.maxWorkingVertices;
    auto* roi = app.add_subcommand("roi", "Interest per vertex (regions of interest, §2 of the paper)");
    roi->add_option("MODEL", model, "a .glb, .gltf or .obj file")->required();
    roi->add_option("--json", json, "write the JSON here (default: stdout)");
    roi->add_option("--ply", ply, "also write the welded mesh with interest as a property and a colour");
    roi->add_option("--working-vertices", workingVertices, "vertices of the finest working mesh")
        ->check(CLI::Range(size_t(64), size_t(50000)));
    roi->add_option("--heatmap", heatmap, "also render the surface coloured by interest from the best view (.png, ...)");
    std::string heatmapField = "interest";
    roi->add_option("--heatmap-field", heatmapField, "what the heat map shows")
        ->check(CLI::IsMember({"interest", "distinctness", "association", "extremity"}));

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

    render::RenderOptions renderOptions;
    std::string output, direction;
    int size = 0;
    bool opaque = false;
    auto* renderCmd = app.add_subcommand("render", "One path-traced view of a model");
    renderCmd->add_option("MODEL", model, "a .glb, .gltf or .obj file")->required();
    renderCmd->add_option("-o,--output", output, "the image: .png, .jpg, .webp or .exr")->required();
    renderCmd->add_option("--dir", direction, "X,Y,Z: from the model's centre towards the camera")->required();
    renderCmd->add_option("--size", size, "width and height in pixels")->check(CLI::Range(1, 8192));
    renderCmd->add_option("--width", renderOptions.width, "width in pixels")->check(CLI::Range(1, 8192));
    renderCmd->add_option("--height", renderOptions.height, "height in pixels")->check(CLI::Range(1, 8192));
    renderCmd->add_option("--spp", renderOptions.samplesPerPixel, "samples per pixel")->check(CLI::Range(1, 65536));
    renderCmd->add_option("--path-length", renderOptions.maxPathLength, "bounces per path")->check(CLI::Range(1, 64));
    renderCmd->add_flag("--opaque", opaque, "a white background instead of a transparent one");
    std::string environment;
    renderCmd->add_option("--environment", environment, "an equirectangular HDR/EXR map instead of the studio lights");
    bool noDenoise = false;
    renderCmd->add_flag("--no-denoise", noDenoise, "keep the raw samples");
    bool shadow = false;
    renderCmd->add_flag("--shadow", shadow, "a soft ground shadow under the model (shadow catcher)");

    std::string galleryModels, galleryOut;
    server::GalleryOptions galleryOptions;
    auto* gallery = app.add_subcommand("gallery", "Every model of a folder: heat map, chosen views and fixed-angle renders; index.html and contact-sheet.png");
    gallery->add_option("MODELS_DIR", galleryModels, "where to find .glb, .gltf and .obj files")->required();
    gallery->add_option("OUT_DIR", galleryOut, "where to write index.html, contact-sheet.png and img/")->required();
    gallery->add_option("--size", galleryOptions.size, "pixels per image")->check(CLI::Range(32, 1024));
    gallery->add_option("--spp", galleryOptions.samplesPerPixel, "samples per pixel")->check(CLI::Range(1, 4096));
    auto* configCmd = app.add_subcommand("config", "Print every configuration key with its default (the content of config/vantage.json)");
    auto* serve = app.add_subcommand("serve", "The HTTP service (config/vantage.json, VANTAGE_* variables, --key value flags)");
    serve->allow_extras();
    serve->prefix_command();

    std::string thumbDir;
    std::string tSize, tViews, tSpp, tFormat, tBackground, tMinElevation;
    bool tHeatmap = false;
    auto* thumb = app.add_subcommand("thumbnail", "The service's pipeline offline: views, images and the result JSON into a folder");
    thumb->add_option("MODEL", model, "a .glb, .gltf or .obj file")->required();
    thumb->add_option("-o,--output", thumbDir, "the folder for result.json and the images")->required();
    thumb->add_option("--size", tSize, "width and height in pixels");
    thumb->add_option("--views", tViews, "at most this many views");
    thumb->add_option("--spp", tSpp, "samples per pixel");
    thumb->add_option("--format", tFormat, "png, jpeg, webp or exr");
    thumb->add_option("--background", tBackground, "transparent or a colour RRGGBB");
    thumb->add_option("--min-elevation", tMinElevation, "lowest camera elevation, degrees");
    thumb->add_flag("--heatmap", tHeatmap, "also render the regions of interest");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (*inspect) return runInspect(model, json);
        if (*roi) return runRoi(model, json, ply, heatmap, heatmapField, workingVertices);
        if (*serve) return runServe(serve->remaining());
        if (*gallery) {
            server::runGallery(galleryModels, galleryOut, galleryOptions);
            return 0;  // a model that fails is a row of the gallery, not a failure of the run
        }
        if (*configCmd) {
            std::cout << server::defaultConfigJson();
            return 0;
        }
        if (*thumb) {
            api::QueryParams params;
            for (const auto& [name, value] : {std::pair{"size", tSize}, {"views", tViews}, {"spp", tSpp}, {"format", tFormat},
                                              {"background", tBackground}, {"min_elevation", tMinElevation}})
                if (!value.empty()) params.emplace_back(name, value);
            if (tHeatmap) params.emplace_back("heatmap", "true");
            return runThumbnail(model, thumbDir, params);
        }
        if (*renderCmd) {
            if (size) renderOptions.width = renderOptions.height = size;
            renderOptions.transparentBackground = !opaque;
            renderOptions.shadowCatcher = shadow;
            renderOptions.denoise = !noDenoise;
            if (!environment.empty())
                renderOptions.lighting = render::Lighting::Map, renderOptions.environmentMap = render::loadEnvironmentMap(environment);
            return runRender(model, output, direction, renderOptions);
        }
        if (*views) {
            viewOptions.symmetry.enabled = !noSymmetry;
            viewOptions.refine = !noRefine;
            return runViews(model, json, workingVertices, viewOptions);
        }
    } catch (const api::BadOption& e) {
        std::cerr << "vantage: error: bad_option: " << e.what() << "\n";
        return 1;
    } catch (const engine::Error& e) {
        std::cerr << "vantage: error: " << engine::errorCodeName(e.code()) << ": " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "vantage: error: internal: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
