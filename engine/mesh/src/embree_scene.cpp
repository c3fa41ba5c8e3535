#include "vantage/engine/mesh/embree_scene.hpp"

#include "vantage/engine/core/error.hpp"

#include <cstring>

namespace vantage::engine {

EmbreeScene::EmbreeScene(const TriangleMesh& mesh) {
    if (mesh.triangles.empty()) return;
    device = rtcNewDevice(nullptr);
    if (!device) throw Error(ErrorCode::Internal, "Embree: cannot create a device");
    scene = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree allocates these buffers itself, with the padding its SIMD loads read past the end.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.positions.size()));
    auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(uint32_t), mesh.triangles.size()));
    if (!v || !i) {
        rtcReleaseGeometry(geom);
        throw Error(ErrorCode::Internal, "Embree: cannot allocate geometry buffers");
    }
    for (size_t k = 0; k < mesh.positions.size(); ++k)
        v[3 * k] = mesh.positions[k].x, v[3 * k + 1] = mesh.positions[k].y, v[3 * k + 2] = mesh.positions[k].z;
    std::memcpy(i, mesh.triangles.data(), mesh.triangles.size() * 3 * sizeof(uint32_t));
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
}

EmbreeScene::~EmbreeScene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
}

}  // namespace vantage::engine
