/// @file mesh_io.cpp
/// @brief Mesh files in and out: assimp reads STL/OBJ/PLY; we write them ourselves.
///
/// Reading: assimp triangulates polygons and joins the vertices of each of its meshes that share
/// a position and every other attribute (assimp 5.2 compares positions to within a few float
/// ulps, which for millimetre data is exact). We then walk the node tree, put every mesh through
/// its node's accumulated transform, weld exactly equal positions across meshes (std::map on the
/// coordinate triple, so the result is the same on every run), drop points, lines and degenerate
/// triangles with a count, and apply the caller's placement.
///
/// Writing is done here rather than through assimp's Exporter: the three formats are simple, our
/// own writer is deterministic byte for byte, keeps OBJ objects named, and writes coordinates in
/// the shortest decimal form that reads back as the same double.

#include "engine/geometry/mesh_io.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

namespace cisim {

MeshError::MeshError(std::string path, const std::string& what)
    : std::runtime_error(path + ": " + what), path_(std::move(path)) {}

namespace {

namespace fs = std::filesystem;

/// The extension of `path`, lower-cased, with its dot (".stl").
std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// True for the formats we read and write.
bool is_supported_extension(const std::string& ext) { return ext == ".stl" || ext == ".obj" || ext == ".ply"; }

/// True if every coordinate of `p` is finite.
bool is_finite(const Eigen::Vector3d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

/// Throws unless the mesh's coordinates are finite and its indices point at its vertices.
void require_valid_indices_and_coordinates(const TriangleMesh& mesh, const std::string& source) {
  for (int v = 0; v < mesh.vertex_count(); ++v) {
    if (!is_finite(mesh.vertices_mm[v])) {
      throw MeshError(source, fmt::format("vertex {} has a NaN or infinite coordinate ({}, {}, {})", v,
                                          mesh.vertices_mm[v].x(), mesh.vertices_mm[v].y(),
                                          mesh.vertices_mm[v].z()));
    }
  }
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    for (const int index : mesh.triangles[t]) {
      if (index < 0 || index >= mesh.vertex_count()) {
        throw MeshError(source, fmt::format("triangle {} has vertex index {} out of range (mesh has {} vertices)", t,
                                            index, mesh.vertex_count()));
      }
    }
  }
}

/// True if the triangle repeats a vertex or has exactly zero area in double precision.
bool is_degenerate(const TriangleMesh& mesh, const std::array<int, 3>& tri) {
  if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) return true;
  const Eigen::Vector3d& a = mesh.vertices_mm[tri[0]];
  const Eigen::Vector3d& b = mesh.vertices_mm[tri[1]];
  const Eigen::Vector3d& c = mesh.vertices_mm[tri[2]];
  // Exactly zero, not "small": a sliver is still a valid triangle for closest-point queries.
  return (b - a).cross(c - a).squaredNorm() == 0.0;
}

/// Removes vertices no triangle uses, keeping the others in order.
void remove_unreferenced_vertices(TriangleMesh& mesh) {
  std::vector<int> new_index(mesh.vertices_mm.size(), -1);
  for (const auto& tri : mesh.triangles)
    for (const int v : tri) new_index[v] = 0;
  int next = 0;
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(mesh.vertices_mm.size());
  for (std::size_t v = 0; v < mesh.vertices_mm.size(); ++v) {
    if (new_index[v] < 0) continue;
    new_index[v] = next++;
    kept.push_back(mesh.vertices_mm[v]);
  }
  for (auto& tri : mesh.triangles)
    for (int& v : tri) v = new_index[v];
  mesh.vertices_mm = std::move(kept);
}

/// Throws unless the placement is a positive finite scale, a proper rotation and a finite shift.
void require_valid_placement(const MeshPlacement& placement, const std::string& path) {
  if (!(std::isfinite(placement.scale) && placement.scale > 0.0)) {
    throw MeshError(path, fmt::format("placement scale must be positive and finite, got {}", placement.scale));
  }
  if (!placement.rotation.allFinite() || !placement.translation_mm.allFinite()) {
    throw MeshError(path, "placement rotation or translation has a NaN or infinite entry");
  }
  constexpr double tolerance = 1e-9;
  const double orthonormality_error =
      (placement.rotation.transpose() * placement.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double determinant = placement.rotation.determinant();
  if (orthonormality_error > tolerance || std::abs(determinant - 1.0) > tolerance) {
    throw MeshError(path, fmt::format("placement rotation is not a proper rotation (|R^T R - I| = {:.3g}, det = {:.12g})",
                                      orthonormality_error, determinant));
  }
}

/// Applies x' = R (s x) + t to every vertex and reverses the triangles if asked.
void apply_placement(TriangleMesh& mesh, const MeshPlacement& placement) {
  for (auto& p : mesh.vertices_mm) p = placement.rotation * (placement.scale * p) + placement.translation_mm;
  if (placement.flip_winding) {
    for (auto& tri : mesh.triangles) std::swap(tri[1], tri[2]);
  }
}

/// The material libraries an OBJ file names (`mtllib`) that do not exist beside it.
std::vector<std::string> missing_material_files(const std::string& path) {
  std::vector<std::string> missing;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("mtllib", 0) != 0 || line.size() < 7 || !std::isspace(static_cast<unsigned char>(line[6]))) continue;
    std::string name = line.substr(7);
    const auto first = name.find_first_not_of(" \t");
    const auto last = name.find_last_not_of(" \t\r");
    if (first == std::string::npos) continue;
    name = name.substr(first, last - first + 1);
    std::error_code ec;  // a name the system refuses (too long, say) is as missing as an absent file
    if (!fs::exists(fs::path(path).parent_path() / name, ec)) missing.push_back(name);
  }
  return missing;
}

