#include "vfkit/sdk/robot.h"

#include "vfkit/sdk/errors.h"

namespace vfkit {

int Robot::link_index(std::string_view name) const {
  const std::vector<std::string>& names = link_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InputError("", "unknown link '" + std::string(name) + "' (links: " + known + ")");
}

bool Robot::set_configuration(const Eigen::Ref<const VectorX>& q) noexcept {
  if (q.size() != dof() || !q.allFinite()) return false;
  return do_set_configuration(q);
}

}  // namespace vfkit
