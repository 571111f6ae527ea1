#include "tests/unit/runtime/alloc_counter.h"

#include <cxxabi.h>
#include <dlfcn.h>
#include <execinfo.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace pv::test::alloc {
namespace {

constexpr int kMaxThreads = 256;
constexpr int kMaxTraces = 20000;  // enough to rank the sources of a failing run
constexpr int kTraceDepth = 20;

std::atomic<bool> gCounting{false};
std::atomic<bool> gTracing{false};
std::atomic<long> gTotal{0};
// Open addressing on the thread id; a slot's tid is claimed once with a CAS.
std::atomic<int> gTid[kMaxThreads];
std::atomic<long> gCount[kMaxThreads];
std::atomic<int> gOverflow{0};
void* gTraces[kMaxTraces][kTraceDepth];
int gDepth[kMaxTraces];
std::atomic<int> gTraceCount{0};

std::atomic<bool> gClassify{false};
// Sources: fixed-size keys under a spin lock (allocation-free, rare in the steady state).
constexpr int kMaxSources = 64;
constexpr int kKeyChars = 240;
struct SourceSlot {
  char caller[kKeyChars];
  char library[64];
  char symbol[kKeyChars];
  long count;
};
SourceSlot gSources[kMaxSources];
int gSourceCount = 0;
std::atomic_flag gSourceLock = ATOMIC_FLAG_INIT;
const void* gExeBase = nullptr;

bool isRuntimeLibrary(const char* path) {
  const char* base = std::strrchr(path, '/');
  base = base ? base + 1 : path;
  for (const char* p : {"libstdc++", "libc.so", "libgcc_s", "libm.so"})
    if (std::strncmp(base, p, std::strlen(p)) == 0) return true;
  return false;
}

void copyName(char* out, size_t size, const char* in) {
  std::snprintf(out, size, "%s", in ? in : "");
}

void classifyThis() {
  void* frames[40];
  const int n = ::backtrace(frames, 40);
  Dl_info info{};
  int i = 0;
  // Frames of the hook itself, up to the replaced allocation function.
  for (int k = 0; k < n; ++k)
    if (::dladdr(frames[k], &info) && info.dli_sname &&
        (!std::strcmp(info.dli_sname, "malloc") || !std::strcmp(info.dli_sname, "calloc") ||
         !std::strcmp(info.dli_sname, "realloc") || !std::strcmp(info.dli_sname, "memalign") ||
         !std::strcmp(info.dli_sname, "aligned_alloc") || !std::strcmp(info.dli_sname, "posix_memalign"))) {
      i = k + 1;
      break;
    }
  const char* library = nullptr;
  const char* symbol = nullptr;
  const char* caller = nullptr;
  const char* firstLibrary = nullptr;
  const char* firstSymbol = nullptr;
  bool found = false;
  for (; i < n; ++i) {
    if (!::dladdr(frames[i], &info)) continue;
    if (info.dli_fbase == gExeBase) {
      caller = info.dli_sname ? info.dli_sname : "(a pickvision function without an exported symbol)";
      found = true;
      break;
    }
    if (info.dli_fname && isRuntimeLibrary(info.dli_fname)) continue;
    if (!firstLibrary) firstLibrary = info.dli_fname, firstSymbol = info.dli_sname;
    library = info.dli_fname;
    symbol = info.dli_sname;
  }
  if (!found) {  // a library's own thread: name the library that allocated, not the thread's entry
    caller = "";
    library = firstLibrary;
    symbol = firstSymbol;
  }
  while (gSourceLock.test_and_set(std::memory_order_acquire)) {
  }
  const char* libBase = library ? (std::strrchr(library, '/') ? std::strrchr(library, '/') + 1 : library) : "";
  int slot = -1;
  for (int k = 0; k < gSourceCount; ++k)
    if (!std::strncmp(gSources[k].caller, caller, kKeyChars - 1) && !std::strncmp(gSources[k].library, libBase, 63) &&
        !std::strncmp(gSources[k].symbol, symbol ? symbol : "", kKeyChars - 1))
      slot = k;
  if (slot < 0 && gSourceCount < kMaxSources) {
    slot = gSourceCount++;
    copyName(gSources[slot].caller, kKeyChars, caller);
    copyName(gSources[slot].library, 64, libBase);
    copyName(gSources[slot].symbol, kKeyChars, symbol);
    gSources[slot].count = 0;
  }
  if (slot >= 0) ++gSources[slot].count;
  gSourceLock.clear(std::memory_order_release);
}

std::string demangled(const char* name) {
  if (!name || !*name) return "";
  int status = 0;
  char* d = abi::__cxa_demangle(name, nullptr, nullptr, &status);
  std::string out = status == 0 && d ? d : name;
  std::free(d);
  return out;
}

thread_local int tTid = 0;
thread_local bool tInHook = false;

void chargeThread() {
  if (tTid == 0) tTid = static_cast<int>(::syscall(SYS_gettid));
  const int tid = tTid;
  for (int probe = 0; probe < kMaxThreads; ++probe) {
    const int i = (tid + probe) % kMaxThreads;
    int seen = gTid[i].load(std::memory_order_relaxed);
    if (seen == 0 && gTid[i].compare_exchange_strong(seen, tid)) seen = tid;
    if (seen == tid) {
      gCount[i].fetch_add(1, std::memory_order_relaxed);
      return;
    }
  }
  gOverflow.fetch_add(1, std::memory_order_relaxed);
}

void keepTrace() {
  const int k = gTraceCount.fetch_add(1, std::memory_order_relaxed);
  if (k >= kMaxTraces) return;
  gDepth[k] = ::backtrace(gTraces[k], kTraceDepth);
}

inline void count() {
  if (!gCounting.load(std::memory_order_relaxed) || tInHook) return;
  tInHook = true;  // backtrace() must not count (nor recurse into) itself
  gTotal.fetch_add(1, std::memory_order_relaxed);
  chargeThread();
  if (gTracing.load(std::memory_order_relaxed)) keepTrace();
  if (gClassify.load(std::memory_order_relaxed)) classifyThis();
  tInHook = false;
}

}  // namespace

