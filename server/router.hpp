// Inside the API server (not for other modules): requests and responses as plain structs, so
// the routes (server/routes.cpp) know nothing of the HTTP library (server/api.cpp adapts it).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "orchestrator/store/store.hpp"
#include "server/api.hpp"

namespace wetsweep::api_detail {

struct HttpRequest {
    std::string method;  // GET, HEAD, POST, PUT, PATCH, DELETE, OPTIONS
    std::string path;    // percent-decoded by the HTTP library
    std::multimap<std::string, std::string> query;
    std::multimap<std::string, std::string> headers;  // lower-case names
    std::string body;

    const std::string* header(const std::string& lower_name) const;
    const std::string* param(const std::string& name) const;  // first value, or nullptr
};

struct HttpResponse {
    int status = 200;
    std::string body;
    std::string content_type = "application/json";
    std::vector<std::pair<std::string, std::string>> headers;
};

// {"error": {"code", "message", "field"?}}.
HttpResponse error_response(int status, const std::string& code, const std::string& message,
                            const std::string& field = "");
// The error body for a status the HTTP library produced itself (413, 400, ...).
std::string library_error_body(int status);

// Read-only Store connections, each used by one request at a time.
class StorePool {
public:
    StorePool(std::string path, std::size_t keep) : path_(std::move(path)), keep_(keep) {}
    std::unique_ptr<Store> acquire();                    // throws StoreError
    void release(std::unique_ptr<Store> s);             // back into the pool (or closed)
    const std::string& path() const { return path_; }

private:
    std::string path_;
    std::size_t keep_;
    std::mutex mu_;
    std::vector<std::unique_ptr<Store>> free_;
};

// Requests answered, by method, route pattern and status.
class RequestCounters {
public:
    void add(const std::string& method, const std::string& route, int status);
    std::vector<std::pair<std::tuple<std::string, std::string, int>, std::uint64_t>> snapshot() const;

private:
    mutable std::mutex mu_;
    std::map<std::tuple<std::string, std::string, int>, std::uint64_t> counts_;
};

struct Context {
    ApiOptions opt;
    std::function<DaemonGauges()> gauges;
    StorePool reads;
    RequestCounters counters;
    Context(ApiOptions o, std::function<DaemonGauges()> g)
        : opt(std::move(o)), gauges(std::move(g)), reads(opt.db_path, static_cast<std::size_t>(opt.threads)) {}
    DaemonGauges daemon_gauges() const { return gauges ? gauges() : DaemonGauges{}; }

    // The read-write connection of submissions and cancels: used under write_mu only.
    std::mutex write_mu;
    Store& writer() {
        if (!writer_) writer_ = std::make_unique<Store>(opt.db_path);
        return *writer_;
    }
    void drop_writer() { writer_.reset(); }

    // Answers reused for opt.cache_s: key -> (when, generation, answer). A write through the
    // API bumps the generation, which makes every entry stale.
    struct Cached {
        std::chrono::steady_clock::time_point at;
        std::uint64_t generation = 0;
        HttpResponse res;
    };
    std::mutex cache_mu;
    std::map<std::string, Cached> cache;
    std::atomic<std::uint64_t> generation{0};

private:
    std::unique_ptr<Store> writer_;
};

// Answers a request (authentication included). Never throws.
HttpResponse dispatch(Context& ctx, const HttpRequest& req);
// Whether the request carries the token (or none is needed): for checks made before a large
// body is read.
bool authorized(const Context& ctx, const HttpRequest& req);
// The pattern of the route a path belongs to ("/api/studies/{id}", "/web/{path}", ...), or
// "unmatched": the label of the request counters.
std::string route_pattern(const std::string& path);
// Whether the path's route takes no body (POST /api/studies/{id}/retry): a request without a
// Content-Length is answered rather than refused with 411.
bool route_takes_no_body(const std::string& path);

// The Prometheus text exposition (server/metrics.cpp).
std::string metrics_text(Context& ctx, Store& store);

// Static files of the web page (server/static_files.cpp): resolves rel (a path relative to
// web_dir, already percent-decoded) to a regular file strictly inside web_dir, through
// symlinks; "" when there is none or the path is refused.
std::string resolve_static(const std::string& web_dir, const std::string& rel);
HttpResponse static_file(const std::string& web_dir, const std::string& rel);

}  // namespace wetsweep::api_detail
