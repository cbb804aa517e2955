#pragma once
/// @file errors.h
/// The two error types users see. Both are thrown only while a fixture is being built
/// (parse, load, configure); the real-time cycle reports a status instead.

#include <stdexcept>
#include <string>

namespace vfkit {

/// Bad user input: a JSON value, a parameter, a file. Carries the file and the JSON path so
/// that what() reads `retina.json: fixtures[1].params.epsilon: expected a positive number, got -1`.
class InputError : public std::runtime_error {
 public:
  /// @param path JSON path of the offending value relative to the object being read
  ///        (`params.epsilon`, `[3].x`), or empty for the whole document.
  /// @param message what is wrong, with the value that was found.
  InputError(std::string path, std::string message);

  /// The same error seen from an enclosing object: `prefix` is prepended to the path
  /// (`fixtures[1]` + `params.epsilon` -> `fixtures[1].params.epsilon`).
  [[nodiscard]] InputError within(const std::string& prefix) const;
  /// The same error with the file it came from; what() then starts with `file: `.
  [[nodiscard]] InputError in_file(const std::string& file) const;

  /// The JSON path of the offending value (may be empty).
  const std::string& path() const noexcept { return path_; }
  /// What is wrong, without file and path.
  const std::string& message() const noexcept { return message_; }
  /// The file the value came from (may be empty).
  const std::string& file() const noexcept { return file_; }

 private:
  InputError(std::string file, std::string path, std::string message);
  static std::string compose(const std::string& file, const std::string& path,
                             const std::string& message);
  std::string file_;
  std::string path_;
  std::string message_;
};

/// A plugin that cannot be found, loaded or trusted. what() names the library file.
class PluginError : public std::runtime_error {
 public:
  /// @param message the whole text, naming the library file.
  explicit PluginError(const std::string& message) : std::runtime_error(message) {}
};

/// Joins JSON path components: `join_path("fixtures[1]", "params")` -> `fixtures[1].params`,
/// `join_path("fixtures", "[1]")` -> `fixtures[1]`.
std::string join_path(const std::string& outer, const std::string& inner);

}  // namespace vfkit
