// Run files: TOML -> RunConfig, and RunConfig -> TOML / JSON. The format is described in
// run_file.hpp. Each section is a table of key descriptors (name, type, allowed range, member);
// one generic reader checks a TOML table against such a table and one generic writer writes it.
#include "io/run_file.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <variant>

#include "sim/initial.hpp"
#include "sim/setup.hpp"

namespace osc::io {

// A TOML basic string.
std::string toml_quote(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f)
          out += fmt::format("\\u{:04X}", c);
        else
          out += ch;
    }
  }
  return out + "\"";
}

// A TOML float that reads back as exactly the same double.
std::string toml_float(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", x);  // shortest round-trip form
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRestPacking = 0.58;  // H = N (pi/6) / (0.58 Lx Ly)
constexpr double kGrainVolume = std::numbers::pi / 6.0;
constexpr double kRampTolerance = 1e-9;  // in steps: a value this close to `to` counts
constexpr double kMaxRampStages = 10000;
const std::vector<std::string> kParameterSections = {"grains", "plate", "sidewalls", "drive"};

// ---- small text helpers ------------------------------------------------------------------------

std::string join_path(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : std::string(sep)) + item;
  return out;
}

// A number as a person would write it: 1.3, 0, -2, 1e-09.
std::string num(double x) { return fmt::format("{}", x); }


std::optional<double> read_double(const std::string& s) {
  double x = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return x;
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

// A TOML value as written in a message.
std::string show(const toml::node& n) {
  if (const auto* v = n.as_integer()) return fmt::format("{}", v->get());
  if (const auto* v = n.as_floating_point()) return num(v->get());
  if (const auto* v = n.as_string()) return toml_quote(v->get());
  if (const auto* v = n.as_boolean()) return v->get() ? "true" : "false";
  return "(" + type_name(n) + ")";
}

// ---- key descriptors ---------------------------------------------------------------------------

using Value = std::variant<std::int64_t, double, std::string>;
enum class Type { Integer, Number, Text };

// An interval of allowed numbers; open ends are excluded.
struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;

  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);  // false for NaN
  }
  std::string describe() const {
    if (hi == kInf) return fmt::format("{} {}", lo_open ? ">" : ">=", num(lo));
    if (lo == -kInf) return fmt::format("{} {}", hi_open ? "<" : "<=", num(hi));
    return fmt::format("{}{}, {}{}", lo_open ? "(" : "[", num(lo), num(hi), hi_open ? ")" : "]");
  }
};
Range any_number() { return {}; }
Range at_least(double lo) { return {lo, kInf, false, false}; }
Range above(double lo) { return {lo, kInf, true, false}; }
Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }

// One key of a section whose values live in a struct S.
template <class S>
struct Key {
  std::string name;
  Type type;
  Range range;                       // Integer and Number keys
  std::vector<std::string> choices;  // Text keys: the allowed values; empty = any string
  std::function<Value(const S&)> get;
  std::function<void(S&, const Value&)> set;
};

template <class S>
Key<S> number(std::string name, double S::*m, Range range) {
  return {std::move(name),
          Type::Number,
          range,
          {},
          [m](const S& s) -> Value { return s.*m; },
          [m](S& s, const Value& v) { s.*m = std::get<double>(v); }};
}

template <class S, class Int>
Key<S> integer(std::string name, Int S::*m, Range range) {
  return {std::move(name),
          Type::Integer,
          range,
          {},
          [m](const S& s) -> Value { return static_cast<std::int64_t>(s.*m); },
          [m](S& s, const Value& v) { s.*m = static_cast<Int>(std::get<std::int64_t>(v)); }};
}

template <class S>
Key<S> text(std::string name, std::string S::*m) {
  return {std::move(name),
          Type::Text,
          {},
          {},
          [m](const S& s) -> Value { return s.*m; },
          [m](S& s, const Value& v) { s.*m = std::get<std::string>(v); }};
}

// A string key naming one of a few values of E.
template <class S, class E>
Key<S> choice(std::string name, E S::*m, std::vector<std::pair<std::string, E>> names) {
  std::vector<std::string> allowed;
  for (const auto& entry : names) allowed.push_back(entry.first);
  return {std::move(name),
          Type::Text,
          {},
          std::move(allowed),
          [m, names](const S& s) -> Value {
            for (const auto& [word, e] : names)
              if (s.*m == e) return word;
            return names.front().first;
          },
          [m, names](S& s, const Value& v) {
            for (const auto& [word, e] : names)
              if (word == std::get<std::string>(v)) s.*m = e;
          }};
}

std::string walls_name(const SystemSpec& s) {
  if (s.walls_x && s.walls_y) return "xy";
  if (s.walls_x) return "x";
  if (s.walls_y) return "y";
  return "none";
}

const std::vector<Key<SystemSpec>>& system_keys() {
  static const std::vector<Key<SystemSpec>> keys = {
      integer("N", &SystemSpec::N, closed(1, limits::kMaxGrains)),
      number("depth", &SystemSpec::depth, at_least(0)),
      number("Lx", &SystemSpec::Lx, above(0)),  // and >= 3 when periodic: read_system
      number("Ly", &SystemSpec::Ly, above(0)),
      integer("seed", &SystemSpec::seed, at_least(0)),
      Key<SystemSpec>{"walls",
                      Type::Text,
                      {},
                      {"none", "x", "y", "xy"},
                      [](const SystemSpec& s) -> Value { return walls_name(s); },
                      [](SystemSpec& s, const Value& v) {
                        const auto& w = std::get<std::string>(v);
                        s.walls_x = w == "x" || w == "xy";
                        s.walls_y = w == "y" || w == "xy";
                      }},
      number("lid", &SystemSpec::lid, at_least(0)),
      number("diameter", &SystemSpec::diameter, above(0)),
      number("K", &SystemSpec::K, closed(limits::kMinK, 1)),
      number("gravity", &SystemSpec::gravity, closed(limits::kMinGravity, limits::kMaxGravity)),
      number("initial_speed", &SystemSpec::initial_speed, at_least(0)),
      text("initial_state", &SystemSpec::initial_state),
  };
  return keys;
}

const std::vector<Key<Material>>& material_keys() {
  static const std::vector<Key<Material>> keys = {
      number("e0", &Material::e0, closed(0, 1)),
      number("beta0", &Material::beta0, closed(-1, 1)),
      number("mu", &Material::mu, closed(0, limits::kMaxMu)),
      choice("law", &Material::law,
             {{"velocity", RestitutionLaw::VelocityDependent}, {"constant", RestitutionLaw::Constant}}),
      number("tc", &Material::tc, at_least(0)),
  };
  return keys;
}

// The two forms of the drive are resolved in apply_drive.
const std::vector<Key<DriveSpec>>& drive_keys() {
  static const std::vector<Key<DriveSpec>> keys = {
      number("Gamma", &DriveSpec::Gamma, open_closed(0, limits::kMaxGamma)),
      number("fstar", &DriveSpec::fstar, above(0)),
      number("A", &DriveSpec::A, at_least(0)),
      number("f", &DriveSpec::f, above(0)),
  };
  return keys;
}

