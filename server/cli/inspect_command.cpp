// The inspect JSON.
#include "inspect_command.hpp"

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "model_files.hpp"
#include <CLI/CLI.hpp>

namespace vantage::cli {
namespace {

nlohmann::json vec(engine::Vec3f v) { return {v.x, v.y, v.z}; }

}  // namespace

std::string inspectJson(const engine::Scene& scene, const engine::Surface& surface) {
    using nlohmann::json;
    json cameras = json::array();
    for (const auto& c : scene.cameras) {
        engine::Vec3f position = engine::transformPoint(c.transform, {0, 0, 0});
        engine::Vec3f forward = engine::normalizedOr(engine::transformVector(c.transform, {0, 0, -1}), {0, 0, -1});
        json cam = {{"name", c.name}, {"type", c.perspective ? "perspective" : "orthographic"},
                    {"position", vec(position)}, {"direction", vec(forward)}};
        if (c.perspective) cam["yfov"] = c.yfov;
        cameras.push_back(cam);
    }
    size_t images = 0;
    for (const auto& t : scene.textures) images += t.image >= 0;
    json j = {
        {"format", engine::modelFormatName(scene.format)},
        {"meshes", scene.meshes.size()},
        {"primitives", scene.primitiveCount()},
        {"instances", scene.instances.size()},
        {"triangles", scene.worldTriangleCount()},
        {"stored_triangles", scene.storedTriangleCount()},
        {"vertices", scene.storedVertexCount()},
        {"points", scene.worldPointCount()},
        {"welded_vertices", surface.mesh.positions.size()},
        {"surface_triangles", surface.mesh.triangles.size()},
        {"components", surface.components.count},
        {"materials", scene.materials.size()},
        {"textures", scene.textures.size()},
        {"images", scene.images.size()},
        {"decoded_textures", images},
        {"bounds", {{"min", vec(surface.bounds.min)}, {"max", vec(surface.bounds.max)}}},
        {"bounding_sphere", {{"center", vec(surface.boundingSphere.center)}, {"radius", surface.boundingSphere.radius}}},
        {"cameras", cameras},
        {"warnings", scene.warnings},
    };
    return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

Command addInspectCommand(CLI::App& app) {
    struct State { std::string model, json; };
    auto s = std::make_shared<State>();
    auto* cmd = app.add_subcommand("inspect", "What a model loads into: meshes, triangles, materials, bounds");
    cmd->add_option("MODEL", s->model, "a .glb, .gltf, .obj, .stl, .ply, .off or .3mf file (its files are read from beside it)")->required();
    cmd->add_option("--json", s->json, "write the JSON here (default: stdout)");
    return {cmd, [s] {
                engine::Scene scene = loadModelFile(s->model, {});
                engine::Surface surface = engine::prepare(scene);
                writeOutput(s->json, inspectJson(scene, surface));
                return 0;
            }};
}

}  // namespace vantage::cli
