// Grasp model: contact frames, inscribed polytopes, wrench map, task box (spec §2-§4).
#include "internal.hpp"

#include <pilegrasp/quality/quality.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace pilegrasp::quality {
namespace {

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& r) {
  Eigen::Matrix3d m;
  m << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return m;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }


std::string vec_field(const char* name, std::size_t i, const char* what) {
  std::ostringstream os;
  os << "contacts[" << i << "]." << name << ": " << what;
  return os.str();
}

}  // namespace

namespace detail {
// Canonical base vertices (1, +-e_a, +-e_b): column d * 6 + e, d over (+t, -t, +b, -b), e over
// (+u, -u, +t, -t, +b, -b).
const Eigen::Matrix<double, 6, 24>& canonical_base() {
  static const Eigen::Matrix<double, 6, 24> z = [] {
    Eigen::Matrix<double, 6, 24> m = Eigen::Matrix<double, 6, 24>::Zero();
    for (int d = 0; d < 4; ++d)
      for (int e = 0; e < 6; ++e) {
        m(0, d * 6 + e) = 1.0;
        m(1 + d / 2, d * 6 + e) = (d % 2 == 0) ? 1.0 : -1.0;
        m(3 + e / 2, d * 6 + e) = (e % 2 == 0) ? 1.0 : -1.0;
      }
    return m;
  }();
  return z;
}
}  // namespace detail

double GraspGeometry::support_contact_set(const Vec6& w) const {
  // W_i = T_i * {(1, +-e_a, +-e_b) : a in {t, b}, b in {u, t, b}} (canonical base vertices), so
  // max_omega w.omega = c_0 + max(|c_1|, |c_2|) + max(|c_3|, |c_4|, |c_5|) with c = T_i^T w:
  // the same maximum as over the 24 columns, in 36 multiplications.
  double h = 0.0;
  for (const Mat6& t : contact_map) {
    const Vec6 c = t.transpose() * w;
    const double m = c[0] + std::max(std::abs(c[1]), std::abs(c[2])) +
                     std::max({std::abs(c[3]), std::abs(c[4]), std::abs(c[5])});
    if (m > 0) h += m;
  }
  return fbar * h;
}

double GraspGeometry::support_box(const Vec6& w) const {
  return w.dot(box_center) + (box_axes.transpose() * w).cwiseAbs().dot(box_half);
}

Mat6X GraspGeometry::candidate_points() const {
  // Per-finger vertex sets with duplicates removed (mu = 0 collapses vertices exactly).
  std::vector<std::vector<Vec6>> per_finger;
  for (const Mat6X& wi : mapped_base) {
    std::vector<Vec6> pts{Vec6::Zero()};
    for (Eigen::Index k = 0; k < wi.cols(); ++k) {
      Vec6 p = fbar * wi.col(k);
      bool dup = false;
      for (const Vec6& q : pts) dup = dup || (p - q).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + fbar);
      if (!dup) pts.push_back(p);
    }
    per_finger.push_back(std::move(pts));
  }
  std::vector<Vec6> sums{Vec6::Zero()};
  for (const auto& pts : per_finger) {
    std::vector<Vec6> next;
    next.reserve(sums.size() * pts.size());
    for (const Vec6& s : sums)
      for (const Vec6& p : pts) next.push_back(s + p);
    sums = std::move(next);
  }
  // Remove coincident sums (symmetric grasps) with a rounded lexicographic key.
  const double scale = 1e-9 * (1.0 + fbar);
  std::vector<std::pair<std::array<long long, 6>, std::size_t>> keys;
  keys.reserve(sums.size());
  for (std::size_t i = 0; i < sums.size(); ++i) {
    std::array<long long, 6> k{};
    for (int d = 0; d < 6; ++d) k[static_cast<std::size_t>(d)] = std::llround(sums[i][d] / scale);
    keys.emplace_back(k, i);
  }
  std::sort(keys.begin(), keys.end());
  Mat6X out(6, static_cast<Eigen::Index>(sums.size()));
  Eigen::Index n = 0;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0 && keys[i].first == keys[i - 1].first) continue;
    out.col(n++) = sums[keys[i].second];
  }
  out.conservativeResize(6, n);
  return out;
}

