// Fast exact facet enumeration for the two-finger sets (issue 3, "exact and fast").
//
// C' = A_1 + A_2 with A_i = T_i(K0) the image of one canonical pyramid K0 over
// (square x octahedron): 25 vertices, 13 facets, the same face lattice for every grasp when
// mu_f, mu_n > 0. Every facet of a Minkowski sum is F + G with F, G the faces of the summands
// maximising its normal n. Shrinking F or G to a facet of itself that does not contain
// lin F ∩ lin G keeps lin F + lin G (induction), so there are faces F' ⊆ F, G' ⊆ G with
// dim F' + dim G' = 5 and lin F' ⊕ lin G' = n^⊥. One of them has dimension >= 3, so n is
// found by projecting onto the (<= 3)-dimensional complement of lin F' and taking the
// generalised cross product of lin G'. A candidate is kept when F' and G' both maximise it
// (tolerance-generous: an extra supporting direction never changes s, k or eps, because each
// is a minimum over all directions of a support-function expression that facets attain).
// eps_L1 uses the same argument on cone(W_1 x 1) + cone(W_2 x 1) in R^7.
//
// What keeps it fast, each step exact:
// - The face lattice of K0 and each face's complement basis are grasp-independent (computed
//   once); a grasp enters only through Z = T_P^{-1} T_Q (the other finger in P's coordinates).
// - Normal-cone pruning (struct Reach): F + G is a facet only if N_P(F) and N_Q(G) meet; a
//   vertex beaten along every generator of one cone cannot be in a face selected by it.
// - Faces with the same linear span give the same candidate normal: one per span class.
// - The 25-vertex maximality tests are closed forms of K0's support function (k0_support).
// - Duplicate normals are dropped (rounded key), so the support repair runs once per facet.
#include "internal.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pilegrasp::quality::detail {
namespace {

struct Face {
  std::uint32_t mask = 0;   // vertex bits (0 = apex, 1 + k = base vertex k)
  std::uint32_t facets = 0; // bits of the K0 facets containing the face (its normal cone's generators)
  int dim = 0;
  std::vector<int> verts;
};

// Face lattice of K0 (canonical coordinates, mu = 1), computed once.
struct Lattice {
  std::vector<Face> faces;
  std::vector<Eigen::Matrix<double, 6, 1>> facet_normals;  // a_j of the 13 facets a_j.z <= c_j
  std::vector<std::vector<int>> by_dim;  // indices into faces, dims 0..6
};

const Lattice& canonical_lattice() {
  static const Lattice lattice = [] {
    Eigen::Matrix<double, 6, 25> z = Eigen::Matrix<double, 6, 25>::Zero();
    for (int d = 0; d < 4; ++d)
      for (int e = 0; e < 6; ++e) {
        const int k = 1 + d * 6 + e;
        z(0, k) = 1.0;
        z(1 + d / 2, k) = (d % 2 == 0) ? 1.0 : -1.0;
        z(3 + e / 2, k) = (e % 2 == 0) ? 1.0 : -1.0;
      }
    // Facets a.z <= c: cap, 4 friction, 8 moment.
    std::vector<std::pair<Eigen::Matrix<double, 1, 6>, double>> facets;
    Eigen::Matrix<double, 1, 6> a;
    a << 1, 0, 0, 0, 0, 0;
    facets.emplace_back(a, 1.0);
    for (int st = -1; st <= 1; st += 2)
      for (int sb = -1; sb <= 1; sb += 2) {
        a << -1, st, sb, 0, 0, 0;
        facets.emplace_back(a, 0.0);
      }
    for (int su = -1; su <= 1; su += 2)
      for (int st = -1; st <= 1; st += 2)
        for (int sb = -1; sb <= 1; sb += 2) {
          a << -1, 0, 0, su, st, sb;
          facets.emplace_back(a, 0.0);
        }
    std::vector<std::uint32_t> masks;
    for (const auto& [row, c] : facets) {
      std::uint32_t m = 0;
      for (int k = 0; k < 25; ++k)
        if (std::abs(row.dot(z.col(k)) - c) < 1e-12) m |= 1u << k;
      masks.push_back(m);
    }
    // Faces = all non-empty intersections of facets, plus K0 itself.
    std::vector<std::uint32_t> all = masks;
    for (std::size_t i = 0; i < all.size(); ++i)
      for (std::uint32_t f : masks) {
        const std::uint32_t x = all[i] & f;
        if (x != 0 && std::find(all.begin(), all.end(), x) == all.end()) all.push_back(x);
      }
    all.push_back((1u << 25) - 1);
    Lattice l;
    l.by_dim.resize(7);
    for (const auto& fa : facets) l.facet_normals.emplace_back(fa.first.transpose());
    for (std::uint32_t m : all) {
      Face f;
      f.mask = m;
      for (std::size_t j = 0; j < masks.size(); ++j)
        if ((masks[j] & m) == m) f.facets |= 1u << j;
      for (int k = 0; k < 25; ++k)
        if (m & (1u << k)) f.verts.push_back(k);
      Eigen::MatrixXd diffs(6, static_cast<Eigen::Index>(f.verts.size()));
      for (std::size_t j = 0; j < f.verts.size(); ++j) diffs.col(static_cast<Eigen::Index>(j)) = z.col(f.verts[j]) - z.col(f.verts[0]);
      f.dim = static_cast<int>(Eigen::FullPivLU<Eigen::MatrixXd>(diffs).rank());
      l.by_dim[static_cast<std::size_t>(f.dim)].push_back(static_cast<int>(l.faces.size()));
      l.faces.push_back(std::move(f));
    }
    return l;
  }();
  return lattice;
}

template <int D>
using VecD = Eigen::Matrix<double, D, 1>;
template <int D>
using MatDX = Eigen::Matrix<double, D, Eigen::Dynamic>;

// Grasp-independent data of one face in canonical coordinates of R^D (D = 6: K0 itself;
// D = 7: K0 x {0}, for the cone construction of eps): complement basis of lin F, the other
// vertices projected on it, and b vertex pairs spanning lin F (b = dim F).
template <int D>
struct CanonicalFace {
  int dim = 0;
  std::uint32_t mask = 0;
  std::uint32_t facets = 0;             // K0 facets containing F: N(F) = cone{a_j}
  int first = 0;                        // a vertex of F
  std::array<int, 6> span{};            // vertices v with v - first spanning lin F
  Eigen::Matrix<double, D, Eigen::Dynamic> complement;  // D x (D - dim), orthonormal
  Eigen::Matrix<double, Eigen::Dynamic, 25> projected;  // (D - dim) x 25: complement^T (z_v - z_first)
};

template <int D>
struct CanonicalFaces {
  std::vector<std::vector<CanonicalFace<D>>> by_dim;  // dims 0..6
  // Faces of one dimension grouped by linear span lin G (parallel faces): every member gives
  // the same candidate normal against a given F, so it is computed once per class.
  std::vector<std::vector<std::vector<int>>> classes_by_dim;
  Eigen::Matrix<double, D, 25> vertices;
};

template <int D>
const CanonicalFaces<D>& canonical_faces(bool apex_only) {
  auto build = [](bool apex) {
    const Lattice& lat = canonical_lattice();
    CanonicalFaces<D> out;
    out.by_dim.resize(7);
    out.vertices.setZero();
    for (int d = 0; d < 4; ++d)
      for (int e = 0; e < 6; ++e) {
        const int k = 1 + d * 6 + e;
        out.vertices(0, k) = 1.0;
        out.vertices(1 + d / 2, k) = (d % 2 == 0) ? 1.0 : -1.0;
        out.vertices(3 + e / 2, k) = (e % 2 == 0) ? 1.0 : -1.0;
      }
    for (const Face& f : lat.faces) {
      if (apex && !(f.mask & 1u)) continue;
      CanonicalFace<D> c;
      c.dim = f.dim;
      c.mask = f.mask;
      c.facets = f.facets;
      c.first = f.verts[0];
      // Greedy spanning set of lin F.
      Eigen::Matrix<double, D, Eigen::Dynamic> basis(D, 0);
      int found = 0;
      for (std::size_t j = 1; j < f.verts.size() && found < f.dim; ++j) {
        Eigen::Matrix<double, D, Eigen::Dynamic> trial(D, found + 1);
        trial.leftCols(found) = basis;
        trial.col(found) = out.vertices.col(f.verts[j]) - out.vertices.col(c.first);
        if (Eigen::FullPivLU<Eigen::MatrixXd>(trial).rank() == found + 1) {
          basis = trial;
          c.span[static_cast<std::size_t>(found++)] = f.verts[j];
        }
      }
      Eigen::Matrix<double, D, D> q = Eigen::Matrix<double, D, D>::Identity();
      if (f.dim > 0) {
        Eigen::HouseholderQR<Eigen::Matrix<double, D, Eigen::Dynamic>> qr(basis);
        q = qr.householderQ();
      }
      c.complement = q.rightCols(D - f.dim);
      c.projected = c.complement.transpose() * (out.vertices.colwise() - out.vertices.col(c.first));
      out.by_dim[static_cast<std::size_t>(f.dim)].push_back(std::move(c));
    }
    out.classes_by_dim.resize(7);
    for (std::size_t dim = 0; dim < 7; ++dim) {
      const auto& fs = out.by_dim[dim];
      auto span_of = [&](const CanonicalFace<D>& f) {
        Eigen::MatrixXd m(D, static_cast<Eigen::Index>(dim));
        for (std::size_t k = 0; k < dim; ++k) m.col(static_cast<Eigen::Index>(k)) = out.vertices.col(f.span[k]) - out.vertices.col(f.first);
        return m;
      };
      for (std::size_t i = 0; i < fs.size(); ++i) {
        bool placed = false;
        if (dim == 0 && !out.classes_by_dim[dim].empty()) {  // lin of a vertex is {0}: one class
          out.classes_by_dim[dim][0].push_back(static_cast<int>(i));
          continue;
        }
        for (auto& cls : out.classes_by_dim[dim]) {
          Eigen::MatrixXd both(D, static_cast<Eigen::Index>(2 * dim));
          both << span_of(fs[static_cast<std::size_t>(cls[0])]), span_of(fs[i]);
          if (Eigen::FullPivLU<Eigen::MatrixXd>(both).rank() == static_cast<Eigen::Index>(dim)) {
            cls.push_back(static_cast<int>(i));
            placed = true;
            break;
          }
        }
        if (!placed) out.classes_by_dim[dim].push_back({static_cast<int>(i)});
      }
    }
    return out;
  };
  static const CanonicalFaces<D> with_all = build(false);
  static const CanonicalFaces<D> with_apex = build(true);
  return apex_only ? with_apex : with_all;
}

template <int K>
inline Eigen::Matrix<double, K, 1> generalised_cross(const std::array<Eigen::Matrix<double, K, 1>, 3>& d) {
  Eigen::Matrix<double, K, 1> n;
  if constexpr (K == 1) {
    n << 1.0;
  } else if constexpr (K == 2) {
    n << -d[0][1], d[0][0];
  } else if constexpr (K == 3) {
    n = d[0].cross(d[1]);
  } else {
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix3d m;
      for (int r = 0, rr = 0; r < 4; ++r) {
        if (r == i) continue;
        m.row(rr++) << d[0][r], d[1][r], d[2][r];
      }
      n[i] = ((i % 2) ? -1.0 : 1.0) * m.determinant();
    }
  }
  return n;
}

