// The SPEC §6 strings of the outcomes.
#include "episode/outcome.h"

namespace pvsim::episode {

const char* ToString(Outcome outcome) {
  switch (outcome) {
    case Outcome::kConverged:
      return "converged";
    case Outcome::kMaxIterations:
      return "max_iterations";
    case Outcome::kStalled:
      return "stalled";
    case Outcome::kDiverged:
      return "diverged";
    case Outcome::kTargetLost:
      return "target_lost";
    case Outcome::kJointLimit:
      return "joint_limit";
    case Outcome::kNumericalFailure:
      return "numerical_failure";
    case Outcome::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

}  // namespace pvsim::episode
