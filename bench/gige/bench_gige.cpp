// GigE acquisition benchmark (not part of ctest). Run it inside the tests' network namespace:
//   tests/integration/gige/run_in_netns.sh build/bench/gige/bench_gige [seconds] [packet_size] [pairs] [rounds]
// 1. Frames per second and CPU per camera at 1280x1024 Mono8 through pickvision-gvsim over
//    loopback: our Aravis back-end, then arv-camera-test-0.8 on the same simulated camera
//    (the peer), with the ratio.
// 2. The stereo pair skew distribution: two simulated cameras, software-triggered together
//    from their own acquisition threads, frames paired by drivers/pairing.h.
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <barrier>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <thread>

#include <opencv2/core.hpp>

#include "drivers/camera.h"
#include "drivers/pairing.h"
#include "pipeline/scene_bundle.h"
#include "tests/integration/gige/process.h"

namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double cpuSeconds(const rusage& r) {
  return r.ru_utime.tv_sec + r.ru_stime.tv_sec + (r.ru_utime.tv_usec + r.ru_stime.tv_usec) / 1e6;
}

double selfCpu() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return cpuSeconds(r);
}

std::unique_ptr<pv::test::Process> startGvsim(const fs::path& scenes, const char* role, const char* ip) {
  auto p = std::make_unique<pv::test::Process>(
      std::vector<std::string>{PV_GVSIM, "--scenes", scenes.string(), "--role", role, "--address", ip});
  if (!p->readLine(10s)) {
    std::fprintf(stderr, "bench_gige: pickvision-gvsim did not start on %s (run inside run_in_netns.sh)\n", ip);
    std::exit(1);
  }
  return p;
}

struct Rate {
  double fps = 0, cpuPercent = 0, simCpuPercent = 0;
};

Rate ours(const fs::path& scenes, double seconds, int packetSize) {
  auto sim = startGvsim(scenes, "left", "127.0.1.1");
  pv::CameraConfig c;
  c.driver = "aravis";
  c.id = "127.0.1.1";
  c.trigger = "free";
  c.frameRate = 1000;  // as fast as the simulator can send
  c.packetSize = packetSize;
  c.bufferCount = 16;
  auto cam = pv::createCamera("left", c);
  if (!cam || !(*cam)->open() || !(*cam)->start()) {
    std::fprintf(stderr, "bench_gige: cannot open the simulated camera\n");
    std::exit(1);
  }
  for (int i = 0; i < 5; ++i) (void)(*cam)->grab(1000ms);  // warm up
  const auto t0 = Clock::now();
  const double cpu0 = selfCpu();
  std::uint64_t frames = 0;
  while (Clock::now() - t0 < std::chrono::duration<double>(seconds))
    if ((*cam)->grab(1000ms)) ++frames;
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = selfCpu() - cpu0;
  const auto s = (*cam)->stats();
  (*cam)->close();
  rusage simUsage{};
  sim->stop(SIGTERM, &simUsage);
  std::printf("  ours: %llu frames in %.1f s, failed %llu, dropped %llu, underrun packets %llu\n",
              static_cast<unsigned long long>(frames), wall, static_cast<unsigned long long>(s.failed),
              static_cast<unsigned long long>(s.dropped), static_cast<unsigned long long>(s.underruns));
  return {frames / wall, 100.0 * cpu / wall, 0};
}

Rate peer(const fs::path& scenes, double seconds, int packetSize) {
  auto sim = startGvsim(scenes, "left", "127.0.1.1");
  pv::test::Process tool({"/usr/bin/stdbuf", "-oL", "/usr/bin/arv-camera-test-0.8", "-n", "127.0.1.1", "-f", "1000", "-i",
                          std::to_string(packetSize)});
  std::vector<double> rates;
  const std::regex line(R"(^\s*(\d+) frames/s)");
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::duration<double>(seconds + 2)) {
    auto l = tool.readLine(2000ms);
    if (!l) continue;
    std::smatch m;
    if (std::regex_search(*l, m, line)) rates.push_back(std::stod(m[1]));
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  rusage usage{};
  tool.stop(SIGINT, &usage);
  sim->stop(SIGTERM);
  if (rates.size() > 1) rates.erase(rates.begin());  // the first second includes the start-up
  double sum = 0;
  for (double r : rates) sum += r;
  std::printf("  arv-camera-test-0.8: %zu one-second reports\n", rates.size());
  return {rates.empty() ? 0 : sum / rates.size(), 100.0 * cpuSeconds(usage) / wall, 0};
}

