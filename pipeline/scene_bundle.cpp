#include "pipeline/scene_bundle.h"

#include <random>

#include "common/files.h"

namespace pv {
namespace fs = std::filesystem;

nlohmann::json truthToJson(const std::vector<TruthObject>& truth) {
  nlohmann::json objs = nlohmann::json::array();
  for (const auto& t : truth)
    objs.push_back({{"model", t.model}, {"x", t.x}, {"y", t.y}, {"z", t.z}, {"rz", t.rz}});
  return nlohmann::json{{"objects", objs}};
}

Expected<std::vector<TruthObject>> truthFromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array())
    return fail(Errc::kParse, what + ": expected {\"objects\": [...]}");
  std::vector<TruthObject> out;
  for (size_t i = 0; i < j["objects"].size(); ++i) {
    const auto& o = j["objects"][i];
    const std::string at = what + ": objects[" + std::to_string(i) + "]";
    if (!o.is_object()) return fail(Errc::kParse, at + " is not an object");
    TruthObject t;
    if (!o.contains("model") || !o["model"].is_string()) return fail(Errc::kParse, at + ".model must be a string");
    t.model = o["model"].get<std::string>();
    for (auto [key, dst] : {std::pair{"x", &t.x}, {"y", &t.y}, {"z", &t.z}, {"rz", &t.rz}}) {
      if (!o.contains(key) || !o[key].is_number())
        return fail(Errc::kParse, at + "." + key + " must be a number");
      *dst = o[key].get<double>();
    }
    out.push_back(std::move(t));
  }
  return out;
}

Expected<SceneBundle> loadSceneBundle(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return fail(Errc::kNotFound, "scene bundle is not a directory: " + dir.string());
  SceneBundle b;
  for (auto [name, dst] : {std::pair{"left.png", &b.left}, {"right.png", &b.right}, {"gray.png", &b.gray}}) {
    auto img = readMonoImage(dir / name);
    if (!img) return fail(img.error().code, "scene " + dir.string() + ": " + img.error().message);
    *dst = *img;
  }
  if (b.left.size() != b.right.size() || b.left.size() != b.gray.size())
    return fail(Errc::kParse, "scene " + dir.string() + ": left, right and gray images differ in size");
  for (auto [name, dst] : {std::pair{"meta.json", &b.meta}}) {
    if (!fs::exists(dir / name)) continue;
    auto text = readTextFile(dir / name);
    if (!text) return std::unexpected(text.error());
    try {
      *dst = nlohmann::json::parse(*text);
    } catch (const nlohmann::json::exception& e) {
      return fail(Errc::kParse, (dir / name).string() + ": " + e.what());
    }
  }
  if (fs::exists(dir / "truth.json")) {
    auto text = readTextFile(dir / "truth.json");
    if (!text) return std::unexpected(text.error());
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(*text);
    } catch (const nlohmann::json::exception& e) {
      return fail(Errc::kParse, (dir / "truth.json").string() + ": " + e.what());
    }
    auto t = truthFromJson(j, (dir / "truth.json").string());
    if (!t) return std::unexpected(t.error());
    b.truth = std::move(*t);
  }
  return b;
}

Expected<void> saveSceneBundle(const fs::path& dir, const SceneBundle& b) {
  std::error_code ec;
  if (fs::exists(dir, ec)) return fail(Errc::kIo, "scene bundle already exists: " + dir.string());
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  std::random_device rd;
  const fs::path tmp = parent / ("." + dir.filename().string() + ".tmp" + std::to_string(rd()));
  if (!fs::create_directory(tmp, ec)) return fail(Errc::kIo, "cannot create " + tmp.string() + ": " + ec.message());
  auto cleanup = [&] { fs::remove_all(tmp, ec); };
  for (auto [name, img] : {std::pair{"left.png", &b.left}, {"right.png", &b.right}, {"gray.png", &b.gray}}) {
    if (img->empty() && img != &b.gray) continue;  // a 2-D sorting scene: gray.png only
    if (auto ok = writeImageAtomic(tmp / name, *img); !ok) {
      cleanup();
      return ok;
    }
  }
  if (b.meta) {
    if (auto ok = writeFileAtomic(tmp / "meta.json", b.meta->dump(2) + "\n"); !ok) {
      cleanup();
      return ok;
    }
  }
  if (b.truth) {
    if (auto ok = writeFileAtomic(tmp / "truth.json", truthToJson(*b.truth).dump(2) + "\n"); !ok) {
      cleanup();
      return ok;
    }
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    cleanup();
    return fail(Errc::kIo, "cannot rename " + tmp.string() + " to " + dir.string() + ": " + ec.message());
  }
  return {};
}

}  // namespace pv
