// Setup-time errors and the argument checks that raise them.
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace legstiff {

// Raised for bad configuration or bad arguments; never from the real-time loop.
class Error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

template <typename Derived>
void check_vector(const Eigen::MatrixBase<Derived>& x, Eigen::Index expected, const char* name) {
  if (x.size() != expected)
    throw Error(std::string(name) + " has size " + std::to_string(x.size()) + ", expected " +
                std::to_string(expected));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw Error(std::string(name) + "[" + std::to_string(i) + "] is not finite (" + std::to_string(x[i]) + ")");
}

template <typename Derived>
void check_matrix(const Eigen::MatrixBase<Derived>& x, Eigen::Index rows, Eigen::Index cols, const char* name) {
  if (x.rows() != rows || x.cols() != cols)
    throw Error(std::string(name) + " is " + std::to_string(x.rows()) + "x" + std::to_string(x.cols()) +
                ", expected " + std::to_string(rows) + "x" + std::to_string(cols));
  if (!x.allFinite()) throw Error(std::string(name) + " has non-finite entries");
}

}  // namespace legstiff
