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
  int dim = 0;
  std::vector<int> verts;
};

// Face lattice of K0 (canonical coordinates, mu = 1), computed once.
struct Lattice {
  std::vector<Face> faces;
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
    for (std::uint32_t m : all) {
      Face f;
      f.mask = m;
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
  int first = 0;                        // a vertex of F
  std::array<int, 6> span{};            // vertices v with v - first spanning lin F
  Eigen::Matrix<double, D, Eigen::Dynamic> complement;  // D x (D - dim), orthonormal
  Eigen::Matrix<double, Eigen::Dynamic, 25> projected;  // (D - dim) x 25: complement^T (z_v - z_first)
};

template <int D>
struct CanonicalFaces {
  std::vector<std::vector<CanonicalFace<D>>> by_dim;  // dims 0..6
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
template <int D, int K>
void pairs_with_complement(const CanonicalFaces<D>& faces, const Eigen::Matrix<double, D, 25>& zq, int a, int target,
                           double tol_q, std::vector<VecD<D>>& out) {
  static_assert(K >= 1 && K <= 4);
  constexpr double tol_p = 1e-9;  // canonical P coordinates are O(1)
  const int b = target - a;
  for (const CanonicalFace<D>& F : faces.by_dim[static_cast<std::size_t>(a)]) {
    const Eigen::Matrix<double, D, K> C = F.complement;
    const Eigen::Matrix<double, K, 25> RQ = C.transpose() * zq;
    const Eigen::Matrix<double, K, 25> RP = F.projected;
    for (const CanonicalFace<D>& G : faces.by_dim[static_cast<std::size_t>(b)]) {
      std::array<Eigen::Matrix<double, K, 1>, 3> d;
      double len_product = 1.0;
      for (int k = 0; k < b; ++k) {
        d[static_cast<std::size_t>(k)] = RQ.col(G.span[static_cast<std::size_t>(k)]) - RQ.col(G.first);
        len_product *= d[static_cast<std::size_t>(k)].norm();
      }
      Eigen::Matrix<double, K, 1> ny = generalised_cross<K>(d);
      const double len = ny.norm();
      if (!(len > 1e-9 * len_product)) continue;  // lin F and lin G not independent
      ny /= len;
      // F must maximise +ny or -ny over P.
      int sign = 0;
      bool conflict = false;
      for (int v = 0; v < 25 && !conflict; ++v) {
        if (F.mask & (1u << v)) continue;
        const double x = ny.dot(RP.col(v));
        if (x > tol_p) {
          conflict = sign > 0;
          sign = -1;
        } else if (x < -tol_p) {
          conflict = sign < 0;
          sign = 1;
        }
      }
      if (conflict) continue;
      for (int s = 1; s >= -1; s -= 2) {
        if (sign != 0 && s != sign) continue;
        const Eigen::Matrix<double, K, 1> n = s * ny;
        const Eigen::Matrix<double, 1, 25> vals = n.transpose() * RQ;
        if (vals.maxCoeff() - vals[G.first] <= tol_q) out.push_back(C * n);
      }
    }
  }
}

template <int D>
void enumerate_pairs(const Eigen::Matrix<double, D, 25>& zq, int target, int min_a, bool apex_only, double tol_q,
                     std::vector<VecD<D>>& out) {
  const CanonicalFaces<D>& faces = canonical_faces<D>(apex_only);
  for (int a = min_a; a <= target; ++a) {
    switch (D - a) {
      case 1: pairs_with_complement<D, 1>(faces, zq, a, target, tol_q, out); break;
      case 2: pairs_with_complement<D, 2>(faces, zq, a, target, tol_q, out); break;
      case 3: pairs_with_complement<D, 3>(faces, zq, a, target, tol_q, out); break;
      case 4: pairs_with_complement<D, 4>(faces, zq, a, target, tol_q, out); break;
      default: break;
    }
  }
}

}  // namespace

std::vector<Vec6> minkowski_facet_normals(const GraspGeometry& g) {
  // Side p: faces of A_p against faces of A_q, in A_p's canonical coordinates.
  std::vector<Vec6> out;
  out.reserve(8192);
  thread_local std::vector<VecD<6>> local;  // reused: avoids page faults on every grasp
  const Eigen::Matrix<double, 6, 25>& z0 = canonical_faces<6>(false).vertices;
  for (int p = 0; p < 2; ++p) {
    const Mat6& tp = g.contact_map[static_cast<std::size_t>(p)];
    const Mat6& tq = g.contact_map[static_cast<std::size_t>(1 - p)];
    const Eigen::PartialPivLU<Mat6> lu(tp);
    const Eigen::Matrix<double, 6, 25> zq = lu.solve(tq * z0);
    const double tol_q = 1e-9 * std::max(1.0, zq.cwiseAbs().maxCoeff());
    local.clear();
    enumerate_pairs<6>(zq, 5, 3, false, tol_q, local);
    const Mat6 back = tp.inverse().transpose();  // canonical normal c -> T_P^{-T} c
    for (const VecD<6>& c : local) out.push_back(back * c);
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
    const Eigen::Matrix<double, 7, 25> zq = lu.solve(tq * z0);
    const double tol_q = 1e-9 * std::max(1.0, zq.cwiseAbs().maxCoeff());
    local.clear();
    enumerate_pairs<7>(zq, 6, p == 0 ? 3 : 4, true, tol_q, local);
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
