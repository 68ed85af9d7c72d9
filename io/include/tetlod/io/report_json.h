// JSON forms of tetlod's reports (what `tetlod check --json` prints).
#pragma once

#include <string>

#include "tetlod/lod/mesh_check.h"

namespace tetlod::io {

/// The checker's report as a JSON document (pretty-printed with `indent` spaces, -1 = compact).
std::string meshReportToJson(const lod::MeshReport& report, int indent = 2);

}  // namespace tetlod::io