// Pairs (F of P with dim a, G of Q with dim target - a), in P's canonical coordinates:
// zq = T_P^{-1} * (Q's vertices). Accepted normals are returned in P's canonical coordinates.
// Normal-cone pruning (exact). A pair (F, G) can give a facet F + G of P + Q only if some
// direction c in N_P(F) = cone{a_j : j in facets(F)} is maximised over Q by all of G. If a Q
// vertex w beats a Q vertex v along every generator a_j (a_j.(w - v) > tol), it beats v for
// every c in the cone (a non-negative combination), so v is in no face Q maximises over N_P(F):
// every G containing v is skipped. Same with the roles swapped (N_Q(G) against P's vertices).
// The tolerance only keeps more pairs (never drops a true one): extra pairs are harmless.
struct Reach {
  // beats[j][v]: vertices w of the other polytope with a_j.w > a_j.v + tol.
  std::array<std::array<std::uint32_t, 25>, 13> beats{};
  bool enabled = false;
  void build(const Eigen::Matrix<double, 6, 25>& other, const std::vector<Eigen::Matrix<double, 6, 1>>& normals) {
    enabled = true;
    for (std::size_t j = 0; j < normals.size(); ++j) {
      const Eigen::Matrix<double, 1, 25> vals = normals[j].transpose() * other;
      const double tol = 1e-9 * std::max(1.0, vals.cwiseAbs().maxCoeff());
      for (int v = 0; v < 25; ++v) {
        std::uint32_t m = 0;
        for (int w = 0; w < 25; ++w)
          if (vals[w] > vals[v] + tol) m |= 1u << w;
        beats[j][static_cast<std::size_t>(v)] = m;
      }
    }
  }
  // Vertices of the other polytope that some direction of cone{a_j : j in facets} may select.
  [[nodiscard]] std::uint32_t reachable(std::uint32_t facets) const {
    if (!enabled || facets == 0) return ~0u;
    std::uint32_t out = 0;
    for (int v = 0; v < 25; ++v) {
      std::uint32_t acc = ~0u;
      for (std::uint32_t f = facets; f != 0 && acc != 0; f &= f - 1) acc &= beats[static_cast<std::size_t>(__builtin_ctz(f))][static_cast<std::size_t>(v)];
      if (acc == 0) out |= 1u << v;
    }
    return out;
  }
};

