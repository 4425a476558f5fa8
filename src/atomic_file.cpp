#include "ratbody/atomic_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include <filesystem>
#include <fstream>

#include "ratbody/error.hpp"

namespace ratbody {
namespace fs = std::filesystem;

namespace {

void remove_quietly(const std::string& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

// Runs `write` (which makes `tmp`), then renames `tmp` onto `path`; the temporary never outlives a failure.
void commit_through(const std::string& path, const std::string& tmp, const std::function<void()>& write) {
  try {
    write();
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  std::error_code ec;
  if (!fs::is_regular_file(tmp, ec)) {
    remove_quietly(tmp);
    throw InputError(path + ": the file was not written (cannot create " + tmp + ")");
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    remove_quietly(tmp);
    throw InputError(path + ": cannot rename " + tmp + " onto it: " + ec.message());
  }
}

}  // namespace

std::string temporary_path(const std::string& path) {
  const fs::path p(path);
  return path + ".tmp-" + std::to_string(::getpid()) + p.extension().string();
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& body) {
  const std::string tmp = temporary_path(path);
  commit_through(path, tmp, [&] {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw InputError(path + ": cannot open " + tmp + " for writing");
    body(os);
    os.flush();
    if (!os) throw InputError(path + ": write failed (disk full?)");
    os.close();
    if (!os) throw InputError(path + ": write failed on close (disk full?)");
  });
}

void write_file_atomically_via(const std::string& path, const std::function<bool(const std::string& tmp)>& body) {
  const std::string tmp = temporary_path(path);
  commit_through(path, tmp, [&] {
    if (!body(tmp)) throw InputError(path + ": cannot write " + tmp);
  });
}

bool process_is_gone(long pid) { return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH; }

int remove_stale_temporaries(const std::string& path) {
  const fs::path p(path);
  const std::string prefix = p.filename().string() + ".tmp-", ext = p.extension().string();
  int removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(p.has_parent_path() ? p.parent_path() : ".", ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() + ext.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
      continue;
    const std::string pid = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (!process_is_gone(std::stol(pid))) continue;  // alive, or not ours to judge
    std::error_code rm;
    if (fs::remove(e.path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace ratbody
