#pragma once
// Dense end faces for the benches until `towerscan synth` makes them (issue 14).

#include "engine/synth/SegmentSynth.h"

#include <cstddef>
#include <cstdint>

namespace towerscan::bench {

/// Adds `count` points drawn uniformly over the plate ring within `ring_mm` inside the
/// scan's compared face's true outer outline, 1 mm noise across the face plane.
void densifyFace(engine::SynthScan& scan, std::size_t count, std::uint64_t seed,
                 double ring_mm = 60.0);

/// Densifies both scans' compared faces so that `share` of each scan lies on it.
void densifyPair(engine::SynthPair& pair, double share, std::uint64_t seed);

}  // namespace towerscan::bench
