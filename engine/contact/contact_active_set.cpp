/// @file contact_active_set.cpp
/// @brief The contact solve of an iterate on the contacts that can press, not on every contact
/// within the search margin.
#include "engine/contact/contact_step.hpp"

#include <algorithm>
#include <string>

namespace cisim::contact_step {
namespace {

/// Below this many contacts the whole problem is solved as it is (nothing to gain).
constexpr int kSmallestReduced = 16;
/// Rounds of "solve, then take in the contacts the forces close" before the whole problem.
constexpr int kMaxRounds = 8;

/// The report of a problem the solver cannot take (contact::problem_error): nothing solved.
contact::PgsReport refused_report(std::string why) {
  contact::PgsReport report;
  report.refused = "contact PGS: " + std::move(why);
  return report;
}

/// W's structure for the problem of the contacts listed (problem order), or null when W is not
/// C K^-1 C^T alone: no stiffness given, or a membrane contact (the shell's compliance joins W).
const contact::DelassusStructure* problem_structure(ContactWorkspace& cw, std::span<const int> listed) {
  if (!cw.delassus_stiffness) return nullptr;
  const int s = static_cast<int>(listed.size());
  for (int a = 0; a < s; ++a) {
    const Contact& c = cw.contacts[listed[a]];
    if (c.surface == ContactSurface::membrane) return nullptr;
    cw.structure_node_a[a] = c.element - 1;  // beam node e is free node e - 1; node 0 is the clamp
    cw.structure_node_b[a] = c.element;
    cw.structure_weight_a[a] = node_weight(c, c.element);
    cw.structure_weight_b[a] = node_weight(c, c.element + 1);
    const Eigen::Matrix3d& f = cw.frames[listed[a]];
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) cw.structure_frames[9 * static_cast<std::size_t>(a) + 3 * r + q] = f(r, q);
  }
  cw.structure = contact::DelassusStructure{cw.delassus_stiffness,
                                            std::span<const int>(cw.structure_node_a.data(), s),
                                            std::span<const int>(cw.structure_node_b.data(), s),
                                            std::span<const double>(cw.structure_weight_a.data(), s),
                                            std::span<const double>(cw.structure_weight_b.data(), s),
                                            std::span<const double>(cw.structure_frames.data(), 9 * static_cast<std::size_t>(s))};
  return &cw.structure;
}

/// Solves the sub-problem of the contacts in cw.active_set, warm-started from cw.force.
contact::PgsReport solve_subset(ContactWorkspace& cw, int k, const contact::PgsOptions& options) {
  const int s = static_cast<int>(cw.active_set.size());
  const int rows = static_cast<int>(cw.contacts.size()) * k;
  for (int a = 0; a < s; ++a) {
    const int i = cw.active_set[a];
    for (int r = 0; r < k; ++r) {
      cw.sub_free[a * k + r] = cw.free_displacement[i * k + r];
      cw.sub_force[a * k + r] = cw.force[i * k + r];
      for (int b = 0; b < s; ++b) {
        const int j = cw.active_set[b];
        for (int q = 0; q < k; ++q)
          cw.sub_delassus[static_cast<std::size_t>(a * k + r) * (s * k) + b * k + q] =
              cw.delassus[static_cast<std::size_t>(i * k + r) * rows + j * k + q];
      }
    }
  }
  contact::ContactProblem problem{
      s, k, std::span<const double>(cw.sub_delassus.data(), static_cast<std::size_t>(s) * k * s * k),
      std::span<const double>(cw.sub_free.data(), static_cast<std::size_t>(s) * k),
      std::span<const double>(cw.sub_friction.data(), s)};
  problem.structure = problem_structure(cw, cw.active_set);
  if (std::string why = contact::problem_error(problem); !why.empty()) return refused_report(std::move(why));
  return contact::solve_contact_pgs(problem, options, std::span<double>(cw.sub_force.data(), static_cast<std::size_t>(s) * k),
                                    std::span<contact::ContactStatus>(cw.sub_status.data(), s), cw.pgs);
}

/// Writes the sub-problem's forces back to their contacts' rows of cw.force.
void scatter_subset_forces(ContactWorkspace& cw, int k) {
  for (std::size_t b = 0; b < cw.active_set.size(); ++b)
    for (int q = 0; q < k; ++q) cw.force[cw.active_set[b] * k + q] = cw.sub_force[b * k + q];
}

}  // namespace

