#pragma once
// A plain-text form of state encodings, stored with learned values (results.h5 attribute
// `state_encoding`) and in exported policies, so a robot maps raw observations to the same state.
// One line per state dimension, in order, fields separated by single spaces:
//   bins <name> <edge_0> ... <edge_n> [not_seen]
//   sigmoid <name> <tau> <a> <b>
//   growth <name> <tau> <a>
// Numbers are written in the shortest form that reads back to the same double.

#include <string>
#include <vector>

#include "learn/state_encoding.hpp"

namespace headstart::learn {

/// Names must be non-empty words (no spaces) and match the encoding's dimension count
/// (InputError otherwise).
std::string EncodingText(const TabularEncoding& encoding, const std::vector<std::string>& names);
std::string EncodingText(const ContinuousEncoding& encoding, const std::vector<std::string>& names);

/// Parsed form of either kind; `names` holds the dimension names in order.
struct ParsedEncoding {
  std::vector<std::string> names;
  std::vector<BinEncoder> bins;         // filled for a tabular encoding
  std::vector<SquashEncoder> squashes;  // filled for a continuous encoding
  bool tabular() const { return !bins.empty(); }
};

/// Throws InputError naming the line for malformed text or a mix of bins and squashes.
ParsedEncoding ParseEncodingText(const std::string& text);

}  // namespace headstart::learn
