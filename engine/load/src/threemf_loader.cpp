// 3MF into a Scene through lib3mf 1.8.1 (Debian's lib3mf-dev, its C interface lib3mf_*).
//
// Before lib3mf sees the bytes, the zip's entries are bounded (zip_bound.hpp): lib3mf inflates
// through libzip, which trusts the archive; and the build's expansion through components is
// counted (threemf_components.hpp): lib3mf walks every path through shared components. Then: every build item with its transform, through
// components objects (their transforms composed, depth bounded); each mesh object once as a
// Mesh, placed by Instances; triangle properties from base materials and colour groups as
// colours (one material colour when a mesh is uniform, vertex colours otherwise). Texture and
// composite properties are not read (a warning). A file lib3mf refuses is invalid_input with
// lib3mf's message; a file whose build holds only beam lattices or slices is unsupported.
// lib3mf's zip source leaked per entry; libzip_source_fix.cpp mends it.
#include "libzip_source_fix.hpp"
#include "scene_limits.hpp"
#include "polygon_soup.hpp"
#include "text_scan.hpp"
#include "threemf_components.hpp"
#include "zip_bound.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <Model/COM/NMR_DLLInterfaces.h>

#include <map>
#include <memory>

namespace vantage::engine {
namespace {

using namespace NMR;

/// Owns one lib3mf instance.
struct Lib3mfRelease {
    void operator()(PLib3MFBase* p) const {
        if (p) lib3mf_release(p);
    }
};
using Handle = std::unique_ptr<PLib3MFBase, Lib3mfRelease>;

std::string lastError(PLib3MFBase* instance) {
    DWORD code = 0;
    LPCSTR message = nullptr;
    if (instance && lib3mf_getlasterror(instance, &code, &message) == LIB3MF_OK && message && *message)
        return std::string(message) + " (lib3mf error " + std::to_string(code) + ")";
    return "lib3mf error";
}

void check(LIB3MFRESULT rc, PLib3MFBase* instance, const char* what) {
    if (rc != LIB3MF_OK) throw Error(ErrorCode::InvalidInput, std::string("3MF: ") + what + ": " + lastError(instance));
}

/// lib3mf's 3 × 4 transform (rows; column 3 the translation) as a Mat4f.
Mat4f toMat4(const MODELTRANSFORM& t) {
    Mat4f m = Mat4f::identity();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m.m[size_t(c * 4 + r)] = t.m_fFields[r][c];
    return m;
}

bool same(Vec4f a, Vec4f b) { return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w; }

Vec4f toLinear(const MODELMESHCOLOR_SRGB& c) {
    return {srgb8ToLinear(c.m_Red / 255.f), srgb8ToLinear(c.m_Green / 255.f), srgb8ToLinear(c.m_Blue / 255.f), c.m_Alpha / 255.f};
}

class ThreeMfConverter {
  public:
    ThreeMfConverter(PLib3MFModel* model, const LoadLimits& limits, Scene& scene)
        : model_(model), limits_(limits), scene_(scene), counter_(limits) {}

    void convertBuild() {
        PLib3MFModelBuildItemIterator* rawItems = nullptr;
        check(lib3mf_model_getbuilditems(model_, &rawItems), model_, "build items");
        Handle items(rawItems);
        BOOL hasNext = false;
        size_t nItems = 0;
        while (lib3mf_builditemiterator_movenext(rawItems, &hasNext) == LIB3MF_OK && hasNext) {
            PLib3MFModelBuildItem* rawItem = nullptr;
            check(lib3mf_builditemiterator_getcurrent(rawItems, &rawItem), rawItems, "build item");
            Handle item(rawItem);
            PLib3MFModelObjectResource* rawObject = nullptr;
            check(lib3mf_builditem_getobjectresource(rawItem, &rawObject), rawItem, "build item object");
            Handle object(rawObject);
            MODELTRANSFORM t;
            check(lib3mf_builditem_getobjecttransform(rawItem, &t), rawItem, "build item transform");
            placeObject(rawObject, toMat4(t), 0);
            ++nItems;
        }
        if (nItems == 0) throw Error(ErrorCode::InvalidInput, "3MF: the build has no items");
        if (scene_.instances.empty()) {
            if (skippedLattices_ > 0 || skippedSlices_ > 0)
                throw Error(ErrorCode::Unsupported, std::string("3MF: the build holds only ") +
                                                        (skippedLattices_ > 0 ? "beam lattices" : "slice stacks") +
                                                        ", which Vantage does not render (no triangles)");
            scene_.warnings.push_back("3MF: the build places no triangles");
        }
    }

