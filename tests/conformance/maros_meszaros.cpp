#include "maros_meszaros.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "vfkit/qp_dump.h"
#include "vfkit/sdk/params.h"

namespace vfkit::conformance {
namespace {

const char* const kNames[] = {"CVXQP1_S", "DUAL1",   "DUAL2",    "DUALC1",   "HS118",
                              "HS21",     "HS268",   "HS35",     "HS35MOD",  "HS51",
                              "HS52",     "HS53",    "HS76",     "PRIMALC1", "QAFIRO",
                              "QPCBLEND", "QSCAGR7", "QSHARE2B", "TAME",     "ZECEVIC2"};

std::vector<MarosMeszarosCase> load_all() {
  // The source tree's copy, else the SDK's (share/vfkit/maros_meszaros).
  std::filesystem::path dir = VFKIT_MAROS_MESZAROS_DIR;
  if (!std::filesystem::exists(dir)) dir = VFKIT_MAROS_MESZAROS_INSTALL_DIR;
  std::vector<MarosMeszarosCase> all;
  for (const char* name : kNames) {
    MarosMeszarosCase c;
    c.name = name;
    c.problem = load_problem(dir / (c.name + ".json"));
    std::ifstream in(dir / (c.name + ".expect.json"));
    if (!in) throw std::runtime_error("cannot read " + (dir / (c.name + ".expect.json")).string());
    const Json expect = Json::parse(in);
    if (expect.at("status").get<std::string>() != "optimal")
      throw std::runtime_error(c.name + ": the reference is not optimal");
    const std::vector<double> x = expect.at("x").get<std::vector<double>>();
    if (static_cast<int>(x.size()) != c.problem.shape.n())
      throw std::runtime_error(c.name + ": the reference x has the wrong size");
    c.x_ref = Eigen::Map<const VectorX>(x.data(), static_cast<Eigen::Index>(x.size()));
    c.objective_ref = expect.at("objective").get<double>();
    c.semidefinite = expect.at("note").get<std::string>().find("H PSD") != std::string::npos;
    all.push_back(std::move(c));
  }
  return all;
}

}  // namespace

const std::vector<MarosMeszarosCase>& maros_meszaros_cases() {
  static const std::vector<MarosMeszarosCase> all = load_all();
  return all;
}

MarosMeszarosError maros_meszaros_error(const MarosMeszarosCase& c, const VectorX& x) {
  const Problem& p = c.problem;
  MarosMeszarosError e;
  const double f = 0.5 * x.dot(p.H * x) + p.g.dot(x);
  const double scale = std::abs(c.objective_ref) + 0.5 * std::abs(c.x_ref.dot(p.H * c.x_ref)) +
                       std::abs(p.g.dot(c.x_ref));
  e.objective = std::abs(f - c.objective_ref) / std::max(1.0, scale);
  e.feasibility = relative_violation(p, x);
  e.kkt = kkt_certificate(p, x);
  return e;
}

}  // namespace vfkit::conformance
