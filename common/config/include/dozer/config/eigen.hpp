// dozer::config support for fixed-size Eigen column vectors (Eigen::Vector3d and friends):
// written in YAML as a sequence of exactly N numbers, e.g. `p_VS_V: [1.2, 0.0, 2.1]`.
// Include this header next to dozer/config/config.hpp where a config struct has such a member.
#pragma once

#include <Eigen/Core>

#include "dozer/config/config.hpp"

namespace dozer::config::detail {

template <class Scalar, int N, int Options, int MaxRows, int MaxCols>
requires(N > 0) struct Codec<Eigen::Matrix<Scalar, N, 1, Options, MaxRows, MaxCols>> {
  using Vector = Eigen::Matrix<Scalar, N, 1, Options, MaxRows, MaxCols>;
  static void decode(const Value& v, Vector& out) {
    v.expect_sequence("a sequence", N);
    Vector result = out;
    for (int i = 0; i < N; ++i) {
      Codec<Scalar>::decode(v.element(static_cast<std::size_t>(i)), result[i]);
    }
    out = result;
  }
  static YAML::Node encode(const Vector& x) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (int i = 0; i < N; ++i) n.push_back(Codec<Scalar>::encode(x[i]));
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  }
};

}  // namespace dozer::config::detail
