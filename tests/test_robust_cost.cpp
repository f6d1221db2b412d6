#include "lcec/pose/robust_cost.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "lcec/core/random.hpp"
#include "test_helpers.hpp"

using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::tolerance;

namespace {

constexpr double kE = 2.718281828459045;

/// |a - b| <= tol * max(1, |b|)
template <class S>
void check_relative(S a, double b, double tol) {
  const double diff = std::abs(static_cast<double>(a) - b);
  CHECK_MESSAGE(diff <= tol * std::max(1.0, std::abs(b)), "got " << static_cast<double>(a) << ", expected " << b);
}

/// weight(eps) * eps must equal rho'(eps), taken by central differences.
template <class S, class Loss>
void check_weight_is_derivative_over_eps(const Loss& loss, const std::vector<double>& residuals) {
  const S h = tolerance<S>(1e-2, 1e-5);
  const double tol = tolerance<S>(2e-3, 1e-7);
  for (double eps_d : residuals) {
    const S eps = static_cast<S>(eps_d);
    const S derivative = (loss.rho(S(eps + h)) - loss.rho(S(eps - h))) / (S(2) * h);
    const S from_weight = loss.weight(eps) * eps;
    CAPTURE(eps_d);
    check_relative(from_weight, static_cast<double>(derivative), tol);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("SquaredLoss: rho = eps^2 / 2, weight 1", S, float, double) {
  const lcec::SquaredLoss loss;
  check_relative(loss.rho(S(3)), 4.5, 1e-7);
  check_relative(loss.rho(S(0)), 0.0, 1e-7);
  check_relative(loss.weight(S(0)), 1.0, 1e-7);
  check_relative(loss.weight(S(250)), 1.0, 1e-7);
  check_weight_is_derivative_over_eps<S>(loss, {0.3, 1.7, 7.0, 40.0});
}

TEST_CASE_TEMPLATE("HuberLoss: quadratic up to delta, linear beyond, continuous at delta", S, float, double) {
  const lcec::HuberLoss loss{2.0};
  check_relative(loss.rho(S(1)), 0.5, 1e-7);
  check_relative(loss.rho(S(2)), 2.0, 1e-7);  // both branches give 2 at delta
  check_relative(loss.rho(S(3)), 4.0, 1e-7);  // 2 (3 - 1)
  check_relative(loss.weight(S(1)), 1.0, 1e-7);
  check_relative(loss.weight(S(3)), 2.0 / 3.0, 1e-7);
  check_relative(loss.weight(S(0)), 1.0, 1e-7);
  check_weight_is_derivative_over_eps<S>(loss, {0.3, 1.7, 2.5, 7.0, 40.0});
}

TEST_CASE_TEMPLATE("CauchyLoss: c^2/2 log(1 + (eps/c)^2), weight 1 / (1 + (eps/c)^2)", S, float, double) {
  const lcec::CauchyLoss loss{2.0};
  check_relative(loss.rho(S(2)), 1.3862943611198906, 1e-6);  // 2 ln 2
  check_relative(loss.rho(S(6)), 4.605170185988092, 1e-6);   // 2 ln 10
  check_relative(loss.weight(S(2)), 0.5, 1e-7);
  check_relative(loss.weight(S(6)), 0.1, 1e-6);
  check_relative(loss.weight(S(0)), 1.0, 1e-7);
  check_weight_is_derivative_over_eps<S>(loss, {0.3, 1.7, 2.5, 7.0, 40.0});
}

TEST_CASE_TEMPLATE("DepthWeightedLoss: Eq. (8) with the guard", S, float, double) {
  const lcec::DepthWeightedLoss loss{10.0, 1.0};
  // eps = sqrt(24): eps_s = sqrt(24 + 1) = 5, rho = 5 / 15 - 1 / 11 = 8 / 33, weight = 10 / (5 * 15^2)
  const S eps = std::sqrt(S(24));
  check_relative(loss.rho(eps), 8.0 / 33.0, 1e-6);
  check_relative(loss.weight(eps), 0.008888888888888889, 1e-6);
  check_relative(loss.G(eps, S(2)), 16.0 / 33.0, 1e-6);
  // at eps = 0 the guard keeps the weight finite: eps_s = 1, weight = 10 / 121; rho(0) = 0
  check_relative(loss.rho(S(0)), 0.0, 1e-7);
  check_relative(loss.weight(S(0)), 0.08264462809917356, 1e-6);
  CHECK(std::isfinite(static_cast<double>(loss.weight(S(0)))));
  // bounded: rho < 1 for any residual
  CHECK(loss.rho(S(1e6)) < S(1));
  check_weight_is_derivative_over_eps<S>(loss, {0.3, 1.7, 2.5, 7.0, 40.0});

  // with a vanishing guard G is the paper's eps (e - K) / (H + eps): G(10) = (e - K) / 2
  const lcec::DepthWeightedLoss paper{10.0, 1e-12};
  check_relative(paper.G(S(10), S(kE - 1)), (kE - 1) / 2, tolerance<S>(1e-6, 1e-12));
  check_relative(paper.G(S(30), S(kE)), kE * 30 / 40, tolerance<S>(1e-6, 1e-12));
}

namespace {

/// from_squared_norm(eps^2) must give rho(eps) and weight(eps).
template <class S, class Loss>
void check_fast_path(const Loss& loss) {
  const double tol = tolerance<S>(1e-6, 1e-14);
  for (double eps_d : {0.0, 0.3, 1.0, 1.7, 2.0, 2.5, 7.0, 40.0, 1e4}) {
    const S eps = static_cast<S>(eps_d);
    S rho = -1, weight = -1;
    loss.from_squared_norm(S(eps * eps), rho, weight);
    CAPTURE(eps_d);
    check_relative(rho, static_cast<double>(loss.rho(eps)), tol);
    check_relative(weight, static_cast<double>(loss.weight(eps)), tol);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("losses: the from_squared_norm fast path agrees with rho and weight", S, float, double) {
  check_fast_path<S>(lcec::SquaredLoss{});
  check_fast_path<S>(lcec::HuberLoss{2.0});
  check_fast_path<S>(lcec::CauchyLoss{2.0});
  check_fast_path<S>(lcec::DepthWeightedLoss{10.0, 1.0});
  check_fast_path<S>(lcec::DepthWeightedLoss{4.0, 0.25});
}

TEST_CASE("losses: validate() names the bad field") {
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::HuberLoss{0.0}.validate(); }), "HuberLoss::delta"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::CauchyLoss{-1.0}.validate(); }), "CauchyLoss::c"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::DepthWeightedLoss{std::nan(""), 1.0}.validate(); }),
                 "DepthWeightedLoss::H"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::DepthWeightedLoss{10.0, 0.0}.validate(); }),
                 "DepthWeightedLoss::guard"));
  lcec::HuberLoss{1.0}.validate();
  lcec::CauchyLoss{1.0}.validate();
  lcec::DepthWeightedLoss{}.validate();
}

