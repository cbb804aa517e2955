#pragma once
/// @file params.h
/// Self-describing plugin parameters. A plugin's parameters are a plain struct with in-class
/// defaults and one static `describe(ParamSchema<P>&)` that names each field, its unit, its
/// range and its text. That one function drives JSON reading, defaults, validation,
/// `vfkit plugins` and the README tables:
///
/// @code
/// struct StayOnPointParams {
///   Vector3 point = Vector3::Zero();
///   static void describe(ParamSchema<StayOnPointParams>& s) {
///     s.add("point", &StayOnPointParams::point,
///           {.unit = "m", .description = "reference position x0 in the base frame",
///            .required = true});
///   }
/// };
/// @endcode

#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vfkit/errors.h"
#include "vfkit/types.h"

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

/// Readers shared by every schema: each validates one JSON value against a spec and throws
/// InputError (path = the parameter name) with the value it found.
namespace param_detail {
bool read_bool(const Json& j, const ParamInfo& info);
int read_int(const Json& j, const ParamInfo& info);
double read_number(const Json& j, const ParamInfo& info);
std::string read_string(const Json& j, const ParamInfo& info);
std::string read_choice(const Json& j, const ParamInfo& info);
std::string read_file(const Json& j, const ParamInfo& info, const ParamContext& context);
Vector3 read_vector3(const Json& j, const ParamInfo& info);
std::vector<double> read_vector(const Json& j, const ParamInfo& info);
std::vector<Vector3> read_points(const Json& j, const ParamInfo& info);
void check_array(const Json& j, const ParamInfo& info);
/// Throws for keys of `object` that are not in `infos` (typos must not pass silently).
void check_keys(const Json& object, const std::vector<ParamInfo>& infos);
Json to_json(const Vector3& v);
Json to_json(const std::vector<Vector3>& v);
/// `j` as JSON text for a message: at most 60 characters, invalid UTF-8 replaced.
std::string shown(const Json& j);
ParamInfo make_info(const char* name, ParamType type, const ParamSpec& spec);
}  // namespace param_detail

/// The schema of parameter struct P: built once by P::describe, then used to read JSON into
/// a P (with defaults and validation) and to list the parameters.
template <class P>
class ParamSchema {
 public:
  /// Builds the schema by calling P::describe(*this).
  ParamSchema() { P::describe(*this); }

