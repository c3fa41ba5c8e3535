// `vantage render MODEL -o IMG --dir X,Y,Z`: one path-traced view of a model.
#include "commands.hpp"
#include "model_files.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/render/render.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

namespace vantage::cli {
namespace {

struct RenderCommand {
    std::string model, output, direction, environment;
    render::RenderOptions options;
    int size = 0;
    bool opaque = false, noDenoise = false, shadow = false;

    int run() {
        if (size) options.width = options.height = size;
        options.transparentBackground = !opaque;
        options.shadowCatcher = shadow;
        options.denoise = !noDenoise;
        if (!environment.empty())
            options.lighting = render::Lighting::Map, options.environmentMap = render::loadEnvironmentMap(environment);
        formatOf(output);
        engine::Vec3f dir = parseDirection(direction, "--dir");
        engine::Scene scene = loadModelFile(model, {});
        render::Renderer renderer(scene);
        render::RenderResult r = renderer.render(renderer.frame(dir, options), options);
        writeImage(output, r.image);
        std::fprintf(stderr, "rendered %dx%d, %d spp, %.0f ms, %.2f Mrays/s\n", options.width, options.height,
                     r.stats.samplesPerPixel, r.stats.milliseconds, double(r.stats.rays) / (r.stats.milliseconds * 1e3));
        return 0;
    }
};

}  // namespace

Command addRenderCommand(CLI::App& app) {
    auto s = std::make_shared<RenderCommand>();
    auto* cmd = app.add_subcommand("render", "One path-traced view of a model");
    cmd->add_option("MODEL", s->model, "a .glb, .gltf, .obj, .stl, .ply, .off or .3mf file")->required();
    cmd->add_option("-o,--output", s->output, "the image: .png, .jpg, .webp or .exr")->required();
    cmd->add_option("--dir", s->direction, "X,Y,Z: from the model's centre towards the camera")->required();
    cmd->add_option("--size", s->size, "width and height in pixels")->check(CLI::Range(1, 8192));
    cmd->add_option("--width", s->options.width, "width in pixels")->check(CLI::Range(1, 8192));
    cmd->add_option("--height", s->options.height, "height in pixels")->check(CLI::Range(1, 8192));
    cmd->add_option("--spp", s->options.samplesPerPixel, "samples per pixel")->check(CLI::Range(1, 65536));
    cmd->add_option("--path-length", s->options.maxPathLength, "bounces per path")->check(CLI::Range(1, 64));
    cmd->add_flag("--opaque", s->opaque, "a white background instead of a transparent one");
    cmd->add_option("--environment", s->environment, "an equirectangular HDR/EXR map instead of the studio lights");
    cmd->add_flag("--no-denoise", s->noDenoise, "keep the raw samples");
    cmd->add_flag("--shadow", s->shadow, "a soft ground shadow under the model (shadow catcher)");
    return {cmd, [s] { return s->run(); }};
}

}  // namespace vantage::cli
