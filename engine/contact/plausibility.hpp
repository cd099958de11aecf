#pragma once
/// @file plausibility.hpp
/// @brief The checks every accepted state passes before it is kept: finite, and in balance. A
/// converged Newton can still hold a state that no push could make (a force miscounted, a NaN
/// that slipped through a norm); such a state fails the solve with its reason.

#include "engine/contact/contact_static_solver.hpp"

namespace cisim {

/// An accepted state is out of balance when the sum of its forces (tool, guide, walls, membrane,
/// loads, inertia) exceeds this fraction of its largest force. The solver's states are balanced
/// to about 1e-6 (the built-in study's 31,202 increments: at most 5.7e-6), and a miscounted
/// contact force is a fraction of order 1.
inline constexpr double kBalanceLimit = 1e-3;

/// An accepted state may hold at most this multiple of the energy put in (the tool's and the
/// loads' work, plus what it held at the start). The walls are rigid and friction and damping
/// dissipate, so the exact bound is 1; the work is a trapezoid over the increments, which
/// underestimates it on a softening curve (a buckling column, a fall). The scenes and the built-in
/// insertion hold at most 0.74 of it (energy_ledger.hpp); a squeeze no push could make holds
/// orders of magnitude more.
inline constexpr double kEnergyLimit = 1.5;

/// What is wrong with an accepted state.
enum class Implausibility : int { none = 0, non_finite, force_imbalance, moment_imbalance, energy_excess };

/// The balance limit of a solve: kBalanceLimit, or 100 times a looser Newton tolerance. (One
/// linearisation a step, which carries its residual forward by design, is checked for finiteness
/// only: load_stepping.cpp.)
double balance_limit(double residual_tolerance);

/// Whether the accepted step's record is a state the physics allows (none), or why not. With an
/// infinite balance limit (one linearisation a step) only finiteness is checked. The energy check
/// ignores excesses below energy_floor_mJ (round-off in the first, unloaded increments).
Implausibility implausible_state(const ContactStepRecord& rec, double limit, double energy_floor_mJ);

/// The energy held beyond what was held at the start, over the energy put in since (0 with none).
double energy_ratio(const ContactStepRecord& rec);

}  // namespace cisim
