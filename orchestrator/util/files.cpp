#include "orchestrator/util/files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace wetsweep {

bool read_file(const std::string& path, std::string& text) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) return false;
    text = ss.str();
    return true;
}

bool write_atomically(const std::string& path, const std::string& data, bool executable) {
    // The process id in the name: two writers of one path never share a temporary file.
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(data.data(), static_cast<std::streamsize>(data.size()));
        out.flush();
        if (!out) {
            std::remove(tmp.c_str());
            return false;
        }
    }
    if (executable) ::chmod(tmp.c_str(), 0755);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

void make_dirs(const std::string& path) {
    for (std::size_t i = 1; i <= path.size(); ++i) {
        if (i != path.size() && path[i] != '/') continue;
        const std::string dir = path.substr(0, i);
        if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
            throw std::runtime_error("cannot create directory " + dir + ": " + std::strerror(errno));
    }
    if (!is_dir(path))
        throw std::runtime_error("cannot create directory " + path + ": not a directory");
}

bool path_exists(const std::string& path) {
    struct stat sb {};
    return ::lstat(path.c_str(), &sb) == 0;
}

bool is_dir(const std::string& path) {
    struct stat sb {};
    return ::stat(path.c_str(), &sb) == 0 && S_ISDIR(sb.st_mode);
}

long file_size(const std::string& path) {
    struct stat sb {};
    return ::stat(path.c_str(), &sb) == 0 && S_ISREG(sb.st_mode) ? static_cast<long>(sb.st_size) : -1;
}

double file_mtime(const std::string& path) {
    struct stat sb {};
    if (::stat(path.c_str(), &sb) != 0) return -1;
    return static_cast<double>(sb.st_mtim.tv_sec) + 1e-9 * static_cast<double>(sb.st_mtim.tv_nsec);
}

}  // namespace wetsweep
