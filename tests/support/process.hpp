#pragma once
/// Starting and stopping real processes from tests: each child is killed and reaped when its
/// handle goes out of scope, so a failing test leaves nothing running.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace exo::test {

class Process {
 public:
  /// Starts `argv[0]` with the arguments; its stdout is captured line by line.
  /// `stderr_to_file`: where its stderr goes ("" = inherited).
  explicit Process(std::vector<std::string> argv, const std::string& stderr_to_file = "");
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  Process(Process&& other) noexcept;

  pid_t pid() const { return pid_; }
  /// Next line of stdout within the timeout (without the newline); nullopt on timeout or EOF.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  /// Reads lines until one contains `needle`; returns it, or nullopt on timeout/EOF.
  std::optional<std::string> wait_for_line(const std::string& needle,
                                           std::chrono::milliseconds timeout);
  /// Sends a signal.
  void kill(int sig);
  /// Waits for exit; returns the exit code (128 + signal when killed), nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  bool running();
  /// Every line read so far.
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
  std::vector<std::string> lines_;
  std::optional<int> exit_code_;
};

/// Runs a command to completion; returns exit code and combined output.
struct RunResult {
  int exit_code = -1;
  std::string output;
};
RunResult run_command(const std::vector<std::string>& argv, std::chrono::milliseconds timeout);

/// A domain id unlikely to clash with other tests running at the same time on this host; the
/// shared-memory port files dead processes left on it are removed first.
int unique_domain_id();
/// Removes Fast DDS's shared-memory port files of `domain` from /dev/shm (only safe while no
/// live participant uses the domain).
void remove_stale_shm_ports(int domain);

/// The whole file as text; empty when it cannot be read.
std::string read_file(const std::string& path);

/// The first top-level `rt:` line of a YAML file (with its newline), or "" when there is none:
/// the deployed real-time settings, so a process test runs the services as deployed.
std::string rt_line_of(const std::string& yaml_path);

}  // namespace exo::test
