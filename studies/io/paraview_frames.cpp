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

}  // namespace

void write_frames(h5::Writer& out, const InsertionResult& r, const TriangleMesh& wall) {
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
  std::vector<int> triangles;
  for (const auto& t : wall.triangles) triangles.insert(triangles.end(), t.begin(), t.end());
  out.create_rows("/frames/wall/triangles", wall.triangles.size(), 3, "1", true);
  out.write_rows("/frames/wall/triangles", 0, wall.triangles.size(), triangles.data());
  out.write_attribute("/frames/wall/triangles", "description", "the wall mesh's triangles, as vertex indices");
}

void write_frames_xdmf(const std::string& xmf_path, const std::string& h5_path, const InsertionResult& r,
                       const TriangleMesh& wall) {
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
  x += "  <Grid Name=\"implant\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < frames; ++i) {
    x += fmt::format("   <Grid Name=\"increment {0}\" GridType=\"Uniform\">\n"
                     "    <Time Value=\"{1}\"/>\n"
                     "    <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"{2}\">\n"
                     "     <DataItem Dimensions=\"{2} 2\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{5}:/frames/segments</DataItem>\n"
                     "    </Topology>\n"
                     "    <Geometry GeometryType=\"XYZ\">\n"
                     "     <DataItem ItemType=\"HyperSlab\" Dimensions=\"{3} 3\">\n"
                     "      <DataItem Dimensions=\"3 2\" Format=\"XML\">{4} 0 1 1 {3} 3</DataItem>\n"
                     "      <DataItem Dimensions=\"{6} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{5}:/frames/centreline_mm</DataItem>\n"
                     "     </DataItem>\n"
                     "    </Geometry>\n   </Grid>\n",
                     i, fmt::format("{:.17g}", r.increments[i].time_s), nodes > 0 ? nodes - 1 : 0, nodes, i * nodes, h5,
                     frames * nodes);
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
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
