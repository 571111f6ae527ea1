#pragma once
// Prometheus text exposition helpers (format 0.0.4) for the servers' statistics.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pv {

// Appends "# HELP", "# TYPE" and one sample per (labels, value); labels are written as given,
// e.g. R"(command="GET")", or empty for none.
void appendMetric(std::string& out, const std::string& name, const std::string& type,
                  const std::string& help,
                  const std::vector<std::pair<std::string, double>>& samples);

}  // namespace pv
