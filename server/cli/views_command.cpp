#include "views_command.hpp"

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "model_files.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"
#include <CLI/CLI.hpp>
#include <chrono>
#include <memory>

namespace vantage::cli {

namespace {
nlohmann::json vec(engine::Vec3f v) { return {v.x, v.y, v.z}; }

nlohmann::json upEstimateJson(const engine::UpEstimate& e) {
    nlohmann::json candidates = nlohmann::json::array();
    for (const auto& c : e.candidates)
        candidates.push_back({{"up", vec(c.up)}, {"margin", c.margin}, {"rocks", c.rocks}, {"tilt_deg", c.tiltDeg}, {"rests_on", vec(c.restsOn)}, {"standing_margin", c.standingMargin}, {"topples", c.topples}, {"cut", c.cut}, {"on_rim", c.onRim}, {"feet", c.feet}, {"on_feet", c.onFeet}, {"symmetric", c.symmetric}, {"band", c.band}, {"height", c.height},
                              {"score", c.score}});
    return {{"source", engine::upSourceName(e.source)}, {"confidence", e.confidence}, {"runner_up", vec(e.runnerUp)},
            {"candidates", candidates}};
}
}  // namespace

std::string viewsJson(const engine::ViewResult& r) {
    using nlohmann::json;
    json views = json::array();
    for (size_t i = 0; i < r.views.size(); ++i) {
        const auto& v = r.views[i];
        views.push_back({{"rank", i},
                         {"direction", vec(v.direction)},
                         {"position", vec(v.position)},
                         {"azimuth_deg", v.azimuthDeg},
                         {"elevation_deg", v.elevationDeg},
                         {"interest_gain", v.interestGain},
                         {"candidate_gain", v.candidateGain}});
    }
    json planes = json::array();
    for (const auto& p : r.symmetryPlanes)
        planes.push_back({{"normal", vec(p.normal)}, {"offset", p.offset}, {"score", p.score}});
    json flatFaces = json::array();
    for (engine::Vec3f n : r.flatFaces) flatFaces.push_back(vec(n));
    json j = {{"center", vec(r.center)},  {"radius", r.radius},
              {"up", vec(r.up)},          {"views", views},
              {"up_estimate", upEstimateJson(r.upEstimate)},
              {"front", r.hasFront ? vec(r.front) : json(nullptr)},
              {"front_lean", r.frontLean},
              {"flat_faces", flatFaces},
              {"picture", r.picture ? vec(*r.picture) : json(nullptr)},
              {"hedged_up", r.hedgedUp ? vec(*r.hedgedUp) : json(nullptr)},
              {"covered_interest", r.coveredInterest}, {"symmetry_planes", planes},
              {"timings_ms", r.timingsMs}};
    return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

namespace {

struct ViewsCommand {
    std::string model, json;
    size_t workingVertices = engine::RoiOptions{}.maxWorkingVertices;
    engine::ViewOptions options;
    bool noSymmetry = false, noRefine = false, noPrior = false;
    std::string up = "auto";

    int run() {
        options.symmetry.enabled = !noSymmetry;
        options.refine = !noRefine;
        options.cameraPrior = !noPrior;
        const std::optional<engine::Vec3f> asked = engine::parseUpAxis(up);
        engine::Scene scene = loadModelFile(model, {});
        engine::applyUpPolicy(options, scene.format, asked);
        auto start = std::chrono::steady_clock::now();
        engine::Surface surface = engine::prepare(scene);
        engine::RoiOptions roiOptions;
        roiOptions.maxWorkingVertices = workingVertices;
        engine::RoiResult roi = engine::computeRoi(surface, engine::samplePaint(scene, roiOptions.appearance), roiOptions);
        double roiMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        engine::ViewResult views = engine::selectViews(surface, roi, options);
        views.timingsMs["prepare_and_roi"] = roiMs;
        writeOutput(json, viewsJson(views));
        return 0;
    }
};

}  // namespace

Command addViewsCommand(CLI::App& app) {
    auto s = std::make_shared<ViewsCommand>();
    auto* cmd = app.add_subcommand("views", "The chosen viewpoints (viewpoint selection, §4 of the paper)");
    cmd->add_option("MODEL", s->model, "a .glb, .gltf, .obj, .stl, .ply, .off or .3mf file")->required();
    cmd->add_option("--json", s->json, "write the JSON here (default: stdout)");
    cmd->add_option("--working-vertices", s->workingVertices, "vertices of the finest working mesh")
        ->check(CLI::Range(size_t(64), size_t(50000)));
    cmd->add_option("--max-views", s->options.maxViews, "at most this many views")->check(CLI::Range(1, 64));
    cmd->add_option("--min-elevation", s->options.minElevationDeg, "lowest camera elevation, degrees (-90: the paper's)")
        ->check(CLI::Range(-90.f, 90.f));
    cmd->add_flag("--no-symmetry", s->noSymmetry, "keep the interest on both sides of symmetry planes");
    cmd->add_flag("--no-refine", s->noRefine, "skip the local refinement of each chosen view");
    cmd->add_flag("--no-prior", s->noPrior, "no camera prior: the first view is the paper's best anywhere above the floor");
    cmd->add_option("--up", s->up, "auto (the format's convention, overturned by the geometry when confident), x, -x, y, -y, z or -z");
    return {cmd, [s] { return s->run(); }};
}

}  // namespace vantage::cli
