// The web page's static files. A request path never reaches a file outside the web directory:
// the path is checked segment by segment (no "..", ".", empty or hidden segments, no
// backslashes or NUL; the HTTP library has already decoded %2e%2e and %2f), and the file is
// then resolved through every symlink and must still lie strictly inside the directory.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "server/router.hpp"

namespace wetsweep::api_detail {

namespace fs = std::filesystem;

namespace {

constexpr std::uintmax_t kMaxFileBytes = 64u << 20;

bool acceptable_relative(const std::string& rel) {
    if (rel.empty() || rel.front() == '/') return false;
    if (rel.find('\\') != std::string::npos || rel.find('\0') != std::string::npos) return false;
    std::size_t start = 0;
    while (true) {
        const std::size_t slash = rel.find('/', start);
        const std::string seg = rel.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
        if (seg.empty() || seg.front() == '.') return false;  // "", ".", "..", ".git", ...
        if (slash == std::string::npos) return true;
        start = slash + 1;
    }
}

std::string mime_type(const std::string& path) {
    const std::string ext = fs::path(path).extension().string();
    static const std::pair<const char*, const char*> kTypes[] = {
        {".html", "text/html; charset=utf-8"},
        {".htm", "text/html; charset=utf-8"},
        {".js", "text/javascript; charset=utf-8"},
        {".mjs", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},
        {".map", "application/json"},
        {".svg", "image/svg+xml"},
        {".png", "image/png"},
        {".jpg", "image/jpeg"},
        {".jpeg", "image/jpeg"},
        {".gif", "image/gif"},
        {".ico", "image/x-icon"},
        {".webp", "image/webp"},
        {".woff", "font/woff"},
        {".woff2", "font/woff2"},
        {".ttf", "font/ttf"},
        {".wasm", "application/wasm"},
        {".txt", "text/plain; charset=utf-8"},
        {".csv", "text/csv; charset=utf-8"},
    };
    for (const auto& [e, t] : kTypes)
        if (ext == e) return t;
    return "application/octet-stream";
}

}  // namespace

std::string resolve_static(const std::string& web_dir, const std::string& rel) {
    if (web_dir.empty() || !acceptable_relative(rel)) return "";
    std::error_code ec;
    const fs::path base = fs::canonical(web_dir, ec);
    if (ec) return "";
    const fs::path real = fs::canonical(base / rel, ec);
    if (ec) return "";
    const std::string b = base.string(), r = real.string();
    const std::string prefix = b.back() == '/' ? b : b + "/";
    if (r.size() <= prefix.size() || r.compare(0, prefix.size(), prefix) != 0) return "";
    if (!fs::is_regular_file(real, ec) || ec) return "";
    return r;
}

HttpResponse static_file(const std::string& web_dir, const std::string& rel) {
    if (web_dir.empty())
        return error_response(404, "not_found", "no web page here: the server was started without a web directory");
    const std::string file = resolve_static(web_dir, rel);
    if (file.empty()) {
        if (rel == "index.html")
            return error_response(404, "not_found",
                                  "the web page is not built: no index.html in " + web_dir + " (run web/build.sh)");
        return error_response(404, "not_found", "no such file");
    }
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(file, ec);
    if (ec || size > kMaxFileBytes) return error_response(404, "not_found", "no such file");
    std::ifstream in(file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    if (!in && !in.eof()) return error_response(500, "internal", "cannot read a file of the web page");
    HttpResponse res;
    res.body = body.str();
    res.content_type = mime_type(file);
    res.headers.emplace_back("Cache-Control", rel == "index.html" ? "no-cache" : "max-age=300");
    res.headers.emplace_back("X-Content-Type-Options", "nosniff");
    return res;
}

}  // namespace wetsweep::api_detail
