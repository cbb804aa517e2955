#include "vfkit/qp_dump.h"

#include <cmath>
#include <string>
#include <vector>

#include "vfkit/assembly.h"

namespace vfkit {

namespace {

constexpr int kMaxDimension = 10000;

Json bound_json(double v) {
  if (std::abs(v) >= kInfinity) return nullptr;
  return v;
}

Json vector_json(const VectorX& v, bool bounds) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(bounds ? bound_json(v[i]) : Json(v[i]));
  return j;
}

Json matrix_json(const MatrixX& m) {
  Json j = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

const Json& member(const Json& dump, const char* key) {
  if (!dump.contains(key)) throw InputError(key, "required key is missing");
  return dump.at(key);
}

int read_size(const Json& dump, const char* key) {
  const Json& j = member(dump, key);
  if (!j.is_number_integer() || j.get<long long>() < 0 || j.get<long long>() > kMaxDimension) {
    throw InputError(key, "expected an integer in [0, " + std::to_string(kMaxDimension) +
                              "], got " + param_detail::shown(j));
  }
  return j.get<int>();
}

double read_value(const Json& j, const std::string& path, bool bound, double infinite) {
  if (bound && j.is_null()) return infinite;
  if (!j.is_number()) {
    throw InputError(path, std::string("expected a number") + (bound ? " or null" : "") + ", got " +
                               param_detail::shown(j));
  }
  const double v = j.get<double>();
  if (std::isnan(v)) throw InputError(path, "expected a number, got NaN");
  if (bound && std::abs(v) >= kInfinity) return v > 0 ? kInfinity : -kInfinity;
  if (!bound && !std::isfinite(v)) throw InputError(path, "expected a finite number");
  return v;
}

void read_vector(const Json& dump, const char* key, int size, bool bound, double infinite,
                 VectorX& out) {
  const Json& j = member(dump, key);
  if (!j.is_array() || static_cast<int>(j.size()) != size) {
    throw InputError(key, "expected an array of " + std::to_string(size) + " numbers");
  }
  out.resize(size);
  for (int i = 0; i < size; ++i) {
    out[i] = read_value(j[static_cast<std::size_t>(i)],
                        std::string(key) + "[" + std::to_string(i) + "]", bound, infinite);
  }
}

// Checks that `key` is an array of `rows` arrays of `cols` values before anything is sized
// from n and m: a dump of a few bytes claiming n = 10000 must not allocate 800 MB.
void check_matrix_shape(const Json& dump, const char* key, int rows, int cols) {
  const Json& j = member(dump, key);
  if (!j.is_array() || static_cast<int>(j.size()) != rows) {
    throw InputError(key, "expected " + std::to_string(rows) + " rows");
  }
  for (int r = 0; r < rows; ++r) {
    const Json& row = j[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<int>(row.size()) != cols) {
      throw InputError(std::string(key) + "[" + std::to_string(r) + "]",
                       "expected a row of " + std::to_string(cols) + " numbers");
    }
  }
}

void read_matrix(const Json& dump, const char* key, int rows, int cols, MatrixX& out) {
  const Json& j = member(dump, key);
  if (!j.is_array() || static_cast<int>(j.size()) != rows) {
    throw InputError(key, "expected " + std::to_string(rows) + " rows");
  }
  out.resize(rows, cols);
  for (int r = 0; r < rows; ++r) {
    const Json& row = j[static_cast<std::size_t>(r)];
    const std::string path = std::string(key) + "[" + std::to_string(r) + "]";
    if (!row.is_array() || static_cast<int>(row.size()) != cols) {
      throw InputError(path, "expected a row of " + std::to_string(cols) + " numbers");
    }
    for (int c = 0; c < cols; ++c) {
      out(r, c) = read_value(row[static_cast<std::size_t>(c)], path + "[" + std::to_string(c) + "]",
                             false, 0.0);
    }
  }
}

}  // namespace

Json problem_to_json(const Problem& p) {
  if (p.shape.m_nonlinear > 0) {
    throw InputError("",
                     "the problem has nonlinear constraints; only linear problems can be "
                     "dumped (use the linear form)");
  }
  Json slacks = Json::array();
  for (const SlackLink& s : p.slacks) slacks.push_back(Json::array({s.row, s.nonlinear}));
  return {{"n", p.shape.n()},
          {"m", p.shape.m_linear},
          {"n_dq", p.shape.n_dq},
          {"H", matrix_json(p.H)},
          {"g", vector_json(p.g, false)},
          {"A", matrix_json(p.A)},
          {"lbA", vector_json(p.lbA, true)},
          {"ubA", vector_json(p.ubA, true)},
          {"lb", vector_json(p.lb, true)},
          {"ub", vector_json(p.ub, true)},
          {"slacks", slacks}};
}

Problem problem_from_json(const Json& dump) {
  if (!dump.is_object()) throw InputError("", "expected a JSON object (a QP dump)");
  static const char* known[] = {"n",   "m",   "n_dq", "H",  "g",     "A",
                                "lbA", "ubA", "lb",   "ub", "slacks"};
  for (auto it = dump.begin(); it != dump.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) {
      // Every message names a path the reader can see: an empty key is shown as `""`.
      throw InputError(it.key().empty() ? std::string("\"\"") : it.key(),
                       "unknown key (known: n, m, n_dq, H, g, A, lbA, ubA, lb, ub, slacks)");
    }
  }
  const int n = read_size(dump, "n");
  const int m = read_size(dump, "m");
  ProblemShape shape;
  shape.n_dq = n;
  shape.m_linear = m;
  Problem p;
  if (dump.contains("n_dq") && dump.contains("slacks")) {
    const int n_dq = read_size(dump, "n_dq");
    if (n_dq > n) throw InputError("n_dq", "expected at most n = " + std::to_string(n));
    shape.n_dq = n_dq;
    shape.n_slack = n - n_dq;
  }
  check_matrix_shape(dump, "H", n, n);
  check_matrix_shape(dump, "A", m, n);
  p.resize(shape);
  read_matrix(dump, "H", n, n, p.H);
  read_vector(dump, "g", n, false, 0.0, p.g);
  read_matrix(dump, "A", m, n, p.A);
  read_vector(dump, "lbA", m, true, -kInfinity, p.lbA);
  read_vector(dump, "ubA", m, true, kInfinity, p.ubA);
  read_vector(dump, "lb", n, true, -kInfinity, p.lb);
  read_vector(dump, "ub", n, true, kInfinity, p.ub);
  const double scale = 1.0 + (n > 0 ? p.H.cwiseAbs().maxCoeff() : 0.0);  // empty: no max
  for (int r = 0; r < n; ++r) {
    for (int c = r + 1; c < n; ++c) {
      if (std::abs(p.H(r, c) - p.H(c, r)) > 1e-9 * scale) {
        throw InputError("H[" + std::to_string(r) + "][" + std::to_string(c) + "]",
                         "H must be symmetric: H[r][c] differs from H[c][r]");
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (p.lb[i] > p.ub[i]) {
      throw InputError("lb[" + std::to_string(i) + "]", "lower bound exceeds the upper bound");
    }
  }
  for (int r = 0; r < m; ++r) {
    if (p.lbA[r] > p.ubA[r]) {
      throw InputError("lbA[" + std::to_string(r) + "]", "lower bound exceeds the upper bound");
    }
  }
  if (shape.n_slack > 0) {
    const Json& slacks = dump.at("slacks");
    if (!slacks.is_array() || static_cast<int>(slacks.size()) != shape.n_slack) {
      throw InputError("slacks",
                       "expected " + std::to_string(shape.n_slack) + " [row, nonlinear] pairs");
    }
    for (int k = 0; k < shape.n_slack; ++k) {
      const Json& s = slacks[static_cast<std::size_t>(k)];
      const std::string path = "slacks[" + std::to_string(k) + "]";
      if (!s.is_array() || s.size() != 2 || !s[0].is_number_integer() || !s[1].is_boolean() ||
          s[0].get<long long>() < 0 || s[0].get<long long>() >= m || s[1].get<bool>()) {
        throw InputError(path, "expected [row, false] with 0 <= row < m");
      }
      p.slacks[static_cast<std::size_t>(k)] = SlackLink{s[0].get<int>(), false};
    }
    // The structure solvers rely on (problem.h): slack k, variable j = n_dq + k, relaxes only
    // its row with coefficient -1, has a positive diagonal entry of H and no coupling, and no
    // two slacks share a row. A dump that breaks it would make a structure-exploiting solver
    // answer a different problem.
    std::vector<char> row_taken(static_cast<std::size_t>(m), 0);
    for (int k = 0; k < shape.n_slack; ++k) {
      const int j = shape.n_dq + k;
      const int row = p.slacks[static_cast<std::size_t>(k)].row;
      const std::string path = "slacks[" + std::to_string(k) + "]";
      if (row_taken[static_cast<std::size_t>(row)]++) {
        throw InputError(path, "row " + std::to_string(row) + " is relaxed by two slacks");
      }
      bool ok = p.A(row, j) == -1.0 && p.H(j, j) > 0.0;
      for (int r = 0; r < m && ok; ++r) ok = r == row || p.A(r, j) == 0.0;
      for (int i = 0; i < n && ok; ++i) ok = i == j || (p.H(i, j) == 0.0 && p.H(j, i) == 0.0);
      if (!ok) {
        throw InputError(path, "slack variable " + std::to_string(j) +
                                   " must have A = -1 in its row and 0 in every other, H[" +
                                   std::to_string(j) + "][" + std::to_string(j) +
                                   "] > 0 and no other entry in its row and column of H");
      }
    }
  }
  return p;
}

Problem load_problem(const std::filesystem::path& file) {
  const Json dump = read_json_file(file);
  try {
    return problem_from_json(dump);
  } catch (const InputError& e) {
    throw e.in_file(file.string());
  }
}

}  // namespace vfkit
