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

bool CellConfig::needsStereo() const {
  for (const auto& j : jobs)
    if (j.mode != JobMode::kSort2d) return true;
  return false;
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
  if (j.mode == JobMode::kDepalletize && cell.cameras && cell.cameras->single)
    m.error("mode", "of job '" + j.name + "' is depalletize, which needs a stereo pair, but 'cameras' has no " +
                        "'right' camera: a single-camera cell runs sort2d jobs only");
  m.finish();
  return j;
}

// A cell that may need no stereo calibration, judged from the raw YAML (validated later):
// every job is sort2d, or `cameras:` lists one camera (its depalletize jobs are refused
// then, naming the job). Read first so that a stereo cell's missing calibration is reported
// before anything else, as it always was.
bool mayOmitCalibration(const YAML::Node& root) {
  const YAML::Node cams = root["cameras"];
  if (cams && cams.IsMap() && cams["left"] && !cams["right"]) return true;
  const YAML::Node jobs = root["jobs"];
  if (!jobs || !jobs.IsSequence() || jobs.size() == 0) return false;
  for (const auto& j : jobs)
    if (!j.IsMap() || !j["mode"] || !j["mode"].IsScalar() || j["mode"].Scalar() != "sort2d") return false;
  return true;
}

CellConfig parseTop(const YAML::Node& root, const std::filesystem::path& file) {
  MapReader top(root, "", file.string());
  CellConfig cell;
  cell.file = file;
  // A cell of sort2d jobs only needs no stereo calibration and no box models.
  if (mayOmitCalibration(root)) cell.calibrationPath = top.optionalPath("calibration").value_or(std::filesystem::path());
  else cell.calibrationPath = top.path("calibration");
  std::set<std::string> names;
  for (const auto& m : top.maps("models")) {
    cell.models.push_back(parseModel(m));
    if (!names.insert(cell.models.back().name).second)
      m.error("name", "repeats model '" + cell.models.back().name + "'");
  }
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
  if (cell.jobs.empty()) {
    if (cell.cameras && cell.cameras->single)
      top.error("cameras", "has no 'right' camera, but without 'jobs' the cell runs the depalletize job 'default', "
                           "which needs a stereo pair: a single-camera cell lists its sort2d jobs under 'jobs'");
    cell.jobs.push_back(JobConfig{"default", JobMode::kDepalletize, {}, {}});
  }
  if (cell.needsStereo()) {
    if (cell.calibrationPath.empty()) top.error("calibration", "is required (only a cell of sort2d jobs may omit it)");
    if (cell.models.empty()) top.error("models", "must list at least one model");
  }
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
