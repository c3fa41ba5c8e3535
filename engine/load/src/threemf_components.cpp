// A tag scan of 3MF model XML (objects, components, build items) and a memoised count of the
// placements they expand to. Not a full XML parser (lib3mf parses): it reads tags, their
// quoted attributes, comments and CDATA as lib3mf does, which is all the ids need.
#include "threemf_components.hpp"

#include "vantage/engine/core/error.hpp"

#include <map>
#include <string_view>
#include <vector>

namespace vantage::engine {
namespace {

/// (part, object id): an object's key, parts named as zip entries ("3D/3dmodel.model").
using ObjectKey = std::pair<std::string, std::string>;

struct Tag {
    std::string_view name;  // without its namespace prefix
    bool closing = false;   // </name>
    bool empty = false;     // <name/>
    std::vector<std::pair<std::string_view, std::string_view>> attributes;  // names without prefix
};

/// The value of attribute `name` (any namespace prefix), or "".
std::string_view attribute(const Tag& tag, std::string_view name) {
    for (const auto& [key, value] : tag.attributes)
        if (key == name) return value;
    return {};
}

std::string_view localName(std::string_view name) {
    if (size_t colon = name.rfind(':'); colon != std::string_view::npos) name.remove_prefix(colon + 1);
    return name;
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// Calls visit(tag) for every element tag of `xml` in order, as an XML parser reads them: a tag
/// ends at the first '>' outside its attributes' quotes (lib3mf's parser takes '<', '>' and "/>"
/// inside a quoted value), and comments, CDATA sections, processing instructions and
/// declarations are skipped whole. One pass: each byte is read a bounded number of times. Stops
/// at the first construct that does not end (the rest is no XML that lib3mf would read).
template <class Visit>
void forEachTag(std::string_view xml, Visit&& visit) {
    size_t at = 0;
    auto skipTo = [&](std::string_view end) {
        const size_t found = xml.find(end, at);
        at = found == std::string_view::npos ? xml.size() + 1 : found + end.size();
    };
    while ((at = xml.find('<', at)) != std::string_view::npos) {
        ++at;
        const std::string_view rest = xml.substr(at);
        if (rest.rfind("!--", 0) == 0) skipTo("-->");
        else if (rest.rfind("![CDATA[", 0) == 0) skipTo("]]>");
        else if (rest.rfind("?", 0) == 0) skipTo("?>");
        else if (rest.rfind("!", 0) == 0) skipTo(">");
        else {
            Tag tag;
            if (at < xml.size() && xml[at] == '/') tag.closing = true, ++at;
            size_t nameEnd = at;
            while (nameEnd < xml.size() && !isSpace(xml[nameEnd]) && xml[nameEnd] != '/' && xml[nameEnd] != '>') ++nameEnd;
            tag.name = localName(xml.substr(at, nameEnd - at));
            at = nameEnd;
            bool ended = false;
            while (at < xml.size()) {
                while (at < xml.size() && isSpace(xml[at])) ++at;
                if (at >= xml.size()) break;
                if (xml[at] == '>') {
                    ++at, ended = true;
                    break;
                }
                if (xml[at] == '/') {
                    ++at;
                    if (at < xml.size() && xml[at] == '>') tag.empty = true, ended = true, ++at;
                    if (ended) break;
                    continue;
                }
                size_t keyEnd = at;
                while (keyEnd < xml.size() && !isSpace(xml[keyEnd]) && xml[keyEnd] != '=' && xml[keyEnd] != '>' &&
                       xml[keyEnd] != '/')
                    ++keyEnd;
                const std::string_view key = localName(xml.substr(at, keyEnd - at));
                at = keyEnd;
                while (at < xml.size() && isSpace(xml[at])) ++at;
                if (at >= xml.size() || xml[at] != '=') {
                    if (keyEnd == at && at < xml.size() && xml[at] != '>' && xml[at] != '/') ++at;  // a stray byte
                    continue;
                }
                ++at;
                while (at < xml.size() && isSpace(xml[at])) ++at;
                if (at >= xml.size()) break;
                if (xml[at] == '"' || xml[at] == '\'') {
                    const size_t close = xml.find(xml[at], at + 1);
                    if (close == std::string_view::npos) return;  // an unterminated value: no more XML
                    tag.attributes.push_back({key, xml.substr(at + 1, close - at - 1)});
                    at = close + 1;
                } else {
                    size_t valueEnd = at;
                    while (valueEnd < xml.size() && !isSpace(xml[valueEnd]) && xml[valueEnd] != '>') ++valueEnd;
                    tag.attributes.push_back({key, xml.substr(at, valueEnd - at)});
                    at = valueEnd;
                }
            }
            if (!ended) return;
            visit(tag);
        }
        if (at > xml.size()) return;  // an unterminated comment or section
    }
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
        forEachTag(xml, [&](const Tag& tag) {
            if (tag.name == "object") {
                if (tag.closing) {
                    inObject = false;
                } else {
                    current = {part, std::string(attribute(tag, "id"))};
                    children_[current];
                    inObject = !tag.empty;
                }
            } else if (tag.name == "component" && !tag.closing && inObject) {
                children_[current].push_back({partOf(attribute(tag, "path"), part), std::string(attribute(tag, "objectid"))});
            } else if (tag.name == "item" && !tag.closing) {
                items_.push_back({partOf(attribute(tag, "path"), part), std::string(attribute(tag, "objectid"))});
            }
        });
    }

    void check() {
        uint64_t total = 0;
        for (const auto& item : items_) {
            total += count(item, 0);
            if (total > limit_) tooMany();
        }
    }

  private:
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