  private:
    void placeObject(PLib3MFModelObjectResource* object, const Mat4f& transform, size_t depth) {
        if (depth >= limits_.maxNodeDepth)
            throw Error(ErrorCode::TooLarge, "3MF: components nested deeper than " + std::to_string(limits_.maxNodeDepth));
        // Components shared at every level multiply: bound the walk itself, not only what it places.
        if (++visits_ > limits_.maxInstances)
            throw Error(ErrorCode::TooLarge, "3MF: the build expands to more than " + std::to_string(limits_.maxInstances) +
                                                 " placed objects and components");
        DWORD id = 0;
        check(lib3mf_resource_getresourceid(object, &id), object, "object id");
        DWORD type = 0;
        check(lib3mf_object_gettype(object, &type), object, "object type");
        if (type == MODELOBJECTTYPE_SUPPORT || type == MODELOBJECTTYPE_OTHER) {
            warnOnce("3MF: objects of type 'support' and 'other' are not shown");
            return;
        }
        BOOL isMesh = false, isComponents = false;
        check(lib3mf_object_ismeshobject(object, &isMesh), object, "object kind");
        check(lib3mf_object_iscomponentsobject(object, &isComponents), object, "object kind");
        if (isMesh) {
            int mesh = meshOf(object, id);
            if (mesh < 0) return;
            if (scene_.instances.size() >= limits_.maxInstances)
                throw Error(ErrorCode::TooLarge, "3MF: more placed objects than the limit of " + std::to_string(limits_.maxInstances));
            if (!isFinite(transform)) throw Error(ErrorCode::InvalidInput, "3MF: a transform of object " + std::to_string(id) + " is not finite");
            size_t triangles = 0;
            for (const auto& p : scene_.meshes[size_t(mesh)].primitives) triangles += p.triangles.size();
            counter_.addWorldTriangles(triangles, "3MF");
            scene_.instances.push_back({mesh, transform, determinant3x3(transform) < 0});
        } else if (isComponents) {
            DWORD n = 0;
            check(lib3mf_componentsobject_getcomponentcount(object, &n), object, "component count");
            for (DWORD i = 0; i < n; ++i) {
                PLib3MFModelComponent* rawComponent = nullptr;
                check(lib3mf_componentsobject_getcomponent(object, i, &rawComponent), object, "component");
                Handle component(rawComponent);
                PLib3MFModelObjectResource* rawChild = nullptr;
                check(lib3mf_component_getobjectresource(rawComponent, &rawChild), rawComponent, "component object");
                Handle child(rawChild);
                MODELTRANSFORM t;
                check(lib3mf_component_gettransform(rawComponent, &t), rawComponent, "component transform");
                placeObject(rawChild, transform * toMat4(t), depth + 1);
            }
        }
    }

    /// The Mesh of a mesh object (converted the first time), or -1 when it has no triangles.
    int meshOf(PLib3MFModelMeshObject* object, DWORD id) {
        auto known = meshOfObject_.find(id);
        if (known != meshOfObject_.end()) return known->second;
        int index = convertMesh(object, id);
        meshOfObject_.emplace(id, index);
        return index;
    }

