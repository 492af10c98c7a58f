// Ranking one object's hypotheses by s with bounds (issue 3): bound, sort, then exact evaluation
// with early exit, warm-started from the binding normals of grasps already evaluated.
#include <pilegrasp/quality/quality.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>

namespace pilegrasp::quality {

void RobustnessRanker::remember(const GraspGeometry& g, const Vec6& normal) {
  if (normal.isZero(0)) return;
  recent_.insert(recent_.begin(), direction_in_box_frame(g, normal));
  if (recent_.size() > kRemembered) recent_.pop_back();
}

namespace {
// Images of a box-frame wrench direction (f, m) under the box's symmetries about the vertical:
// mirror y -> -y (f_y, m_x, m_z flip: moments are pseudo-vectors), mirror x -> -x (f_x, m_y, m_z
// flip) and their product, the 180 deg turn (f_x, f_y, m_x, m_y flip).
void append_images(const Vec6& n, std::vector<Vec6>& out) {
  out.push_back(n);
  Vec6 y = n, x = n, r = n;
  y[1] = -y[1], y[3] = -y[3], y[5] = -y[5];
  x[0] = -x[0], x[4] = -x[4], x[5] = -x[5];
  r[0] = -r[0], r[1] = -r[1], r[3] = -r[3], r[4] = -r[4];
  out.push_back(y);
  out.push_back(x);
  out.push_back(r);
}
// Vertices of K0 (apex 0, base vertex 1 + col) within delta of the maximum of c.z.
std::uint32_t face_mask(const Vec6& c, double delta) {
  double vals[25];
  vals[0] = 0.0;
  double m = 0.0;
  for (int d = 0; d < 4; ++d)
    for (int e = 0; e < 6; ++e) {
      const double v = c[0] + ((d % 2 == 0) ? 1.0 : -1.0) * c[1 + d / 2] + ((e % 2 == 0) ? 1.0 : -1.0) * c[3 + e / 2];
      vals[1 + d * 6 + e] = v;
      m = std::max(m, v);
    }
  std::uint32_t mask = 0;
  for (int k = 0; k < 25; ++k)
    if (vals[k] >= m - delta) mask |= 1u << k;
  return mask;
}

Vec6 k0_vertex(int k) {
  Vec6 z = Vec6::Zero();
  if (k == 0) return z;
  const int d = (k - 1) / 6, e = (k - 1) % 6;
  z[0] = 1.0;
  z[1 + d / 2] = (d % 2 == 0) ? 1.0 : -1.0;
  z[3 + e / 2] = (e % 2 == 0) ? 1.0 : -1.0;
  return z;
}

// The plane through the face pair (F of finger 0, G of finger 1) in this grasp's geometry: the
// facet F + G of C' if the pair still forms one. Any unit direction gives a valid bound, so both
// signs are tried and the smaller value of h_C'(n) - h_E(n) is returned.
double face_pair_value(const GraspGeometry& g, const std::array<std::uint32_t, 2>& masks, Vec6& normal) {
  std::array<Vec6, 50> pts;
  std::array<int, 2> count{0, 0};
  Mat6 scatter = Mat6::Zero();
  for (int i = 0; i < 2; ++i) {
    Vec6 first = Vec6::Zero();
    for (int k = 0; k < 25; ++k) {
      if (!(masks[static_cast<std::size_t>(i)] & (1u << k))) continue;
      const Vec6 p = g.contact_map[static_cast<std::size_t>(i)] * k0_vertex(k);
      if (count[static_cast<std::size_t>(i)]++ == 0) {
        first = p;
        continue;
      }
      const Vec6 d = p - first;
      scatter.noalias() += d * d.transpose();
    }
  }
  if (count[0] + count[1] < 7) return kInf;
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(scatter);
  if (!(eig.eigenvalues()[1] > 1e-12 * eig.eigenvalues()[5])) return kInf;
  const Vec6 n = eig.eigenvectors().col(0);
  const double a = g.support_contact_set(n) - g.support_box(n);
  const double b = g.support_contact_set(-n) - g.support_box(-n);
  normal = a <= b ? n : Vec6(-n);
  return std::min(a, b);
}
}  // namespace

void RobustnessRanker::remember_face_pair(const GraspGeometry& g, const Vec6& normal) {
  if (g.fingers != 2 || normal.isZero(0)) return;
  std::array<std::uint32_t, 2> masks{};
  for (int i = 0; i < 2; ++i) {
    const Vec6 c = g.contact_map[static_cast<std::size_t>(i)].transpose() * normal;
    masks[static_cast<std::size_t>(i)] = face_mask(c, 1e-9 * (1.0 + c.cwiseAbs().maxCoeff()));
  }
  for (const auto& f : face_pairs_)
    if (f == masks) return;
  face_pairs_.insert(face_pairs_.begin(), masks);
  if (face_pairs_.size() > kRemembered) face_pairs_.pop_back();
}

RankingOutcome RobustnessRanker::rank(const std::vector<GraspWrenchInput>& grasps) {
  RankingOutcome out;
  if (grasps.empty()) return out;
  std::vector<GraspGeometry> geo;
  geo.reserve(grasps.size());
  for (const GraspWrenchInput& gi : grasps) geo.push_back(build_geometry(gi, model_, box_));

  // No remembered direction yet: evaluate one grasp exactly to get one (its result is kept).
  std::vector<RobustnessResult> known(grasps.size());
  std::vector<char> evaluated(grasps.size(), 0);
  if (recent_.empty()) {
    const std::size_t first = grasps.size() / 2;
    known[first] = equilibrium_robustness_warm(geo[first], {});
    evaluated[first] = 1;
    ++out.exact;
    if (known[first].case_name == "inside") {
      remember(geo[first], known[first].binding_normal);
      remember_face_pair(geo[first], known[first].binding_normal);
    }
  }

  // Bounds: min over remembered directions of h_C'(n) - h_E(n) >= s (+inf without directions).
  // Each remembered normal is also tried mirrored in the box's x-z and y-z planes and turned by
  // 180 deg about z: hypotheses come in mirror-image pairs (and swapped finger order), whose binding
  // normals are these images. Every direction gives a valid bound, so extra ones only tighten it.
  std::vector<Vec6> probes;
  for (const Vec6& n : recent_) append_images(n, probes);
  std::vector<double> bound(grasps.size(), kInf);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    if (evaluated[i]) {
      bound[i] = known[i].s;
      continue;
    }
    for (const Vec6& n : probes) {
      const Vec6 d = direction_from_box_frame(geo[i], n);
      bound[i] = std::min(bound[i], geo[i].support_contact_set(d) - geo[i].support_box(d));
    }
  }
  std::vector<std::size_t> order(grasps.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bound[a] > bound[b]; });

  double best = -kInf;
  std::ptrdiff_t best_index = -1;
  // Numerical ties: a grasp must beat the best by more than this to replace it (far below the 1e-6 N
  // accuracy of s; symmetric hypotheses have equal s up to rounding and are not re-evaluated).
  auto tie = [&] { return kTieTolerance * std::max(1.0, std::abs(best)); };
  auto consider = [&](std::size_t i, const RobustnessResult& r) {
    const auto ii = static_cast<std::ptrdiff_t>(i);
    if (best_index < 0 || r.s > best + tie()) {
      best = r.s;
      best_index = ii;
      out.result = r;
    }
  };
  std::vector<Vec6> seeds;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    if (best_index >= 0 && bound[i] <= best + tie()) {  // s_i <= bound_i <= best + tie, here and after
      for (std::size_t rest = k; rest < order.size(); ++rest) out.bounded_out += evaluated[order[rest]] ? 0 : 1;
      break;
    }
    if (evaluated[i]) {
      consider(i, known[i]);
      continue;
    }
    // The best grasp's binding normal first: it is the likeliest to prove s_i < best at once.
    seeds.clear();
    if (best_index >= 0 && out.result.case_name == "inside")
      seeds.push_back(direction_from_box_frame(geo[i], direction_in_box_frame(geo[static_cast<std::size_t>(best_index)], out.result.binding_normal)));
    for (const Vec6& n : probes) seeds.push_back(direction_from_box_frame(geo[i], n));
    // Face pairs of earlier binding facets, rebuilt in this grasp's geometry: when the facet type
    // persists between neighbouring hypotheses this is s itself, and often proves s <= best at once.
    if (best_index >= 0) {
      bool below = false;
      Vec6 n;
      for (const auto& masks : face_pairs_) {
        const double v = face_pair_value(geo[i], masks, n);
        if (v <= best + tie()) {
          below = true;
          break;
        }
        if (v < kInf) seeds.insert(seeds.begin(), n);
      }
      if (below) {
        ++out.early_exits;
        continue;
      }
    }
    const RobustnessResult r = equilibrium_robustness_warm(geo[i], seeds, best_index >= 0 ? best + tie() : -kInf);
    if (r.proven_below) {
      ++out.early_exits;
      continue;
    }
    ++out.exact;
    if (r.case_name == "inside") {
      remember(geo[i], r.binding_normal);
      remember_face_pair(geo[i], r.binding_normal);
      append_images(recent_.front(), probes);
    }
    consider(i, r);
  }
  out.best = best_index;
  return out;
}

}  // namespace pilegrasp::quality