GraspGeometry build_geometry(const GraspWrenchInput& grasp, const ContactModel& model, const WrenchBox& box) {
  if (grasp.contacts.size() < 2) throw InputError("contacts: at least two contacts are required");
  if (!finite(grasp.centroid)) throw InputError("centroid: not finite");
  if (!std::isfinite(grasp.mass_kg) || grasp.mass_kg < 0) throw InputError("mass: must be finite and >= 0");
  if (!(model.max_grip_force >= 0) || !std::isfinite(model.max_grip_force))
    throw InputError("max_grip_force: must be finite and >= 0");
  if (!(model.friction_coefficient >= 0) || !(model.moment_friction_coefficient >= 0))
    throw InputError("friction coefficients must be >= 0");
  if (!box.center.allFinite() || !box.half_widths.allFinite() || (box.half_widths.array() < 0).any())
    throw InputError("wrench box: centre and half-widths must be finite, half-widths >= 0");
  const Eigen::Vector3d vertical = model.vertical.normalized();

  GraspGeometry g;
  g.contact_map.reserve(grasp.contacts.size());
  g.mapped_base.reserve(grasp.contacts.size());
  g.fingers = static_cast<int>(grasp.contacts.size());
  g.fbar = model.max_grip_force;
  g.mu_f = model.friction_coefficient;
  g.mu_n = model.moment_friction_coefficient;

  double sum_r2 = 0.0;
  for (std::size_t i = 0; i < grasp.contacts.size(); ++i) {
    const Contact& c = grasp.contacts[i];
    if (!finite(c.position)) throw InputError(vec_field("position", i, "not finite"));
    if (!finite(c.normal)) throw InputError(vec_field("normal", i, "not finite"));
    if (c.normal.norm() < 1e-9) throw InputError(vec_field("normal", i, "zero length, cannot be normalised"));
    sum_r2 += (c.position - grasp.centroid).squaredNorm();
  }
  g.rho = std::sqrt(sum_r2);
  if (!(g.rho > 1e-12)) throw InputError("contacts: all contacts are at the centroid (r_rms = 0)");

  for (const Contact& c : grasp.contacts) {
    const Eigen::Vector3d u = c.normal.normalized();
    const Eigen::Vector3d r = c.position - grasp.centroid;
    Eigen::Vector3d t = vertical.cross(u);
    if (t.norm() < 1e-9) t = Eigen::Vector3d::UnitX().cross(u);  // u parallel to vertical
    if (t.norm() < 1e-9) t = Eigen::Vector3d::UnitY().cross(u);
    t.normalize();
    const Eigen::Vector3d b = u.cross(t);
    // Canonical coordinates z = (lambda, a_t, a_b, m_u, m_t, m_b) -> contact wrench (f, n).
    Mat6 contact = Mat6::Zero();
    contact.block<3, 1>(0, 0) = -u;
    contact.block<3, 1>(0, 1) = g.mu_f * t;
    contact.block<3, 1>(0, 2) = g.mu_f * b;
    contact.block<3, 1>(3, 3) = g.mu_n * u;
    contact.block<3, 1>(3, 4) = g.mu_n * t;
    contact.block<3, 1>(3, 5) = g.mu_n * b;
    // L_i: contact wrench -> balanced external wrench, homogenised (spec §4.1).
    Mat6 map = Mat6::Zero();
    map.block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
    map.block<3, 3>(3, 0) = -cross_matrix(r) / g.rho;
    map.block<3, 3>(3, 3) = -Eigen::Matrix3d::Identity() / g.rho;
    const Mat6 T = map * contact;
    g.contact_map.push_back(T);
    g.mapped_base.emplace_back(T * detail::canonical_base());
  }

  // Box axes (spec §2, E_frame).
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (box.frame == BoxFrame::Grasp) {
    const Eigen::Vector3d d = grasp.contacts.back().position - grasp.contacts.front().position;
    Eigen::Vector3d x = d - d.dot(vertical) * vertical;
    if (x.norm() < 1e-12) x = Eigen::Vector3d::UnitX() - vertical.x() * vertical;
    if (x.norm() < 1e-12) x = Eigen::Vector3d::UnitY() - vertical.y() * vertical;
    x.normalize();
    R.col(0) = x;
    R.col(1) = vertical.cross(x);
    R.col(2) = vertical;
  }
  Vec6 c = box.center;
  if (box.center_is_weight) {
    c.setZero();
    c.head<3>() = -grasp.mass_kg * box.gravity * vertical;
  } else if (box.frame == BoxFrame::Grasp) {
    c.head<3>() = R * box.center.head<3>();
    c.tail<3>() = R * box.center.tail<3>();
  }
  g.box_center = c;
  g.box_center.tail<3>() /= g.rho;
  g.box_axes.setZero();
  g.box_axes.block<3, 3>(0, 0) = R;
  g.box_axes.block<3, 3>(3, 3) = R;
  g.box_half = box.half_widths;
  g.box_half.tail<3>() /= g.rho;
  std::vector<int> active;
  for (int k = 0; k < 6; ++k)
    if (g.box_half[k] > 0) active.push_back(k);
  // Vertices in Gray-code order (one signed column flips per step), same set as all sign patterns.
  const int nv = 1 << active.size();
  g.box_vertices.reserve(static_cast<std::size_t>(nv));
  std::array<Vec6, 6> cols;
  Vec6 v = g.box_center;
  for (std::size_t j = 0; j < active.size(); ++j) {
    cols[j] = g.box_axes.col(active[j]) * g.box_half[active[j]];
    v -= cols[j];
  }
  g.box_vertices.push_back(v);
  for (int step = 1; step < nv; ++step) {
    const int bit = __builtin_ctz(static_cast<unsigned>(step));
    const int gray = step ^ (step >> 1);
    if ((gray >> bit) & 1) v += 2.0 * cols[static_cast<std::size_t>(bit)];
    else v -= 2.0 * cols[static_cast<std::size_t>(bit)];
    g.box_vertices.push_back(v);
  }
  g.load.setZero();
  g.load.head<3>() = -grasp.mass_kg * box.gravity * vertical;
  return g;
}

