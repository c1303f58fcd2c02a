// Atomic file writes: temporary in the same directory, write, fsync, rename (POSIX).
#include "solver/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace kelvin {
namespace {

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

std::filesystem::path temp_path_for(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  // Appended piecewise: GCC 12 at -O3 warns falsely (-Wrestrict, bug 105329) on "." + string.
  std::string name(1, '.');
  name += path.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  name += '.';
  name += std::to_string(counter.fetch_add(1));
  return path.parent_path() / name;
}

// Write the temporary; on failure remove it and throw.
void write_temp(const std::filesystem::path& tmp, const std::filesystem::path& dest, std::string_view contents) {
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    int e = errno;
    throw std::runtime_error("cannot write " + dest.string() + ": cannot create a temporary in its directory: " +
                             errno_text(e));
  }
  const char* p = contents.data();
  std::size_t left = contents.size();
  int err = 0;
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (!err && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && !err) err = errno;
  if (err) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + dest.string() + ": " + errno_text(err));
  }
}

void sync_directory(const std::filesystem::path& dir) {  // best effort: make the renames durable
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path, std::string_view contents) {
  if (path.filename().empty()) throw std::invalid_argument("write_file_atomic: no file name in " + path.string());
  const auto tmp = temp_path_for(path);
  write_temp(tmp, path, contents);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    int e = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path.string() + ": rename failed: " + errno_text(e));
  }
  sync_directory(path.parent_path());
}

void write_files_atomic(const std::filesystem::path& dir,
                        const std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& [name, body] : files) {
    std::filesystem::path n(name);
    if (name.empty() || n.has_parent_path() || n.filename() != n || name == "." || name == "..")
      throw std::invalid_argument("write_files_atomic: not a plain file name: \"" + name + "\"");
  }
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> done;  // (temporary, destination)
  auto remove_all_temps = [&] {
    for (const auto& d : done) ::unlink(d.first.c_str());
  };
  try {
    for (const auto& [name, body] : files) {
      const auto dest = dir / name;
      const auto tmp = temp_path_for(dest);
      write_temp(tmp, dest, body);
      done.emplace_back(tmp, dest);
    }
  } catch (...) {
    remove_all_temps();
    throw;
  }
  for (std::size_t i = 0; i < done.size(); ++i) {
    if (::rename(done[i].first.c_str(), done[i].second.c_str()) != 0) {
      int e = errno;
      for (std::size_t j = i; j < done.size(); ++j) ::unlink(done[j].first.c_str());
      throw std::runtime_error("cannot write " + done[i].second.string() + ": rename failed: " + errno_text(e));
    }
  }
  sync_directory(dir);
}

bool ensure_directory(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  auto st = fs::status(dir, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) throw std::runtime_error("output path " + dir.string() + " exists and is not a directory");
    return false;
  }
  if (!fs::create_directories(dir, ec) && ec)
    throw std::runtime_error("cannot create output directory " + dir.string() + ": " + ec.message());
  return true;
}

std::string output_dir_problem(const std::filesystem::path& dir, std::string_view option) {
  if (dir.empty()) return std::string(option) + ": the output directory must not be empty";
  std::error_code ec;
  const auto st = std::filesystem::status(dir, ec);
  if (std::filesystem::exists(st) && !std::filesystem::is_directory(st))
    return std::string(option) + " " + dir.string() + ": exists and is not a directory";
  return {};
}

}  // namespace kelvin
