/// @file paraview_frames.cpp
/// @brief /frames datasets and their XDMF 3 sidecar.

#include "studies/io/paraview_frames.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace cisim {
namespace {

/// Nodes per frame.
std::size_t frame_nodes(const InsertionResult& r) {
  return r.increments.empty() ? 0 : r.frames_mm.size() / (3 * r.increments.size());
}

/// Whether the frames carry a membrane: one is given, and every increment kept a displacement of
/// its every vertex.
bool has_membrane_frames(const InsertionResult& r, const TriangleMesh* membrane) {
  return membrane != nullptr && !r.increments.empty() &&
         r.membrane_frames_mm.size() == r.increments.size() * 3 * membrane->vertices_mm.size();
}

/// Writes a mesh's triangles as rows of three vertex indices.
void write_triangles(h5::Writer& out, const std::string& path, const TriangleMesh& mesh, const std::string& what) {
  std::vector<int> triangles;
  for (const auto& t : mesh.triangles) triangles.insert(triangles.end(), t.begin(), t.end());
  out.create_rows(path, mesh.triangles.size(), 3, "1", true);
  out.write_rows(path, 0, mesh.triangles.size(), triangles.data());
  out.write_attribute(path, "description", what);
}

/// The XDMF DataItem of rows [first, first + rows) of `dataset`, an HDF5 dataset of `total` rows of
/// 3 doubles.
std::string hyperslab_rows(const std::string& dataset, std::size_t first, std::size_t rows, std::size_t total) {
  return fmt::format("     <DataItem ItemType=\"HyperSlab\" Dimensions=\"{1} 3\">\n"
                     "      <DataItem Dimensions=\"3 2\" Format=\"XML\">{0} 0 1 1 {1} 3</DataItem>\n"
                     "      <DataItem Dimensions=\"{2} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{3}</DataItem>\n"
                     "     </DataItem>\n",
                     first, rows, total, dataset);
}

}  // namespace

void write_frames(h5::Writer& out, const InsertionResult& r, const TriangleMesh& wall, const TriangleMesh* membrane) {
  const std::size_t frames = r.increments.size(), nodes = frame_nodes(r);
  out.write_matrix("/frames/centreline_mm", r.frames_mm.data(), frames * nodes, 3, "mm");
  out.write_attribute("/frames/centreline_mm", "description",
                      fmt::format("node positions x y z of every increment: rows i * {} to (i + 1) * {} - 1 are "
                                  "increment i, base (node 0) to tip", nodes, nodes));
  std::vector<int> segments;
  for (std::size_t n = 0; n + 1 < nodes; ++n) segments.insert(segments.end(), {static_cast<int>(n), static_cast<int>(n + 1)});
  out.create_rows("/frames/segments", nodes > 0 ? nodes - 1 : 0, 2, "1", true);
  out.write_rows("/frames/segments", 0, nodes > 0 ? nodes - 1 : 0, segments.data());
  out.write_attribute("/frames/segments", "description", "the centreline's elements, as pairs of node indices");
  std::vector<double> time;
  for (const InsertionIncrement& i : r.increments) time.push_back(i.time_s);
  out.write("/frames/time_s", time, "s");
  out.write_attribute("/frames/time_s", "description", "time of each frame at the tool's speed");
  std::vector<double> vertices;
  for (const Eigen::Vector3d& v : wall.vertices_mm) vertices.insert(vertices.end(), {v.x(), v.y(), v.z()});
  out.write_matrix("/frames/wall/vertices_mm", vertices.data(), wall.vertices_mm.size(), 3, "mm");
  out.write_attribute("/frames/wall/vertices_mm", "description", "the wall mesh's vertices, x y z");
  write_triangles(out, "/frames/wall/triangles", wall, "the wall mesh's triangles, as vertex indices");
  if (!has_membrane_frames(r, membrane)) return;
  const std::size_t membrane_vertices = membrane->vertices_mm.size();
  std::vector<double> positions(r.membrane_frames_mm.size());
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t v = 0; v < membrane_vertices; ++v)
      for (int d = 0; d < 3; ++d) {
        const std::size_t i = 3 * (f * membrane_vertices + v) + d;
        positions[i] = membrane->vertices_mm[v][d] + r.membrane_frames_mm[i];
      }
  out.write_matrix("/frames/membrane/positions_mm", positions.data(), frames * membrane_vertices, 3, "mm");
  out.write_attribute("/frames/membrane/positions_mm", "description",
                      fmt::format("the membrane's vertices, deflected, x y z of every increment: rows i * {} to "
                                  "(i + 1) * {} - 1 are increment i", membrane_vertices, membrane_vertices));
  out.write_matrix("/frames/membrane/displacement_mm", r.membrane_frames_mm.data(), frames * membrane_vertices, 3, "mm");
  out.write_attribute("/frames/membrane/displacement_mm", "description",
                      "the membrane's displacement from rest, the same rows as positions_mm");
  write_triangles(out, "/frames/membrane/triangles", *membrane, "the membrane's triangles, as vertex indices");
}

