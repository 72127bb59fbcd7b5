#include "io/config.hpp"

#include <algorithm>
#include <boost/program_options/errors.hpp>
#include <boost/program_options/options_description.hpp>
#include <boost/program_options/parsers.hpp>
#include <boost/program_options/value_semantic.hpp>
#include <boost/tokenizer.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "core/error.hpp"
#include "core/input_file.hpp"

namespace headstart::io {
namespace {

namespace po = boost::program_options;

constexpr const char* kSweepSection = "sweep";
constexpr const char* kSweepPrefix = "sweep.";

// Boost's config-file parser trims these characters around names and values.
constexpr const char* kWhitespace = " \t\r\n";

std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(kWhitespace);
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(kWhitespace);
  return text.substr(first, last - first + 1);
}

// A comma-separated list with the blanks around its elements removed: "a, b" and "a,b" hold the
// same values (the readers of list keys trim each element).
std::string ListCanonical(const std::string& value) {
  if (value.find(',') == std::string::npos) return value;
  std::string canonical, element;
  std::istringstream in(value);
  bool first = true;
  while (std::getline(in, element, ',')) {
    canonical += (first ? "" : ",") + Trim(element);
    first = false;
  }
  if (value.back() == ',') canonical += ',';
  return canonical;
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

std::string SectionOf(const std::string& name) {
  const auto dot = name.find('.');
  return dot == std::string::npos ? "" : name.substr(0, dot);
}

std::string KeyPartOf(const std::string& name) {
  const auto dot = name.find('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

// Shortest text that reads back to the same double.
std::string FormatDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  HEADSTART_DEMAND(result.ec == std::errc(), "to_chars failed");
  return std::string(buffer, result.ptr);
}

std::string TypeName(KeyType type) {
  switch (type) {
    case KeyType::kInt:
      return "int";
    case KeyType::kDouble:
      return "double";
    case KeyType::kBool:
      return "bool";
    case KeyType::kString:
      return "string";
  }
  return "?";
}

std::string RangeText(const KeySpec& spec) {
  // An integer key's bounds in the form its parser takes (100000, not 1e+05).
  const auto bound = [&spec](double value) {
    return spec.type == KeyType::kInt ? std::to_string(static_cast<long long>(value))
                                      : FormatDouble(value);
  };
  std::string text;
  if (spec.min && spec.max) {
    text = bound(*spec.min) + " .. " + bound(*spec.max);
  } else if (spec.min) {
    text = ">= " + bound(*spec.min);
  } else if (spec.max) {
    text = "<= " + bound(*spec.max);
  }
  return text;
}

std::string UnitSuffix(const KeySpec& spec) {
  if (spec.unit.empty() || spec.unit == "1") return "";
  return " (" + spec.unit + ")";
}

std::string ChoicesText(const KeySpec& spec) {
  std::string text;
  for (const auto& choice : spec.choices) text += (text.empty() ? "" : " | ") + choice;
  return text;
}

// What a value of this key may be, for the "allowed ..." part of a message.
std::string AllowedText(const KeySpec& spec) {
  const std::string range = RangeText(spec);
  switch (spec.type) {
    case KeyType::kInt:
      return (range.empty() ? "any integer" : "integers " + range) + UnitSuffix(spec);
    case KeyType::kDouble:
      return (range.empty() ? "any finite number" : "finite numbers " + range) + UnitSuffix(spec);
    case KeyType::kBool:
      return "true, false, 1, 0, yes, no, on, off";
    case KeyType::kString:
      return spec.choices.empty() ? "any text without '#' or line breaks" : ChoicesText(spec);
  }
  return "";
}

std::string OutOfRange(const KeySpec& spec, const std::string& value) {
  return spec.name + " = " + ShownValue(value) + " is out of range: allowed " + RangeText(spec) +
         UnitSuffix(spec);
}

bool InRange(const KeySpec& spec, double value) {
  return (!spec.min || value >= *spec.min) && (!spec.max || value <= *spec.max);
}

// The normalised text of `value` for `spec`, or the problem as "key = value is ...: allowed ...".
struct Checked {
  std::string text;
  std::string problem;
};

Checked CheckValue(const KeySpec& spec, const std::string& value) {
  const auto bad = [&](const std::string& what) {
    return Checked{
        "", spec.name + " = " + ShownValue(value) + " " + what + ": allowed " + AllowedText(spec)};
  };
  // from_chars takes no leading '+', INI users may write one.
  const std::string number = (!value.empty() && value[0] == '+') ? value.substr(1) : value;
  const char* begin = number.data();
  const char* end = number.data() + number.size();
  switch (spec.type) {
    case KeyType::kInt: {
      std::int64_t parsed = 0;
      const auto result = std::from_chars(begin, end, parsed);
      if (number.empty() || result.ptr != end || (number[0] == '-' && value[0] == '+')) {
        return bad("is not an integer");
      }
      if (result.ec == std::errc::result_out_of_range) return {"", OutOfRange(spec, value)};
      if (result.ec != std::errc()) return bad("is not an integer");
      if (!InRange(spec, static_cast<double>(parsed))) return {"", OutOfRange(spec, value)};
      return {std::to_string(parsed), ""};
    }
    case KeyType::kDouble: {
      double parsed = 0.0;
      const auto result = std::from_chars(begin, end, parsed);
      if (number.empty() || result.ptr != end || (number[0] == '-' && value[0] == '+')) {
        return bad("is not a number");
      }
      // from_chars reads "nan", "inf" and overflows like "1e999" (out of range).
      if (result.ec != std::errc() || !std::isfinite(parsed)) return bad("is not a finite number");
      if (!InRange(spec, parsed)) return {"", OutOfRange(spec, value)};
      return {FormatDouble(parsed), ""};
    }
    case KeyType::kBool: {
      const std::string lower = Lower(value);
      if (lower == "true" || lower == "1" || lower == "yes" || lower == "on") return {"true", ""};
      if (lower == "false" || lower == "0" || lower == "no" || lower == "off") return {"false", ""};
      return bad("is not a bool");
    }
    case KeyType::kString: {
      // Such text would not survive a round trip through ToIni and the INI parser.
      const bool control = std::any_of(value.begin(), value.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 && c != '\t';
      });
      if (control || value.find('#') != std::string::npos || Trim(value) != value) {
        return bad("cannot be written to an INI file");
      }
      if (!spec.choices.empty() &&
          std::find(spec.choices.begin(), spec.choices.end(), value) == spec.choices.end()) {
        return bad("is not one of the choices");
      }
      return {value, ""};
    }
  }
  return bad("has an unknown type");
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The closest candidate when it is close enough to be a plausible typo, else "".
std::string Closest(const std::string& word, const std::vector<std::string>& candidates) {
  if (word.size() > 256) return "";  // no key is that long; the distance would take long
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const auto& candidate : candidates) {
    const std::size_t distance = EditDistance(Lower(word), Lower(candidate));
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return best_distance <= limit ? best : "";
}

}  // namespace

std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates) {
  return Closest(word, candidates);
}

// One INI source: a file read when it is parsed, or a text already in memory named `path` in
// messages.
struct ConfigSource {
  std::string path;
  const std::string* text = nullptr;
};

namespace {

std::vector<std::string> Sections(const ConfigSchema& schema) {
  std::set<std::string> sections;
  for (const auto& spec : schema.keys()) sections.insert(SectionOf(spec.name));
  return {sections.begin(), sections.end()};
}

std::string Join(const std::vector<std::string>& items, const std::string& separator) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : separator) + item;
  return text;
}

