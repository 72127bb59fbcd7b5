#include "learn/wundt.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace headstart::learn {
namespace {

// 1 / (1 + e^{-z}) without overflow for large |z|.
double Logistic(double z) {
  if (z >= 0.0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

}  // namespace

double Wundt(const WundtParams& params, double novelty) {
  return params.m0 + params.m1 * Logistic(params.rho1 * (novelty - params.n1)) -
         params.m2 * Logistic(params.rho2 * (novelty - params.n2));
}

double Quantile(std::vector<double> sample, double q) {
  if (sample.empty()) throw InternalError("quantile of an empty sample");
  if (!(q >= 0.0 && q <= 1.0))
    throw InternalError("quantile must be in [0, 1], got " + std::to_string(q));
  std::sort(sample.begin(), sample.end());
  const double position = q * static_cast<double>(sample.size() - 1);
  const auto lower = static_cast<std::size_t>(std::floor(position));
  const std::size_t upper = std::min(lower + 1, sample.size() - 1);
  const double fraction = position - static_cast<double>(lower);
  return sample[lower] + fraction * (sample[upper] - sample[lower]);
}

WundtParams CalibrateWundt(const std::vector<double>& novelty_sample,
                           const WundtCalibration& calibration, const WundtParams& base) {
  if (novelty_sample.size() < 2) {
    throw InternalError("Wundt calibration needs at least 2 novelty values, got " +
                        std::to_string(novelty_sample.size()));
  }
  for (const double value : novelty_sample) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw InternalError("Wundt calibration: novelty values must be finite and >= 0, got " +
                          std::to_string(value));
    }
  }
  const double low = calibration.low_quantile, high = calibration.high_quantile;
  if (!(low > 0.0 && low < high && high < 1.0)) {
    throw InputError("Wundt calibration: quantiles must satisfy 0 < low < high < 1, got " +
                     std::to_string(low) + " and " + std::to_string(high));
  }
  if (!(calibration.sharpness > 0.0) || !(calibration.floor_sharpness >= 0.0)) {
    throw InputError("Wundt calibration: sharpness must be > 0 and floor_sharpness >= 0");
  }
  WundtParams params = base;
  params.n1 = Quantile(novelty_sample, low);
  params.n2 = Quantile(novelty_sample, high);
  if (!(params.n1 > 0.0) || !(params.n2 > params.n1)) {
    throw InputError("Wundt calibration: the warm-up novelties have too little spread (quantiles " +
                     std::to_string(params.n1) + " and " + std::to_string(params.n2) +
                     "); use a longer warm-up or set the Wundt parameters by hand");
  }
  params.rho2 = calibration.sharpness / (params.n2 - params.n1);
  params.rho1 = std::max(params.rho2, calibration.floor_sharpness / params.n1);
  return params;
}

}  // namespace headstart::learn
