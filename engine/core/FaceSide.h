#pragma once
/// Which end face of a segment: its upper (towards N+1) or lower one.

namespace towerscan::engine {

enum class FaceSide { Upper, Lower };

}  // namespace towerscan::engine
