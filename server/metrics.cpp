// /metrics: the Prometheus text exposition format (version 0.0.4), every family with its
// HELP and TYPE lines, and the request counters of the API.
#include <map>
#include <sstream>

#include "server/router.hpp"

namespace wetsweep::api_detail {

void RequestCounters::add(const std::string& method, const std::string& route, int status) {
    // Labels stay few: a method outside HTTP's own set (a request the library refused) is "other".
    static const char* const kMethods[] = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
    std::string m = "other";
    for (const char* k : kMethods)
        if (method == k) m = k;
    std::lock_guard<std::mutex> lock(mu_);
    ++counts_[{m, route, status}];
}

std::vector<std::pair<std::tuple<std::string, std::string, int>, std::uint64_t>> RequestCounters::snapshot() const {
    std::lock_guard<std::mutex> lock(mu_);
    return {counts_.begin(), counts_.end()};
}

namespace {

// A label value: backslash, double quote and newline escaped.
std::string label(const std::string& v) {
    std::string out;
    for (char c : v) {
        if (c == '\\') out += "\\\\";
        else if (c == '"') out += "\\\"";
        else if (c == '\n') out += "\\n";
        else out += c;
    }
    return out;
}

void family(std::ostringstream& o, const char* name, const char* type, const char* help) {
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
}

}  // namespace

std::string metrics_text(Context& ctx, Store& store) {
    // Every state is listed, also at 0, so a dashboard's series never disappear.
    std::map<std::string, long long> runs = {{"queued", 0}, {"running", 0}, {"done", 0}, {"failed", 0}, {"canceled", 0}};
    std::map<std::string, long long> studies = {
        {"queued", 0}, {"running", 0}, {"complete", 0}, {"failed", 0}, {"canceled", 0}};
    std::uint64_t simulated = 0;
    store.transaction([&] {
        for (const auto& [state, n] : store.run_counts()) runs[to_string(state)] += n;
        for (const auto& [state, n] : store.study_counts()) studies[to_string(state)] += n;
        simulated = store.events_simulated();
    });
    const DaemonGauges g = ctx.daemon_gauges();

    std::ostringstream o;
    family(o, "wetsweep_runs", "gauge", "Runs in the store by state.");
    for (const auto& [state, n] : runs) o << "wetsweep_runs{state=\"" << label(state) << "\"} " << n << '\n';
    family(o, "wetsweep_studies", "gauge", "Studies in the store by state.");
    for (const auto& [state, n] : studies) o << "wetsweep_studies{state=\"" << label(state) << "\"} " << n << '\n';
    family(o, "wetsweep_queue_depth", "gauge", "Runs waiting for a worker.");
    o << "wetsweep_queue_depth " << g.queue_depth << '\n';
    family(o, "wetsweep_workers", "gauge", "Workers of the executor.");
    o << "wetsweep_workers " << g.workers << '\n';
    family(o, "wetsweep_workers_busy", "gauge", "Workers running a run.");
    o << "wetsweep_workers_busy " << g.workers_busy << '\n';
    family(o, "wetsweep_executor_info", "gauge", "The executor in use.");
    o << "wetsweep_executor_info{executor=\"" << label(g.executor.empty() ? "none" : g.executor) << "\"} 1\n";
    family(o, "wetsweep_events_simulated_total", "counter", "Engine events of all finished runs.");
    o << "wetsweep_events_simulated_total " << simulated << '\n';
    family(o, "wetsweep_http_requests_total", "counter",
           "HTTP requests answered, by method, route pattern and status.");
    for (const auto& [key, n] : ctx.counters.snapshot()) {
        const auto& [method, route, code] = key;
        o << "wetsweep_http_requests_total{method=\"" << label(method) << "\",route=\"" << label(route)
          << "\",code=\"" << code << "\"} " << n << '\n';
    }
    return o.str();
}

}  // namespace wetsweep::api_detail