void write_frames_xdmf(const std::string& xmf_path, const std::string& h5_path, const InsertionResult& r,
                       const TriangleMesh& wall, const TriangleMesh* membrane) {
  namespace fs = std::filesystem;
  const std::string h5 = fs::path(h5_path).filename().string();
  const std::size_t frames = r.increments.size(), nodes = frame_nodes(r);
  std::string x = "<?xml version=\"1.0\" ?>\n<!-- cisim insertion frames: open in ParaView (XDMF3 reader) -->\n";
  x += "<Xdmf Version=\"3.0\">\n <Domain>\n";
  x += fmt::format("  <Grid Name=\"wall\" GridType=\"Uniform\">\n"
                   "   <Topology TopologyType=\"Triangle\" NumberOfElements=\"{0}\">\n"
                   "    <DataItem Dimensions=\"{0} 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{2}:/frames/wall/triangles</DataItem>\n"
                   "   </Topology>\n"
                   "   <Geometry GeometryType=\"XYZ\">\n"
                   "    <DataItem Dimensions=\"{1} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{2}:/frames/wall/vertices_mm</DataItem>\n"
                   "   </Geometry>\n  </Grid>\n",
                   wall.triangles.size(), wall.vertices_mm.size(), h5);
  // One uniform grid per increment: its time, topology, geometry and optional attribute.
  auto frame_grid = [&](std::size_t i, const std::string& topology, const std::string& geometry,
                        const std::string& attribute) {
    return fmt::format("   <Grid Name=\"increment {}\" GridType=\"Uniform\">\n    <Time Value=\"{:.17g}\"/>\n{}"
                       "    <Geometry GeometryType=\"XYZ\">\n{}    </Geometry>\n{}   </Grid>\n",
                       i, r.increments[i].time_s, topology, geometry, attribute);
  };
  const std::size_t segments = nodes > 0 ? nodes - 1 : 0;
  const std::string polyline = fmt::format(
      "    <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"{0}\">\n"
      "     <DataItem Dimensions=\"{0} 2\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{1}:/frames/segments</DataItem>\n"
      "    </Topology>\n",
      segments, h5);
  x += "  <Grid Name=\"implant\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < frames; ++i)
    x += frame_grid(i, polyline, hyperslab_rows(h5 + ":/frames/centreline_mm", i * nodes, nodes, frames * nodes), "");
  x += "  </Grid>\n";
  if (has_membrane_frames(r, membrane)) {
    const std::size_t vertices = membrane->vertices_mm.size();
    const std::string triangles = fmt::format(
        "    <Topology TopologyType=\"Triangle\" NumberOfElements=\"{0}\">\n"
        "     <DataItem Dimensions=\"{0} 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{1}:/frames/membrane/triangles</DataItem>\n"
        "    </Topology>\n",
        membrane->triangles.size(), h5);
    x += "  <Grid Name=\"membrane\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t i = 0; i < frames; ++i)
      x += frame_grid(
          i, triangles, hyperslab_rows(h5 + ":/frames/membrane/positions_mm", i * vertices, vertices, frames * vertices),
          "    <Attribute Name=\"displacement_mm\" AttributeType=\"Vector\" Center=\"Node\">\n" +
              hyperslab_rows(h5 + ":/frames/membrane/displacement_mm", i * vertices, vertices, frames * vertices) +
              "    </Attribute>\n");
    x += "  </Grid>\n";
  }
  x += " </Domain>\n</Xdmf>\n";
  const std::string temp = xmf_path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::binary);
    out << x;
    if (!out) throw std::runtime_error(fmt::format("{}: cannot write: {}", temp, std::strerror(errno)));
  }
  std::error_code ec;
  fs::rename(temp, xmf_path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw std::runtime_error(fmt::format("{}: cannot rename into place: {}", xmf_path, ec.message()));
  }
}

}  // namespace cisim
