#pragma once
/// @file param_info.h
/// What is known of one parameter independent of its struct: its JSON shape, its rules
/// (ParamSpec, as a plugin writes them) and its description (ParamInfo, as `vfkit plugins`
/// lists it). params.h builds schemas from these.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace vfkit {

using Json = nlohmann::json;

/// The JSON shape of a parameter.
enum class ParamType {
  boolean,
  integer,
  number,
  string,
  choice,
  file,
  vector3,
  vector,
  points,
  list,    ///< array of objects with their own schema
  object,  ///< one nested object with its own schema
  json,    ///< any JSON value, passed on unread (a plugin's own parameters)
};
/// The type as shown by `vfkit plugins` ("number", "vector3", ...).
const char* to_string(ParamType type) noexcept;

/// Rules and documentation of one parameter. Designated initialisers keep call sites readable.
struct ParamSpec {
  const char* unit = "";         ///< SI unit ("m", "rad", "N", "1" for dimensionless); "" if none.
  const char* description = "";  ///< One sentence; states the frame for geometric quantities.
  std::optional<double> min =
      std::nullopt;  ///< Lower bound on a number (or each element of an array).
  std::optional<double> max =
      std::nullopt;                ///< Upper bound on a number (or each element of an array).
  bool min_exclusive = false;      ///< `min` itself is not allowed.
  bool max_exclusive = false;      ///< `max` itself is not allowed.
  bool required = false;           ///< No default: the key must be present.
  bool nonzero = false;            ///< Vectors: the zero vector is rejected.
  std::size_t min_items = 0;       ///< Arrays: fewest elements.
  std::size_t max_items = 100000;  ///< Arrays: most elements (guards against hostile files).
};

/// What `vfkit plugins` and the loader know of one parameter, independent of the struct.
struct ParamInfo {
  std::string name;
  ParamType type = ParamType::number;
  std::string unit;
  std::string description;
  Json default_value;  ///< null when required
  bool required = false;
  std::optional<double> min, max;
  bool min_exclusive = false, max_exclusive = false;
  bool nonzero = false;
  std::size_t min_items = 0, max_items = 0;
  std::vector<std::string> choices;  ///< for ParamType::choice
  std::vector<ParamInfo> fields;     ///< for ParamType::list: the fields of each element

  /// "(0, inf)", "[3, 256]", "one of: linear, nonlinear", or "" when unrestricted.
  std::string range_text() const;
  /// The entry of `vfkit plugins --json`: name, type, unit, description, default, range.
  Json to_json() const;
};

/// Where a parameter set is read from: relative `file` parameters resolve against `base_dir`.
struct ParamContext {
  std::filesystem::path base_dir;
};

}  // namespace vfkit