// The keys of the drive's active form ((Gamma, fstar) or (A, f)).
bool drive_key_active(const DriveSpec& d, const std::string& name) {
  return d.by_amplitude ? (name == "A" || name == "f") : (name == "Gamma" || name == "fstar");
}

const std::vector<Key<OutputSpec>>& output_keys() {
  static const std::vector<Key<OutputSpec>> keys = {
      number("strobe_phase", &OutputSpec::strobe_phase, closed_open(0, 1)),
      integer("strobe_every", &OutputSpec::strobe_every, closed(1, limits::kMaxCycles)),
      integer("gsd_every", &OutputSpec::gsd_every, closed(0, limits::kMaxCycles)),
      integer("checkpoint_every", &OutputSpec::checkpoint_every, closed(1, limits::kMaxCycles)),
      number("progress_seconds", &OutputSpec::progress_seconds, above(0)),
      number("grid", &OutputSpec::grid, above(0)),
      number("envelope_grid", &OutputSpec::envelope_grid, at_least(0)),
      number("envelope_dz", &OutputSpec::envelope_dz, above(0)),
      number("dz", &OutputSpec::dz, above(0)),
      integer("field_phases", &OutputSpec::field_phases, closed(1, limits::kMaxFieldPhases)),
  };
  return keys;
}

const std::vector<Key<SettleSpec>>& settle_keys() {
  static const std::vector<Key<SettleSpec>> keys = {
      integer("frames", &SettleSpec::frames, closed(0, limits::kMaxCycles)),
      number("wavelength_tol", &SettleSpec::wavelength_tol, open_closed(0, 1)),
      choice("parity", &SettleSpec::parity, {{"strobed", SettleParity::Strobed}, {"best", SettleParity::Best}}),
  };
  return keys;
}

// The plain keys of a [[stage]] table (its sub-tables are read separately).
const std::vector<Key<Stage>>& stage_keys() {
  static const std::vector<Key<Stage>> keys = {
      text("name", &Stage::name),
      integer("cycles", &Stage::cycles, closed(1, limits::kMaxCycles)),
  };
  return keys;
}
const std::vector<std::string> kStageTables = {"ramp", "grains", "plate", "sidewalls", "drive"};

struct TopLevel {
  std::int64_t cycles = 0;
};
const std::vector<Key<TopLevel>>& top_keys() {
  static const std::vector<Key<TopLevel>> keys = {integer("cycles", &TopLevel::cycles, closed(1, limits::kMaxCycles))};
  return keys;
}
const std::vector<std::string> kTopTables = {"system", "grains", "plate", "sidewalls",
                                             "drive",  "output", "settle", "stage"};

struct RampSpec {
  std::string key;
  double from = 0.0, to = 0.0, step = 0.0;
};
const std::vector<Key<RampSpec>>& ramp_keys() {
  static const std::vector<Key<RampSpec>> keys = {
      text("key", &RampSpec::key),
      number("from", &RampSpec::from, any_number()),
      number("to", &RampSpec::to, any_number()),
      number("step", &RampSpec::step, any_number()),
  };
  return keys;
}

Material& material(Parameters& p, std::string_view section) {
  if (section == "grains") return p.grains;
  if (section == "plate") return p.plate;
  return p.sidewalls;
}
const Material& material(const Parameters& p, std::string_view section) {
  return material(const_cast<Parameters&>(p), section);
}

// ---- reading -----------------------------------------------------------------------------------

// A checked value of a key and the node it came from (for the message's location).
struct Given {
  Value value;
  const toml::node* node = nullptr;
};
using Assignments = std::map<std::string, Given>;  // key name -> value

template <class S>
void apply(S& target, const Assignments& given, const std::vector<Key<S>>& keys) {
  for (const auto& key : keys)
    if (const auto it = given.find(key.name); it != given.end()) key.set(target, it->second.value);
}

// Checks TOML tables against key descriptors and reports errors with their origin.
class Reader {
 public:
  // overrides: dotted path -> the override text that set it; label: how an override is named
  // in messages ("--set", or e.g. "sweep.toml: axis").
  // override_nodes: the value nodes that overrides inserted -> the override text.
  Reader(std::string source, std::map<std::string, std::string> overrides, std::string label = "--set",
         std::map<const toml::node*, std::string> override_nodes = {})
      : source_(std::move(source)),
        overrides_(std::move(overrides)),
        label_(std::move(label)),
        override_nodes_(std::move(override_nodes)) {}

  const std::string& source() const { return source_; }

  // Where the value at `path` came from: "--set <override>" or "<source>:<line>" or "<source>".
  std::string where(const std::string& path, const toml::node* node) const {
    for (const auto& [set_path, text] : overrides_)  // an override set this value or a table above
      if (path == set_path || path.starts_with(set_path + ".")) return label_ + " " + text;
    if (const auto it = override_nodes_.find(node); node != nullptr && it != override_nodes_.end())
      return label_ + " " + it->second;  // a message about another key that names an override's value
    if (node != nullptr && node->source().begin.line > 0)
      return fmt::format("{}:{}", source_, node->source().begin.line);
    for (const auto& [set_path, text] : overrides_)  // a table that an override created
      if (set_path.starts_with(path + ".")) return label_ + " " + text;
    return source_;
  }

  [[noreturn]] void fail(const std::string& path, const toml::node* node, const std::string& message) const {
    throw ConfigError(where(path, node) + ": " + message, path);
  }

