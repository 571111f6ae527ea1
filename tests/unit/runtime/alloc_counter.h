#pragma once
// Counts heap allocations for the no-allocation proofs. alloc_counter.cpp replaces malloc,
// calloc, realloc, memalign, aligned_alloc and posix_memalign for the whole binary (operator
// new, std::string, std::vector and cv::Mat all end there), so linking it into a test binary
// counts every allocation of every thread of the process: the test thread, the pipeline's
// threads and any thread a library starts (OpenCV's parallel_for pool). Each allocation is
// charged to the kernel thread id that made it, so a failure names the threads.

#include <string>
#include <vector>

namespace pv::test::alloc {

struct ThreadCount {
  int tid = 0;
  long count = 0;
  std::string name;  // /proc/self/task/<tid>/comm, when the thread still exists
};

// Where counted allocations came from (with classify): the pickvision function that made
// them, or that called into the library that made them.
struct Source {
  std::string caller;   // demangled pickvision function ("" when no pickvision frame: a library's thread)
  std::string library;  // "" when the pickvision code allocated itself (operator new, vectors, strings)
  std::string symbol;   // the library function it called, as the library exports it (may be approximate)
  long count = 0;
};

// Resets the counts and counts from now on. With `backtraces`, the first 20000 counted
// allocations keep their call stacks for printBacktraces(). With `classify`, every counted
// allocation is attributed to a Source (a backtrace and dladdr per allocation; the binary
// must export its symbols: ENABLE_EXPORTS).
void start(bool backtraces = false, bool classify = false);
std::vector<Source> sources();
// Stops counting; returns the number of allocations since start().
long stop();
long total();
// Per-thread counts of the last start()..stop() window (threads that allocated only).
std::vector<ThreadCount> perThread();
// Writes the kept call stacks to stderr (symbols as backtrace_symbols_fd prints them; resolve
// the +0x offsets with addr2line -Cfe BINARY).
void printBacktraces();
// "tid 123 (pv-range): 4, ..." for a failure message.
std::string describe();

}  // namespace pv::test::alloc
