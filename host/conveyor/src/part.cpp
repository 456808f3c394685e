#include "relay/conveyor/part.hpp"

namespace relay::conveyor {

std::string_view to_string(PartShape shape) {
  switch (shape) {
    case PartShape::kPart:
      return "part";
    case PartShape::kMerged:
      return "merged";
    case PartShape::kIrregular:
      return "irregular";
  }
  return "unknown";
}

}  // namespace relay::conveyor
