// Basic types shared by the whole core. Positions are stored row-major, (N, 3), so that a
// NumPy array of shape (N, 3) and dtype float64 maps onto them without a copy.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace forcehet {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using PositionsRef = Eigen::Ref<Positions>;
using ConstPositionsRef = Eigen::Ref<const Positions>;
using VectorRef = Eigen::Ref<Eigen::VectorXd>;
using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;

/// Raised for input that breaks a documented precondition; the bindings turn it into ValueError.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Raised when a computation diverges (NaN, runaway energy); the bindings give RuntimeError.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument(message);
}

}  // namespace forcehet
