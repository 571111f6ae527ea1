#include "daemon/servers/metrics_text.h"

#include <charconv>

namespace pv {

void appendMetric(std::string& out, const std::string& name, const std::string& type,
                  const std::string& help,
                  const std::vector<std::pair<std::string, double>>& samples) {
  out += "# HELP " + name + " " + help + "\n# TYPE " + name + " " + type + "\n";
  for (const auto& [labels, value] : samples) {
    out += name;
    if (!labels.empty()) out += "{" + labels + "}";
    char buf[64];
    auto [p, ec] = std::to_chars(buf, buf + sizeof buf, value);
    out += ' ';
    out.append(buf, ec == std::errc() ? p : buf);
    out += '\n';
  }
}

}  // namespace pv
