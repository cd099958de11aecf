#pragma once
/// @file energy_ledger.hpp
/// @brief The energy audit of accepted states (internal to engine/contact): the work the tool and
/// the loads have done against the energy the implant, the guide, the membrane and the motion
/// hold. The walls are rigid (no work) and friction and damping only dissipate, so a state that
/// holds more than was put in is one that no push could make (a squeeze of tens of N under a
/// push of a mN is one).

#include "engine/contact/contact_step.hpp"

#include <Eigen/Geometry>

namespace cisim::contact_step {

/// The work done so far and the last accepted state's tool and tip (the trapezoid's left end).
struct EnergyLedger {
  double work_mJ = 0.0;            ///< the clamp's and the tip loads' work since the start, N mm
  double initial_stored_mJ = 0.0;  ///< held at the start (a pre-curved array straightened in its tube)
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero(), tip_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond base_rotation = Eigen::Quaterniond::Identity(), tip_rotation = Eigen::Quaterniond::Identity();
  Vector6 clamp_wrench = Vector6::Zero();  ///< the clamp's force (N) and moment (N mm) on the implant
  Vector6 tip_wrench = Vector6::Zero();    ///< the tip load (N, N mm)
};

/// The elastic energy of the implant's elements (after evaluate_elements), N mm.
double strain_energy_mJ(const BeamWorkspace& ws);
/// The membrane's elastic energy, 1/2 f . u over its contacts (f the implant's force on it), N mm.
double membrane_energy_mJ(const ContactWorkspace& cw, int rows_per_contact);
/// Starts the ledger at the initial state (load factor 0, after evaluate_elements).
void start_ledger(EnergyLedger& ledger, const StepContext& ctx, const BeamWorkspace& ws);
/// Adds the accepted step's work (trapezoid on the clamp's and the tip's motion, forces and
/// moments) and writes the record's energies (after record_diagnostics).
void audit_step(EnergyLedger& ledger, const StepContext& ctx, const BeamWorkspace& ws, const ContactWorkspace& cw,
                double load_factor, ContactStepRecord& rec);

}  // namespace cisim::contact_step
