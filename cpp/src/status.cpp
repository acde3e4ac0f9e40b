#include "legstiff/status.hpp"

namespace legstiff {

const char* to_string(Status s) {
  switch (s) {
    case Status::Optimal: return "OPTIMAL";
    case Status::Relaxed: return "RELAXED";
    case Status::Failed: return "FAILED";
    case Status::InvalidInput: return "INVALID_INPUT";
    case Status::Unconstrained: return "UNCONSTRAINED";
  }
  return "UNKNOWN";
}

}  // namespace legstiff
