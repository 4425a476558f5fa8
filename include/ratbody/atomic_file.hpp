// One way to write a file that a user keeps: through a temporary beside it, renamed into place when complete,
// so that a crash, a full disk or a bad value never leaves a half-written file under the final name. Every
// part writes files this way, so it sits beside error.hpp, below all of them.
//
//   write_file_atomically("out/report.json", [&](std::ostream& os) { os << json; });
//   write_file_atomically_via("out/frame.png", [&](const std::string& tmp) { return cv::imwrite(tmp, img); });
//
// On any failure (the temporary cannot be made, the body throws, the stream goes bad, the file the body was
// to make is missing, the rename fails) the temporary is removed, whatever stood at `path` before is left as
// it was, and an InputError naming `path` is thrown (a body's own exception passes through unchanged).
#pragma once
#include <functional>
#include <iosfwd>
#include <string>

namespace ratbody {

// The temporary beside `path`: PATH.tmp-PID.EXT (the extension kept, for writers that pick a format by it;
// the process id, so two processes writing one name do not share a temporary).
std::string temporary_path(const std::string& path);

// `body` writes the file's bytes to a binary stream on the temporary.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& body);

// `body` creates the file at the name it is given (for writers that take a file name: OpenCV, HDF5). A body
// that reports failure by returning false gets the same error as one that leaves no file.
void write_file_atomically_via(const std::string& path, const std::function<bool(const std::string& tmp)>& body);

// Removes what killed runs left beside `path`: the temporaries PATH.tmp-PID.EXT of processes that are gone (a
// SIGKILL inside a write gives no chance to clean up). Those of a live process (another run writing there) stay.
// Returns how many were removed. For a command that writes `path` to call when it starts.
int remove_stale_temporaries(const std::string& path);

// True when `pid` names no running process (kill(pid, 0) fails with ESRCH): a temporary carrying it is stale.
bool process_is_gone(long pid);

}  // namespace ratbody
