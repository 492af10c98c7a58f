// Ray-cast RGB-D renderer over the MuJoCo scene: per-geom screen rectangles and a z-buffer
// (notes §4, "rect-major"), own ray-primitive/triangle tests so hits carry a normal and a
// local point (mj_ray gives neither in 2.2.2), flat colour patterns and Lambert shading.
#include <pilegrasp/sim/sim_cell.hpp>

#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace pilegrasp::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Hit {
  double t = kInf;
  Vec3 normal;  // local frame
};

bool solve_quadratic(double a, double b, double c, double& t0, double& t1) {
  const double disc = b * b - 4 * a * c;
  if (disc < 0 || a == 0) return false;
  const double s = std::sqrt(disc);
  t0 = (-b - s) / (2 * a);
  t1 = (-b + s) / (2 * a);
  return true;
}

void hit_sphere(const Vec3& p, const Vec3& d, const Vec3& centre, double r, Hit& best) {
  const Vec3 o = p - centre;
  double t0, t1;
  if (!solve_quadratic(d.dot(d), 2 * o.dot(d), o.dot(o) - r * r, t0, t1)) return;
  const double t = t0 > 1e-9 ? t0 : t1;
  if (t > 1e-9 && t < best.t) {
    best.t = t;
    best.normal = (o + t * d) / r;
  }
}

void hit_ellipsoid(const Vec3& p, const Vec3& d, const Vec3& s, Hit& best) {
  const Vec3 ps = p.cwiseQuotient(s), ds = d.cwiseQuotient(s);
  double t0, t1;
  if (!solve_quadratic(ds.dot(ds), 2 * ps.dot(ds), ps.dot(ps) - 1, t0, t1)) return;
  const double t = t0 > 1e-9 ? t0 : t1;
  if (t > 1e-9 && t < best.t) {
    best.t = t;
    best.normal = (p + t * d).cwiseQuotient(s.cwiseProduct(s)).normalized();
  }
}

void hit_box(const Vec3& p, const Vec3& d, const Vec3& h, Hit& best) {
  double tmin = -kInf, tmax = kInf;
  int axis = -1;
  double sign = 1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(p[k]) > h[k]) return;
      continue;
    }
    double ta = (-h[k] - p[k]) / d[k], tb = (h[k] - p[k]) / d[k];
    double s = -1;
    if (ta > tb) {
      std::swap(ta, tb);
      s = 1;
    }
    if (ta > tmin) {
      tmin = ta;
      axis = k;
      sign = s;
    }
    tmax = std::min(tmax, tb);
    if (tmin > tmax) return;
  }
  if (axis < 0 || tmin <= 1e-9 || tmin >= best.t) return;
  best.t = tmin;
  best.normal = Vec3::Zero();
  best.normal[axis] = sign;
}

void hit_cylinder_side(const Vec3& p, const Vec3& d, double r, double h, Hit& best) {
  double t0, t1;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < 1e-15 || !solve_quadratic(a, 2 * (p.x() * d.x() + p.y() * d.y()), p.x() * p.x() + p.y() * p.y() - r * r, t0, t1)) return;
  for (double t : {t0, t1}) {
    if (t <= 1e-9 || t >= best.t) continue;
    const Vec3 q = p + t * d;
    if (std::abs(q.z()) > h) continue;
    best.t = t;
    best.normal = Vec3(q.x() / r, q.y() / r, 0);
    return;
  }
}

void hit_cylinder(const Vec3& p, const Vec3& d, double r, double h, Hit& best) {
  hit_cylinder_side(p, d, r, h, best);
  if (std::abs(d.z()) < 1e-15) return;
  for (double zc : {-h, h}) {
    const double t = (zc - p.z()) / d.z();
    if (t <= 1e-9 || t >= best.t) continue;
    const Vec3 q = p + t * d;
    if (q.x() * q.x() + q.y() * q.y() > r * r) continue;
    best.t = t;
    best.normal = Vec3(0, 0, zc > 0 ? 1 : -1);
  }
}

void hit_capsule(const Vec3& p, const Vec3& d, double r, double h, Hit& best) {
  hit_cylinder_side(p, d, r, h, best);
  hit_sphere(p, d, Vec3(0, 0, h), r, best);
  hit_sphere(p, d, Vec3(0, 0, -h), r, best);
}

