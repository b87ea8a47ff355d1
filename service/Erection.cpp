// A stored tower's erection: only the seating runs (the analyses are parsed, not recomputed),
// so it answers in milliseconds and follows every new or re-scanned segment by itself.
#include "service/Erection.h"

#include "service/Checks.h"
#include "service/JsonVectors.h"
#include "service/StoredAnalysis.h"

#include "engine/core/Error.h"

#include <string>

namespace towerscan::service {
namespace {

constexpr const char* kStage = "erection";

/// Why scan `id` has no analysis to offer: its last job's state.
std::string notAnalysed(storage::Store& store, storage::Id id) {
  const auto job = store.latestJobOfScan(id);
  std::string why = "its current scan " + std::to_string(id) + " is not analysed";
  if (!job) return why;
  why +=
      ": job " + std::to_string(job->id) + " is " + std::string(storage::jobStateName(job->state));
  if (job->error) why += ": " + *job->error;
  return why;
}

}  // namespace

ErectionDefaults towerErectionSettings(const storage::TowerRow& tower,
                                       const ErectionDefaults& defaults) {
  ErectionDefaults out = defaults;
  const storage::TowerErectionRow& own = tower.erection;
  if (own.verticality_ratio) out.tolerances.verticality_ratio = *own.verticality_ratio;
  // A tower that sets either verticality form uses that one.
  if (own.verticality_mm) {
    out.tolerances.verticality_mm = own.verticality_mm;
  } else if (own.verticality_ratio) {
    out.tolerances.verticality_mm.reset();
  }
  if (own.corner_step_mm) out.tolerances.corner_step_mm = *own.corner_step_mm;
  if (own.min_contact_ratio) out.tolerances.min_contact_ratio = *own.min_contact_ratio;
  if (own.max_shim_mm) out.corrections.max_shim_mm = *own.max_shim_mm;
  return out;
}

TowerErection erectStoredTower(storage::Store& store, const std::string& tower,
                               const ErectionDefaults& defaults) {
  const auto row = store.tower(tower);
  if (!row) {
    throw engine::Error(kStage, "tower \"" + tower + "\" does not exist",
                        engine::ErrorKind::NotFound);
  }
  TowerErection out;
  out.tower = tower;
  out.settings = towerErectionSettings(*row, defaults);
  std::vector<storage::SegmentRow> ordered;
  for (auto& segment : store.segments(row->id)) {
    if (segment.order) {
      ordered.push_back(std::move(segment));
    } else {
      out.warnings.push_back("erection: segment \"" + segment.name +
                             "\" has no order, so it has no place in the tower");
    }
  }
  if (ordered.size() < 2) {
    throw engine::Error(kStage, "tower \"" + tower + "\" has " + std::to_string(ordered.size()) +
                                    " segment(s) with an order; an erection needs at least two");
  }
  out.analyses.resize(ordered.size());
  out.segments.resize(ordered.size());
  out.scans.assign(ordered.size(), 0);
  out.sha256.resize(ordered.size());
  for (std::size_t i = 0; i < ordered.size(); ++i) {
    engine::ErectionSegment& s = out.segments[i];
    s.name = ordered[i].name;
    s.order = static_cast<long>(*ordered[i].order);
    const auto scans = store.scansOfSegment(ordered[i].id);  // oldest first
    if (scans.empty()) {
      s.problem = "it has no scan";
      continue;
    }
    const storage::ScanRow& current = scans.back();
    out.scans[i] = current.id;
    out.sha256[i] = current.sha256;
    if (current.design_x) s.design_x = parseDesignX(*current.design_x);
    const auto stored = loadStoredAnalysis(store, current.id);
    if (!stored) {
      s.problem = notAnalysed(store, current.id);
      continue;
    }
    engine::ScanAnalysis& a = out.analyses[i];
    a.axis = vec3(stored->document.at("axis"));
    a.upper = stored->upper;
    a.lower = stored->lower;
    if (a.upper) loadFaceSample(store, current.id, "upper", *a.upper);
    if (a.lower) loadFaceSample(store, current.id, "lower", *a.lower);
    s.analysis = &a;
  }
  engine::ErectionParams params;
  params.tolerances = out.settings.tolerances;
  out.erection = engine::erectTower(out.segments, params);
  out.corrections = engine::correctTower(out.segments, out.erection, out.settings.corrections);
  return out;
}

}  // namespace towerscan::service