// "unknown key ..." with a suggestion and what exists; `what` is "key" or "swept key".
std::string UnknownKeyMessage(const ConfigSchema& schema, const std::string& name,
                              const std::string& what) {
  std::vector<std::string> names;
  for (const auto& spec : schema.keys()) names.push_back(spec.name);
  const std::string section = SectionOf(name);
  auto sections = Sections(schema);
  sections.push_back(kSweepSection);
  std::sort(sections.begin(), sections.end());
  // A near spelling in the key's own section first ([dribble] alpah: dribble.alpha); else the
  // same name in other sections ([head] beta: dribble.beta, not head.tau); else the nearest key.
  // (Within the section only the key part is compared, so that the shared section name does not
  // make far keys look near.)
  std::vector<std::string> own_section, same_name;
  for (const auto& candidate : names) {
    if (SectionOf(candidate) == SectionOf(name)) own_section.push_back(KeyPartOf(candidate));
    if (KeyPartOf(candidate) == KeyPartOf(name)) same_name.push_back(candidate);
  }
  const std::string near = SectionOf(name).empty() ? "" : Closest(KeyPartOf(name), own_section);
  std::string suggestion = !near.empty()        ? SectionOf(name) + "." + near
                           : !same_name.empty() ? Join(same_name, " or ")
                                                : Closest(name, names);
  const std::string did_you_mean = suggestion.empty() ? "" : ": did you mean " + suggestion + "?";
  // Names are echoed as values are: control bytes escaped, cut at 80 characters.
  const std::string shown = ShownValue(name), shown_section = ShownValue(section);
  if (section.empty()) {
    return what + " " + shown + " is outside any section" + did_you_mean +
           " (sections: " + Join(sections, ", ") + ")";
  }
  if (std::find(sections.begin(), sections.end(), section) == sections.end() ||
      section == kSweepSection) {
    const std::string section_suggestion = Closest(section, sections);
    return "unknown section [" + shown_section + "] (" + what + " " + shown + ")" +
           (section_suggestion.empty() ? std::string()
                                       : ": did you mean [" + section_suggestion + "]?") +
           " (sections: " + Join(sections, ", ") + ")";
  }
  std::vector<std::string> in_section;
  for (const auto& candidate : names) {
    if (SectionOf(candidate) == section) in_section.push_back(KeyPartOf(candidate));
  }
  return "unknown " + what + " " + shown + did_you_mean + " (keys in [" + section +
         "]: " + Join(in_section, ", ") + ")";
}

