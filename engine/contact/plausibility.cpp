/// @file plausibility.cpp
/// @brief The plausibility checks of an accepted state.

#include "engine/contact/plausibility.hpp"

#include <algorithm>
#include <cmath>

namespace cisim {

double balance_limit(double residual_tolerance) { return std::max(kBalanceLimit, 100.0 * residual_tolerance); }

double energy_ratio(const ContactStepRecord& rec) {
  const double held = rec.stored_energy_mJ - rec.initial_energy_mJ;
  return rec.input_work_mJ > 0.0 ? held / rec.input_work_mJ : 0.0;
}

Implausibility implausible_state(const ContactStepRecord& rec, double limit, double energy_floor_mJ) {
  const bool finite = rec.tip_position_mm.allFinite() && rec.base_reaction_force_N.allFinite() &&
                      rec.base_reaction_moment_N_mm.allFinite() && std::isfinite(rec.wall_normal_force_N) &&
                      std::isfinite(rec.membrane_normal_force_N) && std::isfinite(rec.force_balance) &&
                      std::isfinite(rec.moment_balance) && std::isfinite(rec.stored_energy_mJ) &&
                      std::isfinite(rec.input_work_mJ);
  if (!finite) return Implausibility::non_finite;
  if (rec.force_balance > limit) return Implausibility::force_imbalance;
  if (rec.moment_balance > limit) return Implausibility::moment_imbalance;
  if (std::isfinite(limit) && rec.stored_energy_mJ - rec.initial_energy_mJ >
                                  kEnergyLimit * std::max(0.0, rec.input_work_mJ) + energy_floor_mJ)
    return Implausibility::energy_excess;
  return Implausibility::none;
}

}  // namespace cisim
