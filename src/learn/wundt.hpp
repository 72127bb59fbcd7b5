#pragma once
// The Wundt curve turns novelty into motivation: rising reward for moderate novelty, falling again
// for too much (Saunders and Gero; the head-actuation paper's eq. 3).

#include <vector>

namespace headstart::learn {

/// M(N) = m0 + m1 / (1 + e^{-rho1 (N - n1)}) - m2 / (1 + e^{-rho2 (N - n2)}); the defaults are the
/// paper's, giving M in [-1, 0.5] for its novelty range.
struct WundtParams {
  double n1 = 50.0;
  double n2 = 200.0;
  double m0 = -1.0;
  double m1 = 1.5;
  double m2 = 0.5;
  double rho1 = 0.1;
  double rho2 = 0.1;
};

/// M(N); overflow-free for any finite N.
double Wundt(const WundtParams& params, double novelty);

/// How CalibrateWundt places the curve on a sample of warm-up novelty values.
struct WundtCalibration {
  double low_quantile = 0.25;  // N1: a quarter of the warm-up novelties are boringly low
  double high_quantile = 0.9;  // N2: the top tenth is too novel
  // rho (N2 - N1): 15 reproduces the paper (rho 0.1 with N1 = 50, N2 = 200): each sigmoid's
  // 10 %..90 % rise (width 2 ln 9 / rho) spans 0.29 of the gap between N1 and N2.
  double sharpness = 15.0;
  // Lower bound on rho1 N1: 5 reproduces the paper, so the rising sigmoid is below 0.7 % at N = 0
  // and M(0) is within 0.0067 m1 of m0.
  double floor_sharpness = 5.0;
};

/// Wundt parameters fitted to `novelty_sample`, keeping m0, m1, m2 of `base`:
///   N1 = quantile(low_quantile), N2 = quantile(high_quantile) (linear interpolation between order
///   statistics, numpy's default), rho2 = sharpness / (N2 - N1),
///   rho1 = max(sharpness / (N2 - N1), floor_sharpness / N1).
/// Scaling the sample by s scales N1, N2 by s and rho by 1/s, so M(s N) is unchanged. Throws
/// InputError for fewer than 2 values, a negative or non-finite value, quantiles outside (0, 1) or
/// not increasing, or a sample whose quantiles coincide or give N1 = 0 (too little spread).
WundtParams CalibrateWundt(const std::vector<double>& novelty_sample,
                           const WundtCalibration& calibration = {}, const WundtParams& base = {});

/// The q-quantile (linear interpolation between order statistics). Throws InputError for an empty
/// sample or q outside [0, 1].
double Quantile(std::vector<double> sample, double q);

}  // namespace headstart::learn
