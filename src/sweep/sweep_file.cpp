// Sweep files: [base] + [axes] -> points. The format is described in sweep_file.hpp. The base
// run and every point are read by the one run-file parser (io/run_file.hpp): a point is the base
// table with one override per axis, so an axis key is checked exactly as `--set` is.
#include "sweep/sweep_file.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "io/run_file.hpp"

namespace osc::sweep {
namespace {

using io::ConfigError;

constexpr double kRangeTolerance = 1e-9;  // in steps: a value this close to stop counts
constexpr const char* kOverrideLabel = "axis";

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(" \t") - first + 1));
}

std::optional<double> read_double(const std::string& s) {
  double x = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return x;
}

std::optional<std::int64_t> read_integer(const std::string& s) {
  std::int64_t x = 0;
  const char* begin = s.data() + (s.starts_with('+') ? 1 : 0);
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), x);
  if (ec != std::errc{} || end != s.data() + s.size() || begin == end) return std::nullopt;
  return x;
}


std::string label_of(double x) { return fmt::format("{}", x); }

// start + i step, rid of rounding noise as a ramp is: rounded to 1e-6 of the step's leading
// decimal.
double range_value(double start, double step, std::size_t i) {
  const double raw = start + static_cast<double>(i) * step;
  const int decimals = std::clamp(6 - static_cast<int>(std::floor(std::log10(std::abs(step)))), 0, 17);
  return read_double(fmt::format("{:.{}f}", raw, decimals)).value_or(raw);
}

// A TOML value as written in the file, for messages.
std::string show(const toml::node& n) {
  if (const auto* v = n.as_string()) return io::toml_quote(v->get());
  if (const auto* v = n.as_integer()) return fmt::format("{}", v->get());
  if (const auto* v = n.as_floating_point()) return io::toml_float(v->get());
  if (const auto* v = n.as_boolean()) return v->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i == 6 && a->size() > 8) {
        out += fmt::format(", ... ({} values)", a->size());
        break;
      }
      out += (i ? ", " : "") + show(*a->get(i));
    }
    return out + "]";
  }
  if (n.is_table()) return "{...}";
  return "(a date or time)";
}

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

std::string at(const std::string& source, int line) {
  return line > 0 ? fmt::format("{}:{}", source, line) : source;
}

// The leaves of [axes]: (dotted key, node); "drive.Gamma" and drive.Gamma give the same key.
void collect_axes(const toml::table& table, const std::string& prefix,
                  std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (auto&& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table())
      collect_axes(*sub, key, out);
    else
      out.emplace_back(key, &node);
  }
}

// One value of a list axis.
void add_value(const toml::node& v, const std::string& where, Axis& axis) {
  if (const auto* i = v.as_integer()) {
    axis.values.push_back(fmt::format("{}", i->get()));
    axis.labels.push_back(fmt::format("{}", i->get()));
    axis.numbers.push_back(static_cast<double>(i->get()));
  } else if (const auto* d = v.as_floating_point()) {
    axis.values.push_back(io::toml_float(d->get()));
    axis.labels.push_back(label_of(d->get()));
    axis.numbers.push_back(d->get());
  } else if (const auto* s = v.as_string()) {
    axis.values.push_back(io::toml_quote(s->get()));
    axis.labels.push_back(s->get());
    axis.numbers.push_back(std::numeric_limits<double>::quiet_NaN());
    axis.numeric = false;
  } else if (const auto* b = v.as_boolean()) {
    axis.values.push_back(b->get() ? "true" : "false");
    axis.labels.push_back(axis.values.back());
    axis.numbers.push_back(std::numeric_limits<double>::quiet_NaN());
    axis.numeric = false;
  } else {
    throw ConfigError(fmt::format("{}: {} is not a value an axis can take: give numbers, strings or booleans",
                                  where, show(v)),
                      axis.key);
  }
}

// The axis whose override produced a run-file message "axis <key>=<value>: ...", if any.
const Axis* axis_of_message(const std::string& message, const std::vector<Axis>& axes,
                            const std::vector<std::string>& overrides) {
  const Axis* best = nullptr;
  std::size_t best_length = 0;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    const std::string head = std::string(kOverrideLabel) + " " + overrides[a];
    if (message.starts_with(head) && head.size() > best_length &&
        (message.size() == head.size() || message[head.size()] == ':' || message[head.size()] == ' ')) {
      best = &axes[a];
      best_length = head.size();
    }
  }
  return best;
}

// "drive.Gamma=2.5 drive.fstar=0.3".
std::string describe_point(const std::vector<Axis>& axes, const Point& p) {
  std::string out;
  for (std::size_t a = 0; a < axes.size(); ++a)
    out += fmt::format("{}{}={}", a ? " " : "", axes[a].key, axes[a].labels[p.value_index[a]]);
  return out;
}

}  // namespace

std::string point_name(std::size_t i, std::size_t n) {
  const std::size_t digits = std::max<std::size_t>(4, fmt::format("{}", n == 0 ? 0 : n - 1).size());
  return fmt::format("{:0{}}", i, digits);
}

