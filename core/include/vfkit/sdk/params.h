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
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vfkit/sdk/detail/param_readers.h"
#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/param_info.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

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
  /// A number that may be absent (no default: the struct's code says what absence means).
  ParamSchema& add(const char* name, std::optional<double> P::*field, const ParamSpec& spec = {}) {
    bind(name, ParamType::number, spec, field,
         [](const Json& j, const ParamInfo& i, const ParamContext&) {
           return std::optional<double>(param_detail::read_number(j, i));
         });
    entries_.back().check = [field, info = entries_.back().info](const P& p) {
      if (p.*field) param_detail::read_number(Json(*(p.*field)), info);
    };
    return *this;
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
  /// An enumeration, written in the file as one of the words of `names`; values of E missing
  /// from `names` cannot be read (an in-memory struct holding one fails check()).
  template <class E>
  ParamSchema& choice(const char* name, E P::*field, std::vector<std::pair<std::string, E>> names,
                      const ParamSpec& spec = {}) {
    static_assert(std::is_enum_v<E>, "choice() stores a word in a string or an enumeration");
    std::vector<std::string> words;
    for (const auto& entry : names) words.push_back(entry.first);
    bind(
        name, ParamType::choice, spec, field,
        [names](const Json& j, const ParamInfo& i, const ParamContext&) {
          const std::string word = param_detail::read_choice(j, i);
          for (const auto& [w, value] : names) {
            if (w == word) return value;
          }
          return names.front().second;  // not reached: read_choice accepts only these words
        },
        words);
    Entry& e = entries_.back();
    const E fallback = P{}.*field;
    for (const auto& [w, value] : names) {
      if (!spec.required && value == fallback) e.info.default_value = w;
    }
    e.check = [field, names, info = e.info](const P& p) {
      for (const auto& entry : names) {
        if (entry.second == p.*field) return;
      }
      std::string got = std::to_string(static_cast<long long>(p.*field));
      if constexpr (requires { to_string(p.*field); }) got = to_string(p.*field);
      throw InputError(info.name, "expected " + info.range_text() + "; got " + got);
    };
    return *this;
  }
  /// A path to a file; a relative path is resolved against the folder of the JSON file.
  ParamSchema& file(const char* name, std::string P::*field, const ParamSpec& spec = {}) {
    bind(name, ParamType::file, spec, field,
         [](const Json& j, const ParamInfo& i, const ParamContext& c) {
           return param_detail::read_file(j, i, c);
         });
    entries_.back().check = [field, info = entries_.back().info](const P& p) {
      if (info.required || !(p.*field).empty()) param_detail::read_file(p.*field, info, {});
    };
    return *this;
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
    entries_.back().check = [field, sub, info = entries_.back().info](const P& p) {
      param_detail::check_array(Json::array_t((p.*field).size()), info);
      for (std::size_t k = 0; k < (p.*field).size(); ++k) {
        try {
          sub->check((p.*field)[k]);
        } catch (const InputError& e) {
          throw e.within(info.name + "[" + std::to_string(k) + "]");
        }
      }
    };
    return *this;
  }

  /// One nested object read with the schema of Q; absent and not required: Q's defaults.
  template <class Q>
  ParamSchema& object(const char* name, Q P::*field, const ParamSpec& spec = {}) {
    auto sub = std::make_shared<ParamSchema<Q>>();
    bind(name, ParamType::object, spec, field,
         [sub](const Json& j, const ParamInfo& info, const ParamContext& c) {
           return sub->read_within(j, info.name, c);
         });
    entries_.back().info.fields = sub->infos();
    entries_.back().info.default_value = Json();
    entries_.back().check = [field, sub, name = std::string(name)](const P& p) {
      sub->check_within(p.*field, name);
    };
    return *this;
  }
  /// One nested object that may be absent (std::nullopt), read with the schema of Q.
  template <class Q>
  ParamSchema& object(const char* name, std::optional<Q> P::*field, const ParamSpec& spec = {}) {
    auto sub = std::make_shared<ParamSchema<Q>>();
    bind(name, ParamType::object, spec, field,
         [sub](const Json& j, const ParamInfo& info, const ParamContext& c) {
           return std::optional<Q>(sub->read_within(j, info.name, c));
         });
    entries_.back().info.fields = sub->infos();
    entries_.back().info.default_value = Json();
    entries_.back().check = [field, sub, name = std::string(name)](const P& p) {
      if (p.*field) sub->check_within(*(p.*field), name);
    };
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

  /// Checks a P built in code by the rules parse() applies to a file: ranges, choices,
  /// required strings not empty, sizes of arrays, nested entries. Throws InputError with the
  /// key's path. Relative `file` paths are taken as they are.
  void check(const P& value) const {
    for (const Entry& e : entries_) e.check(value);
  }

  /// read() and check() for an entry nested under `name`: messages carry `name.` in front.
  P read_within(const Json& object, const std::string& name, const ParamContext& context) const {
    try {
      if (!object.is_object())
        throw InputError("", "expected an object, got " + param_detail::shown(object));
      return read(object, context);
    } catch (const InputError& e) {
      throw e.within(name);
    }
  }
  void check_within(const P& value, const std::string& name) const {
    try {
      check(value);
    } catch (const InputError& e) {
      throw e.within(name);
    }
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
    /// Throws if the field of a P does not satisfy `info` (check()).
    std::function<void(const P&)> check;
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
    // The value as the file would have it, read back by the same reader. Types without a
    // JSON form here (enumerations, lists, objects) get their own check from their method.
    e.check = [field, reader, info = e.info](const P& p) {
      const Json j = default_json(p.*field);
      if (!j.is_null()) reader(j, info, ParamContext{});
    };
    entries_.push_back(std::move(e));
    return *this;
  }

  // A field's value as JSON (its default when given P{}); null for types that have no JSON
  // form here.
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
