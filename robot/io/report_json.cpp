#include "robot/io/report_json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace selfloc {

Json reportNumber(double v) {
  if (!std::isfinite(v)) return Json(nullptr);
  // The double nearest the 10-digit decimal: nlohmann writes it in the fewest digits that read back
  // as it, so a parser gets exactly what "%.10g" text would give.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  const double rounded = std::strtod(buf, nullptr);
  return Json(std::isfinite(rounded) ? rounded : v);  // within 10 digits of the largest double: as it is
}

std::string reportText(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n"; }

}  // namespace selfloc
