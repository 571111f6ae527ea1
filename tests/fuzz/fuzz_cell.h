#pragma once
// A CellService for fuzzing that never blocks: what it answers is chosen by the input, so
// every reply path of the robot session is reached.

#include <cstdint>
#include <string>
#include <vector>

#include "daemon/cell_service.h"

namespace pv::fuzz {

class FuzzCell : public CellService {
 public:
  explicit FuzzCell(std::uint8_t mode) : mode_(mode) {}

  Expected<std::uint64_t> trigger(const std::string& job) override {
    if (mode_ & 1) return fail(Errc::kBusy, "busy");
    if (!job.empty() && job != "boxes") return fail(Errc::kJob, "unknown job " + job);
    return ++scene_;
  }
  Expected<NextObject> next(std::chrono::milliseconds) override {
    if (mode_ & 2) return fail(static_cast<Errc>(mode_ % 14), "scripted \xff\x01, error");
    NextObject n{scene_, std::nullopt, 0, 1.5};
    if (left_ > 0) {
      --left_;
      n.object = object();
      n.remaining = left_;
    }
    return n;
  }
  Expected<SceneObjects> allObjects(std::chrono::milliseconds) override {
    if (mode_ & 4) return fail(Errc::kTimeout, "not ready");
    return SceneObjects{scene_, {object(), object()}};
  }
  CellStatus status() const override {
    return CellStatus{static_cast<CellState>(mode_ % 5), scene_, 12.5,
                      static_cast<Errc>(mode_ % 14), "text, with comma", "boxes"};
  }
  Expected<std::string> setJob(const std::string& name) override {
    if (name != "boxes") return fail(Errc::kJob, "unknown job " + name);
    return name;
  }
  std::vector<std::string> jobNames() const override { return {"boxes"}; }
  Expected<std::string> snapshot(const std::string& tag, bool) override { return "/tmp/" + tag; }
  void resetError() override {}

 private:
  Detection object() const {
    Detection d;
    d.model = (mode_ & 8) ? "b\xc3\x28x" : "box";  // also an invalid UTF-8 model name
    d.x = -0.0004, d.y = 1e300, d.z = 450, d.rz = -180, d.score = 1;
    return d;
  }
  std::uint8_t mode_;
  std::uint64_t scene_ = 0;
  int left_ = 2;
};

}  // namespace pv::fuzz
