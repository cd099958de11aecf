// Tests for engine/scene/scene_keys.hpp: each member key names the member it fills, once.

#include "engine/scene/scene_keys.hpp"

#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>

#include <set>
#include <string>
#include <variant>

using namespace cisim;
using namespace cisim::scene_detail;

namespace {

/// The member's value in `object` as a spec's Value (engine units), for comparing with a fallback.
template <class T>
Value member_value(const T& object, const Member<T>& member) {
  if (const auto* m = std::get_if<double T::*>(&member)) return object.*(*m);
  if (const auto* i = std::get_if<int T::*>(&member)) return static_cast<std::int64_t>(object.*(*i));
  if (const auto* v = std::get_if<Eigen::Vector3d T::*>(&member)) {
    const Eigen::Vector3d& x = object.*(*v);
    return Vec3{x[0], x[1], x[2]};
  }
  if (const auto* t = std::get_if<std::string T::*>(&member)) return object.*(*t);
  return object.*std::get<bool T::*>(member);
}

/// The kind of value a member holds, as the spec's Kind says it should.
template <class T>
Kind member_kind(const Member<T>& member) {
  if (std::holds_alternative<double T::*>(member)) return Kind::Number;
  if (std::holds_alternative<int T::*>(member)) return Kind::Integer;
  if (std::holds_alternative<Eigen::Vector3d T::*>(member)) return Kind::Vector3;
  if (std::holds_alternative<std::string T::*>(member)) return Kind::Text;
  return Kind::Bool;
}

/// Each key's member is of its kind and no other key's, and a defaulted key's fallback is the
/// struct's default there: a key bound to the wrong member would read into it and print from it.
template <class T>
void check_member_keys(const std::vector<MemberKey<T>>& keys, const std::vector<KeySpec>& specs) {
  static const T defaults{};  // static: GCC 12 takes a local one for uninitialised
  REQUIRE(keys.size() == specs.size());
  std::set<std::size_t> members;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const MemberKey<T>& k = keys[i];
    INFO(k.spec.stem);
    CHECK(specs[i].stem == k.spec.stem);  // the reader's specs are the member keys', in order
    CHECK(member_kind(k.member) == k.spec.kind);
    // Distinct members: the variant's alternative and the member's address in one object.
    const auto address = std::visit(
        [&](auto m) { return reinterpret_cast<std::size_t>(&(defaults.*m)) - reinterpret_cast<std::size_t>(&defaults); },
        k.member);
    CHECK(members.insert(address).second);
    if (k.spec.presence == Presence::Default) CHECK(member_value(defaults, k.member) == k.spec.fallback);
  }
}

}  // namespace

TEST_CASE("Each member key fills its own member, whose default is the key's", "[scene][scene_keys]") {
  check_member_keys(section_keys(), section_specs());
  check_member_keys(base_keys(), base_specs());
  check_member_keys(load_keys(), load_specs());
  check_member_keys(mesh_cochlea_keys(), mesh_cochlea_specs());
  check_member_keys(parametric_cochlea_keys(), parametric_cochlea_specs());
  check_member_keys(contact_keys(), contact_specs());
  check_member_keys(membrane_keys(), membrane_specs());
  check_member_keys(insertion_keys(), insertion_specs());
  // [solver]'s residual tolerance defaults to 1e-8 in the file's spec and the struct alike (an
  // insertion scene sets 1e-6 when the file leaves it out: scene_toml.cpp).
  check_member_keys(solver_keys(), solver_specs());
}

TEST_CASE("A scene printed from its member keys reads back to the same members", "[scene][scene_keys]") {
  // Every member key with a value away from its default, through the printer and the reader.
  BeamScene scene = parse_scene_text(default_insertion_toml(), "built-in");
  scene.solver.max_step_cuts = 7;
  scene.solver.settle_speed_mm_s = 3.25;
  scene.contact.friction = 0.375;
  scene.contact.mode = "single_linearisation";
  scene.membrane.rupture_deflection_mm = 0.0625;
  scene.membrane.enabled = false;
  scene.insertion.fold_length_mm = 1.5;
  scene.insertion.stop_rules = false;
  scene.insertion.guide = "none";
  scene.implant.sections[0].rest_curvature_1_mm = Eigen::Vector3d(0.0, 0.125, 0.0);
  scene.cochlea.segments_around = 24;
  BeamScene back = parse_scene_text(to_toml(scene), "printed");
  CHECK(back.solver.max_step_cuts == 7);
  CHECK(back.solver.settle_speed_mm_s == 3.25);
  CHECK(back.contact.friction == 0.375);
  CHECK(back.contact.mode == "single_linearisation");
  CHECK(back.membrane.rupture_deflection_mm == 0.0625);
  CHECK_FALSE(back.membrane.enabled);
  CHECK(back.insertion.fold_length_mm == 1.5);
  CHECK_FALSE(back.insertion.stop_rules);
  CHECK(back.insertion.guide == "none");
  CHECK(back.implant.sections[0].rest_curvature_1_mm == Eigen::Vector3d(0.0, 0.125, 0.0));
  CHECK(back.cochlea.segments_around == 24);
  back.source_name = scene.source_name;  // the printed text's first line names its source
  CHECK(to_toml(back) == to_toml(scene));
}

TEST_CASE("The implant's, the base's and the mesh cochlea's member keys print and read back", "[scene][scene_keys]") {
  // [implant] has one member key and the sections' table array: elements is read through the list.
  REQUIRE(implant_keys().size() == 1);
  CHECK(implant_specs().size() == 2);
  CHECK(implant_specs().back().kind == Kind::TableArray);

  // A static scene prints [base] and [load]: a tilted base reads back to the same unit directions.
  BeamScene stat = parse_scene_text(default_scene_toml(), "built-in static");
  stat.base.position_mm = Eigen::Vector3d(0.5, -1.25, 2.0);
  stat.base.axis = Eigen::Vector3d(0.6, 0.8, 0.0);
  stat.base.normal = Eigen::Vector3d(0.0, 0.0, 1.0);
  BeamScene back = parse_scene_text(to_toml(stat), "printed");
  CHECK(back.base.position_mm == stat.base.position_mm);
  CHECK(back.base.axis == stat.base.axis);
  CHECK(back.base.normal == stat.base.normal);
  back.source_name = stat.source_name;
  CHECK(to_toml(back) == to_toml(stat));

  // A mesh cochlea prints its source's keys only, and no membrane_mesh when it has none.
  CochleaSpec mesh;
  mesh.source = "mesh";
  mesh.wall_mesh = "/data/wall.stl";
  mesh.entry_point_mm = Eigen::Vector3d(1.0, 2.0, 3.0);
  mesh.mesh_rotation_deg = 30.0;
  const std::string text = cochlea_to_toml(mesh);
  CHECK(text.find("wall_mesh = \"/data/wall.stl\"") != std::string::npos);
  CHECK(text.find("membrane_mesh") == std::string::npos);
  CHECK(text.find("mesh_rotation_deg = 30.0") != std::string::npos);
  CHECK(text.find("turns") == std::string::npos);  // a parametric key
  mesh.membrane_mesh = "/data/membrane.stl";
  CHECK(cochlea_to_toml(mesh).find("membrane_mesh = \"/data/membrane.stl\"") != std::string::npos);
}
