#include "farm/statistics.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

namespace headstart::farm {

MeanCi MeanWithCi(const std::vector<double>& values) {
  MeanCi result;
  double sum = 0.0;
  for (const double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++result.count;
  }
  if (result.count == 0) {
    result.mean = std::numeric_limits<double>::quiet_NaN();
    result.half_width = result.mean;
    return result;
  }
  result.mean = sum / result.count;
  if (result.count < 2) {
    result.half_width = std::numeric_limits<double>::quiet_NaN();
    return result;
  }
  double squares = 0.0;
  for (const double v : values) {
    if (!std::isnan(v)) squares += (v - result.mean) * (v - result.mean);
  }
  const double sd = std::sqrt(squares / (result.count - 1));
  const boost::math::students_t t(result.count - 1);
  result.half_width = boost::math::quantile(boost::math::complement(t, 0.025)) * sd /
                      std::sqrt(static_cast<double>(result.count));
  return result;
}

}  // namespace headstart::farm