    int convertMesh(PLib3MFModelMeshObject* object, DWORD id) {
        DWORD nV = 0, nT = 0;
        check(lib3mf_meshobject_getvertexcount(object, &nV), object, "vertex count");
        check(lib3mf_meshobject_gettrianglecount(object, &nT), object, "triangle count");
        DWORD stack = 0;  // stays 0 when the object has no slice stack
        lib3mf_meshobject_getslicestackid(object, &stack);
        if (nT == 0) {
            DWORD beams = 0;
            lib3mf_meshobject_getbeamcount(object, &beams);
            if (beams > 0) ++skippedLattices_, warnOnce("3MF: beam lattices are not rendered");
            else if (stack > 0) ++skippedSlices_, warnOnce("3MF: slice stacks are not rendered");
            return -1;
        }
        // A mesh beside a slice stack may be only its outline (the consortium's sliced samples
        // carry a bounding box): the slices, which would be the shape, are not read.
        if (stack > 0)
            warnOnce("3MF: slice stacks are not rendered; an object that has one is shown by its mesh, which may be only an approximation");
        const std::string what = "3MF object " + std::to_string(id);
        counter_.addVertices(nV, what);
        counter_.addStoredTriangles(nT, what);
        std::vector<MODELMESHVERTEX> vertices(nV);
        std::vector<MODELMESHTRIANGLE> triangles(nT);
        check(lib3mf_meshobject_getvertices(object, vertices.data(), nV, nullptr), object, "vertices");
        check(lib3mf_meshobject_gettriangleindices(object, triangles.data(), nT, nullptr), object, "triangles");

        PolygonSoup soup;
        soup.positions.resize(nV);
        for (DWORD v = 0; v < nV; ++v) {
            const float* p = vertices[v].m_fPosition;
            soup.positions[v] = {p[0], p[1], p[2]};
            if (!isFinite(soup.positions[v]))
                throw Error(ErrorCode::InvalidInput, what + ": vertex " + std::to_string(v) + " is not finite");
        }
        std::vector<std::array<Vec4f, 3>> corners = cornerColors(object, nT, what);
        bool uniform = true;
        for (const auto& c : corners) uniform &= same(c[0], corners[0][0]) && same(c[1], corners[0][0]) && same(c[2], corners[0][0]);

        Primitive prim;
        prim.triangles.reserve(nT);
        for (DWORD t = 0; t < nT; ++t) {
            const DWORD* i = triangles[t].m_nIndices;
            for (int k = 0; k < 3; ++k)
                if (i[k] >= nV)
                    throw Error(ErrorCode::InvalidInput, what + ": triangle " + std::to_string(t) + " names vertex " +
                                                             std::to_string(i[k]) + " of " + std::to_string(nV));
            prim.triangles.push_back({i[0], i[1], i[2]});
        }
        Material material = plainMaterial(false);
        if (uniform && !corners.empty()) {
            if (hasColors_) material.baseColorFactor = corners[0][0];
            prim.positions = std::move(soup.positions);
        } else if (auto colors = sharedVertexColors(prim.triangles, corners, nV)) {
            material = plainMaterial(true);
            prim.positions = std::move(soup.positions);
            prim.colors = std::move(*colors);
        } else {
            // Colours differ at a shared vertex: each triangle gets vertices of its own.
            material = plainMaterial(true);
            prim.positions.reserve(3 * size_t(nT));
            prim.colors.reserve(3 * size_t(nT));
            for (DWORD t = 0; t < nT; ++t) {
                auto tri = prim.triangles[t];
                for (int k = 0; k < 3; ++k) {
                    prim.positions.push_back(soup.positions[tri[size_t(k)]]);
                    prim.colors.push_back(corners[t][size_t(k)]);
                }
                prim.triangles[t] = {3 * t, 3 * t + 1, 3 * t + 2};
            }
        }
        if (material.baseColorFactor.w < 1) material.alphaMode = AlphaMode::Blend;
        prim.material = int(scene_.materials.size());
        scene_.materials.push_back(material);
        Mesh mesh;
        std::vector<char> name(256);
        ULONG needed = 0;
        if (lib3mf_object_getnameutf8(object, name.data(), ULONG(name.size()), &needed) == LIB3MF_OK) mesh.name = name.data();
        mesh.primitives.push_back(std::move(prim));
        scene_.meshes.push_back(std::move(mesh));
        return int(scene_.meshes.size() - 1);
    }