void start(bool backtraces, bool classify) {
  if (backtraces || classify) {  // the first backtrace() loads libgcc_s, which allocates: do it now
    void* warm[4];
    (void)::backtrace(warm, 4);
    Dl_info info{};
    if (::dladdr(reinterpret_cast<void*>(&start), &info)) gExeBase = info.dli_fbase;
  }
  gSourceCount = 0;
  gClassify.store(classify);
  for (int i = 0; i < kMaxThreads; ++i) {
    gTid[i].store(0);
    gCount[i].store(0);
  }
  gOverflow.store(0);
  gTraceCount.store(0);
  gTotal.store(0);
  gTracing.store(backtraces);
  gCounting.store(true);
}

long stop() {
  gCounting.store(false);
  return gTotal.load();
}

long total() { return gTotal.load(); }

std::vector<Source> sources() {
  std::vector<Source> out;
  for (int k = 0; k < gSourceCount; ++k)
    out.push_back(Source{demangled(gSources[k].caller), gSources[k].library, demangled(gSources[k].symbol),
                         gSources[k].count});
  return out;
}

std::vector<ThreadCount> perThread() {
  std::vector<ThreadCount> out;
  for (int i = 0; i < kMaxThreads; ++i) {
    const long n = gCount[i].load();
    if (n == 0) continue;
    ThreadCount t;
    t.tid = gTid[i].load();
    t.count = n;
    std::ifstream comm("/proc/self/task/" + std::to_string(t.tid) + "/comm");
    std::getline(comm, t.name);
    out.push_back(t);
  }
  if (gOverflow.load() > 0) out.push_back(ThreadCount{-1, gOverflow.load(), "(threads beyond the table)"});
  return out;
}

void printBacktraces() {
  const int n = std::min(gTraceCount.load(), kMaxTraces);
  for (int k = 0; k < n; ++k) {
    std::fprintf(stderr, "--- counted allocation %d\n", k + 1);
    std::fflush(stderr);
    ::backtrace_symbols_fd(gTraces[k], gDepth[k], STDERR_FILENO);
  }
}

std::string describe() {
  std::string s;
  for (const auto& t : perThread())
    s += (s.empty() ? "" : ", ") + std::string("tid ") + std::to_string(t.tid) + " (" +
         (t.name.empty() ? "ended" : t.name) + "): " + std::to_string(t.count);
  return s.empty() ? "none" : s;
}

}  // namespace pv::test::alloc

using pv::test::alloc::count;

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
