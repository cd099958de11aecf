#include "kernels/beam_element.hpp"

#include "kernels/beam_element_core.hpp"

namespace cisim::kernels {
namespace {

/// Loads lane values of type S from array p at index i (contiguous for SIMD).
template <class S>
S load(const double* p, int i) {
  if constexpr (std::is_same_v<S, double>) {
    return p[i];
  } else {
    return S::load_unaligned(p + i);
  }
}
template <class S>
void store(double* p, int i, const S& v) {
  if constexpr (std::is_same_v<S, double>) {
    p[i] = v;
  } else {
    v.store_unaligned(p + i);
  }
}

/// Gathers element e's input (lanes e .. e + width - 1).
template <class S>
ElementInput<S> gather(int e, const BeamNodesView& n, const BeamSectionsView& s) {
  ElementInput<S> in;
  in.xa = {load<S>(n.x, e), load<S>(n.y, e), load<S>(n.z, e)};
  in.xb = {load<S>(n.x, e + 1), load<S>(n.y, e + 1), load<S>(n.z, e + 1)};
  in.qa = {load<S>(n.qw, e), load<S>(n.qx, e), load<S>(n.qy, e), load<S>(n.qz, e)};
  in.qb = {load<S>(n.qw, e + 1), load<S>(n.qx, e + 1), load<S>(n.qy, e + 1), load<S>(n.qz, e + 1)};
  in.rest_length = load<S>(s.rest_length_mm, e);
  in.axial_stiffness = load<S>(s.axial_stiffness_N, e);
  in.shear_stiffness = load<S>(s.shear_stiffness_N, e);
  in.torsion_stiffness = load<S>(s.torsion_stiffness_N_mm2, e);
  in.bending_stiffness = load<S>(s.bending_stiffness_N_mm2, e);
  in.rest_force_strain = {load<S>(s.rest_force_strain[0], e), load<S>(s.rest_force_strain[1], e),
                          load<S>(s.rest_force_strain[2], e)};
  in.rest_curvature = {load<S>(s.rest_curvature_1_mm[0], e), load<S>(s.rest_curvature_1_mm[1], e),
                       load<S>(s.rest_curvature_1_mm[2], e)};
  return in;
}

/// Evaluates elements [e, e + width) with lane type S and scatters the results.
template <class S>
void evaluate(int e, int count, const BeamNodesView& nodes, const BeamSectionsView& sections,
              const BeamElementOutput& out) {
  const ElementInput<S> in = gather<S>(e, nodes, sections);
  S force[12];
  S energy;
  if (out.tangent != nullptr) {
    S tangent[144];
    element_force_tangent(in, force, tangent, energy);
    for (int k = 0; k < 144; ++k) store(out.tangent + k * count, e, tangent[k]);
  } else {
    element_force(in, force, energy);
  }
  for (int k = 0; k < 12; ++k) store(out.force + k * count, e, force[k]);
  store(out.energy_N_mm, e, energy);
}

}  // namespace

void beam_elements_scalar(int element_count, const BeamNodesView& nodes,
                          const BeamSectionsView& sections, const BeamElementOutput& out) {
  for (int e = 0; e < element_count; ++e) evaluate<double>(e, element_count, nodes, sections, out);
}

void beam_elements_simd(int element_count, const BeamNodesView& nodes,
                        const BeamSectionsView& sections, const BeamElementOutput& out) {
  constexpr int width = static_cast<int>(SimdBatch::size);
  int e = 0;
  for (; e + width <= element_count; e += width) evaluate<SimdBatch>(e, element_count, nodes, sections, out);
  for (; e < element_count; ++e) evaluate<double>(e, element_count, nodes, sections, out);
}

int simd_lane_count() { return static_cast<int>(SimdBatch::size); }

std::string simd_arch_name() { return SimdBatch::arch_type::name(); }

}  // namespace cisim::kernels
