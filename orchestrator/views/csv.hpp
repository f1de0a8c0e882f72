// The one CSV dialect of every CSV the project writes (the API's export.csv, `wetsweep export
// --csv`, the report's points.csv and runs.csv): RFC 4180.
// - A field is quoted when it holds a comma, a double quote, CR or LF; a quote inside is doubled.
// - Every line, the header's included, ends in CRLF.
// - Numbers in their shortest round-trip form (std::to_chars: 42, 1.189, 1e-05, 2.5e+20);
//   NaN (unknown) is an empty field, +-infinity (an open bound) is inf / -inf, which pandas, R
//   and Python's float() read back as infinities.
// - Booleans are true / false.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wetsweep {

std::string csv_field(const std::string& text);  // quoted when needed
std::string csv_number(double v);                // the number format above

// Rows built field by field: CsvWriter w({"a", "b"}); w.number(1).text("x"); w.end_row(); w.str().
class CsvWriter {
public:
    explicit CsvWriter(const std::vector<std::string>& header);
    CsvWriter& text(const std::string& s);
    CsvWriter& number(double v);
    CsvWriter& integer(long long v);
    CsvWriter& unsigned_integer(std::uint64_t v);
    CsvWriter& boolean(bool v);
    CsvWriter& empty();  // an unknown value
    void end_row();
    const std::string& str() const { return out_; }

private:
    void separate();
    std::string out_;
    bool row_started_ = false;
};

}  // namespace wetsweep
