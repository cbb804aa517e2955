#include "vfkit/sdk/primitive.h"

namespace vfkit {

int error_dimension(ErrorShape shape) noexcept {
  switch (shape) {
    case ErrorShape::none:
      return 0;
    case ErrorShape::halfspace:
      return 1;
    case ErrorShape::polygon:
      return 2;
    case ErrorShape::sphere:
      return 3;
  }
  return 0;
}

const char* to_string(RegionUnit unit) noexcept { return unit == RegionUnit::angle ? "rad" : "m"; }

const char* to_string(ErrorShape shape) noexcept {
  switch (shape) {
    case ErrorShape::none:
      return "none";
    case ErrorShape::halfspace:
      return "halfspace";
    case ErrorShape::polygon:
      return "polygon";
    case ErrorShape::sphere:
      return "sphere";
  }
  return "unknown";
}

double Primitive::nominal_error() const noexcept {
  ErrorValue value;
  error(Vector6::Zero(), value);
  const int dim = error_dimension(shape());
  if (dim == 1) return value.e[0];
  return value.e.head(dim).norm();
}

}  // namespace vfkit
