// Files as the service writes them: whole, or not at all. Every result, checkpoint, job script,
// archive and report file goes through write_atomically, so a reader (or a kill -9) never sees
// half a file.
#pragma once

#include <string>

namespace wetsweep {

// The whole file into text; false if it cannot be opened or read.
bool read_file(const std::string& path, std::string& text);

// Written beside path under a name of this process and renamed over it; false (and no file
// left behind) when anything fails. executable: mode 0755 (job scripts).
bool write_atomically(const std::string& path, const std::string& data, bool executable = false);

// Every missing directory of path (like mkdir -p); throws std::runtime_error naming the one
// that could not be made.
void make_dirs(const std::string& path);

// Whether something (a file, a directory, even a dangling link) is at path.
bool path_exists(const std::string& path);
bool is_dir(const std::string& path);
// Size of a regular file in bytes; -1 unless path is one.
long file_size(const std::string& path);
// Last modification time (Unix seconds, with the file system's resolution); -1 if absent.
double file_mtime(const std::string& path);

}  // namespace wetsweep
