// ApiServer: cpp-httplib around the routes of server/routes.cpp. Every request of every method
// goes to one dispatcher (so unknown routes are 404 and wrong methods 405 with an Allow header,
// always with a JSON body); errors the library produces itself (413, a malformed request) get
// a JSON body in the error handler; every answer is counted for /metrics.
#include <httplib.h>  // Debian's build options come from pkg-config (PkgConfig::HTTPLIB)

#include <arpa/inet.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "server/api.hpp"
#include "server/router.hpp"

namespace wetsweep {

namespace api_detail {

struct Impl {
    Context ctx;
    httplib::Server svr;
    std::thread thread;
    std::atomic<bool> listening{false}, finished{false};
    int port = -1;
    bool started = false, used = false;
    Impl(ApiOptions o, std::function<DaemonGauges()> g) : ctx(std::move(o), std::move(g)) {}
};

namespace {

bool is_loopback(const std::string& host) {
    if (host == "localhost") return true;
    in_addr a4{};
    if (inet_pton(AF_INET, host.c_str(), &a4) == 1) return (ntohl(a4.s_addr) >> 24) == 127;
    in6_addr a6{};
    if (inet_pton(AF_INET6, host.c_str(), &a6) == 1) return IN6_IS_ADDR_LOOPBACK(&a6) != 0;
    return false;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

HttpRequest convert(const httplib::Request& r) {
    HttpRequest q;
    q.method = r.method;
    q.path = r.path;
    q.query.insert(r.params.begin(), r.params.end());
    for (const auto& [k, v] : r.headers) q.headers.emplace(lower(k), v);
    q.body = r.body;
    return q;
}

void apply(const HttpResponse& from, httplib::Response& to) {
    to.status = from.status;
    for (const auto& [k, v] : from.headers) to.set_header(k.c_str(), v);
    if (!from.body.empty() || !from.content_type.empty()) to.set_content(from.body, from.content_type.c_str());
}

void split_seconds(double s, time_t& sec, time_t& usec) {
    s = std::clamp(s, 0.001, 3600.0);
    sec = static_cast<time_t>(s);
    usec = static_cast<time_t>(std::lround((s - static_cast<double>(sec)) * 1e6));
}

}  // namespace
}  // namespace api_detail

using namespace api_detail;

ApiServer::ApiServer(ApiOptions opt, std::function<DaemonGauges()> gauges) {
    if (opt.db_path.empty()) throw std::runtime_error("the API server needs a database path");
    if (opt.threads < 1 || opt.threads > 1024)
        throw std::runtime_error("the API server needs 1 to 1024 threads, got " + std::to_string(opt.threads));
    if (opt.body_limit == 0 || opt.import_limit == 0)
        throw std::runtime_error("the API server's body limits must be above 0");
    if (opt.port < 0 || opt.port > 65535)
        throw std::runtime_error("port must be from 0 to 65535, got " + std::to_string(opt.port));
    if (opt.host.empty()) opt.host = "127.0.0.1";
    if (!is_loopback(opt.host) && opt.token.empty())
        throw std::runtime_error("refusing to serve the API on " + opt.host +
                                 " without a token: any machine that reaches that address could submit and cancel "
                                 "studies. Set a token (--token or WETSWEEP_TOKEN), or bind 127.0.0.1");
    impl_ = std::make_unique<Impl>(std::move(opt), std::move(gauges));
}

ApiServer::~ApiServer() { stop(); }

int ApiServer::port() const { return impl_->port; }

void ApiServer::start() {
    Impl& m = *impl_;
    if (m.used) throw std::runtime_error("the API server was already started once");
    m.used = true;
    const ApiOptions& o = m.ctx.opt;
    // The database must exist and be ours before the first reader opens it read-only.
    try {
        m.ctx.writer();
    } catch (const std::exception& e) {
        throw std::runtime_error(std::string("API server: ") + e.what());
    }

    httplib::Server& s = m.svr;
    const std::size_t threads = static_cast<std::size_t>(o.threads);
    s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    time_t sec = 0, usec = 0;
    split_seconds(o.read_timeout_s, sec, usec);
    s.set_read_timeout(sec, usec);
    split_seconds(o.write_timeout_s, sec, usec);
    s.set_write_timeout(sec, usec);
    // An idle kept-alive connection holds a thread: not for long, and not for ever.
    s.set_keep_alive_timeout(2);
    s.set_keep_alive_max_count(1000);
    // The library's limit is the larger one; each route's own is enforced before its body is
    // read (below, from Content-Length) and again by the route (a chunked body).
    s.set_payload_max_length(std::max(o.body_limit, o.import_limit));
    s.set_tcp_nodelay(true);
    // The library's default also sets SO_REUSEPORT, which would let a second server bind the
    // same port and take half of the connections; SO_REUSEADDR alone only allows a restart
    // while old connections linger.
    s.set_socket_options([](socket_t sock) {
        int yes = 1;
        ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });

    Context* ctx = &m.ctx;
    // Answers are counted before they are written, so a client that has its answer finds it
    // counted in /metrics.
    const httplib::Server::Handler handler = [ctx](const httplib::Request& req, httplib::Response& res) {
        const HttpResponse r = dispatch(*ctx, convert(req));
        ctx->counters.add(req.method, route_pattern(req.path), r.status);
        apply(r, res);
    };
    s.Get(".*", handler);  // HEAD too
    s.Post(".*", handler);
    s.Put(".*", handler);
    s.Patch(".*", handler);
    s.Delete(".*", handler);
    s.Options(".*", handler);
    // A body of unknown length (neither Content-Length nor chunked): the library would read it
    // until the client closes or the read timeout passes, so a client that keeps the connection
    // open would wait seconds for an error. Refused before any of it is read, saying how to send one.
    s.set_pre_routing_handler([ctx](const httplib::Request& req, httplib::Response& res) {
        const bool with_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
        const std::string pattern = route_pattern(req.path);
        const bool archive = pattern == "/api/import";
        // An answer made here, before any body is read; the connection closes (a body may follow).
        auto answer_now = [&](const HttpResponse& r) {
            ctx->counters.add(req.method, pattern, r.status);
            apply(r, res);
            res.set_header("Connection", "close");
            return httplib::Server::HandlerResponse::Handled;
        };
        // Answered before an archive of up to import_limit bytes is read from a stranger.
        if (archive && !authorized(*ctx, convert(req))) return answer_now(dispatch(*ctx, convert(req)));  // the 401
        if (req.has_header("Content-Length")) {
            // RFC 9112, 6.3: a Content-Length that is not one decimal number (the library reads
            // "12abc" as 12 and takes the first of two different ones) leaves the framing
            // unknown: 400, and the connection closed. Repeats of one value are allowed (RFC
            // 9110, 8.6).
            const auto range = req.headers.equal_range("Content-Length");
            const std::string v = range.first->second;
            bool framed = true;
            for (auto it = range.first; it != range.second; ++it)
                framed = framed && it->second == v;
            const bool digits = !v.empty() && v.size() <= 18 &&
                                std::all_of(v.begin(), v.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
            if (!framed || !digits) {
                std::string shown;
                for (auto it = range.first; it != range.second; ++it) {
                    std::string one = it->second.substr(0, 24);
                    for (char& c : one)
                        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
                    shown += (shown.empty() ? "'" : ", '") + one + "'";
                }
                return answer_now(error_response(400, "bad_content_length",
                                                 std::string(framed ? "the Content-Length header is " + shown +
                                                                          ", not a decimal number of bytes"
                                                                    : "the request has Content-Length headers that differ (" +
                                                                          shown + ")") +
                                                     ": the body cannot be framed",
                                                 "Content-Length"));
            }
            const std::size_t limit = archive ? ctx->opt.import_limit : ctx->opt.body_limit;
            if (std::stoull(v) <= limit) return httplib::Server::HandlerResponse::Unhandled;
            return answer_now(error_response(413, "payload_too_large",
                                             "the body has " + v + " bytes, above the limit of " +
                                                 std::to_string(limit) + " for " + req.method + " " + req.path));
        }
        if (!with_body ||
            req.get_header_value("Transfer-Encoding").find("chunked") != std::string::npos)
            return httplib::Server::HandlerResponse::Unhandled;
        // A route that takes no body (`curl -X POST URL` sends no Content-Length): nothing to
        // wait for, answered here before the library would try to read one.
        if (route_takes_no_body(req.path)) return answer_now(dispatch(*ctx, convert(req)));
        return answer_now(error_response(
            411, "length_required",
            req.method + " needs a body with a Content-Length header (curl: -H " +
                (archive ? "'Content-Type: application/octet-stream' --data-binary @FILE)"
                         : "'Content-Type: application/json' --data-binary @spec.json)"),
            "Content-Length"));
    });
    // Errors the library answers by itself (a body above the limit, a request it cannot
    // parse): the same JSON error body as every other error. Ours already have a body.
    s.set_error_handler(httplib::Server::HandlerWithResponse(
        [ctx](const httplib::Request& req, httplib::Response& res) {
            if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
            ctx->counters.add(req.method, route_pattern(req.path), res.status);
            res.set_content(library_error_body(res.status), "application/json");
            return httplib::Server::HandlerResponse::Handled;
        }));
    s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown error";
        try {
            if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            what = e.what();
        } catch (...) {
        }
        res.status = 500;
        res.set_content(error_response(500, "internal", what).body, "application/json");
    });

