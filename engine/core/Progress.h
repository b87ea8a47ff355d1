#pragma once
/// Progress reporting and cooperative cancellation between stages.

#include <functional>
#include <string_view>

namespace towerscan::engine {

/// Called at stage boundaries with the stage name and overall progress in [0, 1].
/// Return false to cancel: the pipeline then throws Error{..., ErrorKind::Cancelled}.
/// May be empty. Called from the thread that runs the pipeline.
using ProgressFn = std::function<bool(std::string_view stage, double progress)>;

}  // namespace towerscan::engine
