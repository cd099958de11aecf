#pragma once
/// @file scene.hpp
/// @brief What a scene file describes, in the engine's units (mm, N, N*mm, MPa, rad).
///
/// Every value here has been validated by the parser: lengths are positive, directions
/// have been normalised, nothing is NaN. Later issues add tables (cochlea, insertion,
/// contact, membrane) beside these.

#include <Eigen/Core>

#include <stdexcept>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cisim {

/// One section of the implant: a straight or curved piece with a linear taper of its diameter.
struct SectionSpec {
  double length_mm = 0.0;
  double diameter_start_mm = 0.0;  ///< at the end nearer the base (the tool)
  double diameter_end_mm = 0.0;    ///< at the end nearer the tip
  double youngs_modulus_MPa = 0.0;
  double poisson_ratio = 0.0;
  double density_kg_m3 = 1100.0;  ///< silicone's (the file's default too: scene_keys.cpp)
  /// Rest curvature in the section's material frame (twist about d1, bending about d2, about d3).
  Eigen::Vector3d rest_curvature_1_mm = Eigen::Vector3d::Zero();
};

/// The implant: sections from base to tip, and how finely it is discretised.
struct ImplantSpec {
  std::vector<SectionSpec> sections;
  int elements = 0;  ///< beam elements over the whole length, spread evenly
};

/// The clamped base: position and orientation of the first node.
struct BaseSpec {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();    ///< implant tangent d1 at the base, unit
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  ///< director d2, unit, orthogonal to axis
};

/// Dead loads at the tip (fixed directions in space), applied in equal load steps.
struct LoadSpec {
  Eigen::Vector3d tip_force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_moment_N_mm = Eigen::Vector3d::Zero();
  /// The clamp moves by this much, in proportion to the load factor (a push or a pull of the
  /// base while its orientation stays).
  Eigen::Vector3d base_displacement_mm = Eigen::Vector3d::Zero();
  int steps = 1;
  /// The clamp's force on the implant along tool_force_axis that a step may overshoot by at most
  /// kToolForceCapTolerance: a step that would is bisected until it lands within (an insertion's
  /// force limit, set by the insertion, not read from a scene). Infinite: no cap.
  double tool_force_cap_N = std::numeric_limits<double>::infinity();
  Eigen::Vector3d tool_force_axis = Eigen::Vector3d::Zero();
};

/// How far past LoadSpec::tool_force_cap_N an accepted step may land (2 %).
inline constexpr double kToolForceCapTolerance = 0.02;

/// [solver] residual_tolerance's default in a scene with [insertion]. A push has no tip load: its
/// residual is scaled by the soft array's bending force, and the stiff axial and guide terms leave
/// a rounding floor near 6e-7 of it (the built-in insertion at rest). The static default, 1e-8,
/// failed every insertion in its first increment.
inline constexpr double kInsertionResidualTolerance = 1e-6;

/// Newton's tolerances and the step-cutting limits.
struct SolverSpec {
  double residual_tolerance = 1e-8;   ///< relative: |residual| / |load scale|
  double increment_tolerance = 1e-12; ///< Newton also stops when an update moves less than this
                                      ///< (relative to the length, or in rad) and the residual is
                                      ///< below sqrt(residual_tolerance): the rounding floor
  int max_iterations = 30;            ///< Newton iterations per load step before a cut
  int max_step_cuts = 12;             ///< halvings of one load increment before giving up
  /// Newton iterations a contact solve may spend over all its attempts (cut, dynamic or kept):
  /// this many per nominal load step, and at least newton_budget_min; past it the run fails as
  /// work_budget. A deterministic bound on a run's time (a clock is not: same inputs, same bits),
  /// so that a jam the solver can only creep through ends with a reason instead of after hours.
  /// Complete built-in insertions spend 3-20 a step, the built-in study's slowest stick-slip runs
  /// more than 50 and fewer than 200 (README, [solver]). The floor is for coarse increments, whose
  /// cost is the physics', not the increment's: the stress map's stick-slip runs at 0.7-1 mm
  /// increments need 18,903-37,699 iterations to end by a physical rule (results/stability.md).
  int newton_budget_per_step = 200;
  int newton_budget_min = 40000;
  /// Implicit dynamics (engine/beam/inertia.hpp) where the quasi-static solve finds no nearby
  /// equilibrium: a snap, a stick-slip release or a buckle is followed in time with the implant's
  /// mass, and the quasi-static steps return once the motion has settled.
  bool dynamics = true;
  /// Accept only stable equilibria: an unstable one is bisected to where stability is lost, and
  /// the fall along its mode is followed dynamically (needs dynamics).
  bool stability_check = true;
  double time_step_s = 1e-4;          ///< the first time step of a dynamic episode (it adapts)
  double damping_time_s = 1e-3;       ///< mass-proportional damping: a free node's speed decays as exp(-t / this)
  double settle_speed_mm_s = 5.0;     ///< settled: no node moves faster than this beyond the tool's feed (and the time step is back up)
  double duration_s = 1.0;            ///< the time the whole load path takes (an insertion: depth / speed)
};