// One `name = value` of a config file with the line it came from (0 when unknown).
struct Entry {
  std::string name;
  std::string value;
  int line = 0;
};

// The (section-prefixed) name of each `key = value` line, in file order, as Boost forms it.
struct ScannedLines {
  std::vector<std::pair<std::string, int>> entries;
  std::vector<std::pair<std::string, int>> all;  // every non-empty line after comment removal
};

ScannedLines ScanLines(const std::string& text) {
  ScannedLines scanned;
  std::istringstream in(text);
  std::string line;
  std::string prefix;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    const std::string content = Trim(hash == std::string::npos ? line : line.substr(0, hash));
    if (content.empty()) continue;
    scanned.all.emplace_back(content, number);
    if (content.front() == '[' && content.back() == ']') {
      prefix = content.substr(1, content.size() - 2);
      if (prefix.empty() || prefix.back() != '.') prefix += '.';
    } else if (const auto equals = content.find('='); equals != std::string::npos) {
      scanned.entries.emplace_back(prefix + Trim(content.substr(0, equals)), number);
    }
  }
  return scanned;
}

std::string ReadFileText(const std::string& path) {
  return ReadInputFile(path, kMaxConfigFileBytes, "config file");
}

po::options_description Description(const ConfigSchema& schema) {
  po::options_description description;
  for (const auto& spec : schema.keys()) {
    // Values are read as text and converted here: Boost would accept "nan" or wrap "-1".
    description.add_options()(spec.name.c_str(), po::value<std::string>());
    description.add_options()((kSweepPrefix + spec.name).c_str(), po::value<std::string>());
  }
  return description;
}

