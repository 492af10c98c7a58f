#pragma once
// Inputs of the spec's golden cases G01-G17 (../shared/notes/quality-indices.md §12),
// reconstructed from the closed forms (the spec's golden.json is not shipped):
//   symmetric pinch: P = (-+0.02, 0, 0), outward normals (-+1, 0, 0), C = 0, so
//   rho = 0.02*sqrt(2) and kappa = mu_n / rho = 0.3*sqrt(2) as in the G02 derivation;
//   "grasp line 30 mm off C": P = (-+0.02, 0.03, 0) (rho^2 = 0.0026, G06's 0.0035 = 0.0009 + rho^2);
//   "normals tilted theta": u = (-+cos theta, sin theta, 0), i.e. tilted the same side in the
//   top view, which gives N*_LP = m g / (mu_f - tan theta) (G10);
//   "centroid beyond a contact": C = (0.03, 0, 0), giving N* = m g (a + c) / (a mu_f + mu_n)
//   = 10.21875 N with a = 0.02, c = 0.03 (G16).
// G18 (a generic grasp) cannot be reconstructed: its inputs are only in golden.json.
#include <pilegrasp/quality/quality.hpp>

#include <cmath>
#include <string>

namespace golden {

using pilegrasp::Contact;
using pilegrasp::GraspWrenchInput;
namespace q = pilegrasp::quality;

struct Case {
  std::string id;
  GraspWrenchInput grasp;
  q::ContactModel model;
  q::WrenchBox box;
};

inline GraspWrenchInput pinch(Eigen::Vector3d p1, Eigen::Vector3d u1, Eigen::Vector3d p2, Eigen::Vector3d u2,
                              Eigen::Vector3d c = Eigen::Vector3d::Zero(), double mass = 0.5) {
  GraspWrenchInput g;
  g.contacts = {Contact{p1, u1}, Contact{p2, u2}};
  g.centroid = c;
  g.mass_kg = mass;
  return g;
}

inline GraspWrenchInput symmetric_pinch() { return pinch({-0.02, 0, 0}, {-1, 0, 0}, {0.02, 0, 0}, {1, 0, 0}); }
inline GraspWrenchInput offset_pinch() { return pinch({-0.02, 0.03, 0}, {-1, 0, 0}, {0.02, 0.03, 0}, {1, 0, 0}); }
inline GraspWrenchInput tilted_pinch(double deg) {
  const double t = deg * M_PI / 180.0;
  return pinch({-0.02, 0, 0}, {-std::cos(t), std::sin(t), 0}, {0.02, 0, 0}, {std::cos(t), std::sin(t), 0});
}
inline GraspWrenchInput rotated(GraspWrenchInput g, double deg) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& c : g.contacts) {
    c.position = r * c.position;
    c.normal = r * c.normal;
  }
  g.centroid = r * g.centroid;
  return g;
}
inline GraspWrenchInput swapped(GraspWrenchInput g) {
  std::swap(g.contacts[0], g.contacts[1]);
  return g;
}

inline q::WrenchBox weight_box() {
  q::WrenchBox b;
  b.center_is_weight = true;
  return b;
}

inline Case make(const std::string& id) {
  Case c;
  c.id = id;
  c.grasp = symmetric_pinch();
  if (id == "G01") c.model.moment_friction_coefficient = 0.0;
  if (id == "G03") c.model.max_grip_force = 400.0;
  if (id == "G04") c.box = weight_box();
  if (id == "G05" || id == "G06" || id == "G07" || id == "G08") c.grasp = offset_pinch();
  if (id == "G06" || id == "G08") c.model.moment_friction_coefficient = 0.0;
  if (id == "G07" || id == "G08") c.box = weight_box();
  if (id == "G09") c.grasp = tilted_pinch(40);
  if (id == "G10") c.grasp = tilted_pinch(20);
  if (id == "G11") c.model.friction_coefficient = 0.0;
  if (id == "G12") c.model.moment_friction_coefficient = 0.12;
  if (id == "G13" || id == "G14") c.grasp = rotated(offset_pinch(), 30);
  if (id == "G14") c.box.frame = q::BoxFrame::Grasp;
  if (id == "G15") c.grasp = swapped(tilted_pinch(20));
  if (id == "G16") c.grasp = pinch({-0.02, 0, 0}, {-1, 0, 0}, {0.02, 0, 0}, {1, 0, 0}, {0.03, 0, 0});
  if (id == "G17") c.box.half_widths.setZero();
  return c;
}

}  // namespace golden