  // The sub-table `key` of `parent` (at `path`), nullptr when absent; anything else is refused.
  const toml::table* subtable(const toml::table& parent, const std::string& path,
                              std::string_view key) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) return nullptr;
    const std::string full = join_path(path, key);
    if (!node->is_table())
      fail(full, node, fmt::format("{} must be a table, got {}", full, type_name(*node)));
    return node->as_table();
  }

  // Checks every key of `table` (at `path`; `context` is "in [grains]" etc. for messages) against
  // `keys`; names in `subtables` are allowed and left to the caller.
  template <class S>
  Assignments read(const toml::table& table, const std::string& path, const std::string& context,
                   const std::vector<Key<S>>& keys, const std::vector<std::string>& subtables = {}) const {
    std::vector<std::pair<std::string, const toml::node*>> entries;  // in the file's order
    for (auto&& [k, node] : table) entries.emplace_back(std::string(k.str()), &node);
    std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
      return a.second->source().begin.line < b.second->source().begin.line;
    });
    Assignments given;
    for (const auto& [name, node] : entries) {
      if (std::find(subtables.begin(), subtables.end(), name) != subtables.end()) continue;
      const std::string full = join_path(path, name);
      const auto key =
          std::find_if(keys.begin(), keys.end(), [&](const Key<S>& k) { return k.name == name; });
      if (key == keys.end()) {
        std::vector<std::string> allowed;
        for (const auto& k : keys) allowed.push_back(k.name);
        allowed.insert(allowed.end(), subtables.begin(), subtables.end());
        fail(full, node,
             fmt::format("unknown key '{}' {} (allowed: {})", full, context, join(allowed, ", ")));
      }
      given[name] = Given{check(*key, full, *node), node};
    }
    return given;
  }

 private:
  template <class S>
  Value check(const Key<S>& key, const std::string& full, const toml::node& node) const {
    const auto out_of_range = [&] {
      fail(full, &node,
           fmt::format("{} = {} is out of range: allowed {}", full, show(node), key.range.describe()));
    };
    switch (key.type) {
      case Type::Integer: {
        if (!node.is_integer())
          fail(full, &node, fmt::format("{} must be an integer, got {}", full, type_name(node)));
        const std::int64_t v = node.as_integer()->get();
        if (!key.range.contains(static_cast<double>(v))) out_of_range();
        return v;
      }
      case Type::Number: {
        double x = 0.0;
        if (const auto* i = node.as_integer())
          x = static_cast<double>(i->get());
        else if (const auto* d = node.as_floating_point())
          x = d->get();
        else
          fail(full, &node, fmt::format("{} must be a number, got {}", full, type_name(node)));
        if (!std::isfinite(x))
          fail(full, &node, fmt::format("{} = {} is not a finite number", full, show(node)));
        if (!key.range.contains(x)) out_of_range();
        return x;
      }
      case Type::Text: {
        if (!node.is_string())
          fail(full, &node, fmt::format("{} must be a string, got {}", full, type_name(node)));
        std::string s = node.as_string()->get();
        if (!key.choices.empty() &&
            std::find(key.choices.begin(), key.choices.end(), s) == key.choices.end()) {
          std::vector<std::string> allowed;
          for (const auto& c : key.choices) allowed.push_back(toml_quote(c));
          fail(full, &node,
               fmt::format("{} = {} is not allowed: allowed {}", full, toml_quote(s), join(allowed, " | ")));
        }
        return s;
      }
    }
    return {};
  }

  std::string source_;
  std::map<std::string, std::string> overrides_;
  std::string label_;
  std::map<const toml::node*, std::string> override_nodes_;
};

SystemSpec read_system(const toml::table& doc, const Reader& r) {
  SystemSpec s;
  const toml::table* table = r.subtable(doc, "", "system");
  if (table == nullptr) return s;
  const Assignments given = r.read(*table, "system", "in [system]", system_keys());
  apply(s, given, system_keys());
  const auto node_of = [&](const char* key) {
    const auto it = given.find(key);
    return it == given.end() ? nullptr : it->second.node;
  };

  const auto check_periodic = [&](const char* key, double length, bool walls, const char* axis) {
    if (walls || length >= 3.0) return;
    r.fail(fmt::format("system.{}", key), node_of(key) != nullptr ? node_of(key) : node_of("walls"),
           fmt::format("system.{} = {} is out of range: allowed >= 3 when {} is periodic (system.walls = {})",
                       key, num(length), axis, toml_quote(walls_name(s))));
  };
  check_periodic("Lx", s.Lx, s.walls_x, "x");
  check_periodic("Ly", s.Ly, s.walls_y, "y");

  if (given.count("depth") != 0 && given.count("N") == 0 && s.depth > 0.0) {
    const double n = std::round(s.depth * kRestPacking * s.Lx * s.Ly / kGrainVolume);
    if (!(n >= 1.0) || n > 1e15)
      r.fail("system.depth", node_of("depth"),
             fmt::format("system.depth = {} gives N = round(depth 0.58 Lx Ly / (pi/6)) = {} grains: "
                         "allowed N > 0 (and at most 1e15)",
                         num(s.depth), num(n)));
    s.N = static_cast<std::int64_t>(n);
  }
  return s;
}

// The parameter tables ([grains], [plate], [sidewalls], [drive]) below `parent` at `path`
// ("" at the top level, "stage.<k>" in stage k).
std::map<std::string, Assignments> read_parameter_tables(const toml::table& parent, const std::string& path,
                                                         int stage, const Reader& r) {
  std::map<std::string, Assignments> tables;
  for (const auto& section : kParameterSections) {
    const toml::table* table = r.subtable(parent, path, section);
    if (table == nullptr) continue;
    const std::string context = stage == 0 ? fmt::format("in [{}]", section)
                                           : fmt::format("in [stage.{}] of stage {}", section, stage);
    const std::string full = join_path(path, section);
    if (section == "drive")
      tables[section] = r.read(*table, full, context, drive_keys());
    else
      tables[section] = r.read(*table, full, context, material_keys());
  }
  return tables;
}

// The drive after applying `given` (the keys of one [drive] table at `path`) to `prev`.
DriveSpec apply_drive(const DriveSpec& prev, const Assignments& given, const std::string& path,
                      const Reader& r) {
  const auto has = [&](const char* key) { return given.count(key) != 0; };
  const bool by_gamma = has("Gamma") || has("fstar");
  const bool by_amplitude = has("A") || has("f");
  if (by_gamma && by_amplitude) {
    const char* g = has("Gamma") ? "Gamma" : "fstar";
    const char* a = has("A") ? "A" : "f";
    r.fail(join_path(path, a), given.at(a).node,
           fmt::format("{} and {} cannot both be given: the drive is either (Gamma, fstar) or (A, f)",
                       join_path(path, g), join_path(path, a)));
  }
  if (!by_gamma && !by_amplitude) return prev;

  DriveSpec d = prev;
  if (prev.by_amplitude != by_amplitude) {  // switching form: both keys of the new form are needed
    const char* first = by_amplitude ? "A" : "Gamma";
    const char* second = by_amplitude ? "f" : "fstar";
    if (!has(first) || !has(second)) {
      const char* present = has(first) ? first : second;
      const char* missing = has(first) ? second : first;
      r.fail(join_path(path, missing), given.at(present).node,
             fmt::format("{} is given without {}: the {} drive is in the {} form, and switching to the {} "
                         "form needs both keys",
                         join_path(path, present), join_path(path, missing),
                         path == "drive" ? "default" : "inherited",
                         prev.by_amplitude ? "(A, f)" : "(Gamma, fstar)",
                         by_amplitude ? "(A, f)" : "(Gamma, fstar)"));
    }
    d = DriveSpec{};
    d.by_amplitude = by_amplitude;
    d.Gamma = d.fstar = d.A = d.f = 0.0;  // the inactive pair is 0
  }
  apply(d, given, drive_keys());
  return d;
}

Parameters apply_parameters(const Parameters& prev, const std::map<std::string, Assignments>& tables,
                            const std::string& path, const Reader& r) {
  Parameters p = prev;
  for (const auto& [section, given] : tables) {
    if (section == "drive")
      p.drive = apply_drive(prev.drive, given, join_path(path, "drive"), r);
    else
      apply(material(p, section), given, material_keys());
  }
  return p;
}