std::vector<Entry> ParseFile(const ConfigSchema& schema, const ConfigSource& source) {
  const std::string& path = source.path;
  std::string text = source.text ? *source.text : ReadFileText(path);
  // Editors on Windows start UTF-8 files with a byte order mark; it is no part of the first line.
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  const ScannedLines scanned = ScanLines(text);
  std::istringstream in(text);
  po::parsed_options parsed(nullptr);
  try {
    parsed = po::parse_config_file<char>(in, Description(schema), /*allow_unregistered=*/true);
  } catch (const po::invalid_config_file_syntax& error) {
    int line = 0;
    for (const auto& [content, number] : scanned.all) {
      if (content == error.tokens()) {
        line = number;
        break;
      }
    }
    const bool semicolon = !error.tokens().empty() && error.tokens().front() == ';';
    throw InputError(path + (line > 0 ? ":" + std::to_string(line) : "") + ": invalid line '" +
                     ShownValue(error.tokens()) + "': expected [section] or key = value" +
                     (semicolon ? " (comments start with #, not ;)" : ""));
  } catch (const po::error& error) {
    throw InputError(path + ": " + error.what());
  }
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < parsed.options.size(); ++i) {
    const auto& option = parsed.options[i];
    Entry entry;
    entry.name = option.string_key;
    entry.value = option.value.empty() ? "" : option.value.front();
    // Boost yields the entries in file order, as the scan does.
    if (i < scanned.entries.size() && scanned.entries[i].first == entry.name) {
      entry.line = scanned.entries[i].second;
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

}  // namespace

std::string SweepListText(const std::vector<std::string>& values) {
  std::string out;
  for (const std::string& value : values) {
    if (!out.empty()) out += ", ";
    if (value.find_first_of(",\"\\") == std::string::npos) {
      out += value;
      continue;
    }
    out += '"';
    for (const char c : value) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    out += '"';
  }
  return out;
}

namespace {

std::string Where(const std::string& path, int line) {
  return line > 0 ? path + ":" + std::to_string(line) : path;
}

SweepAxis ParseSweep(const ConfigSchema& schema, const std::string& key, const std::string& list,
                     const std::string& where) {
  const KeySpec* spec = schema.Find(key);
  if (spec == nullptr) {
    throw InputError(where + ": " + UnknownKeyMessage(schema, key, "swept key"));
  }
  if (!spec->not_swept.empty()) {
    throw InputError(where + ": sweep." + key + " cannot be swept: " + spec->not_swept);
  }
  SweepAxis axis{key, {}, where};
  // Comma-separated; a value that holds commas itself (bin edges) is written in double quotes,
  // with \\ and \" inside them (SweepListText writes them so).
  std::vector<std::string> elements;
  try {
    // The tokenizer ends an unclosed quote silently at the end of the text: refuse it first.
    bool quoted = false;
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (list[i] == '\\')
        ++i;
      else if (list[i] == '"')
        quoted = !quoted;
    }
    if (quoted) throw boost::escaped_list_error("a double quote is not closed");
    const boost::escaped_list_separator<char> separator('\\', ',', '"');
    for (const std::string& element :
         boost::tokenizer<boost::escaped_list_separator<char>>(list, separator)) {
      elements.push_back(Trim(element));
    }
  } catch (const boost::escaped_list_error& e) {
    throw InputError(where + ": [sweep] " + key + " = " + list + ": " + e.what() +
                     ": allowed a comma-separated list, values with commas in double quotes");
  }
  if (Trim(list).empty()) elements.clear();
  if (elements.empty()) {
    throw InputError(where + ": [sweep] " + key +
                     " has no values: allowed a comma-separated list of " + AllowedText(*spec));
  }
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const Checked checked = CheckValue(*spec, elements[i]);
    if (!checked.problem.empty()) {
      throw InputError(where + ": [sweep] value " + std::to_string(i + 1) + " of " +
                       std::to_string(elements.size()) + ": " + checked.problem);
    }
    if (std::find(axis.values.begin(), axis.values.end(), checked.text) != axis.values.end()) {
      throw InputError(where + ": [sweep] " + key + " lists " + checked.text +
                       " twice: allowed distinct values");
    }
    axis.values.push_back(checked.text);
  }
  return axis;
}

}  // namespace

std::string ShownValue(const std::string& value) {
  constexpr std::size_t kShown = 80;
  std::string shown;
  for (std::size_t i = 0; i < value.size() && i < kShown; ++i) {
    const auto c = static_cast<unsigned char>(value[i]);
    if (c == '\t' || (c >= 0x20 && c != 0x7f)) {
      shown += static_cast<char>(c);
    } else {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      shown += escaped;
    }
  }
  if (value.size() > kShown) shown += "... (" + std::to_string(value.size()) + " bytes)";
  return shown;
}

KeySpec IntKey(std::string name, std::int64_t default_value, std::string unit, std::string help,
               std::optional<double> min, std::optional<double> max) {
  KeySpec spec;
  spec.name = std::move(name);
  spec.type = KeyType::kInt;
  spec.default_value = std::to_string(default_value);
  spec.unit = std::move(unit);
  spec.help = std::move(help);
  spec.min = min;
  spec.max = max;
  return spec;
}

