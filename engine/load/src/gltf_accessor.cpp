// Checked glTF accessor reads (dense and sparse, all component types, normalised integers).
#include "gltf_accessor.hpp"

#include "vantage/engine/core/error.hpp"

#include <algorithm>
#include <cstring>
#include <sstream>

namespace vantage::engine::gltf {
namespace {

[[noreturn]] void invalid(const std::string& what, const std::string& message) {
    throw Error(ErrorCode::InvalidInput, what + ": " + message);
}

int componentSize(int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

int componentsOfType(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return 1;
        case TINYGLTF_TYPE_VEC2: return 2;
        case TINYGLTF_TYPE_VEC3: return 3;
        case TINYGLTF_TYPE_VEC4: return 4;
        case TINYGLTF_TYPE_MAT2: return 4;
        case TINYGLTF_TYPE_MAT3: return 9;
        case TINYGLTF_TYPE_MAT4: return 16;
        default: return 0;
    }
}

/// A validated byte range of one buffer view: [data, data + size).
struct ViewBytes {
    const uint8_t* data = nullptr;
    size_t size = 0;
    size_t stride = 0;  // 0 = tightly packed
};

ViewBytes viewBytes(const tinygltf::Model& model, int viewIndex, const std::string& what) {
    if (viewIndex < 0 || size_t(viewIndex) >= model.bufferViews.size())
        invalid(what, "buffer view " + std::to_string(viewIndex) + " does not exist");
    const auto& view = model.bufferViews[size_t(viewIndex)];
    if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
        invalid(what, "buffer view " + std::to_string(viewIndex) + " names buffer " + std::to_string(view.buffer) +
                          ", which does not exist");
    const auto& buffer = model.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
        std::ostringstream s;
        s << "buffer view " << viewIndex << " (offset " << view.byteOffset << ", length " << view.byteLength
          << ") exceeds buffer " << view.buffer << " of " << buffer.size() << " bytes";
        invalid(what, s.str());
    }
    if (view.byteStride != 0 && (view.byteStride < 4 || view.byteStride > 252))
        invalid(what, "buffer view " + std::to_string(viewIndex) + " has byteStride " +
                          std::to_string(view.byteStride) + " outside 4..252");
    return {buffer.data() + view.byteOffset, view.byteLength, view.byteStride};
}

/// Checks that `count` elements of `elementSize` bytes, `stride` apart, starting at `offset`,
/// fit in `size` bytes.
void checkFits(size_t offset, size_t count, size_t stride, size_t elementSize, size_t size,
               const std::string& what) {
    if (count == 0) return;
    // count is bounded by the caller's limit (≤ 2^32), stride ≤ 252: no overflow in 64 bits.
    uint64_t end = uint64_t(offset) + uint64_t(stride) * (uint64_t(count) - 1) + elementSize;
    if (offset > size || end > size) {
        std::ostringstream s;
        s << count << " elements of " << elementSize << " bytes (stride " << stride << ", offset " << offset
          << ") exceed their buffer view of " << size << " bytes";
        invalid(what, s.str());
    }
}

float readComponentAsFloat(const uint8_t* p, int componentType, bool normalized) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, p, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? float(p[0]) / 255.f : float(p[0]);
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            auto v = int8_t(p[0]);
            return normalized ? std::max(float(v) / 127.f, -1.f) : float(v);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? float(v) / 65535.f : float(v);
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v;
            std::memcpy(&v, p, 2);
            return normalized ? std::max(float(v) / 32767.f, -1.f) : float(v);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            return normalized ? float(double(v) / 4294967295.0) : float(v);
        }
        default: return 0;
    }
}

uint32_t readComponentAsUint(const uint8_t* p, int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            return v;
        }
        default: return 0;
    }
}

const tinygltf::Accessor& accessorAt(const tinygltf::Model& model, int index, const std::string& what) {
    if (index < 0 || size_t(index) >= model.accessors.size())
        invalid(what, "accessor " + std::to_string(index) + " does not exist");
    return model.accessors[size_t(index)];
}