/// Contact of the implant with the walls (the scene's [cochlea] meshes): Signorini's law with
/// Coulomb friction, solved by projected Gauss-Seidel on the Delassus operator.
struct ContactSpec {
  double friction = 0.0;             ///< Coulomb coefficient mu >= 0; 0: no tangential rows at all
  double margin_mm = 0.1;            ///< walls are searched within the local radius plus this
  double point_spacing = 1.0;        ///< collision points at most this many local radii apart, > 0
  double tolerance = 1e-8;           ///< complementarity residual of the contact solve (relative)
  int max_iterations = 1000;         ///< Gauss-Seidel sweeps per contact solve
  double penetration_tolerance_mm = 1e-7;  ///< Newton has converged only when no point penetrates more
  std::string mode = "coupled";      ///< "coupled": contact and Newton iterate to convergence;
                                     ///< "single_linearisation": one of each per load step
};

/// The cochlea: the built-in parametric model, or wall (and membrane) meshes from files.
/// Defaults and their sources: ../shared/reference/parameters.md.
struct CochleaSpec {
  std::string source = "parametric";  ///< "parametric" or "mesh"

  // The parametric model (consensus cochlear coordinates: z along the modiolus, angle 0 at the
  // round window).
  double basal_diameter_mm = 9.0;          ///< A: round window, through the modiolus, to the lateral wall
  double duct_length_mm = 0.0;             ///< lateral wall, round window to apex; 0: 4.16 A - 2.7
  double turns = 2.5;                      ///< of the scala tympani, from the round window
  double height_mm = 3.0;                  ///< rise along the modiolar axis over all turns
  double flat_turns = 1.0;                 ///< the basal part whose rise starts flat (quadratic)
  double lumen_height_base_mm = 1.28;      ///< scala tympani height at 0 deg
  double lumen_height_apex_mm = 0.6;       ///< ... toward the apex
  double lumen_height_decay_deg = 203.0;   ///< h = apex + (base - apex) exp(-angle / decay)
  double width_to_height = 1.8;            ///< section width over height; 1.8 gives 2.29 mm^2 at 0 deg
  double ovoid = 0.2;                      ///< 0: ellipse; > 0 narrower at the roof (egg shape)
  double membrane_width_base_mm = 0.1;     ///< basilar membrane width at 0 deg
  double membrane_width_apex_mm = 0.5;     ///< ... at the apex (linear in angle)
  double hook_length_mm = 2.0;             ///< straight hook from the round window to angle 0
  /// Width of the bony surface (the promontory) around the round window, in the entry plane, so
  /// that a tip that misses the window meets bone; 0: the entrance is an open end.
  double round_window_bone_mm = 3.0;
  double scale = 1.0;                      ///< uniform scale of the whole model
  int segments_per_turn = 96;              ///< rings per turn of the spiral
  /// Wall segments around a cross-section. 24 left the built-in insertion's peaks 9-10 % low and
  /// 2 % apart between runs tilted by 0.01 deg; from 32 on they agree within 1.5 % and 0.2 %
  /// (results/pareto.md, "The wall's mesh and the presets").
  int segments_around = 64;
  int membrane_segments_across = 4;        ///< membrane segments across its width

  // Meshes from files (STL, OBJ, PLY; mm): paths relative to the scene file. The parser stores
  // them absolute (resolved against the scene file's directory, or the current directory for text).
  std::string wall_mesh;
  std::string membrane_mesh;               ///< optional
  double mesh_scale = 1.0;
  Eigen::Vector3d mesh_rotation_axis = Eigen::Vector3d::UnitZ();
  double mesh_rotation_deg = 0.0;
  Eigen::Vector3d mesh_translation_mm = Eigen::Vector3d::Zero();
  bool flip_winding = false;               ///< make triangle normals point into the lumen
  // Where the implant enters a loaded mesh (the parametric model computes these itself); in the
  // mesh's own frame, before mesh_scale and the rigid transform, like the mesh itself.
  Eigen::Vector3d entry_point_mm = Eigen::Vector3d::Zero();        ///< required for a mesh
  Eigen::Vector3d entry_tangent = Eigen::Vector3d::UnitX();        ///< required for a mesh; normalised
  Eigen::Vector3d modiolar_axis = Eigen::Vector3d::UnitZ();        ///< normalised
  Eigen::Vector3d modiolus_point_mm = Eigen::Vector3d::Zero();     ///< a point on the modiolar axis
};

