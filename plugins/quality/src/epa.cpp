// Expanding-polytope search (EPA) for s and eps_L1 (issue 3, "exact and fast").
//
// Both indices are a minimum over unit directions n of  f(n) = h_P(n) - h_E(n):
//   s     : P = C' (support: sum over fingers of fbar * max(0, closed-form finger support)), E = box;
//   eps_L1: P = conv(W_1 U W_2) (support: max over fingers, no apex), E = {0}.
// The search keeps an inner polytope Q = conv(support points of P) as a triangulated 6-D hull.
// For every convex Q inside P and every x in P, sd_Q(x) <= sd_P(x), so when E lies in P
//   lower = min_j (b_j - h_E(n_j))  over Q's facets  <=  s  <=  f(n)  for every queried n = upper.
// Each step queries P's support in the normal of Q's facet with the smallest margin. If the support
// value equals the facet offset (within tol) that facet's plane supports P, so upper <= lower + tol:
// the value is exact (the vertex set is finite, so this happens after finitely many steps). Otherwise
// the support point lies beyond the facet and is added (beneath-beyond). Exactness therefore needs no
// facet enumeration; the reported value is f at the final normal, i.e. the support-repaired margin,
// as in the reference. Any inconsistency (non-manifold horizon, repeated point, degenerate start)
// reports failure and the caller falls back to the full enumeration.
#include "internal.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace pilegrasp::quality::detail {
namespace {

struct Facet {
  std::array<int, 6> v{};   // point indices
  std::array<int, 6> nb{};  // nb[k]: facet across the ridge opposite v[k]
  Vec6 n = Vec6::Zero();
  double b = 0.0;
  double margin = 0.0;      // b - h_E(n)
  std::uint32_t visible_stamp = 0;
  std::uint32_t checked_stamp = 0;
  bool alive = true;
};

// Closed-form support of one finger's 24 base vectors in canonical coordinates c = T^T n:
// max over (1, +-e_a, +-e_b) is c_0 + max(|c_1|, |c_2|) + max(|c_3|, |c_4|, |c_5|); col = argmax.
const Eigen::Matrix<double, 6, 24>& kBase() { return canonical_base(); }

inline double finger_support(const Vec6& c, int& col) {
  const int d = std::abs(c[1]) >= std::abs(c[2]) ? (c[1] >= 0 ? 0 : 1) : (c[2] >= 0 ? 2 : 3);
  const double a = std::abs(c[1]) >= std::abs(c[2]) ? std::abs(c[1]) : std::abs(c[2]);
  int e = 0;
  double m = std::abs(c[3]);
  if (std::abs(c[4]) > m) m = std::abs(c[4]), e = 2;
  if (std::abs(c[5]) > m) m = std::abs(c[5]), e = 4;
  if (c[3 + e / 2] < 0) e += 1;
  col = d * 6 + e;
  return c[0] + a + m;
}

struct ContactSetOracle {
  const GraspGeometry& g;
  std::array<Mat6, 2> tt;
  explicit ContactSetOracle(const GraspGeometry& geo) : g(geo) {
    for (int i = 0; i < 2; ++i) tt[static_cast<std::size_t>(i)] = geo.contact_map[static_cast<std::size_t>(i)].transpose();
  }
  static constexpr int kIds = 625;
  double operator()(const Vec6& n, Vec6& point, int& id) const {
    double h = 0.0;
    point.setZero();
    id = 0;
    for (int i = 0; i < 2; ++i) {
      int col = 0;
      const double v = finger_support(tt[static_cast<std::size_t>(i)] * n, col);
      int fid = 0;
      if (v > 0) {
        h += v;
        point += g.mapped_base[static_cast<std::size_t>(i)].col(col);
        fid = 1 + col;
      }
      id = id * 25 + fid;
    }
    point *= g.fbar;
    return g.fbar * h;
  }
  // Points of C' within delta of the support value in direction n: sums of the fingers' near-maximal
  // vertices (the apex counts when the finger's maximum is <= delta).
  void face(const Vec6& n, double delta, std::vector<Vec6>& out) const {
    std::array<std::vector<Vec6>, 2> per;
    for (int i = 0; i < 2; ++i) {
      const Vec6 c = tt[static_cast<std::size_t>(i)] * n;
      const Eigen::Matrix<double, 1, 24> vals = c.transpose() * kBase();
      const double m = std::max(0.0, vals.maxCoeff());
      const double d = delta / g.fbar;
      if (m <= d) per[static_cast<std::size_t>(i)].push_back(Vec6::Zero());
      for (int k = 0; k < 24; ++k)
        if (vals[k] >= m - d) per[static_cast<std::size_t>(i)].push_back(g.fbar * g.mapped_base[static_cast<std::size_t>(i)].col(k));
    }
    out.clear();
    for (const Vec6& a : per[0])
      for (const Vec6& b : per[1]) out.push_back(a + b);
  }
};

struct UnionOracle {
  const GraspGeometry& g;
  std::array<Mat6, 2> tt;
  explicit UnionOracle(const GraspGeometry& geo) : g(geo) {
    for (int i = 0; i < 2; ++i) tt[static_cast<std::size_t>(i)] = geo.contact_map[static_cast<std::size_t>(i)].transpose();
  }
  static constexpr int kIds = 48;
  double operator()(const Vec6& n, Vec6& point, int& id) const {
    int c0 = 0, c1 = 0;
    const double v0 = finger_support(tt[0] * n, c0);
    const double v1 = finger_support(tt[1] * n, c1);
    if (v0 >= v1) {
      point = g.mapped_base[0].col(c0);
      id = c0;
      return v0;
    }
    point = g.mapped_base[1].col(c1);
    id = 24 + c1;
    return v1;
  }
  void face(const Vec6& n, double delta, std::vector<Vec6>& out) const {
    out.clear();
    std::array<Eigen::Matrix<double, 1, 24>, 2> vals;
    double m = -kInf;
    for (int i = 0; i < 2; ++i) {
      vals[static_cast<std::size_t>(i)] = (tt[static_cast<std::size_t>(i)] * n).transpose() * kBase();
      m = std::max(m, vals[static_cast<std::size_t>(i)].maxCoeff());
    }
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 24; ++k)
        if (vals[static_cast<std::size_t>(i)][k] >= m - delta) out.push_back(g.mapped_base[static_cast<std::size_t>(i)].col(k));
  }
};