// max over K0's vertices of c.z (the apex gives 0), in closed form: K0's base vertices are
// (1, +-e_a, +-e_b), so the maximum is c_0 + max(|c_1|, |c_2|) + max(|c_3|, |c_4|, |c_5|).
// For D = 7 (the lifted eps construction) every vertex has z_6 = 0 and c_6 does not enter.
template <class V>
inline double k0_support(const V& c) {
  const double base = c[0] + std::max(std::abs(c[1]), std::abs(c[2])) +
                      std::max({std::abs(c[3]), std::abs(c[4]), std::abs(c[5])});
  return base > 0 ? base : 0.0;
}

template <int D, int K>
void pairs_with_complement(const CanonicalFaces<D>& faces, const Eigen::Matrix<double, D, 25>& zq,
                           const Eigen::Matrix<double, D, D>& zmap_t, int a, int target, double tol_q,
                           const Reach& reach_q, const std::vector<std::uint32_t>& reach_p_of_g,
                           std::vector<VecD<D>>& out) {
  static_assert(K >= 1 && K <= 4);
  constexpr double tol_p = 1e-9;  // canonical P coordinates are O(1), |c| = 1
  const int b = target - a;
  const auto& gs = faces.by_dim[static_cast<std::size_t>(b)];
  const auto& classes = faces.classes_by_dim[static_cast<std::size_t>(b)];
  std::array<int, 64> live{};
  for (const CanonicalFace<D>& F : faces.by_dim[static_cast<std::size_t>(a)]) {
    const std::uint32_t reach_f = reach_q.reachable(F.facets);
    const Eigen::Matrix<double, D, K>& C = F.complement;
    Eigen::Matrix<double, K, 25> RQ;
    bool rq_ready = false;
    const VecD<D> zf = faces.vertices.col(F.first);
    for (const auto& cls : classes) {
      int nlive = 0;
      for (int gi : cls)
        if ((gs[static_cast<std::size_t>(gi)].mask & ~reach_f) == 0 && (F.mask & ~reach_p_of_g[static_cast<std::size_t>(gi)]) == 0)
          live[static_cast<std::size_t>(nlive++)] = gi;
      if (nlive == 0) continue;
      if (!rq_ready) {
        RQ.noalias() = C.transpose() * zq;
        rq_ready = true;
      }
      // Candidate normal: orthogonal to lin F (inside the complement C) and to lin G.
      const CanonicalFace<D>& G0 = gs[static_cast<std::size_t>(cls[0])];
      std::array<Eigen::Matrix<double, K, 1>, 3> d;
      double len_product = 1.0;
      for (int k = 0; k < b; ++k) {
        d[static_cast<std::size_t>(k)] = RQ.col(G0.span[static_cast<std::size_t>(k)]) - RQ.col(G0.first);
        len_product *= d[static_cast<std::size_t>(k)].norm();
      }
      Eigen::Matrix<double, K, 1> ny = generalised_cross<K>(d);
      const double len = ny.norm();
      if (!(len > 1e-9 * len_product)) continue;  // lin F and lin G not independent
      ny /= len;
      const VecD<D> c0 = C * ny;
      const double at_f = c0.dot(zf);
      for (int sgn = 1; sgn >= -1; sgn -= 2) {
        // F must maximise c = sgn * c0 over P (closed form of the 25-vertex test).
        const VecD<D> c = sgn * c0;
        if (k0_support(c) - sgn * at_f > tol_p) continue;
        // Some live member G must maximise c over Q: c.zq_w = (Z^T c).z0_w with zq = Z z0.
        const VecD<D> cq = zmap_t * c;
        const double hq = k0_support(cq);
        for (int i = 0; i < nlive; ++i) {
          const CanonicalFace<D>& G = gs[static_cast<std::size_t>(live[static_cast<std::size_t>(i)])];
          if (hq - cq.dot(faces.vertices.col(G.first)) <= tol_q) {
            out.push_back(c);
            break;
          }
        }
      }
    }
  }
}