std::string Sweep::describe(std::size_t point) const { return describe_point(axes, points.at(point)); }

void expand_range(const std::string& range, const std::string& where, const std::string& key, Axis& axis) {
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto colon = range.find(':', start);
    parts.push_back(trim(std::string_view(range).substr(start, colon == std::string::npos ? std::string::npos
                                                                                          : colon - start)));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const auto malformed = [&](const std::string& why) {
    throw ConfigError(fmt::format("{}: {}: a range is \"start:step:stop\" (e.g. \"2.0:0.5:7.0\"), a list is "
                                  "[a, b, ...]",
                                  where, why),
                      key);
  };
  if (parts.size() != 3) malformed(fmt::format("expected 3 numbers separated by ':', got {}", parts.size()));
  const auto empty = [&](const std::string& start, const std::string& step, const std::string& stop) {
    const bool down = read_double(stop).value_or(0) < read_double(start).value_or(0);
    throw ConfigError(fmt::format("{} is empty: from {} in steps of {} it never reaches {}{}", where, start, step,
                                  stop,
                                  down ? fmt::format(" (counting down needs a negative step: \"{}:-{}:{}\")",
                                                     start, step, stop)
                                       : fmt::format(" (counting up needs a positive step: \"{}:{}:{}\")", start,
                                                     step.substr(step.starts_with('-') ? 1 : 0), stop)),
                      key);
  };

  const auto i0 = read_integer(parts[0]), di = read_integer(parts[1]), i1 = read_integer(parts[2]);
  if (i0 && di && i1) {  // an integer range
    if (*di == 0) throw ConfigError(fmt::format("{}: the step must not be 0", where), key);
    const std::int64_t span = *i1 - *i0;
    if (span != 0 && (span > 0) != (*di > 0)) empty(parts[0], parts[1], parts[2]);
    const std::int64_t count = span / *di + 1;
    if (count > static_cast<std::int64_t>(kMaxPoints))
      throw ConfigError(fmt::format("{} has {} values: at most {}", where, count, kMaxPoints), key);
    for (std::int64_t i = 0; i < count; ++i) {
      const std::int64_t v = *i0 + i * *di;
      axis.values.push_back(fmt::format("{}", v));
      axis.labels.push_back(axis.values.back());
      axis.numbers.push_back(static_cast<double>(v));
    }
    return;
  }
  std::array<double, 3> x{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto v = read_double(parts[i].starts_with('+') ? parts[i].substr(1) : parts[i]);
    if (!v) malformed(fmt::format("'{}' is not a number", parts[i]));
    if (!std::isfinite(*v)) malformed(fmt::format("'{}' is not a finite number", parts[i]));
    x[i] = *v;
  }
  const double start = x[0], step = x[1], stop = x[2];
  if (step == 0.0) throw ConfigError(fmt::format("{}: the step must not be 0", where), key);
  const double steps = (stop - start) / step;
  if (steps < -kRangeTolerance) empty(parts[0], parts[1], parts[2]);
  const double count = std::floor(steps + kRangeTolerance) + 1.0;
  if (!(count <= static_cast<double>(kMaxPoints)))
    throw ConfigError(fmt::format("{} has {} values: at most {}", where, count, kMaxPoints), key);
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
    const double v = range_value(start, step, i);
    axis.values.push_back(io::toml_float(v));
    axis.labels.push_back(label_of(v));
    axis.numbers.push_back(v);
  }
}

