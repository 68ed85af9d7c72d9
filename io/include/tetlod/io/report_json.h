// JSON forms of tetlod's reports (what `tetlod check --json` prints).
#pragma once

#include <string>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/simplify_layered.h"

namespace tetlod::io {

/// The checker's report as a JSON document (pretty-printed with `indent` spaces, -1 = compact).
std::string meshReportToJson(const lod::MeshReport& report, int indent = 2);

/// The layered simplifier's level report as a JSON document (`tetlod simplify --report`):
/// the paper's Table 1 columns (rate, layers, vertices, tets), the budget, fidelity (volume
/// error, two-sided boundary Hausdorff distance in mm and % of the diagonal), quality, timing,
/// what each step did and every fallback with its count.
std::string levelReportToJson(const lod::LevelReport& report, int indent = 2);

}  // namespace tetlod::io
