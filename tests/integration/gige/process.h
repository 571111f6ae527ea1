#pragma once
// A child process for the black-box tests: started with arguments, its stdout read line by
// line with a deadline, stopped by signal. No shell in between.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace pv::test {

class Process {
 public:
  explicit Process(std::vector<std::string> argv);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  bool running() const { return pid_ > 0; }
  // The next line of the child's stdout, or nullopt when none arrives in time / EOF.
  std::optional<std::string> readLine(std::chrono::milliseconds timeout);
  // Sends `signal` and reaps the child; returns its exit status (-signal when killed).
  int stop(int signal);

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string buffered_;
};

}  // namespace pv::test