// ---- ramps -------------------------------------------------------------------------------------

struct Ramp {
  std::string section, key;  // "drive", "Gamma"
  std::vector<double> values;
  int decimals = -1;  // for the stage names; -1 = shortest form
  const toml::node* node = nullptr;
};

// The fewest decimals (up to 12) that write x exactly, or -1.
int decimals_of(double x) {
  for (int d = 0; d <= 12; ++d)
    if (read_double(fmt::format("{:.{}f}", x, d)) == x) return d;
  return -1;
}

// from + i step, rid of rounding noise: rounded to 1e-6 of the step's leading decimal.
double ramp_value(double from, double step, std::size_t i) {
  const double raw = from + static_cast<double>(i) * step;
  const int decimals = std::clamp(6 - static_cast<int>(std::floor(std::log10(std::abs(step)))), 0, 17);
  return read_double(fmt::format("{:.{}f}", raw, decimals)).value_or(raw);
}

std::optional<Ramp> read_ramp(const toml::table& stage_table, const std::string& stage_path, int stage,
                              const Reader& r) {
  const toml::table* table = r.subtable(stage_table, stage_path, "ramp");
  if (table == nullptr) return std::nullopt;
  const std::string path = stage_path + ".ramp";
  const Assignments given =
      r.read(*table, path, fmt::format("in [stage.ramp] of stage {}", stage), ramp_keys());
  for (const auto& key : ramp_keys())
    if (given.count(key.name) == 0)
      r.fail(
          join_path(path, key.name), table,
          fmt::format(
              "{}.{} is required: a ramp is {{ key = \"drive.Gamma\", from = 3.5, to = 2.1, step = -0.1 }}",
              path, key.name));
  RampSpec spec;
  apply(spec, given, ramp_keys());

  // The key: a float key of one of the parameter sections.
  Ramp ramp;
  ramp.node = table;
  std::vector<std::string> allowed;
  const Range* range = nullptr;
  for (const auto& section : kParameterSections) {
    const auto consider = [&](const auto& keys) {
      for (const auto& k : keys) {
        if (k.type != Type::Number) continue;
        const std::string name = section + "." + k.name;
        allowed.push_back(name);
        if (name == spec.key) {
          ramp.section = section;
          ramp.key = k.name;
          range = &k.range;
        }
      }
    };
    if (section == "drive")
      consider(drive_keys());
    else
      consider(material_keys());
  }
  if (range == nullptr)
    r.fail(path + ".key", given.at("key").node,
           fmt::format("{}.key = {} is not a parameter a ramp can change (allowed: {})", path,
                       toml_quote(spec.key), join(allowed, ", ")));

  // The values.
  const auto& step_node = given.at("step").node;
  if (spec.step == 0.0) r.fail(path + ".step", step_node, fmt::format("{}.step must not be 0", path));
  const double span = spec.to - spec.from;
  if (span != 0.0 && (span > 0.0) != (spec.step > 0.0))
    r.fail(path + ".step", step_node,
           fmt::format("{}.step = {} has the wrong sign: from {} {} to {} needs a {} step", path,
                       num(spec.step), num(spec.from), span > 0.0 ? "up" : "down", num(spec.to),
                       span > 0.0 ? "positive" : "negative"));
  const double count = std::floor(span / spec.step + kRampTolerance) + 1.0;
  if (!(count <= kMaxRampStages))
    r.fail(path, table,
           fmt::format("{} from {} to {} by {} gives {} stages: at most {}", path, num(spec.from),
                       num(spec.to), num(spec.step), num(count), num(kMaxRampStages)));
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
    const double v = ramp_value(spec.from, spec.step, i);
    if (!range->contains(v))
      r.fail(path, table,
             fmt::format("{} takes {} to {}, which is out of range: allowed {}", path, spec.key, num(v),
                         range->describe()));
    ramp.values.push_back(v);
  }
  const int d_from = decimals_of(spec.from), d_step = decimals_of(spec.step);
  ramp.decimals = (d_from < 0 || d_step < 0) ? -1 : std::max(d_from, d_step);
  return ramp;
}

// ---- stages and the document -------------------------------------------------------------------

// A parameter key of [[stage]] k that only restates the value the stage inherits.
struct Restated {
  int stage;
  std::string section, key;
};

// True when `value` for section.key is what `p` already holds (a drive key: in the same form).
bool restates(const Parameters& p, const std::string& section, const std::string& key, const Value& value) {
  const auto same = [&](const auto& keys, const auto& target) {
    for (const auto& k : keys)
      if (k.name == key) return k.get(target) == value;
    return false;
  };
  if (section == "drive") return drive_key_active(p.drive, key) && same(drive_keys(), p.drive);
  return same(material_keys(), material(p, section));
}

// Reads [[stage]] k (1-based) and appends its stage (or, with a ramp, its stages) to `out`;
// `current` holds the parameters it inherits and is updated. The stage's keys that restate
// `current` are appended to *restated when it is given.
void read_stage(const toml::node& node, int k, Parameters& current, std::vector<Stage>& out,
                const Reader& r, std::vector<Restated>* restated) {
  const std::string path = fmt::format("stage.{}", k);
  const toml::table* table = node.as_table();
  if (table == nullptr)
    r.fail(path, &node, fmt::format("{} must be a table ([[stage]]), got {}", path, type_name(node)));
  const Assignments given =
      r.read(*table, path, fmt::format("in [[stage]] {}", k), stage_keys(), kStageTables);
  if (given.count("cycles") == 0)
    r.fail(path + ".cycles", table, fmt::format("{}.cycles is required (an integer >= 1)", path));
  Stage head;
  head.name = fmt::format("stage-{}", k);
  apply(head, given, stage_keys());
  if (head.name.empty())
    r.fail(path + ".name", given.at("name").node, fmt::format("{}.name must not be empty", path));

  auto tables = read_parameter_tables(*table, path, k, r);
  if (restated != nullptr)
    for (const auto& [section, given] : tables)
      for (const auto& [key, g] : given)
        if (restates(current, section, key, g.value)) restated->push_back({k, section, key});
  const std::optional<Ramp> ramp = read_ramp(*table, path, k, r);
  if (!ramp) {
    head.params = apply_parameters(current, tables, path, r);
    current = head.params;
    out.push_back(head);
    return;
  }
  const std::string ramped = fmt::format("{}.{}.{}", path, ramp->section, ramp->key);
  if (const auto it = tables[ramp->section].find(ramp->key); it != tables[ramp->section].end())
    r.fail(
        ramped, it->second.node,
        fmt::format("{} is set in the stage and also ramped by {}.ramp: remove one of them", ramped, path));
  if (ramp->section == "drive") {  // the ramped key decides the drive's form in this stage
    const bool amplitude = ramp->key == "A" || ramp->key == "f";
    const char* partner = ramp->key == "Gamma"   ? "fstar"
                          : ramp->key == "fstar" ? "Gamma"
                          : ramp->key == "A"     ? "f"
                                                 : "A";
    const Assignments& drive = tables["drive"];
    const std::array<const char*, 2> other_form =
        amplitude ? std::array<const char*, 2>{"Gamma", "fstar"} : std::array<const char*, 2>{"A", "f"};
    for (const char* other : other_form)
      if (const auto it = drive.find(other); it != drive.end())
        r.fail(fmt::format("{}.drive.{}", path, other), it->second.node,
               fmt::format("{}.drive.{} cannot be given while {}.ramp changes drive.{}: the drive is either "
                           "(Gamma, fstar) or (A, f)",
                           path, other, path, ramp->key));
    if (current.drive.by_amplitude != amplitude && drive.count(partner) == 0)
      r.fail(
          fmt::format("{}.drive.{}", path, partner), ramp->node,
          fmt::format("{}.ramp changes drive.{}, but the inherited drive is in the {} form: switching to the "
                      "{} form needs {}.drive.{} as well",
                      path, ramp->key, amplitude ? "(Gamma, fstar)" : "(A, f)",
                      amplitude ? "(A, f)" : "(Gamma, fstar)", path, partner));
  }
  for (const double v : ramp->values) {
    auto with_value = tables;
    with_value[ramp->section][ramp->key] = Given{v, ramp->node};
    Stage s;
    s.name = ramp->decimals < 0 ? fmt::format("{}-{}", head.name, v)
                                : fmt::format("{}-{:.{}f}", head.name, v, ramp->decimals);
    s.cycles = head.cycles;
    s.params = apply_parameters(current, with_value, path, r);
    current = s.params;
    out.push_back(s);
  }
}

