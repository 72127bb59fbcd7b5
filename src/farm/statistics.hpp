#pragma once
// Mean and 95% confidence interval over seeds (Student t), the figure every summary reports.

#include <vector>

namespace headstart::farm {

struct MeanCi {
  double mean = 0.0;
  double half_width = 0.0;  // 95% CI is mean +- half_width; NaN for fewer than two values
  int count = 0;
};

/// Mean and Student-t 95% half-width of the values (NaN entries are ignored).
MeanCi MeanWithCi(const std::vector<double>& values);

}  // namespace headstart::farm
