#pragma once
/// Which end face of a segment: shared by the face extraction and the analysis.

namespace towerscan::engine {

enum class FaceSide { Upper, Lower };

}  // namespace towerscan::engine
