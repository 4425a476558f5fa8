// Test support: run the built `ratbody` tool (RATBODY_CLI_PATH) as a child process and SIGKILL it at a chosen point:
// a time after it starts, a delay after a line of its output or after a file first appears under a folder, or
// inside the write of a file. The write is held
// deterministically: before the tool starts, the temporary that write_file_atomically will open (PATH.tmp-PID.EXT,
// atomic_file.hpp) is made a FIFO with a one-page buffer; the tool's open succeeds, its writes go into the FIFO, the
// test reads a chosen number of bytes and then kills it, blocked in the middle of the write with the rest unwritten
// (the FIFO is removed after; the rename onto PATH never happened). A file smaller than the page the FIFO buffers
// cannot be held: the tool writes it whole and goes on (write_held is then false). The validation layer is on, as in
// run_cli.hpp.
#pragma once
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <string>

namespace ratbody::test {

struct KillPlan {
  enum class When { never, after_start, after_line, inside_write, after_first_entry };
  When when = When::never;
  double delay_s = 0;  // after_start: seconds after the start; after_line: seconds after the line
  std::string line;    // after_line: the first output line that starts with this
  std::string file;    // inside_write: the final path of the file whose write is held
  size_t bytes = 0;    // inside_write: bytes of that file let through before the kill (0: killed at its first write)
  // after_first_entry: seconds (delay_s) after a file first appears under the watched folder (run_and_kill)
  static KillPlan at(double s) { return {When::after_start, s, "", "", 0}; }
  static KillPlan after(const std::string& line, double s) { return {When::after_line, s, line, "", 0}; }
  static KillPlan inside(const std::string& file, size_t bytes) { return {When::inside_write, 0, "", file, bytes}; }
  static KillPlan after_first_entry(double s) { return {When::after_first_entry, s, "", "", 0}; }
};

struct KilledRun {
  bool killed = false;      // SIGKILL sent before the tool ended by itself
  int code = -1;            // its exit status when it ended by itself
  std::string out;          // stdout and stderr
  bool write_held = false;  // inside_write: killed inside that write, the temporary never renamed
  size_t bytes_let_through = 0;
  double seconds = 0;
  double first_entry_s = -1;  // with a folder to watch: when a file first appeared under it (-1: never)
};

// `watch`: a folder polled every 2 ms, until a file appears under it, for KilledRun::first_entry_s (and
// after_first_entry).
inline KilledRun run_and_kill(const std::string& args, const KillPlan& plan, const std::string& watch = "",
                              double give_up_s = 300) {
  namespace fs = std::filesystem;
  using clock = std::chrono::steady_clock;
  KilledRun r;
  int out_pipe[2], go_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(go_pipe) != 0) {
    ADD_FAILURE() << "pipe failed";
    return r;
  }
  const std::string cmd = "exec " + std::string(RATBODY_CLI_PATH) + " " + args;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out_pipe[1], 1);
    dup2(out_pipe[1], 2);
    close(out_pipe[0]), close(out_pipe[1]), close(go_pipe[1]);
    char c;
    if (read(go_pipe[0], &c, 1) != 1) _exit(122);  // the test has set its trap
    close(go_pipe[0]);
    setenv("RATBODY_VALIDATION", "1", 1);
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));  // exec: the tool keeps this pid
    _exit(121);
  }
  close(out_pipe[1]), close(go_pipe[0]);
  const auto t0 = clock::now();
  std::string fifo;
  int fifo_fd = -1;
  if (plan.when == KillPlan::When::inside_write) {
    fifo = plan.file + ".tmp-" + std::to_string(pid) + fs::path(plan.file).extension().string();
    if (mkfifo(fifo.c_str(), 0600) != 0 || (fifo_fd = open(fifo.c_str(), O_RDONLY | O_NONBLOCK)) < 0)
      ADD_FAILURE() << "cannot make the FIFO " << fifo;
    else
      fcntl(fifo_fd, F_SETPIPE_SZ, 4096);  // the tool blocks once a page of it is unread
  }
  if (write(go_pipe[1], "g", 1) != 1) ADD_FAILURE() << "cannot start the child";
  close(go_pipe[1]);

  auto kill_now = [&] {
    if (!r.killed) kill(pid, SIGKILL);
    r.killed = true;
  };
  double deadline = plan.when == KillPlan::When::after_start ? plan.delay_s : -1;  // seconds after t0; -1: none yet
  std::string line;
  bool out_open = true;
  while (out_open) {
    const double now = std::chrono::duration<double>(clock::now() - t0).count();
    if (now > give_up_s) {
      ADD_FAILURE() << args << ": still running after " << give_up_s << " s";
      kill_now();
    }
    if (!watch.empty() && r.first_entry_s < 0) {
      std::error_code ec;
      bool any_file = false;  // a file, not a folder made early (at its start predict makes its output folder)
      for (auto it = fs::recursive_directory_iterator(watch, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
        if (it->is_regular_file(ec)) {
          any_file = true;
          break;
        }
      if (any_file) {
        r.first_entry_s = now;
        if (plan.when == KillPlan::When::after_first_entry) deadline = now + plan.delay_s;
      }
    }
    if (deadline >= 0 && now >= deadline) kill_now();
    pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {fifo_fd, POLLIN, 0}};
    const int n_fds = fifo_fd >= 0 && !r.killed ? 2 : 1;
    double wait_s = deadline >= 0 && !r.killed ? std::max(0.0, deadline - now) : 1.0;
    if (!watch.empty() && r.first_entry_s < 0) wait_s = std::min(wait_s, 0.002);
    if (poll(fds, n_fds, static_cast<int>(std::ceil(wait_s * 1000))) < 0) continue;
    if (n_fds == 2 && (fds[1].revents & POLLIN)) {
      char buf[4096];
      const size_t want = plan.bytes > r.bytes_let_through ? std::min(sizeof buf, plan.bytes - r.bytes_let_through) : 0;
      if (want > 0) {
        const ssize_t got = read(fifo_fd, buf, want);
        if (got > 0) r.bytes_let_through += size_t(got);
      }
      if (r.bytes_let_through >= plan.bytes) kill_now();
    }
    if (fds[0].revents & (POLLIN | POLLHUP)) {
      char buf[4096];
      const ssize_t got = read(out_pipe[0], buf, sizeof buf);
      if (got <= 0) {
        out_open = false;
        break;
      }
      r.out.append(buf, size_t(got));
      if (plan.when == KillPlan::When::after_line && deadline < 0)
        for (size_t start = 0, end; (end = r.out.find('\n', start)) != std::string::npos; start = end + 1)
          if (r.out.compare(start, plan.line.size(), plan.line) == 0) {
            deadline = std::chrono::duration<double>(clock::now() - t0).count() + plan.delay_s;
            break;
          }
    }
  }
  close(out_pipe[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.seconds = std::chrono::duration<double>(clock::now() - t0).count();
  if (r.killed && !(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)) r.killed = false;  // it had ended already
  if (!r.killed) r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (fifo_fd >= 0) {
    close(fifo_fd);
    struct stat st {};
    r.write_held = r.killed && r.bytes_let_through >= plan.bytes && stat(fifo.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
    unlink(fifo.c_str());
    struct stat fin {};
    if (stat(plan.file.c_str(), &fin) == 0 && S_ISFIFO(fin.st_mode)) ADD_FAILURE() << plan.file << " became the FIFO";
  }
  EXPECT_EQ(r.out.find("Vulkan validation"), std::string::npos) << args << ": " << r.out;
  return r;
}

}  // namespace ratbody::test
