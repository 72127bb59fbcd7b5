#include "farm/statistics.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

#include "core/random.hpp"

namespace headstart::farm {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kZ95 = 1.959963984540054;  // two-sided 95% normal quantile

std::vector<double> Finite(const std::vector<double>& values) {
  std::vector<double> kept;
  for (const double v : values) {
    if (!std::isnan(v)) kept.push_back(v);
  }
  return kept;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return values.empty() ? kNan : sum / static_cast<double>(values.size());
}

double Iqm(std::vector<double> values) {
  if (values.empty()) return kNan;
  std::sort(values.begin(), values.end());
  const std::size_t cut = values.size() / 4;
  return Mean(std::vector<double>(values.begin() + static_cast<std::ptrdiff_t>(cut),
                                  values.end() - static_cast<std::ptrdiff_t>(cut)));
}

// Linear-interpolation quantile of sorted values (numpy's default).
double Quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (position - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

}  // namespace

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

Interval WilsonShare(const std::vector<double>& zero_or_one) {
  const std::vector<double> values = Finite(zero_or_one);
  Interval result{kNan, kNan, kNan, static_cast<int>(values.size())};
  if (values.empty()) return result;
  const double n = static_cast<double>(values.size());
  double k = 0.0;
  for (const double v : values) k += v > 0.5 ? 1.0 : 0.0;
  const double p = k / n, z2 = kZ95 * kZ95;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = kZ95 / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  result.value = p;
  result.lo = std::max(0.0, centre - half);
  result.hi = std::min(1.0, centre + half);
  return result;
}

double InterquartileMean(const std::vector<double>& values) { return Iqm(Finite(values)); }

Interval Bootstrap(const std::vector<double>& all, SeedStatistic statistic, std::uint64_t seed,
                   int resamples) {
  const std::vector<double> values = Finite(all);
  const auto compute = [&](const std::vector<double>& v) {
    return statistic == SeedStatistic::kMean ? Mean(v) : Iqm(v);
  };
  Interval result{compute(values), kNan, kNan, static_cast<int>(values.size())};
  if (values.size() < 2) return result;
  RandomStream stream(seed);
  std::vector<double> estimates, sample(values.size());
  estimates.reserve(static_cast<std::size_t>(resamples));
  for (int b = 0; b < resamples; ++b) {
    for (auto& s : sample) s = values[stream.Index(values.size())];
    estimates.push_back(compute(sample));
  }
  std::sort(estimates.begin(), estimates.end());
  result.lo = Quantile(estimates, 0.025);
  result.hi = Quantile(estimates, 0.975);
  return result;
}

SeedFigureColumns::SeedFigureColumns(std::string name, FigureKind kind, bool with_iqm)
    : name_(std::move(name)), kind_(kind), with_iqm_(with_iqm) {}

void SeedFigureColumns::AddRow(const std::vector<double>& per_seed, const std::string& label,
                               bool iqm) {
  const std::uint64_t seed = DeriveSeed(HashString(label), name_);
  switch (kind_) {
    case FigureKind::kMeasure: {
      const MeanCi stat = MeanWithCi(per_seed);
      mean_.push_back(stat.mean);
      ci_.push_back(stat.half_width);
      break;
    }
    case FigureKind::kRate: {
      const Interval stat = Bootstrap(per_seed, SeedStatistic::kMean, seed);
      mean_.push_back(stat.value);
      lo_.push_back(stat.lo);
      hi_.push_back(stat.hi);
      break;
    }
    case FigureKind::kShare: {
      const Interval stat = WilsonShare(per_seed);
      mean_.push_back(stat.value);
      lo_.push_back(stat.lo);
      hi_.push_back(stat.hi);
      break;
    }
  }
  if (with_iqm_) {
    const Interval trimmed = iqm ? Bootstrap(per_seed, SeedStatistic::kInterquartileMean, seed + 1)
                                 : Interval{std::nan(""), std::nan(""), std::nan(""), 0};
    iqm_.push_back(trimmed.value);
    iqm_lo_.push_back(trimmed.lo);
    iqm_hi_.push_back(trimmed.hi);
  }
}

void SeedFigureColumns::AppendTo(io::Table& table) const {
  table.columns.push_back({name_ + "_mean", mean_});
  if (kind_ == FigureKind::kMeasure) {
    table.columns.push_back({name_ + "_ci95", ci_});
  } else {
    table.columns.push_back({name_ + "_mean_lo", lo_});
    table.columns.push_back({name_ + "_mean_hi", hi_});
  }
  if (with_iqm_) {
    table.columns.push_back({name_ + "_iqm", iqm_});
    table.columns.push_back({name_ + "_iqm_lo", iqm_lo_});
    table.columns.push_back({name_ + "_iqm_hi", iqm_hi_});
  }
}

}  // namespace headstart::farm
