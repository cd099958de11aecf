/// @file scene_fields.cpp
/// @brief Reading one scene table against its key specs (scene_fields.hpp).

#include "engine/scene/scene_fields.hpp"

#include "engine/scene/edit_distance.hpp"
#include "engine/scene/scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <optional>

namespace cisim::scene_detail {

/// Formats "file:line:column: key: reason", leaving out what is unknown.
std::string format_error(const std::string& file, int line, int column, const std::string& key,
                         const std::string& reason) {
  std::string out = file;
  if (line > 0) out += fmt::format(":{}:{}", line, column);
  out += ": ";
  if (!key.empty()) out += key + ": ";
  return out + reason;
}

/// Throws SceneError at a TOML source position.
[[noreturn]] void fail(const Source& src, const toml::source_position& at, const std::string& key,
                       const std::string& reason) {
  throw SceneError(src.name, static_cast<int>(at.line), static_cast<int>(at.column), key, reason);
}

/// "a.b" from a table path and a key (the root's path is empty).
std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : fmt::format("{}.{}", path, key);
}

namespace {

/// A key name recognised as a spec in one of its units.
struct Match {
  const KeySpec* spec = nullptr;
  const Unit* unit = nullptr;  ///< null for dimensionless keys
};

/// Finds the spec (and unit) a key spells exactly, if any.
std::optional<Match> match_key(std::string_view key, std::span<const KeySpec> specs) {
  for (const KeySpec& spec : specs) {
    if (spec.dim == Dimension::None) {
      if (key == spec.stem) return Match{&spec, nullptr};
      continue;
    }
    for (const Unit& unit : units_of(spec.dim))
      if (key == spelled(spec.stem, unit)) return Match{&spec, &unit};
  }
  return std::nullopt;
}

/// The dimensioned spec whose stem starts the key (e.g. "length" for "length_cm"), longest first.
const KeySpec* stem_with_wrong_unit(std::string_view key, std::span<const KeySpec> specs) {
  const KeySpec* best = nullptr;
  for (const KeySpec& spec : specs) {
    if (spec.dim == Dimension::None) continue;
    const bool bare = key == spec.stem;
    const bool prefixed = key.size() > spec.stem.size() && key.starts_with(spec.stem) &&
                          key[spec.stem.size()] == '_';
    if ((bare || prefixed) && (!best || spec.stem.size() > best->stem.size())) best = &spec;
  }
  return best;
}

/// The accepted key name closest to `key`, if one is within two edits (a typo, not another key).
std::optional<std::string> suggest(std::string_view key, std::span<const KeySpec> specs) {
  std::optional<std::string> best;
  std::size_t best_distance = 3;
  auto consider = [&](const std::string& name) {
    const std::size_t d = edit_distance(key, name);
    if (d < best_distance) {
      best_distance = d;
      best = name;
    }
  };
  for (const KeySpec& spec : specs) {
    if (spec.dim == Dimension::None) {
      consider(std::string(spec.stem));
      continue;
    }
    for (const Unit& unit : units_of(spec.dim)) consider(spelled(spec.stem, unit));
  }
  return best;
}

/// The TOML type of a node, as a user would call it.
std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

/// Everything the reader needs to say where a value is.
struct Site {
  const Source& src;
  toml::source_position at;
  std::string key;  ///< dotted path as written in the file
};

/// Reads a number (an integer is fine), refusing NaN and infinity; returns it as written.
double read_number(const toml::node& node, const Site& site, std::string_view what = "") {
  double x = 0.0;
  if (const auto* f = node.as_floating_point()) {
    x = f->get();
  } else if (const auto* i = node.as_integer()) {
    x = static_cast<double>(i->get());
  } else {
    fail(site.src, site.at, site.key, fmt::format("{}must be a number, got {}", what, type_name(node)));
  }
  if (!std::isfinite(x))
    fail(site.src, site.at, site.key, fmt::format("{}must be a finite number, got {}", what, x));
  return x;
}

/// Reads an array of exactly three finite numbers; returns it as written.
Vec3 read_vector3(const toml::node& node, const Site& site) {
  const auto* array = node.as_array();
  if (!array)
    fail(site.src, site.at, site.key,
         fmt::format("must be an array of 3 numbers, got {}", type_name(node)));
  if (array->size() != 3)
    fail(site.src, site.at, site.key,
         fmt::format("must be an array of 3 numbers, got {} element{}", array->size(),
                     array->size() == 1 ? "" : "s"));
  Vec3 v{};
  for (std::size_t i = 0; i < 3; ++i)
    v[i] = read_number(*array->get(i), site, fmt::format("element {} ", i));
  return v;
}

/// "> 0 mm", ">= 1 and <= 100000": the accepted range of a spec, in the unit the user wrote.
std::string describe_range(const KeySpec& spec, const Unit* unit) {
  const double factor = unit ? unit->factor : 1.0;
  const std::string unit_text = unit ? fmt::format(" {}", unit->display) : "";
  auto part = [&](const Limit& limit, std::string_view strict_op, std::string_view loose_op) {
    return fmt::format("{} {}{}", limit.strict ? strict_op : loose_op, limit.value / factor,
                       unit_text);
  };
  std::string out;
  if (spec.low.active) out = part(spec.low, ">", ">=");
  if (spec.high.active) out += (out.empty() ? "" : " and ") + part(spec.high, "<", "<=");
  return out;
}

/// Whether x (engine units) lies within the spec's limits.
bool within(const KeySpec& spec, double x) {
  if (spec.low.active && (spec.low.strict ? !(x > spec.low.value) : !(x >= spec.low.value)))
    return false;
  if (spec.high.active && (spec.high.strict ? !(x < spec.high.value) : !(x <= spec.high.value)))
    return false;
  return true;
}

/// Checks a scalar against the spec's limits; `written` is the value as the user gave it.
void check_range(const KeySpec& spec, const Unit* unit, double converted, double written,
                 const Site& site) {
  if (!within(spec, converted))
    fail(site.src, site.at, site.key,
         fmt::format("must be {}, got {}", describe_range(spec, unit), written));
}

/// Reads one value of a spec and converts it to engine units.
Value read_value(const toml::node& node, const KeySpec& spec, const Unit* unit, const Site& site) {
  const double factor = unit ? unit->factor : 1.0;
  switch (spec.kind) {
    case Kind::Number: {
      const double written = read_number(node, site);
      const double x = written * factor;
      check_range(spec, unit, x, written, site);
      return x;
    }
    case Kind::Integer: {
      const auto* i = node.as_integer();
      if (!i) {
        std::string got(type_name(node));
        if (const auto* f = node.as_floating_point()) got += fmt::format(" ({})", f->get());
        fail(site.src, site.at, site.key, fmt::format("must be an integer, got {}", got));
      }
      const std::int64_t n = i->get();
      check_range(spec, unit, static_cast<double>(n), static_cast<double>(n), site);
      return n;
    }
    case Kind::Vector3: {
      Vec3 v = read_vector3(node, site);
      for (double& x : v) x *= factor;
      return v;
    }
    case Kind::Text: {
      const auto* s = node.as_string();
      if (!s) fail(site.src, site.at, site.key, fmt::format("must be a string, got {}", type_name(node)));
      return s->get();
    }
    case Kind::Bool: {
      const auto* b = node.as_boolean();
      if (!b)
        fail(site.src, site.at, site.key, fmt::format("must be true or false, got {}", type_name(node)));
      return b->get();
    }
    case Kind::Table:
      if (!node.is_table())
        fail(site.src, site.at, site.key, fmt::format("must be a table, got {}", type_name(node)));
      return {};
    case Kind::TableArray: {
      const auto* array = node.as_array();
      if (!array || !array->is_array_of_tables()) {
        if (array && array->empty())
          fail(site.src, site.at, site.key,
               fmt::format("must have at least one entry [[{}]]", site.key));
        fail(site.src, site.at, site.key,
             fmt::format("must be an array of tables ([[{}]]), got {}", site.key,
                         array ? "an array of other values" : type_name(node)));
      }
      return {};
    }
  }
  return {};
}

}  // namespace

