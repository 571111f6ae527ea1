#pragma once
// A 2-D sorting job as the daemon's pipeline stages: the scene is the gray image of one
// camera (the left one), grabbed with the projector off and no pairing (needsStereo() is
// false); nothing on the range and extraction threads, Sort2dJob::detect on the positioning
// thread, so the poses are those of `pickvision sort` on the same image. Library pv_sort2d_stages (kept apart from pv_match2d so that the
// matchers do not depend on the daemon runtime).
//
// Detection::modelIndex is the model's index in the sort2d job file (its `models:` order).

#include <memory>

#include "common/error.h"
#include "config/cell_config.h"
#include "pipeline/runtime/stages.h"

namespace pv {

// job.mode must be kSort2d; job.sort2d is the job file (errors name it, Errc::kJob).
Expected<std::shared_ptr<SceneStages>> createSort2dStages(const JobConfig& job);

}  // namespace pv
