#pragma once
// The cell configuration (DESIGN.md §5, a contract). Loading is strict: an unknown key or a
// bad value is an error naming the file, the key, its line and what is allowed.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/camera_config.h"
#include "config/daemon_config.h"
#include "config/models.h"
#include "config/projector_config.h"
#include "config/range_params.h"
#include "config/recognition_params.h"

namespace pv {

enum class JobMode { kDepalletize, kSort2d };

// A job selects the active models and mode; the robot's JOB command and the PLC's command 3
// switch between jobs. Without `jobs:` there is one job "default" with every model.
struct JobConfig {
  std::string name;
  JobMode mode = JobMode::kDepalletize;
  std::vector<std::string> models;  // names from `models:`; empty = all
  std::filesystem::path sort2d;     // sort2d: the job file written by `pickvision teach`
};

struct CellConfig {
  std::filesystem::path file;             // the config file itself
  std::filesystem::path calibrationPath;  // resolved; empty only when every job is sort2d
  std::vector<ModelConfig> models;        // may be empty only when every job is sort2d
  std::optional<CameraPairConfig> cameras;  // single: every job is sort2d (checked at load)
  ProjectorConfig projector;
  RangeParams range;
  ExtractParams extract;
  PositionParams position;
  DaemonConfig daemon;
  std::vector<JobConfig> jobs;  // never empty after loading

  const ModelConfig* findModel(const std::string& name) const;
  const JobConfig* findJob(const std::string& name) const;
  // True when a job needs the stereo pair and the projector (a depalletize job); a cell
  // whose jobs are all sort2d runs on one camera (the left one) with the projector off.
  bool needsStereo() const;
};

Expected<CellConfig> loadCellConfig(const std::filesystem::path& path);
// Same, from text; `name` stands for the file in messages and relative paths.
Expected<CellConfig> parseCellConfig(const std::string& yaml, const std::filesystem::path& name);

}  // namespace pv
