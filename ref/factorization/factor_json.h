// The factorization's results as JSON (`lfm factor --json`, `lfm factor --trace --json`): one
// object per trace step and one for a whole factorization, every number at full precision.
// The text forms are the CLI's; these are the machine-readable forms the README documents.
#pragma once

#include "ref/factorization/factorization.h"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <string>

namespace lfm::factor {

// A matrix as an array of rows, a vector as an array.
nlohmann::json matrix_rows_json(const Eigen::MatrixXd& m);
nlohmann::json vector_json(const Eigen::VectorXd& v);

// One trace step: {"kind": "svd"|"power_step"|"power_term"|"nmf_init"|"nmf_step"|"note", ...}.
nlohmann::json trace_step_json(const TraceStep& step);

// A factorization of `a` (read from `file`): sizes, diagnostics, factors, term energy and the
// reconstruction surface * view^T.
nlohmann::json factorization_json(const std::string& file, const Eigen::MatrixXd& a,
                                  const Factorization& f);

}  // namespace lfm::factor