void hit_mesh(const mjModel* m, int mesh, const Vec3& p, const Vec3& d, Hit& best) {
  const int vadr = m->mesh_vertadr[mesh], fadr = m->mesh_faceadr[mesh], nf = m->mesh_facenum[mesh];
  const float* vert = m->mesh_vert + 3 * vadr;
  for (int f = 0; f < nf; ++f) {
    const int* face = m->mesh_face + 3 * (fadr + f);
    const Vec3 a(vert[3 * face[0]], vert[3 * face[0] + 1], vert[3 * face[0] + 2]);
    const Vec3 b(vert[3 * face[1]], vert[3 * face[1] + 1], vert[3 * face[1] + 2]);
    const Vec3 c(vert[3 * face[2]], vert[3 * face[2] + 1], vert[3 * face[2] + 2]);
    // Moller-Trumbore
    const Vec3 e1 = b - a, e2 = c - a;
    const Vec3 pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-18) continue;
    const double inv = 1.0 / det;
    const Vec3 tv = p - a;
    const double u = tv.dot(pv) * inv;
    if (u < 0 || u > 1) continue;
    const Vec3 qv = tv.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(qv) * inv;
    if (t <= 1e-9 || t >= best.t) continue;
    best.t = t;
    best.normal = e1.cross(e2).normalized();
  }
}

Vec3 pattern_colour(const GeomLook& look, const Vec3& p) {
  auto band = [&](double x) { return static_cast<long>(std::floor(x / look.period)) & 1L; };
  switch (look.pattern) {
    case ColourPattern::Solid: return look.colour;
    case ColourPattern::StripesX: return band(p.x()) ? look.colour2 : look.colour;
    case ColourPattern::StripesY: return band(p.y()) ? look.colour2 : look.colour;
    case ColourPattern::StripesZ: return band(p.z()) ? look.colour2 : look.colour;
    case ColourPattern::Checker: return (band(p.x()) ^ band(p.y()) ^ band(p.z())) ? look.colour2 : look.colour;
    case ColourPattern::HalfZ: return p.z() > 0 ? look.colour2 : look.colour;
  }
  return look.colour;
}

}  // namespace