/// Whether `text` has a line that is `line` (with trailing blanks or a carriage return).
bool has_line(const std::string& text, std::string_view line) {
  for (std::size_t at = text.find(line); at != std::string::npos; at = text.find(line, at + 1)) {
    if (at > 0 && text[at - 1] != '\n') continue;
    std::size_t end = at + line.size();
    while (end < text.size() && (text[end] == ' ' || text[end] == '\t' || text[end] == '\r')) ++end;
    if (end == text.size() || text[end] == '\n') return true;
  }
  return false;
}

/// Bytes a PLY scalar type takes in a binary file (0: not a PLY type).
int ply_type_size(std::string_view type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

/// Whether `type` is one of PLY's scalar type names.
bool is_ply_type(std::string_view type) { return ply_type_size(type) > 0; }

/// Throws unless a PLY header keeps to the format's grammar and its element counts fit the file.
/// The grammar (Turk's PLY, which every writer follows): "ply", a format line, then comment,
/// obj_info, element and property lines, each with the words it needs, up to end_header. assimp
/// reads some headers outside it forever (seeking to and fro over lines that are none of these: the
/// mesh fuzzer), so they are refused here, naming the line. The counts: assimp allocates what they
/// say (zeroed: a gigabyte for a count of 10^8), reads a vertex count beyond the data as vertices
/// anyway, and loops over an element without properties as many times as its count says (3.3e18
/// for one the fuzzer wrote). So at least: a binary element its scalars' sizes (a list its
/// count's), an ASCII one two characters a property ("0 "), any element one byte. `head` is the
/// file's start, which holds the whole header (end_header checked).
void require_valid_ply_header(const std::string& path, const std::string& head, std::uintmax_t file_bytes) {
  std::istringstream lines(head);
  std::string line, format;
  std::string element;
  double count = 0.0, min_bytes = 0.0, needed = 0.0;
  std::size_t header_bytes = 0;
  int line_number = 0, elements = 0;
  const auto refuse = [&](std::string_view why) {
    throw MeshError(path, fmt::format("cannot read mesh: line {} of the PLY header {}", line_number, why));
  };
  auto close_element = [&] {
    if (!element.empty()) needed += count * std::max(min_bytes, 1.0);
    element.clear();
  };
  while (std::getline(lines, line)) {
    ++line_number;
    header_bytes += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    // Comments may hold any text (UTF-8 names); every other line is plain ASCII words.
    if (word == "comment" || word == "obj_info") continue;
    if (std::any_of(line.begin(), line.end(), [](char c) {
          const auto byte = static_cast<unsigned char>(c);
          return byte >= 0x7f || (byte < 0x20 && c != '\t');
        }))
      refuse("has a byte that is not printable ASCII outside a comment");
    std::string extra;
    if (line_number == 1) {
      if (word != "ply" || words >> extra) refuse("is not 'ply' (the first line of a PLY file)");
    } else if (word == "format") {
      std::string version;
      words >> format >> version;
      if (line_number != 2 || (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") ||
          version.empty() || version.find_first_not_of("0123456789.") != std::string::npos || words >> extra)
        refuse("is not the second line's 'format ascii|binary_little_endian|binary_big_endian <version>'");
    } else if (line_number == 2) {
      refuse("is not a format line ('format ascii|binary_little_endian|binary_big_endian <version>')");
    } else if (word == "element") {
      close_element();
      std::string count_text;
      words >> element >> count_text;
      const bool whole = !count_text.empty() && count_text.size() <= 20 &&
                         count_text.find_first_not_of("0123456789") == std::string::npos;
      if (element.empty() || !whole || words >> extra)
        refuse("is not an element line with a name and a whole, non-negative count ('element <name> <count>')");
      count = std::stod(count_text);
      min_bytes = 0.0;
      ++elements;
    } else if (word == "property") {
      if (element.empty()) refuse("is a property before any element line");
      std::string type, name;
      words >> type;
      const bool binary = format != "ascii";
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> name;
        if (!is_ply_type(count_type) || !is_ply_type(item_type) || name.empty() || words >> extra)
          refuse("is not a list property ('property list <count type> <item type> <name>', types such as uchar, int)");
        min_bytes += binary ? ply_type_size(count_type) : 2.0;
      } else {
        words >> name;
        if (!is_ply_type(type) || name.empty() || words >> extra)
          refuse("is not a property line ('property <type> <name>', a type such as float, double, int, uchar)");
        min_bytes += binary ? ply_type_size(type) : 2.0;
      }
    } else if (word == "end_header") {
      if (words >> extra) refuse("has words after end_header");
      break;
    } else {
      refuse("is none of format, comment, obj_info, element, property and end_header");
    }
  }
  close_element();
  if (elements == 0) refuse("ends the header with no element line");
  const double after_header = static_cast<double>(file_bytes) - static_cast<double>(header_bytes);
  // An ASCII file's last value needs no separator after it.
  if (needed > after_header + 1.0)
    throw MeshError(path, fmt::format("cannot read mesh: the PLY header's element counts need at least {:.0f} bytes of "
                                      "data, and {:.0f} follow the header (a count beyond the data)",
                                      needed, std::max(0.0, after_header)));
}

/// Throws unless `path` names a readable, non-empty file of a supported format.
void require_readable_mesh_file(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw MeshError(path, "cannot read mesh: file not found");
  if (fs::is_directory(status)) throw MeshError(path, "cannot read mesh: is a directory, not a file");
  if (!std::ifstream(path, std::ios::binary)) throw MeshError(path, "cannot read mesh: file cannot be opened");
  const std::string ext = lower_extension(path);
  if (!is_supported_extension(ext)) {
    throw MeshError(path, fmt::format("unknown mesh format '{}' (expected .stl, .obj or .ply)", ext));
  }
  if (fs::file_size(path, ec) == 0) throw MeshError(path, "cannot read mesh: file is empty");
  if (ext == ".ply") {
    // assimp reads a PLY header without end_header forever: the header must end in the first MiB.
    std::ifstream in(path, std::ios::binary);
    std::string head(1 << 20, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    // Whatever its first line: assimp takes "pLy" for "ply", and read such a file without an
    // end_header line forever too (the mesh fuzzer).
    if (!has_line(head, "end_header"))
      throw MeshError(path, "cannot read mesh: the PLY header has no end_header line");
    require_valid_ply_header(path, head, fs::file_size(path, ec));
  }
}

/// An assimp message cut to a readable length (a bad byte in an STL gives one of 572 KB).
std::string short_message(const char* what) {
  std::string text(what ? what : "");
  if (text == "std::bad_alloc")  // assimp allocates what a file's counts or indices say
    return "reading it would need more memory than can be allocated (a count or an index far beyond the file's data)";
  constexpr std::size_t kMost = 300;
  if (text.size() > kMost) text = text.substr(0, kMost) + fmt::format("... ({} characters in all)", text.size());
  return text;
}

/// Every face of the file's meshes names at least one vertex and only vertices it has: assimp's
/// post-processing crashes on anything else (a negative PLY index, a truncated binary file, a
/// face of no vertices).
void require_faces_in_range(const aiScene& scene, const std::string& path) {
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices == 0 || face.mIndices == nullptr)
        throw MeshError(path, fmt::format("face {} names no vertex", f));
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh.mNumVertices)
          throw MeshError(path, fmt::format("face {} names vertex {} of {} (a negative or out-of-range index, or a "
                                            "truncated file)",
                                            f, static_cast<int>(face.mIndices[k]), mesh.mNumVertices));
    }
  }
}

