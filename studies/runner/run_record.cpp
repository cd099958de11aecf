/// @file run_record.cpp
/// @brief Run records from insertion results, and their byte form.

#include "studies/runner/run_record.hpp"

#include "studies/io/run_quantities.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace cisim {

namespace {

/// The per-increment quantity (run_quantities.hpp) each trace field is, in TraceField order.
constexpr std::array<std::string_view, kTraceFields> kTraceQuantities{
    "depth",    "time",          "insertion_force", "wall_normal_force", "wall_friction_force", "angular_depth",
    "residual", "force_balance", "max_penetration", "membrane_force",    "membrane_max_stress"};

/// The study's own summary scalars, after the run's (summary_quantities()).
constexpr std::array<FieldInfo, 3> kStudySummaryFields{{
    {"tool_angle_deg", "deg", "insertion angle of this run (the design value, tilted by the repetition)"},
    {"tool_azimuth_deg", "deg", "insertion azimuth of this run (the design value, tilted by the repetition)"},
    {"wall_time_s", "s", "wall-clock time of the run (differs between reruns; nothing else does)"},
}};
static_assert(summary_tool_angle_deg + kStudySummaryFields.size() == kSummaryFields);

}  // namespace

const std::array<FieldInfo, kSummaryFields>& summary_fields() {
  static const std::array<FieldInfo, kSummaryFields> fields = [] {
    std::array<FieldInfo, kSummaryFields> f{};
    const auto run = summary_quantities();
    if (run.size() != static_cast<std::size_t>(summary_tool_angle_deg))
      throw std::logic_error("the summary fields do not match the run's summary quantities");
    for (std::size_t i = 0; i < run.size(); ++i) f[i] = {run[i].name, run[i].units, run[i].description};
    for (std::size_t i = 0; i < kStudySummaryFields.size(); ++i) f[run.size() + i] = kStudySummaryFields[i];
    return f;
  }();
  return fields;
}

const std::array<FieldInfo, kTraceFields>& trace_fields() {
  // The names carry the unit ("depth_mm"): a study's traces sit side by side in /runs/traces.
  static const std::array<std::string, kTraceFields> names = [] {
    std::array<std::string, kTraceFields> n;
    for (int f = 0; f < kTraceFields; ++f) n[f] = name_with_units(increment_quantity(kTraceQuantities[f]));
    return n;
  }();
  static const std::array<FieldInfo, kTraceFields> fields = [] {
    std::array<FieldInfo, kTraceFields> f{};
    for (int i = 0; i < kTraceFields; ++i) {
      const IncrementQuantity& q = increment_quantity(kTraceQuantities[i]);
      f[i] = {names[i], q.units, q.description};
    }
    return f;
  }();
  return fields;
}

RunRecord make_record(const RunPlan& plan, const BeamScene& scene, const InsertionResult& result, double wall_time_s) {
  RunRecord r;
  r.run_id = plan.run_id;
  r.seed = plan.seed;
  r.status = result.status;
  r.failure_kind = result.solve.failure.kind;
  r.reason = result.reason;
  auto& s = r.summary;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto run = summary_quantities();
  for (std::size_t f = 0; f < run.size(); ++f)
    s[f] = run[f].membrane_only && !result.has_membrane ? nan : run[f].value(result);
  s[summary_tool_angle_deg] = scene.insertion.angle_deg;
  s[summary_tool_azimuth_deg] = scene.insertion.azimuth_deg;
  s[summary_wall_time_s] = wall_time_s;
  RunTrace& t = r.trace;
  const std::size_t n = result.increments.size();
  for (auto& v : t.values) v.reserve(n);
  t.tip_position_mm.reserve(3 * n);
  std::array<const IncrementQuantity*, kTraceFields> quantity{};
  for (int f = 0; f < kTraceFields; ++f) quantity[f] = &increment_quantity(kTraceQuantities[f]);
  for (const InsertionIncrement& inc : result.increments) {
    for (int f = 0; f < kTraceFields; ++f) t.values[f].push_back(quantity[f]->value(inc));  // 0 with no membrane
    t.contacts.push_back(inc.contacts);
    t.newton_iterations.push_back(inc.newton_iterations);
    t.tip_position_mm.insert(t.tip_position_mm.end(), {inc.tip_position_mm.x(), inc.tip_position_mm.y(), inc.tip_position_mm.z()});
  }
  return r;
}