void SimCell::render(const RenderSettings& rs, RenderBuffers& out) const {
  const SimWorld& w = *world_;
  const mjModel* m = w.m;
  const mjData* d = w.d;
  const int width = rs.intrinsics.width, height = rs.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const double fx = rs.intrinsics.fx, fy = rs.intrinsics.fy, cx = rs.intrinsics.cx, cy = rs.intrinsics.cy;
  const Mat3 R = rs.camera_to_table.linear();
  const Vec3 origin = rs.camera_to_table.translation();

  std::vector<double> tbuf(n, kInf);
  std::vector<int> gbuf(n, -1);
  std::vector<Eigen::Vector3f> nbuf(n, Eigen::Vector3f::Zero());
  std::vector<Eigen::Vector3f> pbuf(n, Eigen::Vector3f::Zero());
  auto ray_cam = [&](int u, int v) { return Vec3((u - cx) / fx, (v - cy) / fy, 1.0).normalized(); };

  // Table plane z = 0 (analytic), the far background.
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Vec3 dir = R * ray_cam(u, v);
      if (dir.z() < 0) tbuf[static_cast<std::size_t>(v) * width + u] = -origin.z() / dir.z();
    }

  std::vector<int> geoms;
  for (int g = 0; g < m->ngeom; ++g) {
    const GeomLook& look = w.look[static_cast<std::size_t>(g)];
    if (!look.drawn || m->geom_rgba[4 * g + 3] == 0.0f) continue;
    if (look.object_id >= 0 && w.in_bin[static_cast<std::size_t>(look.object_id)]) continue;
    if (look.object_id == -2 && !rs.draw_gripper) continue;
    geoms.push_back(g);
  }

  auto draw_rows = [&](int row_begin, int row_end) {
    for (int g : geoms) {
      const GeomLook& look = w.look[static_cast<std::size_t>(g)];
      const Vec3 xpos(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
      Mat3 xmat;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) xmat(r, c) = d->geom_xmat[9 * g + 3 * r + c];
      // Screen rectangle of the geom's local bounding box.
      int u0 = 0, u1 = width - 1, v0 = row_begin, v1 = row_end - 1;
      bool behind = false;
      double umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 local((corner & 1) ? look.local_max.x() : look.local_min.x(), (corner & 2) ? look.local_max.y() : look.local_min.y(),
                         (corner & 4) ? look.local_max.z() : look.local_min.z());
        const Vec3 pc = R.transpose() * (xpos + xmat * local - origin);
        if (pc.z() < 1e-3) {
          behind = true;
          break;
        }
        umin = std::min(umin, fx * pc.x() / pc.z() + cx);
        umax = std::max(umax, fx * pc.x() / pc.z() + cx);
        vmin = std::min(vmin, fy * pc.y() / pc.z() + cy);
        vmax = std::max(vmax, fy * pc.y() / pc.z() + cy);
      }
      if (!behind) {
        if (umax < 0 || vmax < row_begin || umin > width - 1 || vmin > row_end - 1) continue;
        u0 = std::max(0, static_cast<int>(std::floor(umin)));
        u1 = std::min(width - 1, static_cast<int>(std::ceil(umax)));
        v0 = std::max(row_begin, static_cast<int>(std::floor(vmin)));
        v1 = std::min(row_end - 1, static_cast<int>(std::ceil(vmax)));
      }
      const Vec3 p_local = xmat.transpose() * (origin - xpos);
      const Mat3 to_local = xmat.transpose() * R;
      const mjtNum* size = m->geom_size + 3 * g;
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * width + u;
          const Vec3 dl = to_local * ray_cam(u, v);
          Hit hit;
          hit.t = tbuf[i];
          switch (m->geom_type[g]) {
            case mjGEOM_SPHERE: hit_sphere(p_local, dl, Vec3::Zero(), size[0], hit); break;
            case mjGEOM_ELLIPSOID: hit_ellipsoid(p_local, dl, Vec3(size[0], size[1], size[2]), hit); break;
            case mjGEOM_BOX: hit_box(p_local, dl, Vec3(size[0], size[1], size[2]), hit); break;
            case mjGEOM_CYLINDER: hit_cylinder(p_local, dl, size[0], size[1], hit); break;
            case mjGEOM_CAPSULE: hit_capsule(p_local, dl, size[0], size[1], hit); break;
            case mjGEOM_MESH: hit_mesh(m, m->geom_dataid[g], p_local, dl, hit); break;
            default: break;
          }
          if (hit.t < tbuf[i]) {
            tbuf[i] = hit.t;
            gbuf[i] = g;
            nbuf[i] = hit.normal.cast<float>();
            pbuf[i] = (p_local + hit.t * dl).cast<float>();
          }
        }
    }
  };
  const int threads = std::clamp(rs.threads, 1, 8);
  if (threads == 1) {
    draw_rows(0, height);
  } else {
    std::vector<std::thread> pool;
    for (int k = 0; k < threads; ++k) pool.emplace_back(draw_rows, height * k / threads, height * (k + 1) / threads);
    for (auto& t : pool) t.join();
  }

  out.depth.assign(n, std::numeric_limits<float>::quiet_NaN());
  out.rgb.assign(3 * n, 0);
  out.cos_incidence.assign(n, 0.0f);
  out.object_id.assign(n, -1);
  const Vec3 light = rs.light_direction.normalized();
  const GeomLook table_look = [&] {
    GeomLook t;
    t.colour = t.colour2 = settings_.table_colour;
    return t;
  }();
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      if (!std::isfinite(tbuf[i])) continue;
      const Vec3 rc = ray_cam(u, v);
      const Vec3 dir = R * rc;
      Vec3 normal = Vec3::UnitZ();
      Vec3 albedo = table_look.colour;
      const int g = gbuf[i];
      if (g >= 0) {
        Mat3 xmat;
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) xmat(r, c) = d->geom_xmat[9 * g + 3 * r + c];
        normal = xmat * nbuf[i].cast<double>();
        const GeomLook& look = w.look[static_cast<std::size_t>(g)];
        albedo = pattern_colour(look, pbuf[i].cast<double>());
        out.object_id[i] = look.object_id;
      }
      if (normal.dot(dir) > 0) normal = -normal;
      const double cos_view = std::abs(normal.dot(dir));
      const double shade = 0.35 + 0.65 * std::max(0.0, normal.dot(light));
      for (int k = 0; k < 3; ++k)
        out.rgb[3 * i + k] = static_cast<std::uint8_t>(std::clamp(albedo[k] * shade * 255.0, 0.0, 255.0));
      out.depth[i] = static_cast<float>(tbuf[i] * rc.z());
      out.cos_incidence[i] = static_cast<float>(cos_view);
    }
}

}  // namespace pilegrasp::sim