/// An assimp node transform as a double-precision affine map.
Eigen::Affine3d to_affine(const aiMatrix4x4& m) {
  Eigen::Matrix4d matrix;
  matrix << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return Eigen::Affine3d(matrix);
}

/// Merges the scene's meshes into one, welding exactly equal positions in order of first use.
class SceneMerger {
 public:
  SceneMerger(const aiScene& scene, const std::string& path) : scene_(scene), path_(path) {}

  /// Walks the node tree from the root and returns the merged (not yet cleaned) mesh.
  TriangleMesh merge() {
    add_node(*scene_.mRootNode, Eigen::Affine3d::Identity());
    return std::move(mesh_);
  }

  int duplicate_vertices_merged() const { return duplicates_; }
  int non_triangles_dropped() const { return non_triangles_; }

 private:
  /// Adds a node's meshes under its accumulated transform, then its children.
  void add_node(const aiNode& node, const Eigen::Affine3d& parent_transform) {
    const Eigen::Affine3d transform = parent_transform * to_affine(node.mTransformation);
    for (unsigned i = 0; i < node.mNumMeshes; ++i) {
      if (node.mMeshes[i] >= scene_.mNumMeshes) {
        throw MeshError(path_, fmt::format("node '{}' names mesh {} of {}", node.mName.C_Str(), node.mMeshes[i],
                                           scene_.mNumMeshes));
      }
      add_mesh(*scene_.mMeshes[node.mMeshes[i]], transform);
    }
    for (unsigned i = 0; i < node.mNumChildren; ++i) add_node(*node.mChildren[i], transform);
  }