void check_unique_names(const RunConfig& c, const Reader& r);
void check_feasible(const RunConfig& c, const Reader& r);

RunConfig interpret(const toml::table& doc, const Reader& r, std::vector<Restated>* restated = nullptr) {
  const Assignments top = r.read(doc, "", "at the top level", top_keys(), kTopTables);
  RunConfig config;
  config.system = read_system(doc, r);
  const Parameters base = apply_parameters(Parameters{}, read_parameter_tables(doc, "", 0, r), "", r);
  if (const toml::table* table = r.subtable(doc, "", "output"))
    apply(config.output, r.read(*table, "output", "in [output]", output_keys()), output_keys());
  if (const toml::table* table = r.subtable(doc, "", "settle"))
    apply(config.settle, r.read(*table, "settle", "in [settle]", settle_keys()), settle_keys());

  const toml::node* stages = doc.get("stage");
  if (stages != nullptr && top.count("cycles") != 0)
    r.fail("cycles", top.at("cycles").node,
           "a top-level cycles and [[stage]] tables cannot both be given: give each [[stage]] its cycles");
  if (stages != nullptr) {
    const toml::array* array = stages->as_array();
    if (array == nullptr)
      r.fail("stage", stages,
             fmt::format("stage must be an array of tables (write [[stage]]), got {}", type_name(*stages)));
    if (array->empty()) r.fail("stage", stages, "stage is empty: give at least one [[stage]]");
    Parameters current = base;
    for (std::size_t i = 0; i < array->size(); ++i)
      read_stage(*array->get(i), static_cast<int>(i) + 1, current, config.stages, r, restated);
  } else if (top.count("cycles") != 0) {
    Stage run;
    run.name = "run";
    run.cycles = std::get<std::int64_t>(top.at("cycles").value);
    run.params = base;
    config.stages.push_back(run);
  } else {
    throw ConfigError(r.source() +
                          ": no stages: give [[stage]] tables, each with cycles, or a top-level "
                          "cycles = <n> for a single stage \"run\"",
                      "cycles");
  }
  check_unique_names(config, r);
  check_feasible(config, r);
  return config;
}

// ---- what a run can do -------------------------------------------------------------------------