// Unit normal of the hyperplane through 6 points (Householder QR of the 5 edge vectors).
inline bool hyperplane(const std::array<const Vec6*, 6>& p, double min_edge_volume, Vec6& n) {
  Eigen::Matrix<double, 6, 5> d;
  for (int k = 0; k < 5; ++k) d.col(k) = *p[static_cast<std::size_t>(k + 1)] - *p[0];
  const Eigen::HouseholderQR<Eigen::Matrix<double, 6, 5>> qr(d);
  // |R_kk| product = 5-volume of the edge parallelotope: reject (near-)flat simplices.
  double vol = 1.0;
  for (int k = 0; k < 5; ++k) vol *= std::abs(qr.matrixQR()(k, k));
  if (!(vol > min_edge_volume)) return false;
  n = qr.householderQ() * Vec6::Unit(5);
  return true;
}

// Scratch state of run(), reused between calls on one thread.
struct RidgeSlot {
  std::uint64_t key;
  std::uint32_t stamp;
  int facet, slot, count;
};
using Entry = std::pair<double, int>;
struct Workspace {
  std::vector<Vec6> pts, face;
  std::vector<Facet> facets;
  std::vector<int> stack, visible, created;
  std::vector<Entry> heap;
  std::vector<RidgeSlot> table = std::vector<RidgeSlot>(4096, RidgeSlot{0, 0, 0, 0, 0});
  // One stamp counter for the whole thread: facets start at stamp 0 and the ridge table never
  // needs clearing (a slot with an old stamp is empty).
  std::uint32_t stamp = 0;
};
// Not inlined on purpose: with the thread_local visible, GCC rematerialises its address (a
// __tls_get_addr call in a shared library) at every use inside run()'s loops instead of keeping it.
[[gnu::noinline]] Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

