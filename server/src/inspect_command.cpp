// The inspect JSON.
#include "inspect_command.hpp"

#include <nlohmann/json.hpp>

namespace vantage::server {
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

}  // namespace vantage::server
