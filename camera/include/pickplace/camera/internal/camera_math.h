// Small numerical helpers shared by the camera models: the real part of a scalar (double or
// ceres::Jet), polynomials, and root finding. Root finding runs in double on the real parts; the
// models then attach the derivatives with ImplicitRoot (the implicit function theorem).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>

namespace pickplace::camera::internal {

// Cap on Newton iterations; bracketed Newton halves the bracket at worst, so 100 steps reach
// double precision from any bracket of doubles.
inline constexpr int kMaxRootIterations = 100;
// Relative step size at which a root counts as converged: a few ulps.
inline constexpr double kRootRelativeTolerance = 4.0 * std::numeric_limits<double>::epsilon();
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The value of a scalar: itself for arithmetic types, the real part for ceres::Jet (also nested).
template <typename T>
double ScalarPart(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return ScalarPart(x.a);
  }
}

// A root x0 of g(x; q), found in double, as a T that carries dx/dq. For doubles that is x0; for
// Jets the implicit function theorem gives dx = -dg / g_x, the derivative part of one Newton
// step -g / g_x from x0 (g ~ 0 there), while the value stays exactly x0, so Jets and doubles
// agree bit for bit. `g` and `g_x` are g and dg/dx at x0 evaluated in T. (Nested Jets keep only
// the outer derivatives.)
template <typename T>
T ImplicitRoot(double x0, const T& g, const T& g_x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return T(x0);
  } else {
    T x = -g / g_x;
    x.a = x0;
    return x;
  }
}

// sum_i c[i] x^i, by Horner's rule.
template <typename T, typename C, std::size_t N>
T EvalPolynomial(const std::array<C, N>& c, const T& x) {
  T value = T(c[N - 1]);
  for (std::size_t i = N - 1; i-- > 0;) value = value * x + c[i];
  return value;
}

// The root of a function that changes sign exactly once on [lo, hi] (e.g. a monotone one).
// `fn(x, &f, &df)` evaluates the function and its derivative; `f_lo_positive` is the sign of
// f(lo). Newton steps from `x0`, with bisection whenever a step would leave the shrinking bracket
// or would not at least halve the step before last (Numerical Recipes' rtsafe), so it always
// converges: quadratically near a simple root, and never slower than bisection.
template <typename Fn>
double SolveBracketed(const Fn& fn, double lo, double hi, bool f_lo_positive, double x0) {
  double x = (x0 > lo && x0 < hi) ? x0 : 0.5 * (lo + hi);
  double step_before_last = hi - lo;
  double step = step_before_last;
  double f = 0.0;
  double df = 0.0;
  fn(x, &f, &df);
  for (int i = 0; i < kMaxRootIterations; ++i) {
    if (f == 0.0) return x;
    if ((f > 0.0) == f_lo_positive) {
      lo = x;
    } else {
      hi = x;
    }
    const double newton = x - f / df;
    const bool newton_inside = newton > lo && newton < hi;  // false for df == 0 and NaN
    if (newton_inside && std::abs(2.0 * f) <= std::abs(step_before_last * df)) {
      step_before_last = step;
      step = x - newton;
      x = newton;
    } else {
      step_before_last = step;
      step = 0.5 * (hi - lo);
      x = lo + step;
    }
    if (std::abs(step) <= kRootRelativeTolerance * std::abs(x) ||
        hi - lo <= kRootRelativeTolerance * std::abs(x)) {
      return x;
    }
    fn(x, &f, &df);
  }
  return x;
}

// Real roots of the polynomial sum_i c[i] x^i (N coefficients) in the half-open interval
// (lo, hi], ascending, written to roots[0..count). Exact isolation: the roots of the derivative
// (found recursively) split [lo, hi] into intervals where the polynomial is monotone, each holding
// at most one root, found by SolveBracketed.
template <std::size_t N>
int RealRootsInInterval(const std::array<double, N>& c, double lo, double hi, double* roots) {
  static_assert(N >= 1);
  if constexpr (N == 1) {
    return 0;  // a constant: no isolated roots
  } else if constexpr (N == 2) {
    if (c[1] == 0.0) return 0;
    const double x = -c[0] / c[1];
    if (x > lo && x <= hi) {
      roots[0] = x;
      return 1;
    }
    return 0;
  } else {
    std::array<double, N - 1> derivative;
    for (std::size_t i = 0; i + 1 < N; ++i) derivative[i] = static_cast<double>(i + 1) * c[i + 1];
    std::array<double, N - 1> critical;  // at most N - 2 are used
    const int num_critical = RealRootsInInterval(derivative, lo, hi, critical.data());
    int count = 0;
    double a = lo;
    double pa = EvalPolynomial(c, lo);
    for (int k = 0; k <= num_critical; ++k) {
      const double b = k < num_critical ? critical[k] : hi;
      if (b <= a) continue;
      const double pb = EvalPolynomial(c, b);
      if (pb == 0.0) {
        roots[count++] = b;
      } else if (pa != 0.0 && (pa > 0.0) != (pb > 0.0)) {
        const auto fn = [&](double x, double* f, double* df) {
          *f = EvalPolynomial(c, x);
          *df = EvalPolynomial(derivative, x);
        };
        roots[count++] = SolveBracketed(fn, a, b, pa > 0.0, 0.5 * (a + b));
      }
      a = b;
      pa = pb;
    }
    return count;
  }
}

// Cauchy's bound: every root x of sum_i c[i] x^i has |x| <= 1 + max_i |c[i] / c[n]| with c[n]
// the highest non-zero coefficient; 0 for a non-zero constant (no roots).
template <std::size_t N>
double RootMagnitudeBound(const std::array<double, N>& c) {
  std::size_t n = N - 1;
  while (n > 0 && c[n] == 0.0) --n;
  if (n == 0) return 0.0;
  double max_ratio = 0.0;
  for (std::size_t i = 0; i < n; ++i) max_ratio = std::max(max_ratio, std::abs(c[i] / c[n]));
  return 1.0 + max_ratio;
}

// The smallest root of sum_i c[i] x^i in (0, hi], or +infinity when there is none.
template <std::size_t N>
double SmallestPositiveRoot(const std::array<double, N>& c, double hi = kInfinity) {
  hi = std::min(hi, RootMagnitudeBound(c));
  std::array<double, N> roots;
  if (!(hi > 0.0) || RealRootsInInterval(c, 0.0, hi, roots.data()) == 0) return kInfinity;
  return roots[0];
}

template <typename S>
S Determinant2x2(const Eigen::Matrix<S, 2, 2>& a) {
  return a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
}

// A^-1 b for a 2x2 matrix, by Cramer's rule (well conditioned for the distortion Jacobians the
// models invert, which stay close to the identity times a scale).
template <typename S>
Eigen::Matrix<S, 2, 1> Solve2x2(const Eigen::Matrix<S, 2, 2>& a, const Eigen::Matrix<S, 2, 1>& b) {
  const S det = Determinant2x2(a);
  return Eigen::Matrix<S, 2, 1>((a(1, 1) * b[0] - a(0, 1) * b[1]) / det,
                                (a(0, 0) * b[1] - a(1, 0) * b[0]) / det);
}

// "parameter 'fx' must be > 0, got -3": for the models' ParamsAreValid().
std::string BadParamMessage(const char* name, const char* requirement, double value);

}  // namespace pickplace::camera::internal
