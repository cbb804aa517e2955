#pragma once
/// @file detail/param_readers.h
/// Implementation of ParamSchema (params.h), not an interface: the readers shared by every
/// schema. Each validates one JSON value against a ParamInfo and throws InputError (path = the
/// parameter name) with the value it found.

#include <string>
#include <vector>

#include "vfkit/sdk/param_info.h"
#include "vfkit/sdk/types.h"

namespace vfkit {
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

}  // namespace vfkit
