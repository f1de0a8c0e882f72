// The daemon's HTTP/JSON API (contract: server/API.md). A light header: no HTTP library and no
// JSON library here; cpp-httplib stays inside server/*.cpp.
//
// Requests are served on a bounded pool of `threads` threads. Reads use read-only Store
// connections from a small pool (one connection is never used by two threads at once), so they
// never take a write lock (the store is in WAL mode); submissions and cancels open a read-write
// Store per request, which waits for the daemon's transactions through SQLite's busy timeout.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "orchestrator/spec/spec.hpp"

namespace wetsweep {

struct ApiOptions {
    std::string db_path;
    std::string host = "127.0.0.1";
    int port = 8080;                 // 0: any free port (see ApiServer::port())
    std::string token;               // "": no authentication (only allowed on loopback)
    std::string web_dir;             // static files of the web page; "": none
    std::size_t body_limit = 1 << 20;
    std::size_t import_limit = 64 << 20;  // POST /api/import's body (an archive) only
    // An archive's content once decompressed (wetsweep serve --import-payload-limit): refused
    // from its header, before anything is decoded or the store's write lock is taken. 128 MiB
    // is three times the largest committed store (42 MB of JSON); the JSON library holds about
    // ten times the text while an import runs.
    std::size_t import_payload_limit = 128 << 20;
    int threads = 8;
    SpecLimits limits;
    double read_timeout_s = 5, write_timeout_s = 5;
    // GET /api/studies and GET /api/studies/{id} (the polled, costly answers: progress is
    // counted over every run) are reused for up to this long; a submission or a cancel through
    // the API makes them fresh at once. 0: never reused.
    double cache_s = 1;
};

// What the daemon knows and the store does not. Called from request threads (for /metrics and
// /healthz): the function must be safe to call from any thread.
struct DaemonGauges {
    int workers = 0, workers_busy = 0, queue_depth = 0;
    std::string executor;
};

namespace api_detail {
struct Impl;
}

class ApiServer {
public:
    // Throws std::runtime_error for a non-loopback host without a token, and for options that
    // cannot work (no database path, threads < 1, a zero body limit).
    ApiServer(ApiOptions opt, std::function<DaemonGauges()> gauges);
    ~ApiServer();
    ApiServer(const ApiServer&) = delete;
    ApiServer& operator=(const ApiServer&) = delete;

    // Opens the database (creating it if absent), binds host:port and serves on background
    // threads; returns once the server accepts connections. Throws std::runtime_error naming
    // the database or host:port on failure. Port 0 picks a free port.
    void start();
    int port() const;  // the bound port once started
    // Stops accepting, finishes the requests in flight and joins the threads. Idempotent; the
    // destructor calls it.
    void stop();

private:
    std::unique_ptr<api_detail::Impl> impl_;
};

}  // namespace wetsweep
