#include "learn/encoding_text.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace headstart::learn {

namespace {

std::string Number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

void CheckNames(const std::vector<std::string>& names, std::size_t dims) {
  if (names.size() != dims) {
    throw InternalError("state encoding: " + std::to_string(names.size()) + " names for " +
                        std::to_string(dims) + " dimensions");
  }
  for (const auto& name : names) {
    if (name.empty() || name.find_first_of(" \t\n") != std::string::npos) {
      throw InternalError("state encoding: dimension name '" + name + "' must be one word");
    }
  }
}

double ParseNumber(const std::string& word, int line) {
  double value = 0.0;
  const auto result = std::from_chars(word.data(), word.data() + word.size(), value);
  if (result.ec != std::errc() || result.ptr != word.data() + word.size() ||
      !std::isfinite(value)) {
    throw InputError("state encoding line " + std::to_string(line) + ": '" + word +
                     "' is not a finite number");
  }
  return value;
}

}  // namespace

std::string EncodingText(const TabularEncoding& encoding, const std::vector<std::string>& names) {
  CheckNames(names, encoding.encoders().size());
  std::ostringstream out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const BinEncoder& bins = encoding.encoders()[i];
    out << "bins " << names[i];
    for (const double edge : bins.edges) out << " " << Number(edge);
    if (bins.has_not_seen_bin) out << " not_seen";
    out << "\n";
  }
  return out.str();
}

std::string EncodingText(const ContinuousEncoding& encoding,
                         const std::vector<std::string>& names) {
  CheckNames(names, encoding.dims.size());
  std::ostringstream out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const SquashEncoder& s = encoding.dims[i];
    if (s.kind == SquashEncoder::Kind::kSigmoid) {
      out << "sigmoid " << names[i] << " " << Number(s.tau) << " " << Number(s.a) << " "
          << Number(s.b) << "\n";
    } else {
      out << "growth " << names[i] << " " << Number(s.tau) << " " << Number(s.a) << "\n";
    }
  }
  return out.str();
}

ParsedEncoding ParseEncodingText(const std::string& text) {
  ParsedEncoding parsed;
  std::istringstream lines(text);
  std::string line_text;
  int line = 0;
  while (std::getline(lines, line_text)) {
    ++line;
    if (line_text.empty()) continue;
    std::istringstream words(line_text);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    const std::string where = "state encoding line " + std::to_string(line);
    if (w.size() < 2) throw InputError(where + ": expected '<kind> <name> <parameters>'");
    parsed.names.push_back(w[1]);
    if (w[0] == "bins") {
      BinEncoder bins;
      std::size_t end = w.size();
      if (w.back() == "not_seen") {
        bins.has_not_seen_bin = true;
        --end;
      }
      for (std::size_t i = 2; i < end; ++i) bins.edges.push_back(ParseNumber(w[i], line));
      try {
        bins.Validate();
      } catch (const InputError& error) {
        throw InputError(where + ": " + error.what());
      }
      parsed.bins.push_back(std::move(bins));
    } else if (w[0] == "sigmoid" || w[0] == "growth") {
      SquashEncoder s;
      s.kind = w[0] == "sigmoid" ? SquashEncoder::Kind::kSigmoid : SquashEncoder::Kind::kGrowth;
      const std::size_t expected = s.kind == SquashEncoder::Kind::kSigmoid ? 5 : 4;
      if (w.size() != expected)
        throw InputError(where + ": " + w[0] + " takes " + std::to_string(expected - 2) +
                         " numbers");
      s.tau = ParseNumber(w[2], line);
      s.a = ParseNumber(w[3], line);
      if (expected == 5) s.b = ParseNumber(w[4], line);
      try {
        s.Validate();
      } catch (const InputError& error) {
        throw InputError(where + ": " + error.what());
      }
      parsed.squashes.push_back(s);
    } else {
      throw InputError(where + ": unknown kind '" + w[0] + "': allowed bins, sigmoid, growth");
    }
  }
  if (parsed.names.empty()) throw InputError("state encoding: no dimensions");
  if (!parsed.bins.empty() && !parsed.squashes.empty()) {
    throw InputError("state encoding: mixes bins with sigmoid/growth dimensions");
  }
  return parsed;
}

}  // namespace headstart::learn