TEST_CASE_TEMPLATE("depth_weight_factors: hand-computed depth factors e - K", S, float, double) {
  const double tol = tolerance<S>(1e-6, 1e-13);
  SUBCASE("symmetric depths, metric d_g (the paper)") {
    // d' = (0, 0.25, 0.5), d_bar' = 0.25, d_g = 4 m: K = exp(-0.0625 / 32) at both ends, 1 in the middle
    const std::vector<S> f = lcec::depth_weight_factors<S>({S(2), S(4), S(6)}, S(2), S(10));
    REQUIRE(f.size() == 3);
    check_relative(f[0], 1.7202330473515697, tol);
    check_relative(f[1], kE - 1, tol);
    check_relative(f[2], 1.7202330473515697, tol);
  }
  SUBCASE("symmetric depths, normalised d_g") {
    // d_g = d_bar' = 0.25: K = exp(-0.0625 / 0.125) = exp(-1/2) at both ends
    lcec::DepthFactorOptions options;
    options.normalise_dg = true;
    const std::vector<S> f = lcec::depth_weight_factors<S>({S(2), S(4), S(6)}, S(2), S(10), options);
    REQUIRE(f.size() == 3);
    check_relative(f[0], 2.1117511687464114, tol);
    check_relative(f[1], kE - 1, tol);
    check_relative(f[2], 2.1117511687464114, tol);
  }
  SUBCASE("asymmetric depths") {
    // depths 3, 5, 11 m in a view spanning 1..11 m: d' = (0.2, 0.4, 1.0), d_bar' = 8/15, d_g = 19/3 m
    const std::vector<S> paper = lcec::depth_weight_factors<S>({S(3), S(5), S(11)}, S(1), S(11));
    REQUIRE(paper.size() == 3);
    check_relative(paper[0], 1.7196659112829191, tol);
    check_relative(paper[1], 1.7185034105543049, tol);
    check_relative(paper[2], 1.7209928284838705, tol);
    lcec::DepthFactorOptions options;
    options.normalise_dg = true;  // d_g = 8/15
    const std::vector<S> normalised = lcec::depth_weight_factors<S>({S(3), S(5), S(11)}, S(1), S(11), options);
    REQUIRE(normalised.size() == 3);
    check_relative(normalised[0], 1.8957042660603804, tol);
    check_relative(normalised[1], 1.749048593982701, tol);
    check_relative(normalised[2], 2.036341077268697, tol);
  }
  SUBCASE("a single depth range gives d' = 0 and the factor e - 1") {
    const std::vector<S> f = lcec::depth_weight_factors<S>({S(7), S(7)}, S(7), S(7));
    REQUIRE(f.size() == 2);
    check_relative(f[0], kE - 1, tol);
    check_relative(f[1], kE - 1, tol);
  }
  CHECK(lcec::depth_weight_factors<S>({}, S(1), S(2)).empty());
}

