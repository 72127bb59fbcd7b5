#pragma once
// Figures over seeds. Means of unbounded figures get a Student-t 95% half-width; shares of seeds
// (k of n reached something) get a Wilson score interval and rates in [0, 1] (goal rates) a
// percentile bootstrap interval, so that neither leaves [0, 1]. As rliable (Agarwal et al., 2021)
// recommends for few-seed RL results, every learner figure also has the interquartile mean over
// seeds with a percentile bootstrap 95% interval.

#include <cstdint>
#include <string>
#include <vector>

#include "io/h5.hpp"

namespace headstart::farm {

struct MeanCi {
  double mean = 0.0;
  double half_width = 0.0;  // 95% CI is mean +- half_width; NaN for fewer than two values
  int count = 0;
};

/// Mean and Student-t 95% half-width of the values (NaN entries are ignored).
MeanCi MeanWithCi(const std::vector<double>& values);

/// A value with a 95% interval [lo, hi] (NaN bounds when there are too few values).
struct Interval {
  double value = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  int count = 0;
};

/// Wilson score 95% interval of the share of 1s among 0/1 values (NaN entries ignored).
Interval WilsonShare(const std::vector<double>& zero_or_one);

/// Interquartile mean: the mean of the values left after trimming floor(n / 4) from each end
/// (scipy.stats.trim_mean(x, 0.25), as rliable computes it); NaN entries ignored.
double InterquartileMean(const std::vector<double>& values);

enum class SeedStatistic { kMean, kInterquartileMean };

/// Percentile bootstrap 95% interval of the mean or IQM over the values: `resamples` resamples
/// with replacement drawn from a stream seeded by `seed` (so summaries repeat exactly).
Interval Bootstrap(const std::vector<double>& values, SeedStatistic statistic, std::uint64_t seed,
                   int resamples = 2000);

/// How a per-seed figure is summarised in a table.
enum class FigureKind {
  kMeasure,  // unbounded: NAME_mean, NAME_ci95 (Student t)
  kRate,     // in [0, 1]: NAME_mean, NAME_mean_lo, NAME_mean_hi (bootstrap)
  kShare,    // 0 or 1 per seed: NAME_mean, NAME_mean_lo, NAME_mean_hi (Wilson)
};

/// What a table with NAME_iqm columns says of them in its title.
inline constexpr const char* kIqmTitleNote =
    "IQM: interquartile mean over seeds, bootstrap interval";

/// Columns of per-seed figures, one row per group: the kind's columns, then NAME_iqm, NAME_iqm_lo,
/// NAME_iqm_hi (bootstrap) unless `with_iqm` is false.
class SeedFigureColumns {
 public:
  SeedFigureColumns(std::string name, FigureKind kind, bool with_iqm = true);
  /// Adds one group's row; `label` seeds the bootstrap. Without `iqm` the row's IQM columns are
  /// NaN (a sample that is not seeds, where trimming quarters means nothing).
  void AddRow(const std::vector<double>& per_seed, const std::string& label, bool iqm = true);
  void AppendTo(io::Table& table) const;

 private:
  std::string name_;
  FigureKind kind_;
  bool with_iqm_;
  std::vector<double> mean_, ci_, lo_, hi_, iqm_, iqm_lo_, iqm_hi_;
};

}  // namespace headstart::farm