std::optional<std::string> range_problem(const KeySpec& spec, double x) {
  if (std::isfinite(x) && within(spec, x)) return std::nullopt;
  const auto units = units_of(spec.dim);
  const Unit* unit = units.empty() ? nullptr : &units.front();
  if (!std::isfinite(x)) return fmt::format("must be a finite number, got {}", x);
  return fmt::format("must be {}, got {}", describe_range(spec, unit), x);
}

/// Checks a TOML table against its specs and resolves every key (unit conversion, defaults).
Fields read_fields(const toml::table& table, std::span<const KeySpec> specs,
                   const std::string& path, const Source& src) {
  Fields fields;
  for (auto&& [key, node] : table) {
    const std::string dotted = join(path, key.str());
    const Site site{src, key.source().begin, dotted};
    const auto match = match_key(key.str(), specs);
    if (!match) {
      if (const KeySpec* spec = stem_with_wrong_unit(key.str(), specs)) {
        const std::string_view given =
            key.str().size() > spec->stem.size() ? key.str().substr(spec->stem.size() + 1) : "";
        fail(src, site.at, dotted,
             fmt::format("wrong unit {}: give it as {}",
                         given.empty() ? std::string("(none given)") : fmt::format("'{}'", given),
                         spellings_list(spec->stem, spec->dim)));
      }
      std::string reason = "unknown key";
      if (const auto hint = suggest(key.str(), specs))
        reason += fmt::format("; did you mean '{}'?", *hint);
      fail(src, site.at, dotted, reason);
    }
    Field& field = fields[match->spec->stem];
    if (field.node)  // the same quantity in two units (TOML itself refuses the same key twice)
      fail(src, site.at, dotted,
           fmt::format("given twice: also as '{}' on line {}", field.key.substr(field.key.rfind('.') + 1),
                       field.at.line));
    field = Field{read_value(node, *match->spec, match->unit, site), &node, site.at, dotted};
  }
  // Keys not given: defaults, or an error pointing at the table that lacks them.
  for (const KeySpec& spec : specs) {
    Field& field = fields[spec.stem];
    if (field.node) continue;
    field.at = table.source().begin;
    field.key = join(path, canonical_name(spec));
    if (spec.presence == Presence::Required)
      fail(src, field.at, field.key, "missing required key");
    if (spec.presence == Presence::Default) field.value = spec.fallback;
  }
  return fields;
}

}  // namespace cisim::scene_detail
