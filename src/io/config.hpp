#pragma once
// Experiment configuration: a schema of typed keys (default, unit, help, allowed range), INI files
// read with Boost.Program_options, `--set section.key=value` overrides, a [sweep] section of value
// lists, and one clear InputError per problem (file, line where known, key, what is allowed).
// io knows nothing of what the keys mean; the farm declares them.

#include <cstdint>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace headstart::io {

enum class KeyType { kInt, kDouble, kBool, kString };

struct KeySpec {
  std::string name;  // "section.key"
  KeyType type = KeyType::kDouble;
  std::string default_value;         // as INI text; validated like any other value
  std::string unit;                  // "m", "Hz", "1" (dimensionless), "" for strings and bools
  std::string help;                  // one sentence
  std::optional<double> min;         // inclusive, numbers only
  std::optional<double> max;         // inclusive
  std::vector<std::string> choices;  // strings only; empty means any string
  std::string not_swept;             // why a [sweep] over it is refused; "" = it may be swept
};

/// Shorthands for declaring keys (GCC 12 warns on designated initializers that omit members).
KeySpec IntKey(std::string name, std::int64_t default_value, std::string unit, std::string help,
               std::optional<double> min = {}, std::optional<double> max = {});
KeySpec DoubleKey(std::string name, double default_value, std::string unit, std::string help,
                  std::optional<double> min = {}, std::optional<double> max = {});
KeySpec BoolKey(std::string name, bool default_value, std::string help);
KeySpec StringKey(std::string name, std::string default_value, std::string help,
                  std::vector<std::string> choices = {});
/// The key, refused as a [sweep] axis with this reason (it sets up the run, not a job).
KeySpec NotSwept(KeySpec spec, std::string why);

class ConfigSchema {
 public:
  /// Adds a key; throws InternalError on a duplicate name or a default that fails validation.
  ConfigSchema& Add(KeySpec spec);
  const KeySpec* Find(const std::string& name) const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  /// The keys grouped by section with type, default, unit, range and help: `headstart run --help`.
  std::string HelpText() const;

 private:
  std::vector<KeySpec> keys_;
  std::map<std::string, std::size_t> index_;
};

/// One swept key and its values (INI text, each validated against the key's spec).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
  std::string origin;  // file:line or --set of the list, for messages; not compared
  bool operator==(const SweepAxis& other) const {
    return key == other.key && values == other.values;
  }
};
/// A [sweep] list as the config files write it: comma-separated, values holding a comma, a quote
/// or a backslash in double quotes (escaped with a backslash), so that it parses back to `values`.
std::string SweepListText(const std::vector<std::string>& values);

/// The origin of a key no file or --set gave a value.
inline constexpr const char* kDefaultOrigin = "default";

struct ConfigSource;  // a file or an in-memory text (config.cpp)

/// Resolved values of every schema key. Getters throw InternalError for an unknown key or a type
/// mismatch (a programming error, not the user's).
class Config {
 public:
  std::int64_t GetInt(const std::string& key) const;
  double GetDouble(const std::string& key) const;
  bool GetBool(const std::string& key) const;
  const std::string& GetString(const std::string& key) const;
  /// The value as normalised INI text.
  const std::string& GetText(const std::string& key) const;
  /// Where the value came from: kDefaultOrigin, "FILE:LINE" or "--set".
  const std::string& Origin(const std::string& key) const;
  /// Where to look for a problem between these keys: the origin of the first one not left at its
  /// default (a message prefix "default:" would point nowhere), else the first key's.
  const std::string& PlaceOf(std::initializer_list<std::string> keys) const;
  const std::vector<SweepAxis>& sweep() const { return sweep_; }

  /// A copy with `key` set to `value` (validated; throws InputError naming `origin`).
  Config With(const std::string& key, const std::string& value, const std::string& origin) const;
  /// The fully resolved configuration as INI text, sections and keys sorted, [sweep] last: feeding
  /// it back to LoadConfig gives an equal Config.
  std::string ToIni() const;
  /// Keys whose values differ, and "sweep.KEY" for sweep axes that differ, sorted (used to refuse a
  /// resume with a changed config).
  std::vector<std::string> Differences(const Config& other) const;
  /// Equal values and sweep axes; origins are not compared.
  bool operator==(const Config& other) const;

 private:
  friend Config LoadConfigSources(const ConfigSchema&, const std::vector<ConfigSource>&,
                                  const std::vector<std::string>&);
  friend Config DefaultConfig(const ConfigSchema&);
  const ConfigSchema* schema_ = nullptr;
  std::map<std::string, std::string> values_;  // normalised text
  std::map<std::string, std::string> origins_;
  std::vector<SweepAxis> sweep_;
};

/// A value as messages echo it: bytes below 0x20 (but tab) and 0x7f escaped as \xNN, cut to 80
/// characters with the full length given, so a NUL or a megabyte value cannot garble a message.
std::string ShownValue(const std::string& value);

/// A config file larger than this is refused before it is read (the largest shipped one is a few
/// kilobytes; the cap keeps a device or a wrong file from filling memory).
inline constexpr std::uintmax_t kMaxConfigFileBytes = std::uintmax_t{16} << 20;

/// All defaults.
Config DefaultConfig(const ConfigSchema& schema);

/// Reads the files in order (later ones override earlier ones), then applies `set_overrides`
/// ("section.key=value"). Throws InputError for a missing or unreadable file (or one that is not
/// a regular file or is larger than kMaxConfigFileBytes), a syntax error, an
/// unknown section or key, a value of the wrong type, a non-finite number, an out-of-range value
/// or a string outside its choices: the message names the file (and line where known), the key and
/// what is allowed. The schema must outlive the Config.
Config LoadConfig(const ConfigSchema& schema, const std::vector<std::string>& files,
                  const std::vector<std::string>& set_overrides);

/// As LoadConfig for one INI text held in memory (a config stored in a file's attribute), named
/// `name` in its messages.
Config LoadConfigText(const ConfigSchema& schema, const std::string& text, const std::string& name);

/// LoadConfig's body, over files and in-memory texts (config.cpp).
Config LoadConfigSources(const ConfigSchema& schema, const std::vector<ConfigSource>& sources,
                         const std::vector<std::string>& set_overrides);

/// The candidate within a plausible typo's distance of `word` (case-insensitive), else "".
std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace headstart::io