/// The basilar membrane's shell (engine/membrane): a linear CST + DKT shell on the cochlea's
/// membrane mesh, attached along its long edges, that the implant presses on. Defaults and their
/// sources: ../shared/reference/parameters.md.
struct MembraneSpec {
  bool enabled = true;               ///< false: the implant passes the membrane as if it were not there
  double thickness_mm = 0.004;       ///< "about 4 um" (the seed paper)
  double youngs_modulus_MPa = 1.5;   ///< 1.3-1.7 MPa, mini-pig nanoindentation (Xue et al. 2025)
  double poisson_ratio = 0.33;       ///< the BeamAdapter scene's membrane (shared/data SOURCE.md)
  double drilling_factor = 1e-6;     ///< drilling stiffness over E t A per triangle; <= 1e-6 (validation.md)
  /// Rupture when one contact's force exceeds this: 42 mN is the lowest force that ruptured the
  /// fresh human cochlear partition under a 0.3 mm probe (42-122 mN, mean 88; PMC4359032). A
  /// collision point's patch is about that probe's size (points a radius apart).
  double rupture_force_N = 0.042;
  /// Rupture when the largest von Mises stress exceeds this; 0: no stress criterion (no
  /// published rupture stress of the human basilar membrane was found).
  double rupture_stress_MPa = 0.0;
  /// Rupture when the membrane's largest deflection exceeds this. No published failure strain of
  /// the basilar membrane was found; 0.1 mm is 25 times the default thickness and a fifth to all
  /// of the membrane's width: an implant that pushes it further has gone through it, and the
  /// linear shell's answer there would mean nothing. 0: no deflection criterion.
  double rupture_deflection_mm = 0.1;
};

/// The insertion: the tool pushes the implant's base along an axis through the cochlea's entry
/// point, and the run stops as soon as its outcome is decided (engine/insertion/insertion.hpp).
struct InsertionSpec {
  double angle_deg = 0.0;            ///< between the insertion axis and the entry tangent, [0, 89]
  double azimuth_deg = 0.0;          ///< about the entry tangent: 0 tilts away from the modiolus
                                     ///< in the basal turn's plane, 90 toward the apex side
  double target_depth_mm = 20.0;     ///< tool advance at which the insertion is complete
  double step_mm = 0.25;             ///< push increment (each one an equilibrium)
  double speed_mm_s = 1.0;           ///< tool speed: gives the increments their times
  double start_gap_mm = 0.0;         ///< the tip starts this far before the entry point
  double force_limit_N = 0.1;        ///< blocked once the insertion force exceeds this
  double stall_window_mm = 2.0;      ///< blocked when, over this much tool advance, ...
  double stall_fraction = 0.1;       ///< ... the tip advanced less than this fraction of it
  double buckle_deflection_mm = 1.0; ///< buckled outside: the free part strays this far off the axis
  double fold_angle_deg = 120.0;     ///< fold-over: the tip turns back by more than this ...
  double fold_length_mm = 2.0;       ///< ... within this length of the centreline from the tip
  /// How the tool holds the implant: "tube" feeds it through a rigid guide on the insertion axis
  /// that ends free_length_mm before the entry point (engine/beam/guide_tube.hpp); "none" only
  /// clamps its base, so everything between the tool and the entry is free.
  std::string guide = "tube";
  double free_length_mm = 3.0;       ///< from the guide's end to the entry point along the axis
  /// The outcome rules that stop a run early (force limit, stall, buckle, fold-over, membrane
  /// rupture); false runs every scene to its target depth or a numerical failure, as SOFA's do.
  bool stop_rules = true;
};

/// A whole static beam scene.
struct BeamScene {
  std::string title;        ///< free text, optional
  std::string source_name;  ///< the file it came from, or "<built-in>"
  ImplantSpec implant;
  BaseSpec base;
  LoadSpec load;
  SolverSpec solver;
  bool has_cochlea = false;  ///< whether the scene has a [cochlea] table
  CochleaSpec cochlea;       ///< its values (defaults when absent)
  bool has_contact = false;  ///< whether the scene has a [contact] table (needs a [cochlea])
  ContactSpec contact;       ///< its values (defaults when absent)
  /// The membrane's settings ([membrane]; defaults when absent). The membrane takes part in the
  /// contact when the scene has [contact], the cochlea has a membrane (the built-in one always;
  /// a loaded one when membrane_mesh is given) and enabled is true: see has_membrane().
  MembraneSpec membrane;
  bool has_insertion = false;  ///< whether the scene has an [insertion] table (needs [contact])
  InsertionSpec insertion;     ///< its values (defaults when absent)
};