  /// Adds one assimp mesh's triangles; counts its points and lines.
  void add_mesh(const aiMesh& in, const Eigen::Affine3d& transform) {
    // One welded index per assimp vertex of this mesh instance, filled on first use.
    std::vector<int> welded(in.mNumVertices, -1);
    for (unsigned f = 0; f < in.mNumFaces; ++f) {
      const aiFace& face = in.mFaces[f];
      if (face.mNumIndices != 3) {
        ++non_triangles_;
        continue;
      }
      std::array<int, 3> tri{};
      for (int corner = 0; corner < 3; ++corner) {
        const unsigned index = face.mIndices[corner];
        if (index >= in.mNumVertices) {
          throw MeshError(path_, fmt::format("mesh '{}' face {} has vertex index {} out of range ({} vertices)",
                                             in.mName.C_Str(), f, index, in.mNumVertices));
        }
        if (welded[index] < 0) welded[index] = weld(in, index, transform);
        tri[corner] = welded[index];
      }
      mesh_.triangles.push_back(tri);
    }
  }

  /// The merged index of assimp vertex `index`: an earlier vertex at the same position, or a new one.
  int weld(const aiMesh& in, unsigned index, const Eigen::Affine3d& transform) {
    const aiVector3D& v = in.mVertices[index];
    const Eigen::Vector3d p = transform * Eigen::Vector3d(v.x, v.y, v.z);
    // NaN would break the map's ordering, so refuse it before the lookup.
    if (!is_finite(p)) {
      throw MeshError(path_, fmt::format("mesh '{}' vertex {} has a NaN or infinite coordinate ({}, {}, {})",
                                         in.mName.C_Str(), index, v.x, v.y, v.z));
    }
    const auto [it, inserted] = index_of_position_.try_emplace({p.x(), p.y(), p.z()}, mesh_.vertex_count());
    if (!inserted) {
      ++duplicates_;
      return it->second;
    }
    mesh_.vertices_mm.push_back(p);
    return it->second;
  }