// The checks that need several keys at once: grid and bin counts from the box, the heights and
// the spacings, the drive's amplitude and speed from (Gamma, fstar, depth, gravity), the lid fit.
// Each refusal names the key to change and its allowed range, given the other keys.
void check_feasible(const RunConfig& c, const Reader& r) {
  const SystemSpec& s = c.system;
  const double d = s.diameter, g = s.gravity;
  const auto refuse = [&](const std::string& key, const std::string& message) { r.fail(key, nullptr, message); };

  // The box in grain diameters: a periodic side holds at least 3 (the 27-cell neighbourhood).
  for (const auto& [key, L, walls] : {std::tuple{"system.Lx", s.Lx, s.walls_x}, std::tuple{"system.Ly", s.Ly, s.walls_y}}) {
    const double lo = walls ? 1.0 : 3.0;
    if (!(L / d >= lo) || !(L / d <= limits::kMaxSide))
      refuse(key, fmt::format("{} = {} is {} grain diameters (system.diameter = {}): allowed [{}, {}] diameters{}",
                              key, num(L), num(L / d), num(d), num(lo), num(limits::kMaxSide),
                              walls ? "" : " when periodic"));
  }
  if (!(s.Lx / d * (s.Ly / d) <= limits::kMaxColumns))
    refuse("system.Lx", fmt::format("system.Lx x system.Ly = {} x {} is {} grain diameters squared: allowed at most {}",
                                    num(s.Lx), num(s.Ly), num(s.Lx / d * (s.Ly / d)), num(limits::kMaxColumns)));
  if (s.lid > 0 && !(s.lid / d <= limits::kMaxLid))
    refuse("system.lid", fmt::format("system.lid = {} is out of range: allowed 0 or at most {} grain diameters",
                                     num(s.lid), num(limits::kMaxLid * d)));
  const double v_unit = std::sqrt(g * d);
  if (!(s.initial_speed <= limits::kMaxSpeed * v_unit))
    refuse("system.initial_speed",
           fmt::format("system.initial_speed = {} is out of range: allowed [0, {}] (= {} sqrt(gravity diameter))",
                       num(s.initial_speed), num(limits::kMaxSpeed * v_unit), num(limits::kMaxSpeed)));

  // The drive of every stage: plate amplitude, frequency and speed within what the plate solver
  // resolves in double precision.
  const double H = sim::layer_depth(s);
  std::int64_t total = 0;
  for (std::size_t k = 0; k < c.stages.size(); ++k) {
    const Stage& st = c.stages[k];
    total += st.cycles;
    const DriveSpec& dr = st.params.drive;
    const auto [A, f] = sim::amplitude_frequency(dr, H, g);
    const std::string form = dr.by_amplitude
                                 ? fmt::format("drive.A = {}, drive.f = {}", num(dr.A), num(dr.f))
                                 : fmt::format("drive.Gamma = {}, drive.fstar = {} (H = {}, gravity = {})",
                                               num(dr.Gamma), num(dr.fstar), num(H), num(g));
    const std::string key = dr.by_amplitude ? "drive.f" : "drive.fstar";
    const std::string where = fmt::format("stage {} '{}': {}", k + 1, st.name, form);
    const double omega = 2.0 * std::numbers::pi * f;
    if (!(f <= limits::kMaxFrequency * std::sqrt(g / d)))
      refuse(key, fmt::format("{} gives a frequency f = {}: allowed at most {} sqrt(gravity / diameter)", where,
                              num(f), num(limits::kMaxFrequency)));
    if (!(A <= limits::kMaxAmplitude * d))
      refuse(key, fmt::format("{} gives a plate amplitude A = {}: allowed at most {} grain diameters", where,
                              num(A), num(limits::kMaxAmplitude)));
    if (!(A * omega <= limits::kMaxSpeed * v_unit))
      refuse(key, fmt::format("{} gives a plate speed A 2 pi f = {}: allowed at most {} sqrt(gravity diameter)",
                              where, num(A * omega), num(limits::kMaxSpeed)));
  }
  if (!(static_cast<double>(total) <= limits::kMaxCycles))
    refuse("cycles", fmt::format("the stages add up to {} cycles: allowed at most {}", total, num(limits::kMaxCycles)));

  // The settle rule needs its frames within the last stage (strobed on cycles c with
  // c % strobe_every == 0, c counted from the run's start), or it could never be met.
  // With settle.parity = "best" the frames are every cycle's, and the window is 2 x frames.
  if (c.settle.frames > 0) {
    const bool best = c.settle.parity == SettleParity::Best;
    if (best && c.output.strobe_every != 1)
      refuse("settle.parity",
             fmt::format("settle.parity = \"best\" compares the frames of even and odd cycles: it needs "
                         "output.strobe_every = 1, not {}",
                         c.output.strobe_every));
    const Stage& last = c.stages.back();
    const std::int64_t start = total - last.cycles, every = c.output.strobe_every;
    const std::int64_t strobed = (total - 1) / every - (start - 1 + every) / every + 1;
    const std::int64_t needed = best ? 2 * c.settle.frames : c.settle.frames;
    if (needed > strobed)
      refuse("settle.frames",
             fmt::format("settle.frames = {} {}cannot fit the last stage '{}': its {} cycles hold {} "
                         "frames (output.strobe_every = {}); allowed at most {}, or lengthen the stage",
                         c.settle.frames, best ? "frames of one parity (2 x frames strobed frames) " : "strobed frames ",
                         last.name, last.cycles, strobed, every, best ? strobed / 2 : strobed));
  }

  // The grains fit: under a lid, the lattice sites between plate and lid at t = 0.
  const sim::Geometry geo = sim::geometry_of(s);
  if (s.initial_state.empty()) {
    const auto [A0, f0] = sim::amplitude_frequency(c.stages.front().params.drive, H, g);
    (void)f0;
    const std::int64_t capacity = sim::lattice_capacity(geo, A0);
    if (s.N > capacity)
      refuse(s.lid > 0 ? "system.lid" : "system.N",
             s.lid > 0 ? fmt::format("system.N = {} grains do not fit below system.lid = {} in the {} x {} box: at "
                                     "most {} (a lattice of spacing 1.05 diameters between plate and lid); "
                                     "raise system.lid or lower system.N",
                                     s.N, num(s.lid), num(s.Lx), num(s.Ly), capacity)
                       : fmt::format("system.N = {} grains do not fit the {} x {} box", s.N, num(s.Lx), num(s.Ly)));
  }

  // Output grids and bins.
  const OutputSpec& o = c.output;
  const auto grid_cells = [&](double spacing) {
    return std::max(1.0, std::round(s.Lx / spacing)) * std::max(1.0, std::round(s.Ly / spacing));
  };
  const auto check_grid = [&](const char* key, double spacing) {
    const double n = grid_cells(spacing);
    if (!(n >= 2.0 && n <= limits::kMaxGridCells))
      refuse(key, fmt::format("{} = {} makes {} columns of the {} x {} box: allowed [2, {}] columns, i.e. "
                              "spacings from {} to {}",
                              key, num(spacing), num(n), num(s.Lx), num(s.Ly), num(limits::kMaxGridCells),
                              num(std::sqrt(s.Lx * s.Ly / limits::kMaxGridCells)), num(std::max(s.Lx, s.Ly) / 2.0)));
    return n;
  };
  check_grid("output.grid", o.grid);
  const double env_cols = o.envelope_grid > 0 ? check_grid("output.envelope_grid", o.envelope_grid)
                                              : (s.Ly <= 20.0 ? std::round(s.Lx) : grid_cells(2.0));
  if (!(env_cols * (limits::kHydroHeight / o.envelope_dz) <= limits::kMaxEnvelopeBins))
    refuse("output.envelope_dz",
           fmt::format("output.envelope_dz = {} with {} envelope columns makes {} bins over {} sigma: allowed at most "
                       "{}, i.e. envelope_dz >= {}",
                       num(o.envelope_dz), num(env_cols), num(env_cols * limits::kHydroHeight / o.envelope_dz),
                       num(limits::kHydroHeight), num(limits::kMaxEnvelopeBins),
                       num(env_cols * limits::kHydroHeight / limits::kMaxEnvelopeBins)));
  const double hydro_bins = static_cast<double>(o.field_phases) * std::ceil(limits::kHydroHeight / o.dz);
  if (!(hydro_bins <= limits::kMaxHydroBins))
    refuse("output.dz", fmt::format("output.dz = {} with output.field_phases = {} makes {} bins over {} sigma: allowed "
                                    "at most {}, i.e. dz >= {}",
                                    num(o.dz), o.field_phases, num(hydro_bins), num(limits::kHydroHeight),
                                    num(limits::kMaxHydroBins),
                                    num(static_cast<double>(o.field_phases) * limits::kHydroHeight / limits::kMaxHydroBins)));
}

// Stage names are unique: each one names its own hydro/<name> group in results.h5.
void check_unique_names(const RunConfig& c, const Reader& r) {
  std::map<std::string, std::size_t> seen;  // name as a group ('/' -> '_') -> stage (1-based)
  for (std::size_t k = 0; k < c.stages.size(); ++k) {
    std::string group = c.stages[k].name;
    std::replace(group.begin(), group.end(), '/', '_');
    const auto [it, fresh] = seen.emplace(group, k + 1);
    if (!fresh)
      r.fail("stage.name", nullptr,
             fmt::format("stage {} is named {} like stage {} ({}): stage names must be unique (each names its "
                         "hydro/<name> group in results.h5)",
                         k + 1, toml_quote(c.stages[k].name), it->second, toml_quote(c.stages[it->second - 1].name)));
  }
}

// ---- overrides ---------------------------------------------------------------------------------

struct Override {
  std::string text;                // as given: "stage.2.plate.mu=0"
  std::vector<std::string> parts;  // "stage", "2", "plate", "mu"
  std::string path;                // normalised: "stage.2.plate.mu"
  const toml::node* node = nullptr;  // the value it inserted
};

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(" \t") - first + 1));
}

std::optional<int> positive_index(const std::string& s) {
  int k = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), k);
  if (ec != std::errc{} || end != s.data() + s.size() || k < 1) return std::nullopt;
  return k;
}

