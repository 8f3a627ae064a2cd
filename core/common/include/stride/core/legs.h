#pragma once
/// @file
/// Which leg, and which legs carry the robot: the one definition of Side and Phase
/// shared by the model, the estimator, the coordinator and the gait.
/// The numbering is stored in logs and CSV columns (walk_phase, walk_stance):
/// do not renumber. Real-time safe: constants only.

#include <cstdint>

namespace stride::core {

/// A leg. Its index (0 left at +y, 1 right) orders every per-leg array.
enum class Side : std::uint8_t { kLeft = 0, kRight = 1 };

/// Gait phase. The gait and the coordinator use single and double support; the
/// estimator also reports flight (no foot sees load).
enum class Phase : std::uint8_t { kSingleSupport = 0, kDoubleSupport = 1, kFlight = 2 };

}  // namespace stride::core
