#pragma once
// Vertex readers for OBJ and STL (binary or ASCII). Only vertices are needed: MuJoCo collides
// (and we draw) each mesh part as its convex hull.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace pilegrasp::sim {

/// Throws InputError naming the file when it cannot be read or has no vertices.
std::vector<Eigen::Vector3d> read_mesh_vertices(const std::string& path);

}  // namespace pilegrasp::sim