  const aiScene& scene_;
  const std::string& path_;
  TriangleMesh mesh_;
  std::map<std::array<double, 3>, int> index_of_position_;
  int duplicates_ = 0;
  int non_triangles_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// Appends a 32-bit unsigned integer, little-endian.
void append_u32_le(std::string& out, std::uint32_t value) {
  for (int byte = 0; byte < 4; ++byte) out.push_back(static_cast<char>((value >> (8 * byte)) & 0xffu));
}

/// Appends a single-precision float, little-endian IEEE 754.
void append_f32_le(std::string& out, double value) {
  append_u32_le(out, std::bit_cast<std::uint32_t>(static_cast<float>(value)));
}

/// Throws if a coordinate would overflow single precision (STL and PLY store floats).
void require_float_range(const TriangleMesh& mesh, const std::string& path) {
  constexpr double float_max = std::numeric_limits<float>::max();
  for (int v = 0; v < mesh.vertex_count(); ++v) {
    if (mesh.vertices_mm[v].cwiseAbs().maxCoeff() > float_max) {
      throw MeshError(path, fmt::format("mesh '{}' vertex {} is beyond single-precision range", mesh.name, v));
    }
  }
}

/// A mesh name fit for one line of a text header.
std::string single_line(const std::string& name, const std::string& fallback) {
  std::string out = name.empty() ? fallback : name;
  std::replace_if(out.begin(), out.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return out;
}

/// The unit normal of a triangle, or zero for a degenerate one.
Eigen::Vector3d triangle_normal(const TriangleMesh& mesh, const std::array<int, 3>& tri) {
  const Eigen::Vector3d n =
      (mesh.vertices_mm[tri[1]] - mesh.vertices_mm[tri[0]]).cross(mesh.vertices_mm[tri[2]] - mesh.vertices_mm[tri[0]]);
  const double length = n.norm();
  return length > 0.0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

/// Binary STL: an 80-byte header, the triangle count, then per facet a normal, 3 corners, 2 spare bytes.
std::string format_binary_stl(const std::vector<const TriangleMesh*>& meshes) {
  std::size_t triangle_total = 0;
  for (const TriangleMesh* mesh : meshes) triangle_total += mesh->triangles.size();
  std::string out;
  out.reserve(84 + 50 * triangle_total);
  // Must not start with "solid", which readers take as the mark of an ascii STL.
  std::string header = "binary STL written by cisim, millimetres";
  header.resize(80, ' ');
  out += header;
  append_u32_le(out, static_cast<std::uint32_t>(triangle_total));
  for (const TriangleMesh* mesh : meshes) {
    for (const auto& tri : mesh->triangles) {
      const Eigen::Vector3d normal = triangle_normal(*mesh, tri);
      for (int k = 0; k < 3; ++k) append_f32_le(out, normal[k]);
      for (const int v : tri)
        for (int k = 0; k < 3; ++k) append_f32_le(out, mesh->vertices_mm[v][k]);
      out.append(2, '\0');
    }
  }
  return out;
}

/// Wavefront OBJ: one named object per mesh, 1-based indices over the whole file.
std::string format_obj(const std::vector<const TriangleMesh*>& meshes) {
  std::string out = "# written by cisim, millimetres\n";
  auto sink = std::back_inserter(out);
  std::size_t index_offset = 1;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriangleMesh& mesh = *meshes[m];
    fmt::format_to(sink, "o {}\n", single_line(mesh.name, fmt::format("mesh{}", m)));
    // "{}" is the shortest text that reads back as the same double.
    for (const auto& p : mesh.vertices_mm) fmt::format_to(sink, "v {} {} {}\n", p.x(), p.y(), p.z());
    for (const auto& tri : mesh.triangles) {
      fmt::format_to(sink, "f {} {} {}\n", tri[0] + index_offset, tri[1] + index_offset, tri[2] + index_offset);
    }
    index_offset += mesh.vertices_mm.size();
  }
  return out;
}

/// Binary little-endian PLY: float x y z per vertex, an int list per face; mesh names as comments.
std::string format_binary_ply(const std::vector<const TriangleMesh*>& meshes) {
  std::size_t vertex_total = 0;
  std::size_t triangle_total = 0;
  for (const TriangleMesh* mesh : meshes) {
    vertex_total += mesh->vertices_mm.size();
    triangle_total += mesh->triangles.size();
  }
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by cisim, millimetres\n";
  auto sink = std::back_inserter(out);
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    fmt::format_to(sink, "comment mesh {}: {} ({} vertices, {} triangles)\n", m,
                   single_line(meshes[m]->name, fmt::format("mesh{}", m)), meshes[m]->vertices_mm.size(),
                   meshes[m]->triangles.size());
  }
  fmt::format_to(sink,
                 "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                 vertex_total, triangle_total);
  for (const TriangleMesh* mesh : meshes)
    for (const auto& p : mesh->vertices_mm)
      for (int k = 0; k < 3; ++k) append_f32_le(out, p[k]);
  std::uint32_t index_offset = 0;
  for (const TriangleMesh* mesh : meshes) {
    for (const auto& tri : mesh->triangles) {
      out.push_back(static_cast<char>(3));
      for (const int v : tri) append_u32_le(out, static_cast<std::uint32_t>(v) + index_offset);
    }
    index_offset += static_cast<std::uint32_t>(mesh->vertices_mm.size());
  }
  return out;
}

/// Writes `content` to a temp file beside `path`, then renames it over `path`.
void write_atomically(const std::string& path, const std::string& content) {
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const fs::path directory = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) {
    throw MeshError(path, fmt::format("cannot write mesh: directory '{}' does not exist", directory.string()));
  }
  // Same directory, so the rename stays on one file system and is atomic.
  const fs::path temp =
      directory / fmt::format(".{}.tmp-{}-{}", target.filename().string(), ::getpid(), counter.fetch_add(1));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (out) out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) {
      fs::remove(temp, ec);
      throw MeshError(path, fmt::format("cannot write mesh: writing '{}' failed", temp.string()));
    }
  }
  fs::rename(temp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw MeshError(path, fmt::format("cannot write mesh: renaming the temp file failed: {}", ec.message()));
  }
}

}  // namespace

