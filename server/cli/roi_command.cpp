// roi JSON and PLY.
#include "roi_command.hpp"

#include "vantage/render/heatmap.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>

#include "commands.hpp"
#include "model_files.hpp"
#include "vantage/engine/views/views.hpp"
#include "vantage/render/render.hpp"
#include <CLI/CLI.hpp>
#include <map>
#include <memory>

namespace vantage::cli {

std::string roiJson(const engine::Surface& s, const engine::RoiResult& r) {
    using nlohmann::json;
    json positions = json::array();
    for (const auto& p : s.mesh.positions) positions.push_back({p.x, p.y, p.z});
    json j = {{"vertex_count", s.mesh.positions.size()},
              {"positions", positions},
              {"interest", r.interest},
              {"distinctness", r.distinctness},
              {"association", r.association},
              {"extremity", r.extremity},
              {"limb_like", r.limbLike},
              {"hull_volume", r.hullVolume},
              {"object_volume", r.objectVolume},
              {"extreme_vertices", r.extremeVertices},
              {"timings_ms", r.timingsMs}};
    return j.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string roiPly(const engine::Surface& s, const engine::RoiResult& r) {
    std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(s.mesh.positions.size()) +
                      "\nproperty float x\nproperty float y\nproperty float z\nproperty float interest\n"
                      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face " +
                      std::to_string(s.mesh.triangles.size()) + "\nproperty list uchar uint vertex_indices\nend_header\n";
    auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
    for (size_t v = 0; v < s.mesh.positions.size(); ++v) {
        const auto& p = s.mesh.positions[v];
        float xyzi[4] = {p.x, p.y, p.z, r.interest[v]};
        put(xyzi, sizeof xyzi);
        auto c = render::heatColor(r.interest[v]);
        put(c.data(), 3);
    }
    for (const auto& t : s.mesh.triangles) {
        uint8_t three = 3;
        put(&three, 1);
        put(t.data(), 12);
    }
    return out;
}

namespace {

struct RoiCommand {
    std::string model, json, ply, heatmap, heatmapField = "interest";
    size_t workingVertices = engine::RoiOptions{}.maxWorkingVertices;

    int run() const {
        engine::Scene scene = loadModelFile(model, {});
        engine::Surface surface = engine::prepare(scene);
        engine::RoiOptions options;
        options.maxWorkingVertices = workingVertices;
        engine::RoiResult roi = engine::computeRoi(surface, options);
        if (!heatmap.empty()) writeHeatmap(scene.format, surface, roi);
        if (!ply.empty()) writeOutput(ply, roiPly(surface, roi));
        writeOutput(json, roiJson(surface, roi));
        return 0;
    }

    /// The surface coloured by one field, rendered from the best view.
    void writeHeatmap(engine::ModelFormat format, const engine::Surface& surface, const engine::RoiResult& roi) const {
        formatOf(heatmap);  // a bad name fails before the work
        engine::ViewOptions viewOptions;
        engine::applyUpPolicy(viewOptions, format, std::nullopt);
        engine::ViewResult views = engine::selectViews(surface, roi, viewOptions);
        const std::map<std::string, const std::vector<float>*> fields = {
            {"interest", &roi.interest}, {"distinctness", &roi.distinctness},
            {"association", &roi.association}, {"extremity", &roi.extremity}};
        engine::Scene painted = render::heatmapScene(surface, *fields.at(heatmapField));
        render::Renderer renderer(painted);
        render::RenderOptions o;
        o.width = o.height = 512;
        o.up = views.up;
        writeImage(heatmap, renderer.render(renderer.frame(views.views.at(0).direction, o), o).image);
    }
};

}  // namespace

Command addRoiCommand(CLI::App& app) {
    auto s = std::make_shared<RoiCommand>();
    auto* cmd = app.add_subcommand("roi", "Interest per vertex (regions of interest, §2 of the paper)");
    cmd->add_option("MODEL", s->model, "a .glb, .gltf or .obj file")->required();
    cmd->add_option("--json", s->json, "write the JSON here (default: stdout)");
    cmd->add_option("--ply", s->ply, "also write the welded mesh with interest as a property and a colour");
    cmd->add_option("--working-vertices", s->workingVertices, "vertices of the finest working mesh")
        ->check(CLI::Range(size_t(64), size_t(50000)));
    cmd->add_option("--heatmap", s->heatmap, "also render the surface coloured by interest from the best view (.png, ...)");
    cmd->add_option("--heatmap-field", s->heatmapField, "what the heat map shows")
        ->check(CLI::IsMember({"interest", "distinctness", "association", "extremity"}));
    return {cmd, [s] { return s->run(); }};
}

}  // namespace vantage::cli