    /// One colour per vertex when every corner at a vertex has the same one; nullopt otherwise.
    static std::optional<std::vector<Vec4f>> sharedVertexColors(const std::vector<std::array<uint32_t, 3>>& triangles,
                                                                const std::vector<std::array<Vec4f, 3>>& corners, size_t nV) {
        std::vector<Vec4f> colors(nV);
        std::vector<char> set(nV, 0);
        for (size_t t = 0; t < triangles.size(); ++t)
            for (size_t k = 0; k < 3; ++k) {
                uint32_t v = triangles[t][k];
                if (set[v] && !same(colors[v], corners[t][k])) return std::nullopt;
                colors[v] = corners[t][k];
                set[v] = 1;
            }
        return colors;
    }

    /// Each triangle's three corner colours (linear); the object's default property where a
    /// triangle names none.
    std::vector<std::array<Vec4f, 3>> cornerColors(PLib3MFModelMeshObject* object, DWORD nT, const std::string& what) {
        hasColors_ = false;
        const Vec4f plain = plainMaterial(false).baseColorFactor;
        Vec4f fallback = plain;
        PLib3MFDefaultPropertyHandler* rawDefault = nullptr;
        if (lib3mf_object_createdefaultpropertyhandler(object, &rawDefault) == LIB3MF_OK) {
            Handle defaults(rawDefault);
            eModelPropertyType type = MODELPROPERTYTYPE_NONE;
            if (lib3mf_defaultpropertyhandler_getpropertytype(rawDefault, &type) == LIB3MF_OK) {
                if (type == MODELPROPERTYTYPE_BASEMATERIALS) {
                    DWORD group = 0, index = 0;
                    if (lib3mf_defaultpropertyhandler_getbasematerial(rawDefault, &group, &index) == LIB3MF_OK)
                        fallback = baseMaterialColor(group, index, plain);
                } else if (type == MODELPROPERTYTYPE_COLOR) {
                    MODELMESHCOLOR_SRGB c;
                    if (lib3mf_defaultpropertyhandler_getcolor(rawDefault, 0, &c) == LIB3MF_OK) fallback = toLinear(c), hasColors_ = true;
                }
            }
        }
        std::vector<std::array<Vec4f, 3>> out(nT, {fallback, fallback, fallback});
        PLib3MFPropertyHandler* rawHandler = nullptr;
        if (lib3mf_meshobject_createpropertyhandler(object, &rawHandler) != LIB3MF_OK) return out;
        Handle handler(rawHandler);
        for (DWORD t = 0; t < nT; ++t) {
            eModelPropertyType type = MODELPROPERTYTYPE_NONE;
            if (lib3mf_propertyhandler_getpropertytype(rawHandler, t, &type) != LIB3MF_OK) continue;
            if (type == MODELPROPERTYTYPE_BASEMATERIALS) {
                DWORD group = 0, index = 0;
                if (lib3mf_propertyhandler_getbasematerial(rawHandler, t, &group, &index) == LIB3MF_OK) {
                    Vec4f c = baseMaterialColor(group, index, fallback);
                    out[t] = {c, c, c};
                }
            } else if (type == MODELPROPERTYTYPE_COLOR) {
                MODELMESH_TRIANGLECOLOR_SRGB c;
                if (lib3mf_propertyhandler_getcolor(rawHandler, t, &c) == LIB3MF_OK) {
                    out[t] = {toLinear(c.m_Colors[0]), toLinear(c.m_Colors[1]), toLinear(c.m_Colors[2])};
                    hasColors_ = true;
                }
            } else if (type == MODELPROPERTYTYPE_TEXCOORD2D || type == MODELPROPERTYTYPE_COMPOSITE) {
                warnOnce("3MF: texture and composite material properties are not read; " + what +
                         " uses its other colours");
            }
        }
        return out;
    }