Sweep parse_sweep_file(const std::string& text, const std::string& source) {
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(text), std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: invalid TOML: {}", source, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  for (auto&& [k, node] : doc)
    if (k.str() != "base" && k.str() != "axes")
      throw ConfigError(fmt::format("{}: unknown key '{}' at the top level of a sweep file (allowed: base, axes; "
                                    "the run's sections go under base: [base.system], [[base.stage]], ...)",
                                    at(source, line_of(node)), k.str()),
                        std::string(k.str()));
  const toml::node* base = doc.get("base");
  if (base == nullptr)
    throw ConfigError(fmt::format("{}: a sweep file needs a [base] table: the run every point starts from "
                                  "([base.system], [base.drive], [[base.stage]], ...)",
                                  source),
                      "base");
  if (!base->is_table())
    throw ConfigError(fmt::format("{}: base must be a table ([base.system], ...)", at(source, line_of(*base))),
                      "base");
  const toml::node* axes_node = doc.get("axes");
  if (axes_node == nullptr || !axes_node->is_table())
    throw ConfigError(fmt::format("{}: a sweep file needs an [axes] table, e.g.\n  [axes]\n  \"drive.Gamma\" = "
                                  "\"2.0:0.5:7.0\"\n  \"drive.fstar\" = [0.2, 0.3, 0.4]",
                                  axes_node ? at(source, line_of(*axes_node)) : source),
                      "axes");

  Sweep sweep;
  sweep.source = source;
  sweep.text = text;

  std::vector<std::pair<std::string, const toml::node*>> leaves;
  collect_axes(*axes_node->as_table(), "", leaves);
  std::stable_sort(leaves.begin(), leaves.end(),
                   [](const auto& a, const auto& b) { return line_of(*a.second) < line_of(*b.second); });
  if (leaves.empty())
    throw ConfigError(fmt::format("{}: [axes] has no axes: give at least one, e.g. \"drive.Gamma\" = "
                                  "\"2.0:0.5:7.0\" or \"grains.mu\" = [0, 0.5]",
                                  at(source, line_of(*axes_node))),
                      "axes");
  std::set<std::string> seen;
  for (const auto& [key, node] : leaves) {
    Axis axis;
    axis.key = key;
    axis.line = line_of(*node);
    axis.spec = show(*node);
    const std::string where = fmt::format("{}: axis \"{}\" = {}", at(source, axis.line), key, axis.spec);
    if (!seen.insert(key).second)
      throw ConfigError(fmt::format("{}: axis \"{}\" is given twice", at(source, axis.line), key), key);
    if (const toml::array* list = node->as_array()) {
      if (list->empty())
        throw ConfigError(fmt::format("{} is empty: give at least one value, e.g. [0.2, 0.3]", where), key);
      for (const toml::node& v : *list) add_value(v, where, axis);
    } else if (const auto* range = node->as_string()) {
      expand_range(range->get(), where, key, axis);
    } else {
      throw ConfigError(fmt::format("{}: an axis is a list of values [a, b, ...] or a range \"start:step:stop\"{}",
                                    where,
                                    node->is_number() ? fmt::format(" (one value: [{}])", axis.spec) : ""),
                        key);
    }
    sweep.axes.push_back(std::move(axis));
  }

  double count = 1.0;
  for (const Axis& a : sweep.axes) count *= static_cast<double>(a.values.size());
  if (count > static_cast<double>(kMaxPoints)) {
    std::string sizes;
    for (const Axis& a : sweep.axes) sizes += fmt::format("{}{} ({})", sizes.empty() ? "" : " x ", a.key, a.values.size());
    throw ConfigError(fmt::format("{}: the axes give {} points: at most {} ({})", source, count, kMaxPoints, sizes),
                      "axes");
  }
  const auto n = static_cast<std::size_t>(count);

  io::RunFileOptions options;
  options.table = "base";
  options.override_label = kOverrideLabel;
  std::map<std::string, std::size_t> by_config;
  std::set<std::string> warned;
  for (std::size_t i = 0; i < n; ++i) {
    Point p;
    p.index = i;
    p.name = point_name(i, n);
    p.value_index.resize(sweep.axes.size());
    for (std::size_t a = sweep.axes.size(), rest = i; a-- > 0;) {  // the last axis varies fastest
      p.value_index[a] = rest % sweep.axes[a].values.size();
      rest /= sweep.axes[a].values.size();
    }
    for (std::size_t a = 0; a < sweep.axes.size(); ++a)
      p.overrides.push_back(sweep.axes[a].key + "=" + sweep.axes[a].values[p.value_index[a]]);

    // A message that starts with "axis <key>=<value>" gets the axis's place in the file.
    const auto locate = [&](const std::string& message) {
      const Axis* axis = axis_of_message(message, sweep.axes, p.overrides);
      return axis != nullptr ? fmt::format("{}: {}", at(source, axis->line), message) : message;
    };
    std::vector<std::string> warnings;
    try {
      p.config = io::parse_run_file(text, p.overrides, source, &warnings, options);
    } catch (const ConfigError& e) {
      throw ConfigError(locate(e.what()), e.key());
    }
    for (const std::string& w : warnings) {
      if (const Axis* axis = axis_of_message(w, sweep.axes, p.overrides))  // "axis ... has no effect"
        throw ConfigError(locate(w) + "; a sweep axis must change the run", axis->key);
      const std::string shown = fmt::format("point {} ({}): {}", p.name, describe_point(sweep.axes, p), w);
      if (warned.insert(w).second) sweep.warnings.push_back(shown);
    }
    p.config_toml = io::to_toml(p.config);
    if (const auto [it, fresh] = by_config.emplace(p.config_toml, i); !fresh) {
      const Point& q = sweep.points[it->second];
      const auto values = [](const Point& x) {
        std::string out;
        for (const auto& o : x.overrides) out += (out.empty() ? "" : " ") + o;
        return out;
      };
      throw ConfigError(fmt::format("{}: points {} ({}) and {} ({}) are the same run: give each axis distinct "
                                    "values",
                                    source, q.name, values(q), p.name, values(p)),
                        sweep.axes[0].key);
    }
    sweep.points.push_back(std::move(p));
  }
  return sweep;
}

Sweep load_sweep_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(fmt::format("sweep file '{}' does not exist", path));
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(fmt::format("sweep file '{}' is a directory", path));
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  if (in) text << in.rdbuf();
  if (!in || in.bad()) throw ConfigError(fmt::format("cannot read sweep file '{}'", path));
  return parse_sweep_file(text.str(), path);
}

bool looks_like_sweep_file(const std::string& text) {
  try {
    const toml::table doc = toml::parse(std::string_view(text));
    return doc.contains("base") || doc.contains("axes");
  } catch (const toml::parse_error&) {
    return false;
  }
}

}  // namespace osc::sweep
