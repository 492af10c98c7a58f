// libqhull_r wrapper: the reference hull (spec §5.2 step 3).
#include "internal.hpp"

#include <Eigen/Dense>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pilegrasp::quality::detail {
namespace {

struct MemStream {
  char* buffer = nullptr;
  std::size_t size = 0;
  FILE* file = nullptr;
  MemStream() { file = open_memstream(&buffer, &size); }
  ~MemStream() {
    if (file) std::fclose(file);
    std::free(buffer);
  }
  std::string text() {
    std::fflush(file);
    return buffer ? std::string(buffer, size) : std::string();
  }
};

// One Qhull run. On success fills `out` with outward unit normals and offsets b (n.x <= b).
bool run_qhull(const Mat6X& points, const char* options, bool polish, HalfSpaces& out, std::string& error) {
  const int dim = 6;
  const int n = static_cast<int>(points.cols());
  std::vector<coordT> coords(static_cast<std::size_t>(n) * dim);
  for (int j = 0; j < n; ++j)
    for (int d = 0; d < dim; ++d) coords[static_cast<std::size_t>(j) * dim + d] = points(d, j);
  MemStream err;
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err.file);
  std::string cmd = std::string("qhull ") + options;
  const int exitcode = qh_new_qhull(qh, dim, n, coords.data(), False, cmd.data(), nullptr, err.file);
  bool ok = exitcode == 0;
  if (ok) {
    out.normals.clear();
    out.offsets.clear();
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      Vec6 normal;
      for (int d = 0; d < dim; ++d) normal[d] = facet->normal[d];
      double offset = -facet->offset;
      if (polish && facet->simplicial) {
        // Re-fit the plane through the simplex's original (unjoggled) points.
        Eigen::Matrix<double, Eigen::Dynamic, 6> diffs(qh_setsize(qh, facet->vertices) - 1, 6);
        vertexT* vertex;
        vertexT** vertexp;
        Vec6 first = Vec6::Zero();
        int row = -1;
        FOREACHvertex_(facet->vertices) {
          const int id = qh_pointid(qh, vertex->point);
          const Vec6 p = points.col(id);
          if (row < 0) first = p;
          else diffs.row(row) = (p - first).transpose();
          ++row;
        }
        Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 6>> svd(diffs, Eigen::ComputeFullV);
        const auto& sv = svd.singularValues();
        if (sv.size() == 5 && sv[4] > 1e-9 * sv[0]) {
          Vec6 fitted = svd.matrixV().col(5);
          if (fitted.dot(normal) < 0) fitted = -fitted;
          normal = fitted;
          offset = normal.dot(first);
        }
      }
      out.normals.push_back(normal);
      out.offsets.push_back(offset);
    }
  } else {
    error = err.text();
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return ok;
}

}  // namespace

HalfSpaces qhull_facets(const Mat6X& points) {
  HalfSpaces h;
  std::string error;
  // Option chain of spec §5.2: scipy's default, then Q12 (QH6271 wide merge), then joggle.
  for (const char* options : {"Qt Qx", "Qt Qx Q12"}) {
    if (run_qhull(points, options, false, h, error)) {
      h.qhull_options = options;
      return h;
    }
  }
  if (run_qhull(points, "QJ", true, h, error)) {
    h.qhull_options = "QJ+polish";
    return h;
  }
  throw std::runtime_error("qhull failed with every option: " + error);
}

int numeric_rank(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return 0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  const auto& s = svd.singularValues();
  if (s.size() == 0 || !(s[0] > 0)) return 0;
  int r = 0;
  for (Eigen::Index k = 0; k < s.size(); ++k)
    if (s[k] > 1e-9 * s[0]) ++r;
  return r;
}

}  // namespace pilegrasp::quality::detail
