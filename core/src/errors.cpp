#include "vfkit/sdk/errors.h"

namespace vfkit {

std::string join_path(const std::string& outer, const std::string& inner) {
  if (outer.empty()) return inner;
  if (inner.empty()) return outer;
  if (inner.front() == '[') return outer + inner;
  return outer + "." + inner;
}

InputError::InputError(std::string path, std::string message)
    : InputError(std::string(), std::move(path), std::move(message)) {}

InputError::InputError(std::string file, std::string path, std::string message)
    : std::runtime_error(compose(file, path, message)),
      file_(std::move(file)),
      path_(std::move(path)),
      message_(std::move(message)) {}

std::string InputError::compose(const std::string& file, const std::string& path,
                                const std::string& message) {
  std::string text;
  if (!file.empty()) text += file + ": ";
  if (!path.empty()) text += path + ": ";
  return text + message;
}

InputError InputError::within(const std::string& prefix) const {
  return InputError(file_, join_path(prefix, path_), message_);
}

InputError InputError::in_file(const std::string& file) const {
  return InputError(file, path_, message_);
}

}  // namespace vfkit
