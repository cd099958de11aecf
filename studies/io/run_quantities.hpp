#pragma once
/// @file run_quantities.hpp
/// @brief What an insertion measures, each quantity defined once: its name, its unit, its
/// description and its value in that unit. The single-run file (/insertion), the study's
/// records (run_record.hpp), its journal and its file (/runs) all read these tables.

#include "engine/insertion/insertion.hpp"

#include <span>
#include <string>
#include <string_view>

namespace cisim {

/// One per-increment quantity: a column of /insertion, and a trace of a study's runs.
struct IncrementQuantity {
  std::string_view name;  ///< as /insertion/<name>
  std::string_view units;
  std::string_view description;
  double (*value)(const InsertionIncrement&);  ///< in `units`
  bool membrane_only;                          ///< written only when the scene has a membrane
};

/// Every per-increment scalar quantity, in the order /insertion lists them.
std::span<const IncrementQuantity> increment_quantities();
/// The quantity called `name`; throws std::logic_error for an unknown name (a programming error).
const IncrementQuantity& increment_quantity(std::string_view name);

/// One scalar a finished run is summarised by: an attribute of /insertion, and a column of a
/// study's /runs/summary.
struct SummaryQuantity {
  std::string_view name;  ///< with its unit ("peak_wall_force_mN"), as the summaries name it
  std::string_view units;
  std::string_view description;
  double (*value)(const InsertionResult&);  ///< in `units`
  bool membrane_only;                       ///< NaN in a study, and no attribute, without a membrane
  bool count = false;                       ///< a count: an integer attribute of /insertion
};

/// The summary quantities a run's result gives, in the order of the study's summary columns.
std::span<const SummaryQuantity> summary_quantities();

/// A quantity's name with its unit as a suffix, as a study's traces name it ("depth" in mm:
/// "depth_mm"; a ratio keeps its name).
std::string name_with_units(const IncrementQuantity& q);

}  // namespace cisim
