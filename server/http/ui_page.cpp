#include "ui_page.hpp"

#include <httplib.h>

#include <algorithm>

namespace vantage::server {

bool isPagePath(std::string_view path) {
    const auto r = pageResources();
    return std::any_of(r.begin(), r.end(), [&](const PageResource& p) { return p.path == path; });
}

std::string pageRoutePattern(const PageResource& r) {
    std::string pattern;
    for (char c : r.path) {
        if (c == '.') pattern += '\\';  // "/ui.js" must not match "/uixjs"
        pattern += c;
    }
    return pattern;
}

void servePageResource(const PageResource& r, httplib::Response& res) {
    res.set_header("Content-Security-Policy", std::string(kPageContentSecurityPolicy));
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Referrer-Policy", "no-referrer");
    res.set_header("Cache-Control", "no-cache");
    res.set_content(std::string(r.body), std::string(r.contentType));
}

}  // namespace vantage::server