// zmap: Q's vertices in P's canonical coordinates are zq = zmap * z0; zq6/zp6: the 6-D vertex
// sets for the normal-cone pruning (nullptr: no pruning).
template <int D>
void enumerate_pairs(const Eigen::Matrix<double, D, D>& zmap, const Eigen::Matrix<double, 6, 25>* zq6,
                     const Eigen::Matrix<double, 6, 25>* zp6, int target, int min_a, bool apex_only, double tol_q,
                     std::vector<VecD<D>>& out) {
  const CanonicalFaces<D>& faces = canonical_faces<D>(apex_only);
  const Eigen::Matrix<double, D, 25> zq = zmap * faces.vertices;
  const Eigen::Matrix<double, D, D> zmap_t = zmap.transpose();
  Reach reach_q, reach_p;
  if (zq6 && zp6) {
    reach_q.build(*zq6, canonical_lattice().facet_normals);
    reach_p.build(*zp6, canonical_lattice().facet_normals);
  }
  std::vector<std::uint32_t> reach_p_of_g;
  for (int a = min_a; a <= target; ++a) {
    const auto& gs = faces.by_dim[static_cast<std::size_t>(target - a)];
    reach_p_of_g.resize(gs.size());
    for (std::size_t gi = 0; gi < gs.size(); ++gi) reach_p_of_g[gi] = reach_p.reachable(gs[gi].facets);
    switch (D - a) {
      case 1: pairs_with_complement<D, 1>(faces, zq, zmap_t, a, target, tol_q, reach_q, reach_p_of_g, out); break;
      case 2: pairs_with_complement<D, 2>(faces, zq, zmap_t, a, target, tol_q, reach_q, reach_p_of_g, out); break;
      case 3: pairs_with_complement<D, 3>(faces, zq, zmap_t, a, target, tol_q, reach_q, reach_p_of_g, out); break;
      case 4: pairs_with_complement<D, 4>(faces, zq, zmap_t, a, target, tol_q, reach_q, reach_p_of_g, out); break;
      default: break;
    }
  }
}

