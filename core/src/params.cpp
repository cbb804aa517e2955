#include "vfkit/sdk/params.h"

#include <cmath>
#include <sstream>

namespace vfkit {

const char* to_string(ParamType type) noexcept {
  switch (type) {
    case ParamType::boolean:
      return "boolean";
    case ParamType::integer:
      return "integer";
    case ParamType::number:
      return "number";
    case ParamType::string:
      return "string";
    case ParamType::choice:
      return "choice";
    case ParamType::file:
      return "file";
    case ParamType::vector3:
      return "vector3";
    case ParamType::vector:
      return "vector";
    case ParamType::points:
      return "points";
    case ParamType::list:
      return "list";
    case ParamType::object:
      return "object";
    case ParamType::json:
      return "json";
  }
  return "unknown";
}

namespace {

using param_detail::shown;

std::string format_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

bool has_range(const ParamInfo& info) { return info.min.has_value() || info.max.has_value(); }

// "a number > 0", "a number in [0, 1]"...
std::string expectation(const ParamInfo& info, const char* noun) {
  const bool vowel = std::string("aeiou").find(noun[0]) != std::string::npos;
  std::string what = std::string(vowel ? "an " : "a ") + noun;
  if (info.min && !info.max) {
    if (*info.min == 0.0 && info.min_exclusive) return std::string("a positive ") + noun;
    if (*info.min == 0.0) return std::string("a non-negative ") + noun;
    return what + (info.min_exclusive ? " > " : " >= ") + format_number(*info.min);
  }
  if (info.max && !info.min) {
    return what + (info.max_exclusive ? " < " : " <= ") + format_number(*info.max);
  }
  if (info.min && info.max) return what + " in " + info.range_text();
  return what;
}

bool in_range(double v, const ParamInfo& info) {
  if (!std::isfinite(v)) return false;
  if (info.min && (info.min_exclusive ? v <= *info.min : v < *info.min)) return false;
  if (info.max && (info.max_exclusive ? v >= *info.max : v > *info.max)) return false;
  return true;
}

double element(const Json& j, const ParamInfo& info, const std::string& path, const char* noun) {
  if (!j.is_number()) {
    throw InputError(path, "expected " + expectation(info, noun) + ", got " + shown(j));
  }
  double v = j.get<double>();
  if (!in_range(v, info)) {
    throw InputError(path, "expected " + expectation(info, noun) + ", got " + shown(j));
  }
  return v;
}

}  // namespace

std::string ParamInfo::range_text() const {
  if (type == ParamType::choice) {
    std::string text = "one of:";
    for (std::size_t i = 0; i < choices.size(); ++i) text += (i ? ", " : " ") + choices[i];
    return text;
  }
  if (!has_range(*this)) return "";
  std::string text = min ? (min_exclusive ? "(" : "[") + format_number(*min) : "(-inf";
  text += ", ";
  text += max ? format_number(*max) + (max_exclusive ? ")" : "]") : "inf)";
  return text;
}

Json ParamInfo::to_json() const {
  Json j = {{"name", name},
            {"type", to_string(type)},
            {"unit", unit},
            {"required", required},
            {"default", default_value},
            {"range", range_text()},
            {"description", description}};
  if (!fields.empty()) {
    Json f = Json::array();
    for (const ParamInfo& field : fields) f.push_back(field.to_json());
    j["fields"] = f;
  }
  return j;
}

namespace param_detail {

// JSON values in messages are shortened: a hostile file must not produce a megabyte line (and
// invalid UTF-8 is replaced, not thrown).
std::string shown(const Json& j) {
  // nlohmann writes NaN and infinities as null; a struct checked in memory can hold them.
  if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    return std::isnan(j.get<double>()) ? "nan" : format_number(j.get<double>());
  }
  std::string text = j.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

ParamInfo make_info(const char* name, ParamType type, const ParamSpec& spec) {
  ParamInfo info;
  info.name = name;
  info.type = type;
  info.unit = spec.unit;
  info.description = spec.description;
  info.required = spec.required;
  info.min = spec.min;
  info.max = spec.max;
  info.min_exclusive = spec.min_exclusive;
  info.max_exclusive = spec.max_exclusive;
  info.nonzero = spec.nonzero;
  info.min_items = spec.min_items;
  info.max_items = spec.max_items;
  return info;
}

bool read_bool(const Json& j, const ParamInfo& info) {
  if (!j.is_boolean()) throw InputError(info.name, "expected true or false, got " + shown(j));
  return j.get<bool>();
}

int read_int(const Json& j, const ParamInfo& info) {
  const bool integral = j.is_number_integer() ||
                        (j.is_number_float() && std::floor(j.get<double>()) == j.get<double>());
  if (!j.is_number() || !integral || std::abs(j.get<double>()) > 1e9) {
    throw InputError(info.name, "expected " + expectation(info, "integer") + ", got " + shown(j));
  }
  double v = j.get<double>();
  if (!in_range(v, info)) {
    throw InputError(info.name, "expected " + expectation(info, "integer") + ", got " + shown(j));
  }
  return static_cast<int>(v);
}

double read_number(const Json& j, const ParamInfo& info) {
  return element(j, info, info.name, "number");
}

std::string read_string(const Json& j, const ParamInfo& info) {
  if (!j.is_string()) throw InputError(info.name, "expected a string, got " + shown(j));
  std::string s = j.get<std::string>();
  if (info.required && s.empty()) throw InputError(info.name, "expected a non-empty string");
  return s;
}

std::string read_choice(const Json& j, const ParamInfo& info) {
  if (j.is_string()) {
    for (const std::string& c : info.choices) {
      if (j.get<std::string>() == c) return c;
    }
  }
  throw InputError(info.name, "expected " + info.range_text() + "; got " + shown(j));
}

std::string read_file(const Json& j, const ParamInfo& info, const ParamContext& context) {
  if (!j.is_string() || j.get<std::string>().empty()) {
    throw InputError(info.name, "expected a file path (string), got " + shown(j));
  }
  std::filesystem::path p(j.get<std::string>());
  if (p.is_relative() && !context.base_dir.empty()) p = context.base_dir / p;
  return p.lexically_normal().string();
}

void check_array(const Json& j, const ParamInfo& info) {
  if (!j.is_array()) throw InputError(info.name, "expected an array, got " + shown(j));
  if (j.size() < info.min_items) {
    throw InputError(info.name, "expected at least " + std::to_string(info.min_items) +
                                    " element(s), got " + std::to_string(j.size()));
  }
  if (j.size() > info.max_items) {
    throw InputError(info.name, "expected at most " + std::to_string(info.max_items) +
                                    " elements, got " + std::to_string(j.size()));
  }
}

Vector3 read_vector3(const Json& j, const ParamInfo& info) {
  if (!j.is_array() || j.size() != 3) {
    throw InputError(info.name, "expected an array of 3 numbers, got " + shown(j));
  }
  Vector3 v;
  for (int k = 0; k < 3; ++k) {
    v[k] = element(j[k], info, info.name + "[" + std::to_string(k) + "]", "number");
  }
  // A direction is normalised by its plugin: a norm that overflows (components ~1e154 and
  // up) would normalise to the zero vector and silently switch the fixture off.
  if (info.nonzero && v.norm() < 1e-12) {
    throw InputError(info.name, "expected a non-zero vector, got " + shown(j));
  }
  if (info.nonzero && !std::isfinite(v.norm())) {
    throw InputError(info.name,
                     "expected a direction whose length is finite (components below "
                     "1e150), got " +
                         shown(j));
  }
  return v;
}

std::vector<double> read_vector(const Json& j, const ParamInfo& info) {
  // A bare number is a list of one (`"max_joint_step": 0.05`: one value for every joint).
  if (j.is_number()) return {element(j, info, info.name, "number")};
  check_array(j, info);
  std::vector<double> v(j.size());
  for (std::size_t k = 0; k < j.size(); ++k) {
    v[k] = element(j[k], info, info.name + "[" + std::to_string(k) + "]", "number");
  }
  return v;
}

std::vector<Vector3> read_points(const Json& j, const ParamInfo& info) {
  check_array(j, info);
  std::vector<Vector3> points(j.size());
  ParamInfo each = info;
  each.nonzero = false;
  for (std::size_t k = 0; k < j.size(); ++k) {
    each.name = info.name + "[" + std::to_string(k) + "]";
    points[k] = read_vector3(j[k], each);
  }
  return points;
}

void check_keys(const Json& object, const std::vector<ParamInfo>& infos) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool known = false;
    for (const ParamInfo& info : infos) known = known || info.name == it.key();
    if (!known) {
      std::string list;
      for (const ParamInfo& info : infos) list += (list.empty() ? "" : ", ") + info.name;
      // Every message names a path the reader can see: an empty key is shown as `""`.
      throw InputError(it.key().empty() ? std::string("\"\"") : it.key(),
                       "unknown key (known: " + (list.empty() ? "none" : list) + ")");
    }
  }
}

Json to_json(const Vector3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json to_json(const std::vector<Vector3>& v) {
  Json j = Json::array();
  for (const Vector3& p : v) j.push_back(to_json(p));
  return j;
}

}  // namespace param_detail
}  // namespace vfkit
