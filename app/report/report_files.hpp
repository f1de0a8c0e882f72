// The files of `wetsweep report`: writing them, and removing those of a previous report.
#pragma once

#include "orchestrator/util/files.hpp"  // make_dirs

#include <string>

namespace wetsweep::app::report {

void write_file(const std::string& path, const std::string& content);  // atomically; throws on failure
// Removes the files a previous report listed in DIR/report-files.txt (relative names without
// "..", regular files only), so that a report never leaves stale plots behind nor deletes
// anything it did not write.
void remove_previous_report(const std::string& dir);

}  // namespace wetsweep::app::report
