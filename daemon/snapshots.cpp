#include "daemon/snapshots.h"

#include <algorithm>
#include <ctime>
#include <vector>

#include <spdlog/spdlog.h>

namespace pv {
namespace fs = std::filesystem;
namespace {

std::string utcStamp() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  tm t{};
  gmtime_r(&ts.tv_sec, &t);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02d.%03ldZ", t.tm_year + 1900, t.tm_mon + 1, t.tm_mday,
                t.tm_hour, t.tm_min, t.tm_sec, ts.tv_nsec / 1000000);
  return buf;
}

std::string safeTag(const std::string& tag) {
  std::string out;
  for (char c : tag.substr(0, 48))
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out;
}

std::uint64_t treeBytes(const fs::path& dir) {
  std::uint64_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.is_regular_file(ec)) n += e.file_size(ec);
  return n;
}

}  // namespace

SnapshotStore::SnapshotStore(fs::path dir, int maxCount, std::uint64_t maxBytes)
    : dir_(std::move(dir)), maxCount_(maxCount), maxBytes_(maxBytes) {}

void SnapshotStore::setLimits(int maxCount, std::uint64_t maxBytes) {
  std::lock_guard lock(mutex_);
  maxCount_ = maxCount;
  maxBytes_ = maxBytes;
}

Expected<fs::path> SnapshotStore::save(SceneBundle bundle, std::uint64_t sceneId, const std::string& kind,
                                       const std::string& tag, nlohmann::json meta) {
  std::lock_guard lock(mutex_);
  std::string name = utcStamp() + "_s" + std::to_string(sceneId) + "_" + kind;
  if (!tag.empty()) name += "_" + safeTag(tag);
  fs::path target = dir_ / name;
  for (int i = 2; fs::exists(target); ++i) target = dir_ / (name + "-" + std::to_string(i));
  meta["scene_id"] = sceneId;
  meta["kind"] = kind;
  meta["tag"] = tag;
  meta["saved_at"] = utcStamp();
  bundle.meta = std::move(meta);
  if (auto ok = saveSceneBundle(target, bundle); !ok) return std::unexpected(ok.error());
  pruneLocked();
  return target;
}

void SnapshotStore::pruneLocked() {
  std::error_code ec;
  std::vector<fs::path> bundles;
  for (const auto& e : fs::directory_iterator(dir_, ec))
    if (e.is_directory(ec) && e.path().filename().string().front() != '.') bundles.push_back(e.path());
  std::sort(bundles.begin(), bundles.end());  // names start with the UTC time: oldest first
  std::vector<std::uint64_t> sizes;
  std::uint64_t total = 0;
  for (const auto& b : bundles) total += sizes.emplace_back(treeBytes(b));
  size_t i = 0;
  while (i + 1 < bundles.size() &&
         (static_cast<int>(bundles.size() - i) > maxCount_ || total > maxBytes_)) {
    spdlog::info("snapshots: removing {} (limits {} bundles, {} MB)", bundles[i].string(), maxCount_,
                 maxBytes_ >> 20);
    fs::remove_all(bundles[i], ec);
    total -= sizes[i];
    ++i;
  }
}

}  // namespace pv
