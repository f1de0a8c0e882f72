#include "orchestrator/views/csv.hpp"

#include <charconv>
#include <cmath>

namespace wetsweep {

std::string csv_field(const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
    std::string quoted = "\"";
    for (char c : text) {
        if (c == '"') quoted += '"';
        quoted += c;
    }
    return quoted + "\"";
}

std::string csv_number(double v) {
    if (std::isnan(v)) return "";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

CsvWriter::CsvWriter(const std::vector<std::string>& header) {
    for (const std::string& h : header) text(h);
    end_row();
}

void CsvWriter::separate() {
    if (row_started_) out_ += ',';
    row_started_ = true;
}

CsvWriter& CsvWriter::text(const std::string& s) {
    separate();
    out_ += csv_field(s);
    return *this;
}

CsvWriter& CsvWriter::number(double v) {
    separate();
    out_ += csv_number(v);
    return *this;
}

CsvWriter& CsvWriter::integer(long long v) {
    separate();
    out_ += std::to_string(v);
    return *this;
}

CsvWriter& CsvWriter::unsigned_integer(std::uint64_t v) {
    separate();
    out_ += std::to_string(v);
    return *this;
}

CsvWriter& CsvWriter::boolean(bool v) {
    separate();
    out_ += v ? "true" : "false";
    return *this;
}

CsvWriter& CsvWriter::empty() {
    separate();
    return *this;
}

void CsvWriter::end_row() {
    out_ += "\r\n";
    row_started_ = false;
}

}  // namespace wetsweep