TEST_CASE("depth_weight_factors: with a metric d_g the kernel is ~1 everywhere (the paper as printed)") {
  // street-like depths 2..60 m, mean ~ 15 m: every factor is within 0.2 % of e - 1
  lcec::Random rng(20251);
  std::vector<double> depths;
  // exponential with mean 13 m by inversion; 1 - u is in (0, 1], so the log is finite
  for (int i = 0; i < 500; ++i) depths.push_back(std::min(60.0, 2.0 - 13.0 * std::log(1.0 - rng.uniform())));
  const std::vector<double> paper = lcec::depth_weight_factors(depths, 2.0, 60.0);
  lcec::DepthFactorOptions options;
  options.normalise_dg = true;
  const std::vector<double> normalised = lcec::depth_weight_factors(depths, 2.0, 60.0, options);
  double paper_max = 0, normalised_max = 0;
  for (std::size_t i = 0; i < depths.size(); ++i) {
    CHECK(paper[i] >= kE - 1 - 1e-12);
    CHECK(normalised[i] >= kE - 1 - 1e-12);
    CHECK(normalised[i] <= kE);
    paper_max = std::max(paper_max, paper[i] - (kE - 1));
    normalised_max = std::max(normalised_max, normalised[i] - (kE - 1));
  }
  CHECK(paper_max < 0.002 * (kE - 1));
  CHECK(normalised_max > 0.5);  // the normalised width does weight by depth
}

TEST_CASE("depth_weight_factors: bad depths and ranges are named") {
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::depth_weight_factors<double>({2.0, -1.0}, 1.0, 10.0); }), "depths[1]"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::depth_weight_factors<double>({2.0, std::nan("")}, 1.0, 10.0); }),
                 "depths[1]"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::depth_weight_factors<double>({2.0}, 10.0, 1.0); }), "view_depth_max"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::depth_weight_factors<double>({2.0}, 0.0, 1.0); }), "view_depth_min"));
}