KeySpec DoubleKey(std::string name, double default_value, std::string unit, std::string help,
                  std::optional<double> min, std::optional<double> max) {
  KeySpec spec = IntKey(std::move(name), 0, std::move(unit), std::move(help), min, max);
  spec.type = KeyType::kDouble;
  spec.default_value = FormatDouble(default_value);
  return spec;
}

KeySpec BoolKey(std::string name, bool default_value, std::string help) {
  KeySpec spec;
  spec.name = std::move(name);
  spec.type = KeyType::kBool;
  spec.default_value = default_value ? "true" : "false";
  spec.help = std::move(help);
  return spec;
}

KeySpec StringKey(std::string name, std::string default_value, std::string help,
                  std::vector<std::string> choices) {
  KeySpec spec;
  spec.name = std::move(name);
  spec.type = KeyType::kString;
  spec.default_value = std::move(default_value);
  spec.help = std::move(help);
  spec.choices = std::move(choices);
  return spec;
}

KeySpec NotSwept(KeySpec spec, std::string why) {
  spec.not_swept = std::move(why);
  return spec;
}

ConfigSchema& ConfigSchema::Add(KeySpec spec) {
  const std::string section = SectionOf(spec.name);
  HEADSTART_DEMAND(!section.empty() && section != kSweepSection && !KeyPartOf(spec.name).empty() &&
                       spec.name.find_first_of(" \t\r\n#=[]") == std::string::npos,
                   "config key '" + spec.name + "' must be section.key");
  HEADSTART_DEMAND(index_.count(spec.name) == 0, "config key '" + spec.name + "' added twice");
  HEADSTART_DEMAND(!spec.min || !spec.max || *spec.min <= *spec.max,
                   "config key '" + spec.name + "' has min > max");
  HEADSTART_DEMAND(spec.choices.empty() || spec.type == KeyType::kString,
                   "config key '" + spec.name + "' has choices but is not a string");
  HEADSTART_DEMAND(
      (!spec.min && !spec.max) || spec.type == KeyType::kInt || spec.type == KeyType::kDouble,
      "config key '" + spec.name + "' has a range but is not a number");
  const Checked checked = CheckValue(spec, spec.default_value);
  HEADSTART_DEMAND(checked.problem.empty(), "default of " + checked.problem);
  spec.default_value = checked.text;
  index_[spec.name] = keys_.size();
  keys_.push_back(std::move(spec));
  return *this;
}

const KeySpec* ConfigSchema::Find(const std::string& name) const {
  const auto found = index_.find(name);
  return found == index_.end() ? nullptr : &keys_[found->second];
}

std::string ConfigSchema::HelpText() const {
  // Sections and keys in declaration order: the farm declares them in a sensible order.
  std::vector<std::string> sections;
  for (const auto& spec : keys_) {
    const std::string section = SectionOf(spec.name);
    if (std::find(sections.begin(), sections.end(), section) == sections.end()) {
      sections.push_back(section);
    }
  }
  std::ostringstream out;
  for (const auto& section : sections) {
    out << "[" << section << "]\n";
    for (const auto& spec : keys_) {
      if (SectionOf(spec.name) != section) continue;
      out << "  " << spec.name << " (" << TypeName(spec.type) << ", default "
          << (spec.default_value.empty() ? "\"\"" : spec.default_value);
      if (!spec.unit.empty()) out << ", unit " << spec.unit;
      if (const std::string range = RangeText(spec); !range.empty()) out << ", range " << range;
      if (!spec.choices.empty()) out << ", choices " << ChoicesText(spec);
      if (!spec.not_swept.empty()) out << ", not a sweep axis";
      out << ")\n";
      if (!spec.help.empty()) out << "      " << spec.help << "\n";
    }
    out << "\n";
  }
  out << "[sweep]\n"
      << "  section.key = v1, v2, ... runs every listed value of that key; several keys form a "
         "grid;\n"
         "  keys marked 'not a sweep axis' are refused there.\n";
  return out.str();
}