// The value of an override as a one-entry table {v = value}: a TOML value, else a string.
toml::table override_value(const std::string& text) {
  try {
    toml::table t = toml::parse(std::string_view("v = " + text), std::string_view("--set"));
    if (t.size() == 1 && t.contains("v")) return t;
  } catch (const toml::parse_error&) {
  }
  toml::table t;
  t.insert("v", text);
  return t;
}

// Applies one override to the document; `label` names it in messages ("--set").
Override apply_override(toml::table& doc, const std::string& text, const std::string& label) {
  const auto fail = [&](const std::string& why) {
    throw ConfigError(label + " " + text + ": " + why, trim(std::string_view(text).substr(0, text.find('='))));
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos) fail("expected key=value, e.g. drive.Gamma=2.5 or stage.2.plate.mu=0");
  Override o;
  o.text = text;
  const std::string key = trim(std::string_view(text).substr(0, eq));
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    o.parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (o.parts.back().empty()) fail(fmt::format("'{}' is not a dotted key like grains.mu", key));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }

  toml::table* table = &doc;
  std::string path;
  for (std::size_t i = 0; i + 1 < o.parts.size(); ++i) {
    const std::string& part = o.parts[i];
    if (i == 0 && part == "stage") {  // stage.<k>.<key>
      const std::optional<int> k = o.parts.size() >= 3 ? positive_index(o.parts[1]) : std::nullopt;
      if (!k) fail("address a key of stage k as stage.<k>.<key>, k = 1, 2, ... (e.g. stage.2.plate.mu=0)");
      toml::array* stages = doc.get_as<toml::array>("stage");
      const std::size_t count = stages == nullptr ? 0 : stages->size();
      if (static_cast<std::size_t>(*k) > count)
        fail(fmt::format("there is no stage {}: the run file has {} [[stage]] table{}", *k, count,
                         count == 1 ? "" : "s"));
      table = stages->get(static_cast<std::size_t>(*k) - 1)->as_table();
      if (table == nullptr) fail(fmt::format("stage {} is not a table", *k));
      path = fmt::format("stage.{}", *k);
      ++i;
      continue;
    }
    path = join_path(path, part);
    if (!table->contains(part)) table->insert(part, toml::table{});
    toml::node* node = table->get(part);
    if (!node->is_table()) fail(fmt::format("{} is not a table (got {})", path, type_name(*node)));
    table = node->as_table();
  }
  o.path = join_path(path, o.parts.back());

  toml::table value = override_value(trim(std::string_view(text).substr(eq + 1)));
  value.get("v")->visit([&](auto& node) { table->insert_or_assign(o.parts.back(), std::move(node)); });
  o.node = table->get(o.parts.back());
  return o;
}

// Overrides of top-level parameters that the first stage replaces have no effect.
void warn_masked_overrides(const toml::table& doc, const std::vector<Override>& overrides,
                           const std::string& label, std::vector<std::string>& warnings) {
  const toml::array* stages = doc.get_as<toml::array>("stage");
  const toml::table* first = (stages == nullptr || stages->empty()) ? nullptr : stages->get(0)->as_table();
  if (first == nullptr) return;
  for (const auto& o : overrides) {
    if (o.parts.size() != 2 || std::find(kParameterSections.begin(), kParameterSections.end(), o.parts[0]) ==
                                   kParameterSections.end())
      continue;
    const std::string& section = o.parts[0];
    const toml::table* table = first->get_as<toml::table>(section);
    const toml::table* ramp = first->get_as<toml::table>("ramp");
    const toml::node* ramp_key = ramp == nullptr ? nullptr : ramp->get("key");
    std::string reason;  // why the top-level value is never used
    if (table != nullptr && table->contains(o.parts[1]))
      reason = fmt::format("stage 1 sets {} itself", o.path);
    else if (ramp_key != nullptr && ramp_key->value<std::string>() == o.path)
      reason = fmt::format("stage 1 ramps {}", o.path);
    else if (section == "drive" && table != nullptr) {
      const bool gamma_form = o.parts[1] == "Gamma" || o.parts[1] == "fstar";
      if (gamma_form ? table->contains("A") || table->contains("f")
                     : table->contains("Gamma") || table->contains("fstar"))
        reason =
            fmt::format("stage 1 gives the drive in the {} form", gamma_form ? "(A, f)" : "(Gamma, fstar)");
    }
    if (!reason.empty())
      warnings.push_back(fmt::format("{} {} has no effect: {} (address the stage: stage.1.{}=...)", label,
                                     o.text, reason, o.path));
  }
}

// Removes the stage keys that only restate the value the stage inherits (the demo's and many run
// files' stages write out the top-level drive and materials): they are no change, and must not
// pin the value against an override of the top-level key. Which keys these are is decided on
// the file as written, before any override; a file that is not valid on its own is left as it is
// (its error is reported when it is read with the overrides).
void drop_restatements(toml::table& doc, const std::string& source_name, const std::string& label) {
  std::vector<Restated> restated;
  try {
    (void)interpret(doc, Reader(source_name, {}, label), &restated);
  } catch (const ConfigError&) {
    return;
  }
  toml::array* stages = doc.get_as<toml::array>("stage");
  for (const Restated& r : restated)
    if (toml::table* section = stages->get(static_cast<std::size_t>(r.stage) - 1)->as_table()->get_as<toml::table>(r.section))
      section->erase(r.key);
}

void warn_weak_drive(const RunConfig& config, std::vector<std::string>& warnings) {
  for (std::size_t i = 0; i < config.stages.size(); ++i) {
    const Stage& s = config.stages[i];
    const DriveSpec& d = s.params.drive;
    const double gamma =
        d.by_amplitude ? d.A * std::pow(2.0 * std::numbers::pi * d.f, 2) / config.system.gravity : d.Gamma;
    if (gamma < 1.0)
      warnings.push_back(fmt::format(
          "stage {} '{}': Gamma = {}{:.4g} < 1: the plate's acceleration never exceeds gravity, so the layer "
          "will not leave the plate",
          i + 1, s.name, d.by_amplitude ? "A (2 pi f)^2 / g = " : "", gamma));
  }
}

// ---- writing -----------------------------------------------------------------------------------

std::string toml_value(const Value& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>)
          return toml_float(x);
        else if constexpr (std::is_same_v<T, std::string>)
          return toml_quote(x);
        else
          return fmt::format("{}", x);
      },
      v);
}

nlohmann::ordered_json json_value(const Value& v) {
  return std::visit([](const auto& x) { return nlohmann::ordered_json(x); }, v);
}

template <class S>
std::vector<std::pair<std::string, Value>> entries(const S& s, const std::vector<Key<S>>& keys) {
  std::vector<std::pair<std::string, Value>> out;
  for (const auto& key : keys) {
    if constexpr (std::is_same_v<S, DriveSpec>)
      if (!drive_key_active(s, key.name)) continue;
    out.emplace_back(key.name, key.get(s));
  }
  return out;
}

