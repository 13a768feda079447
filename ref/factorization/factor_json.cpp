#include "ref/factorization/factor_json.h"

#include <nlohmann/json.hpp>

namespace lfm::factor {

using nlohmann::json;

json matrix_rows_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

json vector_json(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

json trace_step_json(const TraceStep& s) {
  json j;
  switch (s.kind) {
    case TraceStep::Kind::svd_result:
      j = {{"kind", "svd"}, {"singular_values", vector_json(s.values)},
           {"u", matrix_rows_json(s.surface)}, {"v", matrix_rows_json(s.view)}};
      break;
    case TraceStep::Kind::power_step:
    case TraceStep::Kind::power_term:
      j = {{"kind", s.kind == TraceStep::Kind::power_step ? "power_step" : "power_term"},
           {"term", s.term + 1}, {"iteration", s.iteration}, {"rayleigh", s.rayleigh},
           {"change", s.change}, {"v", vector_json(s.vector)}};
      if (s.kind == TraceStep::Kind::power_term) j["rel_error"] = s.rel_error;
      break;
    case TraceStep::Kind::nmf_init:
    case TraceStep::Kind::nmf_step:
      j = {{"kind", s.kind == TraceStep::Kind::nmf_init ? "nmf_init" : "nmf_step"},
           {"iteration", s.iteration}, {"rel_error", s.rel_error}, {"decrease", s.change},
           {"w", matrix_rows_json(s.surface)}, {"h", matrix_rows_json(s.view)}};
      break;
    case TraceStep::Kind::note: j = {{"kind", "note"}, {"text", s.text}}; break;
  }
  return j;
}

json factorization_json(const std::string& file, const Eigen::MatrixXd& a, const Factorization& f) {
  const FactorDiagnostics& d = f.diag;
  return {{"file", file},
          {"rows", a.rows()},
          {"cols", a.cols()},
          {"method", d.method},
          {"solver", d.solver},
          {"rank", d.rank},
          {"iterations", d.iterations},
          {"term_iterations", d.term_iterations},
          {"converged", d.converged},
          {"fallback", d.fallback},
          {"note", d.note},
          {"rel_error", d.rel_error},
          {"bound", d.eckart_young_bound},
          {"term_energy", f.term_energy},
          {"singular_values", vector_json(d.singular_values)},
          {"sign_rule", kSignRule},
          {"surface", matrix_rows_json(f.surface)},
          {"view", matrix_rows_json(f.view)},
          {"reconstruction", matrix_rows_json(f.reconstruction())}};
}

}  // namespace lfm::factor
