// Wolfe's minimum-norm-point algorithm (spec §5.3), exact and finite.
#include <pilegrasp/quality/quality.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace pilegrasp::quality {
namespace {

// `lmo(x, q)` returns an id and sets q = argmin_j q_j.x over the shifted points q_j = p_j - e.
template <class Lmo>
MinNormResult wolfe(Lmo&& lmo, long start_id, const Vec6& start_q, double max_q2, const Vec6& e) {
  const double z1 = 1e-13 * max_q2;
  const double z2 = 1e-12;
  std::vector<long> ids{start_id};
  std::vector<Vec6> pts{start_q};
  std::vector<double> w{1.0};
  Vec6 x = start_q;
  int iterations = 0;
  for (; iterations < 10000; ++iterations) {
    Vec6 q;
    const long j = lmo(x, q);
    if (x.dot(x) - q.dot(x) <= z1) break;
    if (std::find(ids.begin(), ids.end(), j) != ids.end()) break;
    ids.push_back(j);
    pts.push_back(q);
    w.push_back(0.0);
    for (int minor = 0; minor < 1000; ++minor) {
      const auto n = static_cast<Eigen::Index>(pts.size());
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + 1, n + 1);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + 1);
      for (Eigen::Index r = 0; r < n; ++r) {
        for (Eigen::Index c = 0; c < n; ++c) a(r, c) = pts[r].dot(pts[c]);
        a(r, n) = 1.0;
        a(n, r) = 1.0;
      }
      rhs[n] = 1.0;
      const Eigen::VectorXd sol = a.completeOrthogonalDecomposition().solve(rhs);
      const Eigen::VectorXd v = sol.head(n);
      if ((v.array() > z2).all()) {
        for (Eigen::Index k = 0; k < n; ++k) w[k] = v[k];
        break;
      }
      double theta = 1.0;
      for (Eigen::Index k = 0; k < n; ++k)
        if (v[k] <= z2 && w[k] > v[k]) theta = std::min(theta, w[k] / (w[k] - v[k]));
      for (Eigen::Index k = 0; k < n; ++k) w[k] = (1 - theta) * w[k] + theta * v[k];
      std::size_t keep = 0;
      for (std::size_t k = 0; k < w.size(); ++k) {
        if (w[k] <= z2) continue;
        ids[keep] = ids[k];
        pts[keep] = pts[k];
        w[keep] = w[k];
        ++keep;
      }
      ids.resize(keep);
      pts.resize(keep);
      w.resize(keep);
      double total = 0;
      for (double wk : w) total += wk;
      for (double& wk : w) wk /= total;
    }
    x.setZero();
    for (std::size_t k = 0; k < pts.size(); ++k) x += w[k] * pts[k];
  }
  MinNormResult r;
  r.distance = x.norm();
  r.closest = x + e;
  Vec6 q;
  lmo(x, q);
  r.certificate = x.dot(x) - q.dot(x);  // = max_j (e - c).(p_j - c)
  r.iterations = iterations;
  return r;
}

}  // namespace

MinNormResult distance_to_hull(const Mat6X& points, const Vec6& e) {
  const Mat6X q = points.colwise() - e;
  Eigen::Index start = 0;
  const Eigen::VectorXd norms = q.colwise().squaredNorm().transpose();
  norms.minCoeff(&start);
  auto lmo = [&q](const Vec6& x, Vec6& out) -> long {
    Eigen::Index j = 0;
    (q.transpose() * x).minCoeff(&j);
    out = q.col(j);
    return static_cast<long>(j);
  };
  return wolfe(lmo, static_cast<long>(start), q.col(start), norms.maxCoeff(), e);
}

MinNormResult distance_to_contact_set(const GraspGeometry& g, const Vec6& e) {
  // Per-finger vertices: apex (id 0) and fbar * W_i (ids 1..24). A point of C' is one vertex
  // per finger; its id packs the choices in base 25.
  const int m = g.fingers;
  std::vector<Mat6X> verts(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    Mat6X v(6, 25);
    v.col(0).setZero();
    v.rightCols(24) = g.fbar * g.mapped_base[static_cast<std::size_t>(i)];
    verts[static_cast<std::size_t>(i)] = std::move(v);
  }
  // Starting point and scale: enumerate every sum once (625 for two fingers).
  long total = 1;
  for (int i = 0; i < m; ++i) total *= 25;
  long best_id = 0;
  double best = kInf, max_q2 = 0;
  Vec6 best_q = Vec6::Zero();
  for (long id = 0; id < total; ++id) {
    Vec6 q = -e;
    long rest = id;
    for (int i = 0; i < m; ++i) {
      q += verts[static_cast<std::size_t>(i)].col(rest % 25);
      rest /= 25;
    }
    const double n2 = q.squaredNorm();
    max_q2 = std::max(max_q2, n2);
    if (n2 < best) {
      best = n2;
      best_id = id;
      best_q = q;
    }
  }
  auto lmo = [&](const Vec6& x, Vec6& out) -> long {
    out = -e;
    long id = 0, place = 1;
    for (int i = 0; i < m; ++i) {
      Eigen::Index j = 0;
      (verts[static_cast<std::size_t>(i)].transpose() * x).minCoeff(&j);
      out += verts[static_cast<std::size_t>(i)].col(j);
      id += place * static_cast<long>(j);
      place *= 25;
    }
    return id;
  };
  return wolfe(lmo, best_id, best_q, max_q2, e);
}

}  // namespace pilegrasp::quality