void skew(const fs::path& scenes, int pairs) {
  auto simL = startGvsim(scenes, "left", "127.0.1.1");
  auto simR = startGvsim(scenes, "right", "127.0.1.2");
  std::unique_ptr<pv::Camera> cams[2];
  const char* ips[2] = {"127.0.1.1", "127.0.1.2"};
  for (int i = 0; i < 2; ++i) {
    pv::CameraConfig c;
    c.driver = "aravis";
    c.id = ips[i];
    c.packetSize = 8000;
    auto cam = pv::createCamera(i == 0 ? "left" : "right", c);
    if (!cam || !(*cam)->open() || !(*cam)->start()) std::exit(1);
    cams[i] = std::move(*cam);
  }
  std::vector<std::int64_t> stamps[2];
  std::barrier sync(2);
  auto run = [&](int i) {  // one acquisition thread per camera, as in the daemon
    for (int k = 1; k <= pairs; ++k) {
      sync.arrive_and_wait();
      if (!cams[i]->trigger(k, true)) continue;
      auto f = cams[i]->grab(2000ms);
      stamps[i].push_back(f ? static_cast<std::int64_t>(f->triggerId) << 48 | (f->timestampNs & ((1LL << 48) - 1)) : -1);
    }
  };
  std::thread a(run, 0), b(run, 1);
  a.join();
  b.join();
  pv::FramePairer pairer(50'000'000);
  std::vector<double> skews;
  for (std::size_t k = 0; k < std::min(stamps[0].size(), stamps[1].size()); ++k) {
    if (stamps[0][k] < 0 || stamps[1][k] < 0) continue;
    auto tag = [](std::int64_t v) {
      return pv::FrameTag{static_cast<std::uint64_t>(v >> 48), v & ((1LL << 48) - 1), 0, 0};
    };
    pairer.offer(pv::Side::kLeft, tag(stamps[0][k]));
    if (auto p = pairer.offer(pv::Side::kRight, tag(stamps[1][k]))) skews.push_back(std::abs(p->skewNs) / 1000.0);
    pv::FrameTag t;
    while (pairer.popDiscarded(t)) {
    }
  }
  std::sort(skews.begin(), skews.end());
  auto pct = [&](double q) { return skews.empty() ? 0 : skews[std::min(skews.size() - 1, std::size_t(q * skews.size()))]; };
  std::printf("pair skew over %zu pairs (|right - left|, us): p50 %.0f  p90 %.0f  p99 %.0f  max %.0f; "
              "given up: %llu\n",
              skews.size(), pct(0.5), pct(0.9), pct(0.99), skews.empty() ? 0 : skews.back(),
              static_cast<unsigned long long>(pairer.stats().unmatched + pairer.stats().outOfTolerance));
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 5;
  const int packetSize = argc > 2 ? std::atoi(argv[2]) : 8000;
  const fs::path dir = fs::temp_directory_path() / "pv-bench-gige";
  fs::remove_all(dir);
  pv::SceneBundle b;
  cv::RNG rng(7);
  for (cv::Mat* m : {&b.left, &b.right, &b.gray}) {
    *m = cv::Mat(1024, 1280, CV_8UC1);
    rng.fill(*m, cv::RNG::UNIFORM, 0, 256);
  }
  if (!pv::saveSceneBundle(dir / "scene", b)) return 1;
  std::printf("GigE acquisition, 1280x1024 Mono8 via pickvision-gvsim over loopback, packet size %d, %.0f s each\n",
              packetSize, seconds);
  // Alternating rounds, medians: the machine's load changes over a run, and both sides
  // should see the same.
  const int rounds = argc > 4 ? std::atoi(argv[4]) : 3;
  std::vector<Rate> os, ps;
  for (int r = 0; r < rounds; ++r) {
    os.push_back(ours(dir, seconds, packetSize));
    ps.push_back(peer(dir, seconds, packetSize));
  }
  auto median = [](std::vector<Rate> v, double Rate::*field) {
    std::sort(v.begin(), v.end(), [field](const Rate& a, const Rate& b) { return a.*field < b.*field; });
    return v[v.size() / 2].*field;
  };
  const Rate o{median(os, &Rate::fps), median(os, &Rate::cpuPercent), 0};
  const Rate p{median(ps, &Rate::fps), median(ps, &Rate::cpuPercent), 0};
  std::printf("medians of %d rounds\n", rounds);
  std::printf("ours                : %6.1f frames/s, %5.1f %% CPU (%.2f ms CPU per frame)\n", o.fps, o.cpuPercent,
              o.fps > 0 ? 10.0 * o.cpuPercent / o.fps : 0);
  std::printf("arv-camera-test-0.8 : %6.1f frames/s, %5.1f %% CPU (%.2f ms CPU per frame)\n", p.fps, p.cpuPercent,
              p.fps > 0 ? 10.0 * p.cpuPercent / p.fps : 0);
  if (p.fps > 0) std::printf("ratio ours / peer   : %.2f x frames/s, %.2f x CPU per frame\n", o.fps / p.fps,
                             o.fps > 0 && p.cpuPercent > 0 ? (o.cpuPercent / o.fps) / (p.cpuPercent / p.fps) : 0);
  skew(dir, argc > 3 ? std::atoi(argv[3]) : 200);
  fs::remove_all(dir);
  return 0;
}