// Duplicate unit normals (one facet is reached from several face pairs) are dropped with a key
// rounded to 1e-10, as the reference does; a split across a rounding boundary only keeps a
// harmless duplicate.
class NormalSet {
 public:
  void clear() {
    if (slots_.empty()) slots_.assign(kSize, 0);
    for (std::uint32_t i : used_) slots_[i] = 0;
    used_.clear();
    keys_.clear();
  }
  bool insert(const Vec6& n) {
    std::array<long long, 6> key{};
    std::uint64_t h = 1469598103934665603ull;
    for (int d = 0; d < 6; ++d) {
      key[static_cast<std::size_t>(d)] = static_cast<long long>(std::floor(n[d] * 1e10 + 0.5));
      h = (h ^ static_cast<std::uint64_t>(key[static_cast<std::size_t>(d)])) * 1099511628211ull;
    }
    if (used_.size() * 2 > kSize) return true;  // table full: keep (a harmless duplicate)
    for (auto i = static_cast<std::uint32_t>(h & (kSize - 1));; i = (i + 1) & (kSize - 1)) {
      if (slots_[i] == 0) {
        keys_.push_back(key);
        slots_[i] = static_cast<std::uint32_t>(keys_.size());
        used_.push_back(i);
        return true;
      }
      if (keys_[slots_[i] - 1] == key) return false;
    }
  }

 private:
  static constexpr std::uint32_t kSize = 1u << 14;
  std::vector<std::uint32_t> slots_;  // 0 = empty, else 1 + index into keys_
  std::vector<std::uint32_t> used_;
  std::vector<std::array<long long, 6>> keys_;
};

}  // namespace