int check_and_clean(TriangleMesh& mesh, const std::string& source) {
  require_valid_indices_and_coordinates(mesh, source);
  const std::size_t before = mesh.triangles.size();
  std::erase_if(mesh.triangles, [&](const std::array<int, 3>& tri) { return is_degenerate(mesh, tri); });
  const int dropped = static_cast<int>(before - mesh.triangles.size());
  if (mesh.triangles.empty()) {
    throw MeshError(source, before == 0 ? std::string("no triangles")
                                        : fmt::format("no triangles left after dropping {} degenerate ones", dropped));
  }
  return dropped;
}

TriangleMesh load_mesh(const std::string& path, const MeshPlacement& placement, MeshLoadReport* report) {
  require_valid_placement(placement, path);
  require_readable_mesh_file(path);

  Assimp::Importer importer;
  // The file as it is first, checked, then post-processed: assimp's post-processing crashes on
  // faces out of range. No step that removes or repairs data: what is dropped is dropped below,
  // and counted.
  const aiScene* scene = importer.ReadFile(path, 0);
  if (scene == nullptr) throw MeshError(path, fmt::format("cannot read mesh: {}", short_message(importer.GetErrorString())));
  require_faces_in_range(*scene, path);
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr) throw MeshError(path, fmt::format("cannot read mesh: {}", short_message(importer.GetErrorString())));
  if (scene->mRootNode == nullptr) throw MeshError(path, "no triangles (the file holds no scene nodes)");

  SceneMerger merger(*scene, path);
  TriangleMesh mesh = merger.merge();
  mesh.name = fs::path(path).stem().string();
  if (mesh.triangles.empty()) {
    throw MeshError(path, merger.non_triangles_dropped() == 0
                              ? std::string("no triangles")
                              : fmt::format("no triangles (only {} points or lines)", merger.non_triangles_dropped()));
  }
  int degenerate_dropped = check_and_clean(mesh, path);
  apply_placement(mesh, placement);
  // A huge scale can overflow a finite file to infinity.
  require_valid_indices_and_coordinates(mesh, path);
  // Rounding in the placement can collapse a sliver to zero area (a near-duplicate vertex of a
  // real segmentation lands on its neighbour once 10 mm are added): drop those too.
  degenerate_dropped += check_and_clean(mesh, path);
  remove_unreferenced_vertices(mesh);

  std::vector<std::string> warnings;
  if (lower_extension(path) == ".obj") {
    for (const std::string& name : missing_material_files(path)) {
      warnings.push_back(fmt::format("material file '{}' not found; materials ignored", name));
    }
  }
  if (degenerate_dropped > 0) warnings.push_back(fmt::format("dropped {} degenerate triangles", degenerate_dropped));
  if (merger.non_triangles_dropped() > 0) {
    warnings.push_back(fmt::format("dropped {} points or lines", merger.non_triangles_dropped()));
  }
  for (const std::string& warning : warnings) spdlog::warn("{}: {}", path, warning);
  spdlog::debug("{}: {} vertices, {} triangles, {} duplicate vertices welded", path, mesh.vertex_count(),
                mesh.triangle_count(), merger.duplicate_vertices_merged());

  if (report != nullptr) {
    report->vertices = mesh.vertex_count();
    report->triangles = mesh.triangle_count();
    report->degenerate_dropped = degenerate_dropped;
    report->duplicate_vertices_merged = merger.duplicate_vertices_merged();
    report->non_triangles_dropped = merger.non_triangles_dropped();
    report->warnings = std::move(warnings);
  }
  return mesh;
}