  /// Declares the parameter `name` stored in `field`; its JSON type follows the field's C++
  /// type (bool, int, double, string, Vector3, vector of numbers, vector of points). The
  /// field's in-class initialiser is the default unless `spec.required`. Returns *this.
  ParamSchema& add(const char* name, bool P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::boolean, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_bool(j, i);
                });
  }
  ParamSchema& add(const char* name, int P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::integer, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_int(j, i);
                });
  }
  ParamSchema& add(const char* name, double P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::number, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_number(j, i);
                });
  }
  ParamSchema& add(const char* name, std::string P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::string, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_string(j, i);
                });
  }
  ParamSchema& add(const char* name, Vector3 P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::vector3, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_vector3(j, i);
                });
  }
  ParamSchema& add(const char* name, std::vector<double> P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::vector, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_vector(j, i);
                });
  }
  ParamSchema& add(const char* name, std::vector<Vector3> P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::points, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext&) {
                  return param_detail::read_points(j, i);
                });
  }
  /// A string restricted to `choices`.
  ParamSchema& choice(const char* name, std::string P::*field, std::vector<std::string> choices,
                      const ParamSpec& spec = {}) {
    return bind(
        name, ParamType::choice, spec, field,
        [](const Json& j, const ParamInfo& i, const ParamContext&) {
          return param_detail::read_choice(j, i);
        },
        std::move(choices));
  }
  /// A path to a file; a relative path is resolved against the folder of the JSON file.
  ParamSchema& file(const char* name, std::string P::*field, const ParamSpec& spec = {}) {
    return bind(name, ParamType::file, spec, field,
                [](const Json& j, const ParamInfo& i, const ParamContext& c) {
                  return param_detail::read_file(j, i, c);
                });
  }
  /// An array of objects, each read with the schema of Q (Q::describe).
  template <class Q>
  ParamSchema& list(const char* name, std::vector<Q> P::*field, const ParamSpec& spec = {}) {
    auto sub = std::make_shared<ParamSchema<Q>>();
    bind(name, ParamType::list, spec, field,
         [sub](const Json& j, const ParamInfo& info, const ParamContext& c) {
           param_detail::check_array(j, info);
           std::vector<Q> items(j.size());
           for (std::size_t k = 0; k < j.size(); ++k) {
             try {
               sub->parse(j[k], items[k], c);
             } catch (const InputError& e) {
               throw e.within(info.name + "[" + std::to_string(k) + "]");
             }
           }
           return items;
         });
    entries_.back().info.fields = sub->infos();
    entries_.back().info.default_value = spec.required ? Json() : Json::array();
    return *this;
  }

  /// One nested object read with the schema of Q; absent and not required: Q's defaults.
  template <class Q>
  ParamSchema& object(const char* name, Q P::*field, const ParamSpec& spec = {}) {
    auto sub = std::make_shared<ParamSchema<Q>>();
    bind(name, ParamType::object, spec, field,
         [sub](const Json& j, const ParamInfo& info, const ParamContext& c) {
           Q value{};
           try {
             if (!j.is_object())
               throw InputError("", "expected an object, got " + param_detail::shown(j));
             sub->parse(j, value, c);
           } catch (const InputError& e) {
             throw e.within(info.name);
           }
           return value;
         });
    entries_.back().info.fields = sub->infos();
    entries_.back().info.default_value = Json();
    return *this;
  }
  /// Any JSON value, kept as it is (a plugin's `params`, read later by the plugin).
  ParamSchema& add(const char* name, Json P::*field, const ParamSpec& spec = {}) {
    bind(name, ParamType::json, spec, field,
         [](const Json& j, const ParamInfo&, const ParamContext&) { return j; });
    entries_.back().info.default_value = Json();
    return *this;
  }

  /// Reads `object` (a JSON object, or null for all defaults) into `out`. Unknown keys,
  /// missing required keys and values out of range throw InputError with the key's path.
  void parse(const Json& object, P& out, const ParamContext& context = {}) const {
    if (!object.is_null() && !object.is_object()) {
      throw InputError("", "expected an object of parameters, got " + param_detail::shown(object));
    }
    std::vector<ParamInfo> all = infos();
    if (object.is_object()) param_detail::check_keys(object, all);
    for (const Entry& e : entries_) {
      const bool present = object.is_object() && object.contains(e.info.name);
      if (!present) {
        if (e.info.required) throw InputError(e.info.name, "required key is missing");
        continue;
      }
      e.read(object.at(e.info.name), out, context);
    }
  }

  /// Reads `object` into a default-constructed P.
  P read(const Json& object, const ParamContext& context = {}) const {
    P out{};
    parse(object, out, context);
    return out;
  }

  /// The parameters with their defaults, as a default-constructed P has them.
  std::vector<ParamInfo> infos() const {
    std::vector<ParamInfo> result;
    for (const Entry& e : entries_) result.push_back(e.info);
    return result;
  }

 private:
  struct Entry {
    ParamInfo info;
    std::function<void(const Json&, P&, const ParamContext&)> read;
  };

  template <class T, class Reader>
  ParamSchema& bind(const char* name, ParamType type, const ParamSpec& spec, T P::*field,
                    Reader reader, std::vector<std::string> choices = {}) {
    Entry e;
    e.info = param_detail::make_info(name, type, spec);
    e.info.choices = std::move(choices);
    if (!spec.required) e.info.default_value = default_json(P{}.*field);
    e.read = [field, reader, info = e.info](const Json& j, P& out, const ParamContext& c) {
      out.*field = reader(j, info, c);
    };
    entries_.push_back(std::move(e));
    return *this;
  }

  template <class T>
  static Json default_json(const T& value) {
    if constexpr (std::is_same_v<T, Vector3> || std::is_same_v<T, std::vector<Vector3>>) {
      return param_detail::to_json(value);
    } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string> ||
                         std::is_same_v<T, std::vector<double>>) {
      return Json(value);
    } else {
      return Json();
    }
  }

  std::vector<Entry> entries_;
};

/// A plugin without parameters.
struct NoParams {
  static void describe(ParamSchema<NoParams>&) {}
};

}  // namespace vfkit