/// Walks a validated accessor and hands each element's first byte to `visit(elementIndex, p)`;
/// sparse substitutions are applied after the dense pass through `visitSparse(elementIndex, p)`.
template <class Visit>
void forEachElement(const tinygltf::Model& model, int index, std::initializer_list<int> allowedTypes,
                    size_t maxCount, const std::string& whatIn, int& nComponents, int& componentType,
                    bool& normalized, size_t& count, Visit&& visit) {
    const std::string what = whatIn + " (accessor " + std::to_string(index) + ")";
    const auto& acc = accessorAt(model, index, what);
    if (std::find(allowedTypes.begin(), allowedTypes.end(), acc.type) == allowedTypes.end())
        invalid(what, "type " + std::to_string(acc.type) + " is not allowed here");
    nComponents = componentsOfType(acc.type);
    componentType = acc.componentType;
    normalized = acc.normalized;
    int cSize = componentSize(acc.componentType);
    if (cSize == 0) invalid(what, "unknown component type " + std::to_string(acc.componentType));
    count = acc.count;
    if (count > maxCount)
        throw Error(ErrorCode::TooLarge, what + ": count " + std::to_string(count) + " exceeds the limit of " +
                                             std::to_string(maxCount));
    const size_t elementSize = size_t(cSize) * size_t(nComponents);

    if (acc.bufferView >= 0) {
        ViewBytes view = viewBytes(model, acc.bufferView, what);
        size_t stride = view.stride ? view.stride : elementSize;
        if (stride < elementSize)
            invalid(what, "byteStride " + std::to_string(stride) + " is smaller than the element size " +
                              std::to_string(elementSize));
        checkFits(acc.byteOffset, count, stride, elementSize, view.size, what);
        if (count > 0 && acc.byteOffset % size_t(cSize) != 0)
            invalid(what, "byteOffset " + std::to_string(acc.byteOffset) + " is not a multiple of the component size");
        for (size_t i = 0; i < count; ++i) visit(i, view.data + acc.byteOffset + i * stride, cSize);
    } else if (!acc.sparse.isSparse) {
        invalid(what, "has neither a buffer view nor sparse values");
    } else {
        static const uint8_t kZeros[64] = {};
        for (size_t i = 0; i < count; ++i) visit(i, kZeros, cSize);
    }

    if (!acc.sparse.isSparse) return;
    const auto& sp = acc.sparse;
    if (sp.count < 0 || size_t(sp.count) > count)
        invalid(what, "sparse count " + std::to_string(sp.count) + " exceeds the count " + std::to_string(count));
    int indexSize = componentSize(sp.indices.componentType);
    if (indexSize == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT)
        invalid(what, "sparse indices have component type " + std::to_string(sp.indices.componentType));
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) invalid(what, "negative sparse byteOffset");
    ViewBytes indexView = viewBytes(model, sp.indices.bufferView, what + " sparse indices");
    ViewBytes valueView = viewBytes(model, sp.values.bufferView, what + " sparse values");
    size_t n = size_t(sp.count);
    checkFits(size_t(sp.indices.byteOffset), n, size_t(indexSize), size_t(indexSize), indexView.size,
              what + " sparse indices");
    checkFits(size_t(sp.values.byteOffset), n, elementSize, elementSize, valueView.size, what + " sparse values");
    for (size_t k = 0; k < n; ++k) {
        uint32_t target = readComponentAsUint(indexView.data + sp.indices.byteOffset + k * size_t(indexSize),
                                              sp.indices.componentType);
        if (target >= count)
            invalid(what, "sparse index " + std::to_string(target) + " is out of range (count " +
                              std::to_string(count) + ")");
        visit(target, valueView.data + sp.values.byteOffset + k * elementSize, cSize);
    }
}

}  // namespace

size_t accessorCount(const tinygltf::Model& model, int accessor, const std::string& what) {
    return accessorAt(model, accessor, what).count;
}

int componentsOf(const tinygltf::Model& model, int accessor) {
    if (accessor < 0 || size_t(accessor) >= model.accessors.size()) return 0;
    return componentsOfType(model.accessors[size_t(accessor)].type);
}

std::vector<float> readFloats(const tinygltf::Model& model, int accessor, std::initializer_list<int> allowedTypes,
                              size_t maxCount, const std::string& what) {
    int nComp = 0, cType = 0;
    bool normalized = false;
    size_t count = 0;
    std::vector<float> out;
    bool sized = false;
    forEachElement(model, accessor, allowedTypes, maxCount, what, nComp, cType, normalized, count,
                   [&](size_t i, const uint8_t* p, int cSize) {
                       if (!sized) {
                           if (cType != TINYGLTF_COMPONENT_TYPE_FLOAT && !normalized &&
                               cType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                               invalid(what, "32-bit integers are not allowed for float attributes");
                           out.assign(count * size_t(nComp), 0.f);
                           sized = true;
                       }
                       for (int c = 0; c < nComp; ++c)
                           out[i * size_t(nComp) + size_t(c)] = readComponentAsFloat(p + c * cSize, cType, normalized);
                   });
    for (float v : out)
        if (!std::isfinite(v)) invalid(what, "contains a value that is not finite");
    return out;
}

std::vector<uint32_t> readUints(const tinygltf::Model& model, int accessor, std::initializer_list<int> allowedTypes,
                                size_t maxCount, const std::string& what) {
    int nComp = 0, cType = 0;
    bool normalized = false;
    size_t count = 0;
    std::vector<uint32_t> out;
    bool sized = false;
    forEachElement(model, accessor, allowedTypes, maxCount, what, nComp, cType, normalized, count,
                   [&](size_t i, const uint8_t* p, int cSize) {
                       if (!sized) {
                           if (cType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                               cType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                               cType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                               invalid(what, "component type " + std::to_string(cType) + " is not an unsigned integer");
                           out.assign(count * size_t(nComp), 0u);
                           sized = true;
                       }
                       for (int c = 0; c < nComp; ++c)
                           out[i * size_t(nComp) + size_t(c)] = readComponentAsUint(p + c * cSize, cType);
                   });
    return out;
}

}  // namespace vantage::engine::gltf