RunRecord failed_record(const RunPlan& plan, const std::string& reason, double wall_time_s) {
  RunRecord r;
  r.run_id = plan.run_id;
  r.seed = plan.seed;
  r.status = InsertionStatus::failed;
  r.reason = reason;
  r.summary.fill(std::numeric_limits<double>::quiet_NaN());
  r.summary[summary_depth_mm] = 0.0;
  r.summary[summary_decided_at_depth_mm] = 0.0;
  r.summary[summary_wall_time_s] = wall_time_s;
  return r;
}

namespace {

/// Appends the bytes of trivially copyable values.
template <class T>
void put(std::string& out, const T* data, std::size_t count) {
  out.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

/// Reads trivially copyable values, refusing to run past the end.
struct ByteReader {
  std::string_view bytes;
  std::size_t at = 0;
  template <class T>
  void get(T* data, std::size_t count) {
    const std::size_t n = count * sizeof(T);
    if (n > bytes.size() - at) throw std::runtime_error("run record: truncated");
    if (n > 0) std::memcpy(data, bytes.data() + at, n);
    at += n;
  }
  template <class T>
  T get() {
    T value{};
    get(&value, 1);
    return value;
  }
};

}  // namespace

std::string serialise(const RunRecord& r) {
  std::string out;
  const std::uint64_t n = r.trace.size();
  const std::int32_t status = static_cast<std::int32_t>(r.status);
  const std::int32_t failure_kind = static_cast<std::int32_t>(r.failure_kind);
  const std::uint64_t reason_size = r.reason.size();
  put(out, &r.run_id, 1);
  put(out, &r.seed, 1);
  put(out, &status, 1);
  put(out, &failure_kind, 1);
  put(out, &reason_size, 1);
  out += r.reason;
  put(out, r.summary.data(), r.summary.size());
  put(out, &n, 1);
  for (const auto& v : r.trace.values) put(out, v.data(), n);
  put(out, r.trace.contacts.data(), n);
  put(out, r.trace.newton_iterations.data(), n);
  put(out, r.trace.tip_position_mm.data(), 3 * n);
  return out;
}

RunRecord deserialise(std::string_view bytes) {
  ByteReader in{bytes};
  RunRecord r;
  r.run_id = in.get<std::int64_t>();
  r.seed = in.get<std::uint64_t>();
  const auto status = in.get<std::int32_t>();
  if (status < 0 || status > static_cast<std::int32_t>(InsertionStatus::failed)) throw std::runtime_error("run record: bad status");
  r.status = static_cast<InsertionStatus>(status);
  const auto failure_kind = in.get<std::int32_t>();
  if (failure_kind < 0 || failure_kind > static_cast<std::int32_t>(kLastSolveFailureKind))
    throw std::runtime_error("run record: bad failure kind");
  r.failure_kind = static_cast<SolveFailureKind>(failure_kind);
  const auto reason_size = in.get<std::uint64_t>();
  if (reason_size > bytes.size()) throw std::runtime_error("run record: truncated");
  r.reason.resize(reason_size);
  in.get(r.reason.data(), reason_size);
  in.get(r.summary.data(), r.summary.size());
  const auto n = in.get<std::uint64_t>();
  if (n > bytes.size()) throw std::runtime_error("run record: truncated");
  for (auto& v : r.trace.values) {
    v.resize(n);
    in.get(v.data(), n);
  }
  r.trace.contacts.resize(n);
  in.get(r.trace.contacts.data(), n);
  r.trace.newton_iterations.resize(n);
  in.get(r.trace.newton_iterations.data(), n);
  r.trace.tip_position_mm.resize(3 * n);
  in.get(r.trace.tip_position_mm.data(), 3 * n);
  if (in.at != bytes.size()) throw std::runtime_error("run record: trailing bytes");
  return r;
}

}  // namespace cisim
