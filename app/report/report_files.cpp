#include "app/report/report_files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace wetsweep::app::report {

void write_file(const std::string& path, const std::string& content) {
    if (!write_atomically(path, content)) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

void remove_previous_report(const std::string& dir) {
    std::ifstream in(dir + "/report-files.txt");
    if (!in) return;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line[0] == '/' || line.find("..") != std::string::npos) continue;
        const std::string p = dir + "/" + line;
        struct stat sb {};
        if (::lstat(p.c_str(), &sb) == 0 && S_ISREG(sb.st_mode)) ::unlink(p.c_str());
    }
}

}  // namespace wetsweep::app::report
