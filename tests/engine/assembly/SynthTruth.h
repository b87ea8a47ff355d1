#pragma once
/// Brute-force truth figures of a synthetic pair, shared by the seating tests and
/// bench/seating_bench (header-only, no test framework).

#include "engine/assembly/AssemblyCheck.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/engine/assembly/FaceFixture.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>

namespace towerscan::engine::fixture {

/// Residuals of N+1's truth corners after the 2-D least-squares fit onto N's in N's face
/// plane, the turn by exhaustive search over [-steps, steps] × step_rad; along N's plan x
/// and y.
inline std::array<Eigen::Vector2d, 4> truthResiduals(const SynthPair& pair, int steps,
                                                     double step_rad) {
  const FaceFrame& f = pair.upper.face.frame;
  std::array<Eigen::Vector2d, 4> base;
  std::array<Eigen::Vector2d, 4> next;
  for (std::size_t j = 0; j < 4; ++j) {
    base[j] = f.toPlan(pair.upper.face.corners_mm[j]);
    next[j] = f.toPlan(pair.lower.face.corners_mm[j]);
  }
  return leastSquaresResiduals(next, base, steps, step_rad);
}

/// What the check knows of a synthetic pair besides its faces: each scan's design x (the
/// truth's) and N+1's height from its analysed scan `lower`.
inline AssemblyContext pairHints(const SynthPair& pair, const ScanAnalysis& lower) {
  AssemblyContext hints;
  hints.upper_design_x =
      Eigen::Vector3d(pair.upper.design_to_scan.linear() * Eigen::Vector3d::UnitX());
  hints.lower_design_x =
      Eigen::Vector3d(pair.lower.design_to_scan.linear() * Eigen::Vector3d::UnitX());
  hints.next_height_mm = segmentHeightMm(lower);
  return hints;
}

}  // namespace towerscan::engine::fixture