    Vec4f baseMaterialColor(DWORD group, DWORD index, Vec4f fallback) {
        PLib3MFModelBaseMaterial* rawGroup = nullptr;
        if (lib3mf_model_getbasematerialbyid(model_, group, &rawGroup) != LIB3MF_OK) return fallback;
        Handle owner(rawGroup);
        BYTE r, g, b, a;
        if (lib3mf_basematerial_getdisplaycolor(rawGroup, index, &r, &g, &b, &a) != LIB3MF_OK) return fallback;
        hasColors_ = true;
        return toLinear({r, g, b, a});
    }

    void warnOnce(const std::string& w) {
        for (const auto& known : scene_.warnings)
            if (known == w) return;
        scene_.warnings.push_back(w);
    }

    PLib3MFModel* model_;
    const LoadLimits& limits_;
    Scene& scene_;
    SceneCounter counter_;
    std::map<DWORD, int> meshOfObject_;
    size_t skippedLattices_ = 0, skippedSlices_ = 0, visits_ = 0;
    bool hasColors_ = false;
};

/// The inflated XML of every .model part (any case), with its entry name.
std::vector<std::pair<std::string, std::string>> modelParts(std::span<const uint8_t> bytes, const std::vector<ZipEntry>& entries) {
    std::vector<std::pair<std::string, std::string>> parts;
    for (const auto& e : entries) {
        std::string lower = e.name;
        for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (lower.size() >= 6 && lower.compare(lower.size() - 6, 6, ".model") == 0) parts.emplace_back(e.name, inflateEntry(bytes, e));
    }
    return parts;
}

void readWarnings(PLib3MFModelReader* reader, Scene& scene) {
    DWORD n = 0;
    if (lib3mf_reader_getwarningcount(reader, &n) != LIB3MF_OK) return;
    for (DWORD i = 0; i < n && i < 20; ++i) {
        DWORD code = 0;
        ULONG needed = 0;
        std::vector<char> text(512);
        if (lib3mf_reader_getwarningutf8(reader, i, &code, text.data(), ULONG(text.size()), &needed) == LIB3MF_OK)
            scene.warnings.push_back("3MF: lib3mf skipped something it could not read: " + std::string(text.data()));
    }
}

}  // namespace

Scene load3mf(std::span<const uint8_t> bytes, const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    const std::vector<ZipEntry> entries = readZipDirectory(bytes);
    checkZipInflation(bytes, entries, limits.maxInflatedBytes);
    checkComponentExpansion(modelParts(bytes, entries), limits.maxInstances, limits.maxNodeDepth);

    const Lib3mfZipSources zipSources;  // declared first: frees what lib3mf drops, after the reader is released
    PLib3MFModel* rawModel = nullptr;
    if (lib3mf_createmodel(&rawModel) != LIB3MF_OK) throw Error(ErrorCode::Internal, "3MF: lib3mf_createmodel failed");
    Handle model(rawModel);
    PLib3MFModelReader* rawReader = nullptr;
    check(lib3mf_model_queryreader(rawModel, "3mf", &rawReader), rawModel, "no reader");
    Handle reader(rawReader);
    std::vector<BYTE> copy(bytes.begin(), bytes.end());  // lib3mf takes a mutable buffer
    // lib3mf's strict mode refuses valid files of the 3MF Consortium's own samples (a missing
    // default property, newer material namespaces), so it reads leniently and what it skipped
    // becomes warnings.
    check(lib3mf_reader_readfrombuffer(rawReader, copy.data(), copy.size()), rawReader, "lib3mf refused the file");
    Scene scene;
    scene.format = ModelFormat::ThreeMf;
    readWarnings(rawReader, scene);
    ThreeMfConverter(rawModel, limits, scene).convertBuild();
    return scene;
}

}  // namespace vantage::engine
