#include "config/cell_config.h"

#include <set>

#include "common/files.h"
#include "config/yaml_reader.h"

namespace pv {

const ModelConfig* CellConfig::findModel(const std::string& name) const {
  for (const auto& m : models)
    if (m.name == name) return &m;
  return nullptr;
}

const JobConfig* CellConfig::findJob(const std::string& name) const {
  for (const auto& j : jobs)
    if (j.name == name) return &j;
  return nullptr;
}

namespace {

JobConfig parseJob(const MapReader& m, const CellConfig& cell) {
  JobConfig j;
  j.name = m.string("name");
  if (j.name.empty() || j.name.find_first_of(",\r\n\"") != std::string::npos)
    m.error("name", "must be non-empty and hold no comma, quote or line break");
  const std::string mode = m.choice("mode", {"depalletize", "sort2d"}, "depalletize");
  j.mode = mode == "sort2d" ? JobMode::kSort2d : JobMode::kDepalletize;
  j.models = m.strings("models");
  for (const auto& name : j.models)
    if (!cell.findModel(name)) m.error("models", "names model '" + name + "', which is not in 'models'");
  if (j.mode == JobMode::kSort2d) j.sort2d = m.path("sort2d");
  else m.allow("sort2d");
  m.finish();
  return j;
}

CellConfig parseTop(const YAML::Node& root, const std::filesystem::path& file) {
  MapReader top(root, "", file.string());
  CellConfig cell;
  cell.file = file;
  cell.calibrationPath = top.path("calibration");
  std::set<std::string> names;
  for (const auto& m : top.maps("models")) {
    cell.models.push_back(parseModel(m));
    if (!names.insert(cell.models.back().name).second)
      m.error("name", "repeats model '" + cell.models.back().name + "'");
  }
  if (cell.models.empty()) top.error("models", "must list at least one model");
  if (top.has("cameras")) cell.cameras = parseCameraPair(top.map("cameras"));
  else top.allow("cameras");
  if (top.has("projector")) cell.projector = parseProjector(top.map("projector"));
  else top.allow("projector");
  cell.range = parseRangeParams(top.map("range"));
  cell.extract = parseExtractParams(top.map("extract"));
  cell.position = parsePositionParams(top.map("position"));
  cell.daemon = parseDaemonConfig(top.map("daemon"));
  std::set<std::string> jobNames;
  for (const auto& m : top.maps("jobs")) {
    cell.jobs.push_back(parseJob(m, cell));
    if (!jobNames.insert(cell.jobs.back().name).second)
      m.error("name", "repeats job '" + cell.jobs.back().name + "'");
  }
  if (cell.jobs.empty()) cell.jobs.push_back(JobConfig{"default", JobMode::kDepalletize, {}, {}});
  top.finish();
  return cell;
}

}  // namespace

Expected<CellConfig> parseCellConfig(const std::string& yaml, const std::filesystem::path& name) {
  try {
    const YAML::Node root = YAML::Load(yaml);
    if (!root.IsMap()) return fail(Errc::kConfig, name.string() + ": the cell config must be a YAML map");
    return parseTop(root, name);
  } catch (const ConfigError& e) {
    return fail(Errc::kConfig, e.what());
  } catch (const YAML::Exception& e) {
    return fail(Errc::kConfig, name.string() + ", line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

Expected<CellConfig> loadCellConfig(const std::filesystem::path& path) {
  auto text = readTextFile(path);
  if (!text) return fail(Errc::kConfig, "cell config: " + text.error().message);
  return parseCellConfig(*text, path);
}

}  // namespace pv
