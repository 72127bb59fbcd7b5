#include "learn/state_encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace headstart::learn {

void SquashEncoder::Validate() const {
  if (!(tau > 0.0) || !std::isfinite(tau)) {
    throw InputError("squash encoder: tau must be positive and finite, got " + std::to_string(tau));
  }
  if (!(a > 0.0) || !std::isfinite(a)) {
    throw InputError("squash encoder: a must be positive and finite, got " + std::to_string(a));
  }
  if (!std::isfinite(b)) throw InputError("squash encoder: b must be finite");
}

double SquashEncoder::Apply(double x) const {
  Validate();
  if (std::isnan(x)) throw InternalError("squash encoder: input is NaN");
  if (kind == Kind::kSigmoid) return tau / (1.0 + std::exp(-a * (x - b)));
  return tau * (1.0 - std::exp(-a * std::max(x, 0.0)));
}

void ContinuousEncoding::Apply(std::span<const double> raw, VecX& out) const {
  if (raw.size() != dims.size()) {
    throw InternalError("continuous encoding: " + std::to_string(raw.size()) + " values for " +
                        std::to_string(dims.size()) + " dimensions");
  }
  const auto size = static_cast<Eigen::Index>(dims.size());
  if (out.size() != size) out.resize(size);
  for (std::size_t i = 0; i < dims.size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = dims[i].Apply(raw[i]);
  }
}

VecX ContinuousEncoding::Apply(std::span<const double> raw) const {
  VecX out;
  Apply(raw, out);
  return out;
}

void BinEncoder::Validate() const {
  if (edges.size() < 2) {
    throw InputError("bin encoder: need at least 2 edges, got " + std::to_string(edges.size()));
  }
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (!std::isfinite(edges[i])) throw InputError("bin encoder: edges must be finite");
    if (i > 0 && !(edges[i] > edges[i - 1])) {
      throw InputError("bin encoder: edges must be strictly ascending (edge " + std::to_string(i) +
                       " is " + std::to_string(edges[i]) + " after " +
                       std::to_string(edges[i - 1]) + ")");
    }
  }
}

int BinEncoder::Bins() const {
  return static_cast<int>(edges.size()) - 1 + (has_not_seen_bin ? 1 : 0);
}

int BinEncoder::Bin(double x) const {
  Validate();
  const int regular = static_cast<int>(edges.size()) - 1;
  if (std::isnan(x)) {
    if (!has_not_seen_bin) throw InternalError("bin encoder: NaN (not seen) but no not-seen bin");
    return regular;
  }
  // The number of interior edges e_1..e_{n-1} that are <= x.
  const auto first = edges.begin() + 1, last = edges.end() - 1;
  return static_cast<int>(std::upper_bound(first, last, x) - first);
}

double BinEncoder::Representative(int bin) const {
  Validate();
  const int regular = static_cast<int>(edges.size()) - 1;
  if (bin < 0 || bin >= Bins()) {
    throw InternalError("bin encoder: bin " + std::to_string(bin) + " out of range [0, " +
                        std::to_string(Bins()) + ")");
  }
  if (bin == regular) return std::numeric_limits<double>::quiet_NaN();
  const auto i = static_cast<std::size_t>(bin);
  return 0.5 * (edges[i] + edges[i + 1]);
}

TabularEncoding::TabularEncoding(std::vector<BinEncoder> dims) : dims_(std::move(dims)) {
  if (dims_.empty()) throw InputError("tabular encoding: need at least one dimension");
  long states = 1;
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    try {
      dims_[i].Validate();
    } catch (const InputError& error) {
      throw InputError("tabular encoding, dimension " + std::to_string(i) + ": " + error.what());
    }
    states *= dims_[i].Bins();
    if (states > kMaxStates) {
      throw InputError("tabular encoding: more than " + std::to_string(kMaxStates) + " states");
    }
  }
  states_ = static_cast<int>(states);
}

std::vector<int> TabularEncoding::Bins(std::span<const double> raw) const {
  if (raw.size() != dims_.size()) {
    throw InternalError("tabular encoding: " + std::to_string(raw.size()) + " values for " +
                        std::to_string(dims_.size()) + " dimensions");
  }
  std::vector<int> bins(dims_.size());
  for (std::size_t i = 0; i < dims_.size(); ++i) bins[i] = dims_[i].Bin(raw[i]);
  return bins;
}

int TabularEncoding::Index(std::span<const int> bins) const {
  if (bins.size() != dims_.size()) {
    throw InternalError("tabular encoding: " + std::to_string(bins.size()) + " bins for " +
                        std::to_string(dims_.size()) + " dimensions");
  }
  int index = 0;
  for (std::size_t i = 0; i < dims_.size(); ++i) {
    const int radix = dims_[i].Bins();
    if (bins[i] < 0 || bins[i] >= radix) {
      throw InternalError("tabular encoding: bin " + std::to_string(bins[i]) + " of dimension " +
                          std::to_string(i) + " out of range [0, " + std::to_string(radix) + ")");
    }
    index = index * radix + bins[i];
  }
  return index;
}

int TabularEncoding::Encode(std::span<const double> raw) const {
  const std::vector<int> bins = Bins(raw);
  return Index(bins);
}

std::vector<int> TabularEncoding::BinsOf(int index) const {
  if (index < 0 || index >= states_) {
    throw InternalError("tabular encoding: state " + std::to_string(index) + " out of range [0, " +
                        std::to_string(states_) + ")");
  }
  std::vector<int> bins(dims_.size());
  for (std::size_t i = dims_.size(); i-- > 0;) {
    const int radix = dims_[i].Bins();
    bins[i] = index % radix;
    index /= radix;
  }
  return bins;
}

std::vector<double> TabularEncoding::Representatives(int index) const {
  const std::vector<int> bins = BinsOf(index);
  std::vector<double> values(bins.size());
  for (std::size_t i = 0; i < bins.size(); ++i) values[i] = dims_[i].Representative(bins[i]);
  return values;
}

}  // namespace headstart::learn