std::vector<Vec6> minkowski_facet_normals(const GraspGeometry& g) {
  // Side p: faces of A_p against faces of A_q, in A_p's canonical coordinates.
  std::vector<Vec6> out;
  out.reserve(2048);
  thread_local std::vector<VecD<6>> local;  // reused: avoids page faults on every grasp
  thread_local NormalSet seen;
  seen.clear();
  const Eigen::Matrix<double, 6, 25>& z0 = canonical_faces<6>(false).vertices;
  // zmaps[p] = T_p^{-1} T_q: the other finger's canonical coordinates in finger p's.
  std::array<Mat6, 2> zmaps;
  std::array<Eigen::Matrix<double, 6, 25>, 2> zs;
  for (int p = 0; p < 2; ++p) {
    const Eigen::PartialPivLU<Mat6> lu(g.contact_map[static_cast<std::size_t>(p)]);
    zmaps[static_cast<std::size_t>(p)] = lu.solve(g.contact_map[static_cast<std::size_t>(1 - p)]);
    zs[static_cast<std::size_t>(p)] = zmaps[static_cast<std::size_t>(p)] * z0;
  }
  for (int p = 0; p < 2; ++p) {
    const Mat6& tp = g.contact_map[static_cast<std::size_t>(p)];
    const Eigen::Matrix<double, 6, 25>& zq = zs[static_cast<std::size_t>(p)];
    const double tol_q = 1e-9 * std::max(1.0, zq.cwiseAbs().maxCoeff());
    local.clear();
    enumerate_pairs<6>(zmaps[static_cast<std::size_t>(p)], &zq, &zs[static_cast<std::size_t>(1 - p)], 5, 3, false, tol_q, local);
    const Mat6 back = tp.inverse().transpose();  // canonical normal c -> T_P^{-T} c
    for (const VecD<6>& c : local) {
      Vec6 n = back * c;
      n.normalize();
      if (seen.insert(n)) out.push_back(n);
    }
  }
  return out;
}

std::vector<Vec6> union_facet_normals(const GraspGeometry& g) {
  // Lift: canonical z (6) plus an extra coordinate that maps to a vector nu_i outside the
  // range of (T_i z, lambda), so that the lifted map is invertible.
  std::array<Eigen::Matrix<double, 7, 7>, 2> lifted;
  for (int i = 0; i < 2; ++i) {
    Eigen::Matrix<double, 7, 6> th = Eigen::Matrix<double, 7, 6>::Zero();
    th.topRows<6>() = g.contact_map[static_cast<std::size_t>(i)];
    th(6, 0) = 1.0;
    Eigen::HouseholderQR<Eigen::Matrix<double, 7, 6>> qr(th);
    const Eigen::Matrix<double, 7, 7> q = qr.householderQ();
    lifted[static_cast<std::size_t>(i)].leftCols<6>() = th;
    lifted[static_cast<std::size_t>(i)].col(6) = q.col(6) * th.norm();
  }
  Eigen::Matrix<double, 7, 25> z0 = Eigen::Matrix<double, 7, 25>::Zero();
  z0.topRows<6>() = canonical_faces<6>(false).vertices;
  std::vector<Vec6> out;
  out.reserve(8192);
  thread_local std::vector<VecD<7>> local;
  for (int p = 0; p < 2; ++p) {
    const auto& tp = lifted[static_cast<std::size_t>(p)];
    const auto& tq = lifted[static_cast<std::size_t>(1 - p)];
    const Eigen::PartialPivLU<Eigen::Matrix<double, 7, 7>> lu(tp);
    const Eigen::Matrix<double, 7, 7> zmap = lu.solve(tq);
    const Eigen::Matrix<double, 7, 25> zq = zmap * z0;
    const double tol_q = 1e-9 * std::max(1.0, zq.cwiseAbs().maxCoeff());
    local.clear();
    enumerate_pairs<7>(zmap, nullptr, nullptr, 6, p == 0 ? 3 : 4, true, tol_q, local);
    const Eigen::Matrix<double, 7, 7> back = tp.inverse().transpose();
    for (const VecD<7>& c : local) {
      const VecD<7> n = back * c;
      const Vec6 head = n.head<6>();
      if (head.norm() > 1e-12 * n.norm()) out.push_back(head);
    }
  }
  return out;
}

}  // namespace pilegrasp::quality::detail