    const std::string where = o.host + ":" + std::to_string(o.port);
    if (o.port == 0) {
        m.port = s.bind_to_any_port(o.host);
        if (m.port <= 0) throw std::runtime_error("cannot listen on " + where + ": " + std::strerror(errno));
    } else {
        if (!s.bind_to_port(o.host, o.port))
            throw std::runtime_error("cannot listen on " + where + ": " + std::strerror(errno) +
                                     " (is another server using the port?)");
        m.port = o.port;
    }
    m.started = true;
    m.thread = std::thread([&m] {
        m.svr.listen_after_bind();
        m.finished = true;
    });
    // Back once the accept loop runs, so stop() always finds it running.
    const auto t0 = std::chrono::steady_clock::now();
    while (!m.svr.is_running() && !m.finished && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!m.svr.is_running()) {
        stop();
        throw std::runtime_error("cannot serve on " + where + ": the server did not start");
    }
}

void ApiServer::stop() {
    if (!impl_) return;
    Impl& m = *impl_;
    if (!m.started) return;
    // stop() only acts on a running accept loop; start() waited for it, so this ends it.
    while (!m.finished && !m.svr.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    m.svr.stop();
    if (m.thread.joinable()) m.thread.join();
    m.started = false;
}

}  // namespace wetsweep