template <class Oracle, class BoxSupport>
EpaResult run(const Oracle& support, const BoxSupport& box_support, const std::vector<Vec6>& seeds, double scale,
              double stop_below, int max_points, HalfSpaces* inner) {
  EpaResult out;
  Workspace* const ws = &workspace();
  std::vector<Vec6>& pts = ws->pts;
  std::vector<Facet>& facets = ws->facets;
  std::vector<int>& stack = ws->stack;
  std::vector<int>& visible = ws->visible;
  std::vector<int>& created = ws->created;
  std::vector<RidgeSlot>& table = ws->table;
  std::vector<Entry>& heap = ws->heap;
  std::uint32_t& stamp = ws->stamp;
  pts.clear();
  facets.clear();
  heap.clear();
  std::array<bool, 625> seen{};
  const double tol = 1e-10 * scale;              // coplanarity / convergence (spec §10 scale: 1e-9 N margins)
  const double independent = 1e-7 * scale;       // Gram-Schmidt residual for the starting simplex
  const double min_volume = std::pow(1e-9 * scale, 5);

  double upper = kInf;
  Vec6 best_n = Vec6::Zero();
  auto probe = [&](const Vec6& dir, Vec6& p, int& id) {
    const double len = dir.norm();
    if (!(len > 0)) return false;
    const Vec6 n = dir / len;
    const double h = support(n, p, id);
    const double f = h - box_support(n);
    if (f < upper) upper = f, best_n = n;
    return true;
  };

  // Starting simplex: support points of the seeds and of +-e_k, greedily affinely independent.
  std::vector<Vec6> basis;
  Vec6 p;
  int id = 0;
  auto try_add = [&](const Vec6& dir) {
    if (pts.size() == 7) return;
    if (!probe(dir, p, id) || seen[static_cast<std::size_t>(id)]) return;
    if (pts.empty()) {
      pts.push_back(p);
      seen[static_cast<std::size_t>(id)] = true;
      return;
    }
    Vec6 r = p - pts[0];
    for (const Vec6& q : basis) r -= r.dot(q) * q;
    const double len = r.norm();
    if (len <= independent) return;
    basis.push_back(r / len);
    pts.push_back(p);
    seen[static_cast<std::size_t>(id)] = true;
  };
  for (const Vec6& s : seeds) {
    try_add(s);
    if (upper < stop_below) {  // a warm direction already proves s < stop_below
      out.status = EpaResult::Below;
      out.value = upper;
      out.normal = best_n;
      return out;
    }
  }
  for (int k = 0; k < 6 && pts.size() < 7; ++k) {
    try_add(Vec6::Unit(k));
    try_add(-Vec6::Unit(k));
  }
  // Diagonal directions, for sets whose axis supports repeat (symmetric grasps).
  for (int mask = 0; mask < 64 && pts.size() < 7; ++mask) {
    Vec6 d;
    for (int k = 0; k < 6; ++k) d[k] = (mask >> k) & 1 ? 1.0 : -1.0;
    d[mask % 6] *= 2.0;
    try_add(d);
  }
  if (upper < stop_below) {
    out.status = EpaResult::Below;
    out.value = upper;
    out.normal = best_n;
    return out;
  }
  if (pts.size() < 7) return out;  // Failed: lower-dimensional or unlucky start

  Vec6 interior = Vec6::Zero();
  for (const Vec6& q : pts) interior += q;
  interior /= 7.0;

  // Min-heap of (margin, facet) in ws->heap.
  auto push = [&](double margin, int facet) {
    heap.emplace_back(margin, facet);
    std::push_heap(heap.begin(), heap.end(), std::greater<>());
  };
  auto pop = [&] {
    std::pop_heap(heap.begin(), heap.end(), std::greater<>());
    heap.pop_back();
  };
  // Orientation, offset and margin of a facet whose unit normal is already in f.n.
  auto orient = [&](Facet& f, double b) {
    if (f.n.dot(interior) > b) {
      f.n = -f.n;
      b = -b;
    }
    f.b = b;
    f.margin = b - box_support(f.n);
  };
  auto finish_facet = [&](Facet& f) {
    const std::array<const Vec6*, 6> ps{&pts[static_cast<std::size_t>(f.v[0])], &pts[static_cast<std::size_t>(f.v[1])],
                                        &pts[static_cast<std::size_t>(f.v[2])], &pts[static_cast<std::size_t>(f.v[3])],
                                        &pts[static_cast<std::size_t>(f.v[4])], &pts[static_cast<std::size_t>(f.v[5])]};
    if (!hyperplane(ps, min_volume, f.n)) return false;
    double b = 0.0;
    for (const Vec6* q : ps) b += f.n.dot(*q);
    orient(f, b / 6.0);
    return true;
  };
  // A new facet through the ridge shared by a visible facet (normal nf) and a hidden one (ng): its
  // normal lies in span(nf, ng) (all planes containing the ridge), orthogonal to p - ridge vertex.
  // Accepted when all six vertices lie on the plane to 1e-12 of the scale, else recomputed by QR.
  const double plane_residual = 1e-12 * scale;
  auto ridge_facet = [&](Facet& f, const Vec6& nf, const Vec6& ng, const Vec6& apex, const Vec6& on_ridge) {
    const Vec6 d = apex - on_ridge;
    Vec6 n = ng.dot(d) * nf - nf.dot(d) * ng;
    const double len = n.norm();
    if (len > 1e-6 * d.norm()) {
      f.n = n / len;
      double lo = kInf, hi = -kInf, sum = 0.0;
      for (int k = 0; k < 6; ++k) {
        const double v = f.n.dot(pts[static_cast<std::size_t>(f.v[static_cast<std::size_t>(k)])]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        sum += v;
      }
      if (hi - lo <= plane_residual) {
        orient(f, sum / 6.0);
        return true;
      }
    }
    return finish_facet(f);
  };
  for (int omit = 0; omit < 7; ++omit) {
    Facet f;
    for (int k = 0, j = 0; k < 7; ++k) {
      if (k == omit) continue;
      f.v[static_cast<std::size_t>(j)] = k;
      f.nb[static_cast<std::size_t>(j)] = k;  // the facet omitting point k is facet k
      ++j;
    }
    if (!finish_facet(f)) return out;
    facets.push_back(f);
    push(f.margin, omit);
  }

  while (true) {
    while (!heap.empty() && !facets[static_cast<std::size_t>(heap.front().second)].alive) pop();
    if (heap.empty()) return out;
    const int j = heap.front().second;
    const Vec6 nj = facets[static_cast<std::size_t>(j)].n;
    const double bj = facets[static_cast<std::size_t>(j)].b;
    const double lower = facets[static_cast<std::size_t>(j)].margin;
    const double h = support(nj, p, id);
    const double f = h - box_support(nj);
    if (f < upper) upper = f, best_n = nj;
    out.points = static_cast<int>(pts.size());
    if (upper < stop_below) {
      out.status = EpaResult::Below;
      out.value = upper;
      out.normal = best_n;
      return out;
    }
    if (h - bj <= tol) {
      // Polish: the plane through P's points on this supporting face (a facet of P when the search
      // converged on one) gives the facet normal to rounding, independent of the tolerance above.
      std::vector<Vec6>& face = ws->face;
      support.face(nj, 1e3 * tol, face);
      if (face.size() >= 6) {
        Vec6 mean = Vec6::Zero();
        for (const Vec6& x : face) mean += x;
        mean /= static_cast<double>(face.size());
        Mat6 scatter = Mat6::Zero();
        for (const Vec6& x : face) scatter.noalias() += (x - mean) * (x - mean).transpose();
        const Eigen::SelfAdjointEigenSolver<Mat6> eig(scatter);
        const Vec6 ev = eig.eigenvalues();
        if (ev[1] > 1e-12 * ev[5] && ev[0] <= 1e-20 * ev[5]) {
          Vec6 np = eig.eigenvectors().col(0);
          if (np.dot(nj) < 0) np = -np;
          Vec6 dummy;
          int did = 0;
          const double fp = support(np, dummy, did) - box_support(np);
          if (fp < upper) upper = fp, best_n = np;
        }
      }
      out.status = EpaResult::Converged;
      out.value = upper;
      out.lower = lower;
      out.normal = best_n;
      if (inner && upper < 0) {  // only an outside caller needs Q
        inner->normals.clear();
        inner->offsets.clear();
        for (const Facet& fa : facets)
          if (fa.alive) inner->normals.push_back(fa.n), inner->offsets.push_back(fa.b);
      }
      return out;
    }
    if (seen[static_cast<std::size_t>(id)] || static_cast<int>(pts.size()) >= max_points) return out;  // inconsistent
    seen[static_cast<std::size_t>(id)] = true;
    const int q = static_cast<int>(pts.size());
    pts.push_back(p);

    // Visible region (connected, from facet j).
    ++stamp;
    stack.assign(1, j);
    visible.clear();
    facets[static_cast<std::size_t>(j)].visible_stamp = stamp;
    while (!stack.empty()) {
      const int fi = stack.back();
      stack.pop_back();
      visible.push_back(fi);
      for (int k = 0; k < 6; ++k) {
        Facet& g = facets[static_cast<std::size_t>(facets[static_cast<std::size_t>(fi)].nb[static_cast<std::size_t>(k)])];
        if (g.visible_stamp == stamp || g.checked_stamp == stamp) continue;
        if (g.n.dot(p) - g.b > tol) {
          g.visible_stamp = stamp;
          stack.push_back(facets[static_cast<std::size_t>(fi)].nb[static_cast<std::size_t>(k)]);
        } else {
          g.checked_stamp = stamp;
        }
      }
    }
    // New facets on the horizon ridges.
    created.clear();
    int paired = 0, ridge_count = 0;
    for (const int fi : visible) {
      for (int k = 0; k < 6; ++k) {
        const int gi = facets[static_cast<std::size_t>(fi)].nb[static_cast<std::size_t>(k)];
        if (facets[static_cast<std::size_t>(gi)].visible_stamp == stamp) continue;
        Facet nf;
        nf.v = facets[static_cast<std::size_t>(fi)].v;
        nf.v[static_cast<std::size_t>(k)] = q;
        nf.nb.fill(-1);
        nf.nb[static_cast<std::size_t>(k)] = gi;
        if (!ridge_facet(nf, facets[static_cast<std::size_t>(fi)].n, facets[static_cast<std::size_t>(gi)].n, p,
                         pts[static_cast<std::size_t>(nf.v[static_cast<std::size_t>((k + 1) % 6)])]))
          return out;
        const int ni = static_cast<int>(facets.size());
        facets.push_back(nf);
        created.push_back(ni);
        Facet& g = facets[static_cast<std::size_t>(gi)];
        bool linked = false;
        for (int& s : g.nb)
          if (s == fi) {
            s = ni;
            linked = true;
            break;
          }
        if (!linked) return out;
        // The ridge opposite slot s contains q and four other points: their bit mask (point indices
        // < 64) identifies it; the two new facets sharing it are paired through a table.
        std::uint64_t others = 0;  // the facet's points except q
        for (int t = 0; t < 6; ++t)
          if (t != k) others |= std::uint64_t{1} << nf.v[static_cast<std::size_t>(t)];
        for (int s = 0; s < 6; ++s) {
          if (s == k) continue;
          const std::uint64_t key = others & ~(std::uint64_t{1} << nf.v[static_cast<std::size_t>(s)]);
          std::uint32_t slot = static_cast<std::uint32_t>((key * 0x9E3779B97F4A7C15ull) >> 52);  // 12 bits
          while (true) {
            RidgeSlot& e = table[slot];
            if (e.stamp != stamp) {
              e = {key, stamp, ni, s, 1};
              break;
            }
            if (e.key == key) {
              if (e.count != 1) return out;  // a third facet on one ridge: non-manifold
              e.count = 2;
              facets[static_cast<std::size_t>(e.facet)].nb[static_cast<std::size_t>(e.slot)] = ni;
              facets[static_cast<std::size_t>(ni)].nb[static_cast<std::size_t>(s)] = e.facet;
              ++paired;
              break;
            }
            slot = (slot + 1) & 4095u;
          }
          ++ridge_count;
          if (ridge_count > 3000) return out;  // table would fill: give up
        }
      }
    }
    for (const int fi : visible) facets[static_cast<std::size_t>(fi)].alive = false;
    if (2 * paired != ridge_count) return out;  // an unpaired ridge: the horizon is not a closed manifold
    for (const int ni : created) push(facets[static_cast<std::size_t>(ni)].margin, ni);
    out.facets_created += static_cast<int>(created.size());
  }
}

double point_scale(const GraspGeometry& g) {
  double m = 0.0;
  for (const Mat6X& w : g.mapped_base) m = std::max(m, w.colwise().norm().maxCoeff());
  return m;
}

}  // namespace

