#pragma once
// A real child process for integration tests: started with fork/exec, its stdout and stderr
// captured to files, killed (SIGKILL) when the test object goes away however the test ends,
// and also when the test process itself dies (PR_SET_PDEATHSIG).

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace startrack::testing {

class ChildProcess {
 public:
  // Starts `argv[0]` (a path) with `argv`, the test's environment plus `env`, output to
  // <log_prefix>.stdout / .stderr.
  ChildProcess(std::vector<std::string> argv, const std::map<std::string, std::string>& env,
               const std::filesystem::path& log_prefix)
      : stdout_path_(log_prefix.string() + ".stdout"),
        stderr_path_(log_prefix.string() + ".stderr") {
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      if (env.count("WATCHDOG_USEC") != 0) {
        setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
      }
      const int out = open(stdout_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open(stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out >= 0) dup2(out, 1);
      if (err >= 0) dup2(err, 2);
      // Signals the test may have blocked must not stay blocked in the child.
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~ChildProcess() {
    if (running()) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }

  bool running() {
    if (exit_code_) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      record(status);
      return false;
    }
    return r == 0;
  }

  void signal(int sig) const { kill(pid_, sig); }

  // Waits up to `timeout` for the exit; its code (128 + signal when killed), or nullopt.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() > end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_code_;
  }

  std::string stdout_text() const { return slurp(stdout_path_); }
  std::string stderr_text() const { return slurp(stderr_path_); }

 private:
  void record(int status) {
    if (WIFEXITED(status)) exit_code_ = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) exit_code_ = 128 + WTERMSIG(status);
  }
  static std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  pid_t pid_ = -1;
  std::string stdout_path_, stderr_path_;
  std::optional<int> exit_code_;
};

}  // namespace startrack::testing