namespace {
const KeySpec& DemandSpec(const ConfigSchema* schema, const std::string& key, KeyType type) {
  HEADSTART_DEMAND(schema != nullptr, "Config used before it was loaded");
  const KeySpec* spec = schema->Find(key);
  HEADSTART_DEMAND(spec != nullptr, "unknown config key '" + key + "'");
  HEADSTART_DEMAND(spec->type == type, "config key '" + key + "' is a " + TypeName(spec->type) +
                                           ", read as " + TypeName(type));
  return *spec;
}
}  // namespace

std::int64_t Config::GetInt(const std::string& key) const {
  DemandSpec(schema_, key, KeyType::kInt);
  return std::stoll(values_.at(key));
}

double Config::GetDouble(const std::string& key) const {
  DemandSpec(schema_, key, KeyType::kDouble);
  const std::string& text = values_.at(key);
  double value = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

bool Config::GetBool(const std::string& key) const {
  DemandSpec(schema_, key, KeyType::kBool);
  return values_.at(key) == "true";
}

const std::string& Config::GetString(const std::string& key) const {
  DemandSpec(schema_, key, KeyType::kString);
  return values_.at(key);
}

const std::string& Config::GetText(const std::string& key) const {
  const auto found = values_.find(key);
  HEADSTART_DEMAND(found != values_.end(), "unknown config key '" + key + "'");
  return found->second;
}

const std::string& Config::Origin(const std::string& key) const {
  const auto found = origins_.find(key);
  HEADSTART_DEMAND(found != origins_.end(), "unknown config key '" + key + "'");
  return found->second;
}

const std::string& Config::PlaceOf(std::initializer_list<std::string> keys) const {
  HEADSTART_DEMAND(keys.size() > 0, "PlaceOf needs a key");
  for (const std::string& key : keys) {
    if (Origin(key) != kDefaultOrigin) return Origin(key);
  }
  return Origin(*keys.begin());
}

Config Config::With(const std::string& key, const std::string& value,
                    const std::string& origin) const {
  HEADSTART_DEMAND(schema_ != nullptr, "Config used before it was loaded");
  const KeySpec* spec = schema_->Find(key);
  if (spec == nullptr) throw InputError(origin + ": " + UnknownKeyMessage(*schema_, key, "key"));
  const Checked checked = CheckValue(*spec, value);
  if (!checked.problem.empty()) throw InputError(origin + ": " + checked.problem);
  Config copy = *this;
  copy.values_[key] = checked.text;
  copy.origins_[key] = origin;
  return copy;
}

std::string Config::ToIni() const {
  std::ostringstream out;
  std::string section;
  for (const auto& [key, value] : values_) {  // std::map: sorted, so sections come together
    if (SectionOf(key) != section) {
      out << (section.empty() ? "" : "\n") << "[" << SectionOf(key) << "]\n";
      section = SectionOf(key);
    }
    out << KeyPartOf(key) << (value.empty() ? " =" : " = " + value) << "\n";
  }
  if (!sweep_.empty()) {
    out << (section.empty() ? "" : "\n") << "[" << kSweepSection << "]\n";
    for (const auto& axis : sweep_) out << axis.key << " = " << SweepListText(axis.values) << "\n";
  }
  return out.str();
}

std::vector<std::string> Config::Differences(const Config& other) const {
  std::set<std::string> differing;
  for (const auto& [key, value] : values_) {
    const auto found = other.values_.find(key);
    if (found == other.values_.end() || ListCanonical(found->second) != ListCanonical(value)) {
      differing.insert(key);
    }
  }
  for (const auto& [key, value] : other.values_) {
    if (values_.count(key) == 0) differing.insert(key);
  }
  std::map<std::string, const SweepAxis*> mine, theirs;
  for (const auto& axis : sweep_) mine[axis.key] = &axis;
  for (const auto& axis : other.sweep_) theirs[axis.key] = &axis;
  for (const auto& [key, axis] : mine) {
    const auto found = theirs.find(key);
    if (found == theirs.end() || !(*found->second == *axis)) differing.insert(kSweepPrefix + key);
  }
  for (const auto& [key, axis] : theirs) {
    if (mine.count(key) == 0) differing.insert(kSweepPrefix + key);
  }
  return {differing.begin(), differing.end()};
}

bool Config::operator==(const Config& other) const { return Differences(other).empty(); }

Config DefaultConfig(const ConfigSchema& schema) {
  Config config;
  config.schema_ = &schema;
  for (const auto& spec : schema.keys()) {
    config.values_[spec.name] = spec.default_value;  // normalised by ConfigSchema::Add
    config.origins_[spec.name] = kDefaultOrigin;
  }
  return config;
}

Config LoadConfig(const ConfigSchema& schema, const std::vector<std::string>& files,
                  const std::vector<std::string>& set_overrides) {
  std::vector<ConfigSource> sources;
  for (const std::string& path : files) sources.push_back({path});
  return LoadConfigSources(schema, sources, set_overrides);
}

Config LoadConfigText(const ConfigSchema& schema, const std::string& text,
                      const std::string& name) {
  return LoadConfigSources(schema, {{name, &text}}, {});
}

Config LoadConfigSources(const ConfigSchema& schema, const std::vector<ConfigSource>& files,
                         const std::vector<std::string>& set_overrides) {
  Config config = DefaultConfig(schema);
  std::map<std::string, SweepAxis> sweep;
  // Where each key was last set and the file of its last sweep (the axis keeps where): a later
  // file overrides an earlier one, so a value set after its key's sweep would be ignored. A value
  // in the sweep's own file (as config.ini writes them) or before it is the base the sweep
  // replaces.
  struct Place {
    std::size_t file = 0;
    std::string where;
  };
  std::map<std::string, Place> last_value;
  std::map<std::string, std::size_t> sweep_file;
  for (std::size_t file = 0; file < files.size(); ++file) {
    const std::string& path = files[file].path;
    std::map<std::string, int> first_line;
    for (const auto& entry : ParseFile(schema, files[file])) {
      const std::string where = Where(path, entry.line);
      if (const auto [previous, inserted] = first_line.emplace(entry.name, entry.line); !inserted) {
        throw InputError(where + ": duplicate key " + ShownValue(entry.name) +
                         (previous->second > 0
                              ? " (first set on line " + std::to_string(previous->second) + ")"
                              : "") +
                         ": allowed once per file");
      }
      if (StartsWith(entry.name, kSweepPrefix)) {
        const std::string key = entry.name.substr(std::string(kSweepPrefix).size());
        sweep[key] = ParseSweep(schema, key, entry.value, where);
        sweep_file[key] = file;
        continue;
      }
      config = config.With(entry.name, entry.value, where);
      last_value[entry.name] = {file, where};
    }
  }
  for (const auto& [key, file] : sweep_file) {
    const auto value = last_value.find(key);
    if (value != last_value.end() && value->second.file > file) {
      throw InputError(value->second.where + ": " + key + " is swept by [sweep] " + key + " (" +
                       sweep.at(key).origin +
                       "), an earlier file, so this value would be ignored: give this file "
                       "before the sweep's, or pin the key here with a one-value [sweep] " +
                       key);
    }
  }
  for (const auto& assignment : set_overrides) {
    const std::string where = "--set " + ShownValue(assignment);
    const auto equals = assignment.find('=');
    const std::string name = Trim(assignment.substr(0, equals));
    if (equals == std::string::npos || name.empty()) {
      throw InputError(where + ": expected section.key=value (or sweep.section.key=v1,v2,...)");
    }
    const std::string value = Trim(assignment.substr(equals + 1));
    if (StartsWith(name, kSweepPrefix)) {
      const std::string key = name.substr(std::string(kSweepPrefix).size());
      sweep[key] = ParseSweep(schema, key, value, where);
      continue;
    }
    if (schema.Find(name) == nullptr) {
      throw InputError(where + ": " + UnknownKeyMessage(schema, name, "key"));
    }
    config = config.With(name, value, where);
    config.origins_[name] = "--set";
  }
  // A swept key takes its values from the sweep, so a plain --set of it would be ignored.
  for (const auto& assignment : set_overrides) {
    const std::string name = Trim(assignment.substr(0, assignment.find('=')));
    if (sweep.count(name)) {
      throw InputError("--set " + assignment + ": " + name + " is swept by sweep." + name +
                       " (in [sweep]), so this value would be ignored: pin it with --set sweep." +
                       name + "=VALUE");
    }
  }
  for (auto& [key, axis] : sweep) config.sweep_.push_back(std::move(axis));
  return config;
}

}  // namespace headstart::io
