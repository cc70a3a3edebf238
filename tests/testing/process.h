// A child process for multi-process tests: spawned with posix_spawn, stderr to a log file,
// every wait bounded. Header-only; tests only.
#ifndef RMARL_TESTS_TESTING_PROCESS_H_
#define RMARL_TESTS_TESTING_PROCESS_H_

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "absl/time/time.h"

extern char** environ;

namespace rmarl::testing {

class Process {
 public:
  Process() = default;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() { Stop(SIGKILL); }

  // Starts `args` (args[0] the binary), stderr appended to `log`, stdout to `out`. False if
  // spawn failed.
  bool Start(std::vector<std::string> args, const std::string& log,
             const std::string& out = "/dev/null") {
    Stop(SIGKILL);
    log_ = log;
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    exit_code_ = kRunning;
    return rc == 0;
  }

  // Waits (bounded) until `file` holds a port > 0; 0 if the process exited or time ran out.
  int WaitForPort(const std::string& file, absl::Duration timeout = absl::Seconds(30)) {
    const absl::Time end = absl::Now() + timeout;
    while (absl::Now() < end) {
      std::ifstream in(file);
      int port = 0;
      if (in >> port && port > 0) return port;
      if (!Running()) return 0;
      absl::SleepFor(absl::Milliseconds(20));
    }
    return 0;
  }

  bool Running() {
    if (pid_ <= 0) return false;
    int status;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      return false;
    }
    return true;
  }

  // Waits (bounded) for exit; returns the exit code, -signal if killed, kRunning on timeout.
  int Wait(absl::Duration timeout) {
    const absl::Time end = absl::Now() + timeout;
    while (Running() && absl::Now() < end) absl::SleepFor(absl::Milliseconds(10));
    return Running() ? kRunning : exit_code_;
  }

  // Sends `sig`, waits at most 30 s (then SIGKILL); returns the exit code or -signal.
  int Stop(int sig) {
    if (!Running()) return exit_code_;
    kill(pid_, sig);
    const int code = Wait(absl::Seconds(30));
    if (code != kRunning) return code;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    exit_code_ = -1000;
    return exit_code_;
  }

  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  static constexpr int kRunning = -9999;

 private:
  pid_t pid_ = -1;
  int exit_code_ = kRunning;
  std::string log_;
};

}  // namespace rmarl::testing

#endif  // RMARL_TESTS_TESTING_PROCESS_H_