void save_mesh(const std::string& path, const std::vector<const TriangleMesh*>& meshes) {
  const std::string ext = lower_extension(path);
  if (!is_supported_extension(ext)) {
    throw MeshError(path, fmt::format("unknown mesh format '{}' (expected .stl, .obj or .ply)", ext));
  }
  if (meshes.empty()) throw MeshError(path, "no meshes to write");
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    if (meshes[m] == nullptr) throw MeshError(path, fmt::format("mesh {} is null", m));
    require_valid_indices_and_coordinates(*meshes[m], path);
    if (ext != ".obj") require_float_range(*meshes[m], path);
  }
  std::size_t vertex_total = 0;
  std::size_t triangle_total = 0;
  for (const TriangleMesh* mesh : meshes) {
    vertex_total += mesh->vertices_mm.size();
    triangle_total += mesh->triangles.size();
  }
  if (vertex_total > std::numeric_limits<std::int32_t>::max() ||
      triangle_total > std::numeric_limits<std::uint32_t>::max()) {
    throw MeshError(path, "too many vertices or triangles for the file format");
  }
  const std::string content =
      ext == ".stl" ? format_binary_stl(meshes) : ext == ".obj" ? format_obj(meshes) : format_binary_ply(meshes);
  write_atomically(path, content);
}

}  // namespace cisim