EpaResult epa_contact_set(const GraspGeometry& g, const std::vector<Vec6>& seeds, double stop_below, HalfSpaces* inner) {
  if (g.fingers != 2 || !(g.fbar > 0)) return {};
  const ContactSetOracle oracle(g);
  auto box = [&g](const Vec6& n) { return g.support_box(n); };
  return run(oracle, box, seeds, 2.0 * g.fbar * point_scale(g), stop_below, 64, inner);
}

EpaResult descend_contact_set(const GraspGeometry& g, const std::vector<Vec6>& starts, double stop_below, int max_steps) {
  EpaResult out;
  if (g.fingers != 2 || !(g.fbar > 0)) return out;
  const ContactSetOracle support(g);
  Vec6 p;
  int id = 0;
  // f(n) = h_C'(n) - h_E(n) at unit n, and its gradient p - e (the two support points) where
  // both are unique.
  const auto f_and_slope = [&](const Vec6& n, Vec6& slope) {
    const double h = support(n, p, id);
    Vec6 e = g.box_center;
    const Vec6 along = g.box_axes.transpose() * n;
    for (int k = 0; k < 6; ++k) e += (along[k] >= 0 ? g.box_half[k] : -g.box_half[k]) * g.box_axes.col(k);
    slope = p - e;
    return h - n.dot(e);
  };
  Vec6 n = Vec6::Zero(), slope = Vec6::Zero(), best_slope = Vec6::Zero();
  double f = kInf;
  for (const Vec6& s : starts) {
    const double len = s.norm();
    if (!(len > 0)) continue;
    const Vec6 u = s / len;
    const double fu = f_and_slope(u, slope);
    if (fu < f) f = fu, n = u, best_slope = slope;
  }
  if (std::isfinite(f)) {
    double step = 0.2;  // radians along the sphere
    const auto tangent_at = [&](const Vec6& v) { return Vec6(v - v.dot(n) * n); };
    Vec6 direction = tangent_at(best_slope);
    for (int k = 0; k < max_steps && step > 1e-4 && !(f < stop_below); ++k) {
      const double len = direction.norm();
      if (!(len > 0)) break;
      const Vec6 trial = (n - step * direction / len).normalized();
      const double ft = f_and_slope(trial, slope);
      ++out.points;
      if (ft < f) {
        f = ft, n = trial, best_slope = slope;
        direction = tangent_at(best_slope);
        step *= 1.5;
      } else {
        // A kink between n and the trial: go on along the shortest combination of the two
        // gradients (a two-element bundle), which descends on both sides of it.
        const Vec6 diff = direction - tangent_at(slope);
        const double d2 = diff.squaredNorm();
        direction -= (d2 > 0 ? std::clamp(direction.dot(diff) / d2, 0.0, 1.0) : 0.0) * diff;
        step *= 0.5;
      }
    }
  }
  out.value = f;
  out.normal = n;
  if (f < stop_below) out.status = EpaResult::Below;
  return out;
}

EpaResult epa_union(const GraspGeometry& g) {
  if (g.fingers != 2) return {};
  const UnionOracle oracle(g);
  auto zero = [](const Vec6&) { return 0.0; };
  return run(oracle, zero, {}, point_scale(g), -kInf, 48, nullptr);
}

}  // namespace pilegrasp::quality::detail