contact::PgsReport solve_iterate_contacts(ContactWorkspace& cw, int k, const contact::PgsOptions& options,
                                          double closing_tolerance_mm, int& rounds) {
  const int m = static_cast<int>(cw.contacts.size());
  const int rows = m * k;
  auto solve_whole = [&] {
    delassus_all_columns(cw, k);
    contact::ContactProblem problem{
        m, k, std::span<const double>(cw.delassus.data(), static_cast<std::size_t>(rows) * rows),
        std::span<const double>(cw.free_displacement.data(), static_cast<std::size_t>(rows)),
        std::span<const double>(cw.friction.data(), m)};
    cw.all_contacts.resize(m);
    for (int i = 0; i < m; ++i) cw.all_contacts[i] = i;
    problem.structure = problem_structure(cw, cw.all_contacts);
    if (std::string why = contact::problem_error(problem); !why.empty()) return refused_report(std::move(why));
    return contact::solve_contact_pgs(problem, options, std::span<double>(cw.force.data(), static_cast<std::size_t>(rows)),
                                      std::span<contact::ContactStatus>(cw.status.data(), m), cw.pgs);
  };
  rounds = 0;
  if (m < kSmallestReduced) return solve_whole();
  // The set: pressed in the warm start, and at each point the plane the free update closes most
  // (a point has up to kPlanesPerPoint planes, most of them neighbours of nearly the same normal;
  // the rounds take in any other that the forces leave closed).
  cw.active_set.clear();
  for (int i = 0; i < m;) {
    int end = i, deepest = -1;
    while (end < m && cw.contacts[end].point == cw.contacts[i].point) {
      cw.in_active_set[end] = cw.force[end * k] > 0.0;
      if (cw.free_displacement[end * k] <= 0.0 &&
          (deepest < 0 || cw.free_displacement[end * k] < cw.free_displacement[deepest * k]))
        deepest = end;
      ++end;
    }
    if (deepest >= 0) cw.in_active_set[deepest] = 1;
    for (; i < end; ++i)
      if (cw.in_active_set[i]) cw.active_set.push_back(i);
  }
  if (static_cast<int>(cw.active_set.size()) == m) return solve_whole();
  contact::PgsReport report;
  int sweeps = 0, newton = 0;
  for (rounds = 1; rounds <= kMaxRounds; ++rounds) {
    delassus_columns(cw, k, cw.active_set);  // the set's columns: its problem, and the others' gaps
    report = solve_subset(cw, k, options);
    if (!report.refused.empty()) return report;
    sweeps += report.iterations;
    newton += report.newton_iterations;
    if (report.non_finite) break;
    // The normal gap of every contact left out, under the set's forces: u_n = b_n + W_n,S lambda_S.
    bool added = false;
    const int s = static_cast<int>(cw.active_set.size());
    for (int i = 0; i < m; ++i) {
      if (cw.in_active_set[i]) continue;
      double u = cw.free_displacement[i * k];
      const double* w = cw.delassus.data() + static_cast<std::size_t>(i * k) * rows;
      for (int b = 0; b < s; ++b)
        for (int q = 0; q < k; ++q) u += w[cw.active_set[b] * k + q] * cw.sub_force[b * k + q];
      if (u < -closing_tolerance_mm) {
        cw.in_active_set[i] = 1;
        added = true;
      }
    }
    if (!added) break;
    // Taken in, in contact order (the set's order fixes the sweeps' order: the same bits on any
    // number of threads), warm-started from this round's forces.
    scatter_subset_forces(cw, k);
    cw.active_set.clear();
    for (int i = 0; i < m; ++i)
      if (cw.in_active_set[i]) cw.active_set.push_back(i);
  }
  if (rounds > kMaxRounds) {  // the set did not settle: the whole problem
    const contact::PgsReport whole = solve_whole();
    rounds = kMaxRounds;
    return whole;
  }
  std::fill(cw.force.begin(), cw.force.begin() + rows, 0.0);  // every contact left out is open
  std::fill(cw.status.begin(), cw.status.begin() + m, contact::ContactStatus::separated);
  scatter_subset_forces(cw, k);
  for (std::size_t b = 0; b < cw.active_set.size(); ++b) cw.status[cw.active_set[b]] = cw.sub_status[b];
  report.iterations = sweeps;
  report.newton_iterations = newton;
  return report;
}

}  // namespace cisim::contact_step
