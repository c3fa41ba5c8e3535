// A tag scan of 3MF model XML (objects, components, build items) and a memoised count of the
// placements they expand to. Not an XML parser: lib3mf parses; this only needs the ids.
#include "threemf_components.hpp"

#include "vantage/engine/core/error.hpp"

#include <map>
#include <string_view>

namespace vantage::engine {
namespace {

/// (part, object id): an object's key, parts named as zip entries ("3D/3dmodel.model").
using ObjectKey = std::pair<std::string, std::string>;

struct Tag {
    std::string_view name;  // without its namespace prefix
    std::string_view text;  // between the name and '>'
    bool closing = false;
};

/// The value of attribute `name` (any namespace prefix) in a tag's text, or "".
std::string_view attribute(std::string_view text, std::string_view name) {
    size_t at = 0;
    while ((at = text.find(name, at)) != std::string_view::npos) {
        const bool starts = at == 0 || text[at - 1] == ' ' || text[at - 1] == ':' || text[at - 1] == '\t' ||
                            text[at - 1] == '\n' || text[at - 1] == '\r';
        size_t eq = at + name.size();
        while (eq < text.size() && (text[eq] == ' ' || text[eq] == '\t')) ++eq;
        if (starts && eq + 1 < text.size() && text[eq] == '=') {
            size_t q = eq + 1;
            while (q < text.size() && (text[q] == ' ' || text[q] == '\t')) ++q;
            if (q < text.size() && (text[q] == '"' || text[q] == '\'')) {
                size_t end = text.find(text[q], q + 1);
                if (end != std::string_view::npos) return text.substr(q + 1, end - q - 1);
            }
        }
        at += name.size();
    }
    return {};
}

std::string partOf(std::string_view path, const std::string& current) {
    if (path.empty()) return current;
    while (!path.empty() && path[0] == '/') path.remove_prefix(1);
    return std::string(path);
}

class Expansion {
  public:
    Expansion(uint64_t limit, size_t maxDepth) : limit_(limit), maxDepth_(maxDepth) {}

    void scan(const std::string& part, std::string_view xml) {
        ObjectKey current;
        bool inObject = false;
        // The next tag is looked for after this one's '>', not after its '<': a '<' inside a tag
        // (malformed XML, or a comment's text) is not a tag, and rescanning from every '<' would
        // make a run of them quadratic (fuzz_3mf found one: seconds for 256 KB, and an entry may
        // inflate to limits.max_inflated_bytes).
        for (size_t at = xml.find('<'), end = 0; at != std::string_view::npos; at = xml.find('<', end + 1)) {
            end = xml.find('>', at);
            if (end == std::string_view::npos) break;
            Tag tag = parse(xml.substr(at + 1, end - at - 1));
            if (tag.name == "object") {
                if (tag.closing) {
                    inObject = false;
                } else {
                    current = {part, std::string(attribute(tag.text, "id"))};
                    children_[current];
                    inObject = !tag.text.empty() && tag.text.back() != '/';
                }
            } else if (tag.name == "component" && !tag.closing && inObject) {
                children_[current].push_back({partOf(attribute(tag.text, "path"), part), std::string(attribute(tag.text, "objectid"))});
            } else if (tag.name == "item" && !tag.closing) {
                items_.push_back({partOf(attribute(tag.text, "path"), part), std::string(attribute(tag.text, "objectid"))});
            }
        }
    }

    void check() {
        uint64_t total = 0;
        for (const auto& item : items_) {
            total += count(item, 0);
            if (total > limit_) tooMany();
        }
    }

  private:
    static Tag parse(std::string_view inside) {
        Tag t;
        if (!inside.empty() && inside[0] == '/') t.closing = true, inside.remove_prefix(1);
        size_t nameEnd = 0;
        while (nameEnd < inside.size() && inside[nameEnd] != ' ' && inside[nameEnd] != '\t' && inside[nameEnd] != '\n' &&
               inside[nameEnd] != '\r' && inside[nameEnd] != '/')
            ++nameEnd;
        std::string_view name = inside.substr(0, nameEnd);
        if (size_t colon = name.rfind(':'); colon != std::string_view::npos) name.remove_prefix(colon + 1);
        t.name = name;
        t.text = inside.substr(nameEnd);
        return t;
    }

    [[noreturn]] void tooMany() const {
        throw Error(ErrorCode::TooLarge, "3MF: the build expands through its components to more than " +
                                             std::to_string(limit_) + " placed objects");
    }

    /// Placements under one object: 1 for a mesh (no components), the sum over its components otherwise.
    uint64_t count(const ObjectKey& key, size_t depth) {
        if (depth > maxDepth_)
            throw Error(ErrorCode::TooLarge, "3MF: components nested deeper than " + std::to_string(maxDepth_));
        auto known = memo_.find(key);
        if (known != memo_.end()) {
            if (known->second == kVisiting) throw Error(ErrorCode::InvalidInput, "3MF: components of object " + key.second + " form a cycle");
            return known->second;
        }
        auto it = children_.find(key);
        if (it == children_.end() || it->second.empty()) return memo_[key] = 1;
        memo_[key] = kVisiting;
        uint64_t n = 1;  // the visit of this components object itself
        for (const auto& child : it->second) {
            n += count(child, depth + 1);
            if (n > limit_) tooMany();
        }
        return memo_[key] = n;
    }

    static constexpr uint64_t kVisiting = UINT64_MAX;
    uint64_t limit_;
    size_t maxDepth_;
    std::map<ObjectKey, std::vector<ObjectKey>> children_;
    std::vector<ObjectKey> items_;
    std::map<ObjectKey, uint64_t> memo_;
};

}  // namespace

void checkComponentExpansion(const std::vector<std::pair<std::string, std::string>>& parts, uint64_t maxPlacements,
                             size_t maxDepth) {
    Expansion e(maxPlacements, maxDepth);
    for (const auto& [name, xml] : parts) e.scan(name, xml);
    e.check();
}

}  // namespace vantage::engine
