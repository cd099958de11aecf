#pragma once
/// @file beam_element.hpp
/// @brief Batched beam element kernels: forces, energies and exact tangents of every element of
/// a chain of nodes, in structure-of-arrays form. The scalar version is the reference; the
/// SIMD version runs one element per lane and must agree with it to rounding.

#include <string>

namespace cisim::kernels {

/// Node arrays of a chain (node i, i+1 bound element i), structure of arrays.
struct BeamNodesView {
  const double* x;
  const double* y;
  const double* z;
  const double* qw;  ///< orientation, unit quaternion (material frame to space)
  const double* qx;
  const double* qy;
  const double* qz;
};

/// Element tables, one entry per element.
struct BeamSectionsView {
  const double* rest_length_mm;
  const double* axial_stiffness_N;
  const double* shear_stiffness_N;
  const double* torsion_stiffness_N_mm2;
  const double* bending_stiffness_N_mm2;
  const double* rest_force_strain[3];
  const double* rest_curvature_1_mm[3];
};

/// Where results go: component-major arrays, entry (component, element) at
/// [component * element_count + element]. `tangent` may be null (forces and energy only).
struct BeamElementOutput {
  double* energy_N_mm;  ///< element_count
  double* force;        ///< 12 * element_count: N for translations, N*mm for rotations
  double* tangent;      ///< 144 * element_count, row-major 12x12 per element
};

/// Scalar reference: one element at a time in plain doubles.
void beam_elements_scalar(int element_count, const BeamNodesView& nodes,
                          const BeamSectionsView& sections, const BeamElementOutput& out);
/// SIMD: one element per lane of the widest xsimd double batch; the tail runs scalar.
void beam_elements_simd(int element_count, const BeamNodesView& nodes,
                        const BeamSectionsView& sections, const BeamElementOutput& out);

/// Number of doubles per SIMD batch in this build, and the architecture's name.
int simd_lane_count();
std::string simd_arch_name();

}  // namespace cisim::kernels
