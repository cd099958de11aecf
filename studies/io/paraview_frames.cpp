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
  out.create_rows(path, mesh.triangles.size(), 3, "1", h5::Element::i32);
  out.write_rows(path, 0, mesh.triangles.size(), triangles.data());
  out.write_attribute(path, "description", what);
}

/// The HDF5 path of increment `i`'s copy of `what` for ParaView (one dataset an increment).
std::string frame_path(const char* what, std::size_t i) { return fmt::format("/frames/paraview/{}/{:06d}", what, i); }

/// An XDMF DataItem of a rows x 3 float64 dataset.
std::string xyz_item(const std::string& h5, const std::string& path, std::size_t rows) {
  return fmt::format("      <DataItem Dimensions=\"{} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}:{}</DataItem>\n",
                     rows, h5, path);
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
  out.create_rows("/frames/segments", nodes > 0 ? nodes - 1 : 0, 2, "1", h5::Element::i32);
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
  // ParaView's XDMF 3 reader (5.11) reads no hyperslab of a packed dataset ("Skipping unrecognized
  // array type [None]", and no points), so each increment also gets a dataset of its own.
  for (std::size_t i = 0; i < frames; ++i)
    out.write_matrix(frame_path("implant", i), r.frames_mm.data() + 3 * i * nodes, nodes, 3, "mm");
  out.write_attribute("/frames/paraview", "description",
                      "the frames again, one dataset an increment, for ParaView's XDMF 3 reader (the .xmf sidecar)");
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
  for (std::size_t i = 0; i < frames; ++i) {
    out.write_matrix(frame_path("membrane_positions", i), positions.data() + 3 * i * membrane_vertices,
                     membrane_vertices, 3, "mm");
    out.write_matrix(frame_path("membrane_displacement", i), r.membrane_frames_mm.data() + 3 * i * membrane_vertices,
                     membrane_vertices, 3, "mm");
  }
}

void write_frames_xdmf(const std::string& xmf_path, const std::string& h5_path, const InsertionResult& r,
                       const TriangleMesh& wall, const TriangleMesh* membrane) {
  namespace fs = std::filesystem;
  const std::string h5 = fs::path(h5_path).filename().string();
  const std::size_t frames = r.increments.size(), nodes = frame_nodes(r);
  const bool with_membrane = has_membrane_frames(r, membrane);
  // A temporal collection of spatial collections (wall, implant, membrane at each increment):
  // the form ParaView's XDMF 3 reader shows every block of at every time step.
  std::string x = "<?xml version=\"1.0\" ?>\n<!-- cisim insertion frames: open in ParaView (XDMF 3 reader) -->\n";
  x += "<Xdmf Version=\"3.0\">\n <Domain>\n  <Grid Name=\"insertion\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  const std::string wall_grid = fmt::format(
      "    <Grid Name=\"wall\" GridType=\"Uniform\">\n"
      "     <Topology TopologyType=\"Triangle\" NumberOfElements=\"{0}\">\n"
      "      <DataItem Dimensions=\"{0} 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{1}:/frames/wall/triangles</DataItem>\n"
      "     </Topology>\n"
      "     <Geometry GeometryType=\"XYZ\">\n{2}     </Geometry>\n    </Grid>\n",
      wall.triangles.size(), h5, xyz_item(h5, "/frames/wall/vertices_mm", wall.vertices_mm.size()));
  const std::size_t segments = nodes > 0 ? nodes - 1 : 0;
  for (std::size_t i = 0; i < frames; ++i) {
    x += fmt::format("   <Grid Name=\"increment {}\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
                     "    <Time Value=\"{:.17g}\"/>\n",
                     i, r.increments[i].time_s);
    x += wall_grid;
    x += fmt::format(
        "    <Grid Name=\"implant\" GridType=\"Uniform\">\n"
        "     <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"{0}\">\n"
        "      <DataItem Dimensions=\"{0} 2\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{1}:/frames/segments</DataItem>\n"
        "     </Topology>\n"
        "     <Geometry GeometryType=\"XYZ\">\n{2}     </Geometry>\n    </Grid>\n",
        segments, h5, xyz_item(h5, frame_path("implant", i), nodes));
    if (with_membrane) {
      const std::size_t vertices = membrane->vertices_mm.size();
      x += fmt::format(
          "    <Grid Name=\"membrane\" GridType=\"Uniform\">\n"
          "     <Topology TopologyType=\"Triangle\" NumberOfElements=\"{0}\">\n"
          "      <DataItem Dimensions=\"{0} 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{1}:/frames/membrane/triangles</DataItem>\n"
          "     </Topology>\n"
          "     <Geometry GeometryType=\"XYZ\">\n{2}     </Geometry>\n"
          "     <Attribute Name=\"displacement_mm\" AttributeType=\"Vector\" Center=\"Node\">\n{3}     </Attribute>\n"
          "    </Grid>\n",
          membrane->triangles.size(), h5, xyz_item(h5, frame_path("membrane_positions", i), vertices),
          xyz_item(h5, frame_path("membrane_displacement", i), vertices));
    }
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n";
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