std::vector<Vec6> detail::finger_facet_probes(const GraspGeometry& g) {
  std::vector<Vec6> probes;
  probes.reserve(13 * g.contact_map.size());
  for (const Mat6& T : g.contact_map) {
    const Mat6 inv_t = T.inverse().transpose();
    if (!inv_t.allFinite()) continue;
    probes.push_back(inv_t.col(0));  // cap lambda <= fbar
    for (int st = -1; st <= 1; st += 2)
      for (int sb = -1; sb <= 1; sb += 2) {
        Vec6 a = Vec6::Zero();
        a << -1, st, sb, 0, 0, 0;
        probes.push_back(inv_t * a);
      }
    for (int su = -1; su <= 1; su += 2)
      for (int st = -1; st <= 1; st += 2)
        for (int sb = -1; sb <= 1; sb += 2) {
          Vec6 a = Vec6::Zero();
          a << -1, 0, 0, su, st, sb;
          probes.push_back(inv_t * a);
        }
  }
  return probes;
}

double robustness_upper_bound(const GraspGeometry& g, const std::vector<Vec6>& directions) {
  double best = kInf;
  auto consider = [&](const Vec6& n) {
    const double len = n.norm();
    if (!(len > 0)) return;
    const Vec6 u = n / len;
    best = std::min(best, g.support_contact_set(u) - g.support_box(u));
  };
  for (const Vec6& n : directions) consider(n);
  // The finger facets' normals through the apex and at the cap are cheap, always-valid probes.
  for (const Vec6& n : detail::finger_facet_probes(g)) consider(n);
  return best;
}

double scaling_upper_bound(const GraspGeometry& g, const std::vector<Vec6>& directions) {
  double best = kInf;
  for (const Vec6& n : directions) {
    const double he = g.support_box(n);
    if (he > 0) best = std::min(best, g.support_contact_set(n) / he);
  }
  return std::max(best, 0.0);
}

}  // namespace pilegrasp::quality
