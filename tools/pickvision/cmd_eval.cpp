// pickvision eval: detect on every scene of a dataset that has truth.json and compare
// (DESIGN.md §6). docs/recognition.md describes the figures, the JSON and the exit codes.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/detector.h"
#include "pipeline/scene_bundle.h"
#include "pipeline/truth_match.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {
namespace fs = std::filesystem;

struct EvalArgs {
  std::string config;
  std::string dataset;
  bool json = false;
  bool show = false;
  double tolMm = 5, tolDeg = 1, tolZMm = 5;
  int limit = 0;
};

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double mean() const {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0 : s / v.size();
  }
  double max() const { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }
  double pct(double p) const {
    if (v.empty()) return 0;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s[std::min(s.size() - 1, static_cast<size_t>(std::ceil(p * s.size())) - 1)];
  }
  nlohmann::json json() const {
    auto r = [](double x) { return std::round(x * 1e4) / 1e4; };
    return {{"mean", r(mean())}, {"max", r(max())}, {"p99", r(pct(0.99))}, {"n", v.size()}};
  }
};

// CPU time of the process so far (user + system), in ms: the wall time of a stage depends on
// what else the machine runs, this does not.
double processCpuMs() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return (ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1e3 + (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e3;
}

void showScene(const std::string& name, const std::vector<Detection>& dets, const std::vector<TruthObject>& truth,
               const std::vector<TruthPair>& pairs, bool ok) {
  std::printf("%s: %s (%zu true, %zu detected)\n", name.c_str(), ok ? "ok" : "FAILED", truth.size(), dets.size());
  std::vector<char> usedD(dets.size(), 0), usedT(truth.size(), 0);
  for (const TruthPair& p : pairs) {
    const Detection& d = dets[p.det];
    const TruthObject& t = truth[p.truth];
    usedD[p.det] = usedT[p.truth] = 1;
    std::printf("  %-8s found %8.1f %8.1f %7.1f %7.2f (score %.2f)  truth %8.1f %8.1f %7.1f %7.2f  err %.2f mm %.2f deg z %.1f\n",
                d.model.c_str(), d.x, d.y, d.z, d.rz, d.score, t.x, t.y, t.z, t.rz, p.dxy, p.drz, d.z - t.z);
  }
  for (size_t i = 0; i < dets.size(); ++i)
    if (!usedD[i])
      std::printf("  %-8s FALSE %8.1f %8.1f %7.1f %7.2f (score %.2f)\n", dets[i].model.c_str(), dets[i].x, dets[i].y,
                  dets[i].z, dets[i].rz, dets[i].score);
  for (size_t j = 0; j < truth.size(); ++j)
    if (!usedT[j])
      std::printf("  %-8s MISSED                                              truth %8.1f %8.1f %7.1f %7.2f\n",
                  truth[j].model.c_str(), truth[j].x, truth[j].y, truth[j].z, truth[j].rz);
}

int runEval(const EvalArgs& a) {
  auto loaded = loadDetector(a.config);
  if (!loaded) {
    std::fprintf(stderr, "pickvision eval: %s\n", loaded.error().describe().c_str());
    return 2;
  }
  std::vector<fs::path> scenes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(a.dataset, ec))
    if (e.is_directory() && fs::exists(e.path() / "truth.json")) scenes.push_back(e.path());
  if (ec) {
    std::fprintf(stderr, "pickvision eval: cannot read dataset directory %s: %s\n", a.dataset.c_str(),
                 ec.message().c_str());
    return 2;
  }
  std::sort(scenes.begin(), scenes.end());
  if (a.limit > 0 && static_cast<int>(scenes.size()) > a.limit) scenes.resize(a.limit);
  if (scenes.empty()) {
    std::fprintf(stderr, "pickvision eval: no scene with truth.json in %s\n", a.dataset.c_str());
    return 2;
  }
  Stats pos, ang, dz, tCpu, tTotal, tRange, tExtract, tPosition;
  int succeeded = 0, errors = 0, truthCount = 0, falseCount = 0, missedCount = 0;
  nlohmann::json failedScenes = nlohmann::json::array();
  for (const fs::path& dir : scenes) {
    const std::string name = dir.filename().string();
    auto bundle = loadSceneBundle(dir);
    const double cpu0 = processCpuMs();
    Expected<SceneResult> r = bundle ? loaded->detector->detect(bundle->left, bundle->right, bundle->gray)
                                     : Expected<SceneResult>(std::unexpected(bundle.error()));
    const double cpuMs = processCpuMs() - cpu0;
    if (!r) {
      ++errors;
      failedScenes.push_back({{"scene", name}, {"error", r.error().describe()}});
      std::fprintf(stderr, "pickvision eval: %s: %s\n", name.c_str(), r.error().describe().c_str());
      continue;
    }
    const std::vector<TruthObject>& truth = *bundle->truth;
    const auto pairs = matchToTruth(r->objects, truth, loaded->cell.models, TruthTolerance{a.tolMm, a.tolDeg, a.tolZMm});
    for (const TruthPair& p : pairs) {
      pos.add(p.dxy);
      ang.add(p.drz);
      dz.add(p.dz);
    }
    const int fa = static_cast<int>(r->objects.size() - pairs.size()), mi = static_cast<int>(truth.size() - pairs.size());
    truthCount += static_cast<int>(truth.size());
    falseCount += fa;
    missedCount += mi;
    const bool ok = fa == 0 && mi == 0;
    succeeded += ok;
    if (!ok) failedScenes.push_back({{"scene", name}, {"false", fa}, {"missed", mi}});
    tTotal.add(r->timing.totalMs);
    tCpu.add(cpuMs);
    tRange.add(r->timing.rangeMs);
    tExtract.add(r->timing.extractMs);
    tPosition.add(r->timing.positionMs);
    if (a.show) showScene(name, r->objects, truth, pairs, ok);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const int n = static_cast<int>(scenes.size());
  const double rate = 100.0 * succeeded / n;
  if (a.json) {
    nlohmann::json j = {{"scenes", n},
                        {"succeeded", succeeded},
                        {"success_rate", rate},
                        {"errors", errors},
                        {"truth_objects", truthCount},
                        {"false_objects", falseCount},
                        {"missed_objects", missedCount},
                        {"tolerance", {{"mm", a.tolMm}, {"deg", a.tolDeg}, {"z_mm", a.tolZMm}}},
                        {"position_error_mm", pos.json()},
                        {"angle_error_deg", ang.json()},
                        {"z_error_mm", dz.json()},
                        {"time_ms",
                         {{"total", tTotal.json()},
                          {"range", tRange.json()},
                          {"extract", tExtract.json()},
                          {"position", tPosition.json()},
                          {"cpu", tCpu.json()}}},
                        {"peak_rss_mb", ru.ru_maxrss / 1024.0},
                        {"failed_scenes", failedScenes}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("scenes %d, succeeded %d: %.2f %% (tolerance %.1f mm, %.2f deg, z %.1f mm)\n", n, succeeded, rate,
                a.tolMm, a.tolDeg, a.tolZMm);
    std::printf("objects: %d true, %d missed, %d false; %d scenes could not be processed\n", truthCount, missedCount,
                falseCount, errors);
    std::printf("position error mm: mean %.3f  p99 %.3f  max %.3f\n", pos.mean(), pos.pct(0.99), pos.max());
    std::printf("angle error deg:   mean %.3f  p99 %.3f  max %.3f\n", ang.mean(), ang.pct(0.99), ang.max());
    std::printf("z error mm:        mean %.3f  p99 %.3f  max %.3f\n", dz.mean(), dz.pct(0.99), dz.max());
    std::printf("time ms (mean/p99/max): total %.1f/%.1f/%.1f  range %.1f  extract %.1f  position %.1f\n", tTotal.mean(),
                tTotal.pct(0.99), tTotal.max(), tRange.mean(), tExtract.mean(), tPosition.mean());
    std::printf("CPU time of detect ms (user + system, all threads): mean %.1f  p99 %.1f  max %.1f\n", tCpu.mean(),
                tCpu.pct(0.99), tCpu.max());
    std::printf("peak memory: %.1f MB\n", ru.ru_maxrss / 1024.0);
  }
  return errors ? 1 : 0;
}

}  // namespace

void registerEval(CLI::App& app, int& rc) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "detect on every scene with truth.json of a dataset and compare with the truth");
  cmd->add_option("--config", args->config, "cell configuration (cell.yaml)")->required();
  cmd->add_option("dataset", args->dataset, "directory of scene bundles")->required();
  cmd->add_flag("--json", args->json, "one JSON object with every figure on stdout");
  cmd->add_flag("--show", args->show, "print each scene's detections next to their truth");
  cmd->add_option("--tol-mm", args->tolMm, "position tolerance (x, y) in mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--tol-deg", args->tolDeg, "angle tolerance in degrees")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--tol-z-mm", args->tolZMm, "height tolerance in mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--limit", args->limit, "evaluate only the first N scenes (0: all)")->check(CLI::NonNegativeNumber);
  cmd->callback([args, &rc] { rc = runEval(*args); });
}

}  // namespace pv::cli