template <class S>
std::string toml_section(const std::string& header, const S& s, const std::vector<Key<S>>& keys) {
  std::string out = header + "\n";
  for (const auto& [name, value] : entries(s, keys)) out += fmt::format("{} = {}\n", name, toml_value(value));
  return out;
}

template <class S>
nlohmann::ordered_json json_section(const S& s, const std::vector<Key<S>>& keys) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [name, value] : entries(s, keys)) j[name] = json_value(value);
  return j;
}

void check_writable(const RunConfig& config) {
  if (config.system.seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw ConfigError(
        fmt::format("system.seed = {} does not fit a TOML integer (at most 2^63 - 1)", config.system.seed),
        "system.seed");
}

}  // namespace

// ---- public API --------------------------------------------------------------------------------

RunConfig parse_run_file(const std::string& toml_text, const std::vector<std::string>& overrides,
                         const std::string& source_name, std::vector<std::string>* warnings,
                         const RunFileOptions& options) {
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(toml_text), std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: invalid TOML: {}", source_name, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  if (!options.table.empty()) {  // the run is one table of the document (moved: keeps line numbers)
    toml::node* node = doc.get(options.table);
    if (node == nullptr)
      throw ConfigError(fmt::format("{}: no [{}] table: it holds the run ([{}.system], [[{}.stage]], ...)",
                                    source_name, options.table, options.table, options.table),
                        options.table);
    if (!node->is_table())
      throw ConfigError(fmt::format("{}:{}: {} must be a table, got {}", source_name, node->source().begin.line,
                                    options.table, type_name(*node)),
                        options.table);
    toml::table run = std::move(*node->as_table());
    doc = std::move(run);
  }
  if (!overrides.empty()) drop_restatements(doc, source_name, options.override_label);
  std::vector<Override> applied;
  std::map<std::string, std::string> origin;
  for (const auto& text : overrides) {
    applied.push_back(apply_override(doc, text, options.override_label));
    origin[applied.back().path] = applied.back().text;
  }
  std::map<const toml::node*, std::string> nodes;  // the values still in the document
  for (std::size_t i = 0; i < applied.size(); ++i) {
    bool replaced = false;  // by a later override of the same key or of a table above it
    for (std::size_t j = i + 1; j < applied.size(); ++j)
      replaced = replaced || applied[i].path == applied[j].path || applied[i].path.starts_with(applied[j].path + ".");
    if (!replaced) nodes[applied[i].node] = applied[i].text;
  }
  const RunConfig config = interpret(doc, Reader(source_name, origin, options.override_label, nodes));
  if (warnings != nullptr) {
    warn_masked_overrides(doc, applied, options.override_label, *warnings);
    warn_weak_drive(config, *warnings);
  }
  return config;
}

Parameters change_parameters(const Parameters& current, const std::vector<std::string>& changes,
                             const std::string& label) {
  toml::table doc;
  std::map<std::string, std::string> origin;
  std::map<const toml::node*, std::string> nodes;
  for (const auto& text : changes) {
    const Override o = apply_override(doc, text, label);
    if (std::find(kParameterSections.begin(), kParameterSections.end(), o.parts.front()) == kParameterSections.end() ||
        o.parts.size() < 2)
      throw ConfigError(fmt::format("{} {}: {} cannot change during a run (allowed: the keys of [grains], "
                                    "[plate], [sidewalls] and [drive], e.g. drive.Gamma=2.5)",
                                    label, text, o.path),
                        o.path);
    origin[o.path] = o.text;
    nodes[o.node] = o.text;
  }
  const Reader r(label, origin, label, nodes);
  return apply_parameters(current, read_parameter_tables(doc, "", 0, r), "", r);
}

RunConfig load_run_file(const std::string& path, const std::vector<std::string>& overrides,
                        std::vector<std::string>* warnings) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw ConfigError(fmt::format("run file '{}' does not exist", path));
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(fmt::format("run file '{}' is a directory", path));
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  if (in) text << in.rdbuf();
  if (!in || in.bad()) throw ConfigError(fmt::format("cannot read run file '{}'", path));
  return parse_run_file(text.str(), overrides, path, warnings);
}

RunConfig demo_config() {
  RunConfig c;
  c.system.N = 8900;
  c.system.depth = 0.0;  // derived: H = 8900 (pi/6) / (0.58 200 10) = 4.0 sigma
  c.system.Lx = 200.0;
  c.system.Ly = 10.0;
  c.system.walls_x = c.system.walls_y = false;  // periodic in x and y
  Parameters p;
  p.grains = Material{0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0};
  p.plate = p.grains;
  p.sidewalls = p.grains;  // unused: there are no sidewalls
  p.drive = DriveSpec{};
  p.drive.by_amplitude = false;
  p.drive.Gamma = 3.0;
  p.drive.fstar = 0.3;
  Stage pattern;
  pattern.name = "pattern";
  pattern.cycles = 60;
  pattern.params = p;
  c.stages = {pattern};
  // Strobed frames every cycle, not every second: consecutive frames show the f/2 response (the
  // pattern inverted from one cycle to the next; python/plot_run.py's f2_response.png); the
  // paper's f/2 strobe is every second of them (fig2_spacetime.png, the movie).
  c.output.strobe_every = 1;
  return c;
}

std::string to_toml(const RunConfig& config) {
  check_writable(config);
  std::string out = "# oscillon run file: the fully resolved configuration\n\n";
  out += toml_section("[system]", config.system, system_keys()) + "\n";
  out += toml_section("[output]", config.output, output_keys());
  // Only when on: the configurations (and checkpoints) of runs without the rule stay as they were.
  if (config.settle.frames > 0) out += "\n" + toml_section("[settle]", config.settle, settle_keys());
  for (const Stage& s : config.stages) {
    out += "\n" + toml_section("[[stage]]", s, stage_keys());
    for (const std::string section : {"grains", "plate", "sidewalls"})
      out += toml_section("[stage." + section + "]", material(s.params, section), material_keys());
    out += toml_section("[stage.drive]", s.params.drive, drive_keys());
  }
  return out;
}

std::string to_json(const RunConfig& config) {
  nlohmann::ordered_json j;
  j["system"] = json_section(config.system, system_keys());
  j["output"] = json_section(config.output, output_keys());
  if (config.settle.frames > 0) j["settle"] = json_section(config.settle, settle_keys());
  j["stage"] = nlohmann::ordered_json::array();
  for (const Stage& s : config.stages) {
    nlohmann::ordered_json stage = json_section(s, stage_keys());
    stage["grains"] = json_section(s.params.grains, material_keys());
    stage["plate"] = json_section(s.params.plate, material_keys());
    stage["sidewalls"] = json_section(s.params.sidewalls, material_keys());
    stage["drive"] = json_section(s.params.drive, drive_keys());
    j["stage"].push_back(stage);
  }
  return j.dump(2) + "\n";
}

}  // namespace osc::io