/// Whether the implant meets a basilar membrane in this scene (see BeamScene::membrane).
inline bool has_membrane(const BeamScene& scene) {
  return scene.has_contact && scene.membrane.enabled &&
         (scene.cochlea.source != "mesh" || !scene.cochlea.membrane_mesh.empty());
}

/// A scene the parser refused: says the file, line, column and key.
class SceneError : public std::runtime_error {
 public:
  SceneError(std::string file, int line, int column, std::string key, const std::string& what);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based; 0 when unknown
  int column() const { return column_; }
  const std::string& key() const { return key_; }  ///< dotted path, e.g. "implant.sections[0].length_mm"

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_;
};

/// The whole text of a scene (or study) file; throws SceneError naming it when it is missing, a
/// directory (`kind`: "scene", "study") or unreadable.
std::string read_text_file(const std::string& path, std::string_view kind);
/// Parses and validates a scene file; throws SceneError.
BeamScene parse_scene_file(const std::string& path);
/// Parses and validates scene text; `source_name` is used in messages.
BeamScene parse_scene_text(const std::string& text, const std::string& source_name);
/// The resolved scene as TOML, every key explicit; parsing it gives the same scene back.
std::string to_toml(const BeamScene& scene);
/// The [cochlea] table of a resolved scene alone: two scenes with the same text share a geometry.
std::string cochlea_to_toml(const CochleaSpec& cochlea);
/// The [membrane] table of a resolved scene alone: with the [cochlea] text, the key of a shared
/// membrane model.
std::string membrane_to_toml(const MembraneSpec& membrane);
/// The built-in example scene (a tapered implant bent by a tip load), as TOML text.
const std::string& default_scene_toml();
/// The built-in insertion (what `cisim run` does with no scene), as TOML text: a straight 25 mm
/// array, 0.8 mm at the base to 0.5 mm at the tip, 250 MPa, into the built-in cochlea at
/// theta = 0, mu = 0.25, 1 mm/s.
const std::string& default_insertion_toml();

/// A named resolution of an insertion (`preset = "fast"` in a scene file, `--preset` on the
/// command line): the knobs that set a run's cost and its error, the built-in wall's mesh among
/// them (results/pareto.md, "The wall's mesh and the presets").
struct ResolutionPreset {
  std::string_view name;
  int elements;               ///< implant.elements
  double step_mm;             ///< insertion.step_mm
  double residual_tolerance;  ///< solver.residual_tolerance
  int segments_around;        ///< cochlea.segments_around, for the built-in (parametric) cochlea
  int segments_per_turn;      ///< cochlea.segments_per_turn, likewise
  std::string_view summary;   ///< the values, as a sentence for messages and --help
};
/// Every preset, "fast" first.
std::span<const ResolutionPreset> resolution_presets();
/// The preset of that name, or null.
const ResolutionPreset* find_resolution_preset(std::string_view name);
/// "\"fast\", \"accurate\"": the names, for messages.
std::string resolution_preset_names();
/// Sets the scene's elements, push increment, Newton tolerance and, for the built-in cochlea, its
/// wall mesh to the preset's (whatever the scene said): what `--preset` does to a parsed scene.
void apply_resolution_preset(BeamScene& scene, const ResolutionPreset& preset);

/// Total implant length in mm.
double implant_length_mm(const ImplantSpec& implant);

/// The memory a run with [contact] may take for its dense arrays (4 GiB): a scene that would need
/// more is refused when it is read, not left to abort with bad_alloc mid-study.
inline constexpr double kContactMemoryBudgetBytes = 4.0 * 1024 * 1024 * 1024;

/// The dense arrays of the contact solve for `elements` beam elements, in bytes: the compliance
/// blocks between the nodes, 9 (n+1)^2 doubles, and the Delassus operator and its sub-problem at
/// one contact a node, 2 x 9 (n+1)^2 more. They dominate everything else for n beyond a few tens.
inline double contact_memory_bytes(int elements) {
  const double nodes = static_cast<double>(elements) + 1.0;
  return 27.0 * nodes * nodes * sizeof(double);
}

}  // namespace cisim
