// Tests for engine/membrane/membrane_model.hpp: the shared membrane's rim, its dof numbering, its
// refusals, and its factorised stiffness against two invariants of a linear elastic shell
// (Maxwell-Betti reciprocity, and the work of a load equal to its strain energy, both positive).

#include "engine/membrane/membrane_model.hpp"

#include "tests/support/plate_meshes.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

using namespace cisim;

namespace {

kernels::ShellMaterial membrane_material() {
  kernels::ShellMaterial m;
  m.youngs_modulus_MPa = 1.0;  // parameters.md's basilar membrane order of magnitude
  m.poisson_ratio = 0.3;
  m.thickness_mm = 0.01;
  return m;
}

/// Every dof of the boundary vertices fixed.
std::vector<std::uint8_t> clamped_rim(const test::PlateMesh& p) {
  std::vector<std::uint8_t> fixed(p.mesh.vertices_mm.size(), 0);
  for (std::size_t v = 0; v < fixed.size(); ++v)
    if (p.on_boundary[v]) fixed[v] = kAllDofs;
  return fixed;
}

}  // namespace

TEST_CASE("The rim is the mesh's outer boundary loop, holes and inner vertices left free", "[membrane][membrane_model]") {
  const test::PlateMesh square = test::square_plate(6, 1.0);
  const std::vector<int> rim = outer_boundary_vertices(square.mesh);
  const std::set<int> rim_set(rim.begin(), rim.end());
  std::set<int> boundary;
  for (std::size_t v = 0; v < square.on_boundary.size(); ++v)
    if (square.on_boundary[v]) boundary.insert(static_cast<int>(v));
  CHECK(rim_set == boundary);  // 24 vertices round a 6 x 6 square

  // A hole (the centre cell's two triangles taken out) leaves its 4 corners free.
  test::PlateMesh holed = square;
  const int a = 3 * 7 + 3;  // the centre cell's lower left corner
  holed.mesh.triangles.erase(std::remove_if(holed.mesh.triangles.begin(), holed.mesh.triangles.end(),
                                            [&](const std::array<int, 3>& t) {
                                              return std::count(t.begin(), t.end(), a) && std::count(t.begin(), t.end(), a + 8);
                                            }),
                             holed.mesh.triangles.end());
  REQUIRE(holed.mesh.triangles.size() == square.mesh.triangles.size() - 2);
  const std::vector<int> holed_rim = outer_boundary_vertices(holed.mesh);
  CHECK(std::set<int>(holed_rim.begin(), holed_rim.end()) == boundary);
}

TEST_CASE("The free numbering covers every dof that is not fixed, once", "[membrane][membrane_model]") {
  const test::PlateMesh p = test::square_plate(4, 1.0);
  const MembraneModel model(p.mesh, membrane_material(), clamped_rim(p));
  int free = 0;
  for (int v = 0; v < model.vertex_count(); ++v) {
    CHECK(model.vertex_fixed(v) == static_cast<bool>(p.on_boundary[static_cast<std::size_t>(v)]));
    for (int d = 0; d < kShellDofs; ++d) {
      const int f = model.free_index(v, d);
      if (model.vertex_fixed(v)) {
        CHECK(f == -1);
      } else {
        REQUIRE(f >= 0);
        CHECK(model.dof_of_free(f) == kShellDofs * v + d);
        ++free;
      }
    }
  }
  CHECK(free == model.free_dof_count());
  CHECK(free == 9 * kShellDofs);  // the 3 x 3 inner vertices of a 4 x 4 square
}

TEST_CASE("A membrane with nothing fixed, or a degenerate triangle, is refused", "[membrane][membrane_model]") {
  const test::PlateMesh p = test::square_plate(2, 1.0);
  CHECK_THROWS_AS(MembraneModel(p.mesh, membrane_material(), std::vector<std::uint8_t>(p.mesh.vertices_mm.size(), 0)),
                  MembraneError);
  test::PlateMesh flat = p;
  flat.mesh.vertices_mm[flat.centre] = flat.mesh.vertices_mm[0];  // two corners of some triangles coincide
  CHECK_THROWS_AS(MembraneModel(flat.mesh, membrane_material(), clamped_rim(flat)), MembraneError);
}

TEST_CASE("The shell's stiffness is reciprocal and its strain energy positive", "[membrane][membrane_model]") {
  const test::PlateMesh p = test::square_plate(8, 1.0);
  const MembraneModel model(p.mesh, membrane_material(), clamped_rim(p));
  const std::size_t n = static_cast<std::size_t>(kShellDofs * model.vertex_count());
  std::vector<double> scratch(2 * static_cast<std::size_t>(model.free_dof_count()));
  auto response = [&](int vertex, int dof, double load) {
    std::vector<double> f(n, 0.0), u(n, 0.0);
    f[static_cast<std::size_t>(kShellDofs * vertex + dof)] = load;
    model.displacement(f, scratch, u);
    return u;
  };
  // Maxwell-Betti: the deflection at j under a unit load at i is the deflection at i under one at j.
  const int i = p.centre, j = p.centre + 2 * 9 + 1;  // two inner vertices
  for (const auto& [di, dj] : {std::pair{2, 2}, std::pair{0, 2}, std::pair{3, 1}}) {
    const std::vector<double> ui = response(i, di, 1e-3), uj = response(j, dj, 1e-3);
    const double a = uj[static_cast<std::size_t>(kShellDofs * i + di)], b = ui[static_cast<std::size_t>(kShellDofs * j + dj)];
    INFO("dofs " << di << ", " << dj);
    CHECK(a == Approx(b).epsilon(1e-9).margin(1e-18));
  }
  // A push along z at the centre: it moves along the push (work f.u > 0), the rim stays, and the
  // shell is stressed; no load, no stress.
  const std::vector<double> u = response(p.centre, 2, 1e-3);
  CHECK(u[static_cast<std::size_t>(kShellDofs * p.centre + 2)] > 0.0);
  for (int v = 0; v < model.vertex_count(); ++v)
    if (model.vertex_fixed(v))
      for (int d = 0; d < kShellDofs; ++d) CHECK(u[static_cast<std::size_t>(kShellDofs * v + d)] == 0.0);
  CHECK(model.max_von_mises_MPa(u) > 0.0);
  CHECK(model.max_von_mises_MPa(std::vector<double>(n, 0.0)) == 0.0);
}
