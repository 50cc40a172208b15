// Orthographic view cameras (formulas of camera.h) and their YAML file form.
#include "hairgraph/camera.h"

#include "hairgraph/fs.h"
#include "yaml_util.h"

#include <Eigen/Geometry>
#include <cmath>

namespace hairgraph {

namespace {

constexpr double kDeg = M_PI / 180.0;

// Camera basis (right, up, toward): the azimuth frame of camera.h, then elevation tilts the
// camera up about its right axis (it looks down at the subject: toward gains +Y), then roll
// turns right/up about the viewing axis (counter-clockwise seen from the camera).
void basis(const Camera& c, Eigen::Vector3d& r, Eigen::Vector3d& u, Eigen::Vector3d& f) {
  const double a = c.azimuth_deg * kDeg, e = c.elevation_deg * kDeg, q = c.roll_deg * kDeg;
  const Eigen::Vector3d r0(std::cos(a), 0, -std::sin(a)), u0(0, 1, 0),
      f0(std::sin(a), 0, std::cos(a));
  const Eigen::Vector3d u1 = std::cos(e) * u0 - std::sin(e) * f0;
  f = std::cos(e) * f0 + std::sin(e) * u0;
  r = std::cos(q) * r0 + std::sin(q) * u1;
  u = -std::sin(q) * r0 + std::cos(q) * u1;
}

}  // namespace

Eigen::Vector3d Camera::right() const {
  Eigen::Vector3d r, u, f;
  basis(*this, r, u, f);
  return r;
}
Eigen::Vector3d Camera::up() const {
  Eigen::Vector3d r, u, f;
  basis(*this, r, u, f);
  return u;
}
Eigen::Vector3d Camera::towardCamera() const {
  Eigen::Vector3d r, u, f;
  basis(*this, r, u, f);
  return f;
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& p) const {
  Eigen::Vector3d r, u, f;
  basis(*this, r, u, f);
  return {cx + scale * p.dot(r), cy - scale * p.dot(u)};
}

Eigen::Vector3d Camera::liftDirection(const Eigen::Vector2d& d) const {
  Eigen::Vector3d r, u, f;
  basis(*this, r, u, f);
  // Rows grow downward, world up is +up.
  const Eigen::Vector3d w = d.x() * r - d.y() * u;
  const double n = w.norm();
  return n > 0 ? Eigen::Vector3d(w / n) : Eigen::Vector3d::Zero();
}

Camera Camera::nominal(const std::string& view, double azimuth_deg, int width, int height) {
  Camera c;
  c.view = view;
  c.azimuth_deg = azimuth_deg;
  c.scale = 1.0;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  c.width = width;
  c.height = height;
  return c;
}

const Camera& CameraSet::find(const std::string& view) const {
  for (const auto& c : cameras)
    if (c.view == view) return c;
  throw Error("no camera for view '" + view + "'");
}

CameraSet readCameras(const std::string& path) {
  using namespace detail;
  const YAML::Node root = loadYaml(path);
  checkVersion(root, path);
  const YAML::Node list = root["cameras"];
  if (!list || !list.IsSequence()) throw Error(path + ": field 'cameras' is missing or not a list");
  CameraSet set;
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node n = list[i];
    const std::string f = "cameras[" + std::to_string(i) + "].";
    if (!n.IsMap()) throw Error(path + ": " + f.substr(0, f.size() - 1) + " is not a mapping");
    Camera c;
    c.view = getString(n["view"], path, f + "view");
    c.azimuth_deg = getNumber(n["azimuth_deg"], path, f + "azimuth_deg");
    c.elevation_deg = getNumberOr(n, "elevation_deg", 0.0, path, f + "elevation_deg");
    c.roll_deg = getNumberOr(n, "roll_deg", 0.0, path, f + "roll_deg");
    c.scale = getNumberOr(n, "scale", 1.0, path, f + "scale");
    if (c.scale <= 0) throw Error(path + ": field '" + f + "scale' must be positive");
    c.cx = getNumber(n["cx"], path, f + "cx");
    c.cy = getNumber(n["cy"], path, f + "cy");
    c.width = n["width"] ? getInt(n["width"], path, f + "width") : 0;
    c.height = n["height"] ? getInt(n["height"], path, f + "height") : 0;
    if (c.width < 0 || c.height < 0)
      throw Error(path + ": field '" + f + "width/height' is negative");
    for (const auto& o : set.cameras)
      if (o.view == c.view) throw Error(path + ": view '" + c.view + "' appears twice");
    set.cameras.push_back(c);
  }
  return set;
}

void writeCameras(const std::string& path, const CameraSet& cams) {
  YAML::Emitter e;
  detail::setupEmitter(e);
  e << YAML::BeginMap << YAML::Key << "version" << YAML::Value << 1;
  e << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : cams.cameras) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "view" << YAML::Value << YAML::DoubleQuoted << c.view;
    e << YAML::Key << "azimuth_deg" << YAML::Value << c.azimuth_deg;
    e << YAML::Key << "elevation_deg" << YAML::Value << c.elevation_deg;
    e << YAML::Key << "roll_deg" << YAML::Value << c.roll_deg;
    e << YAML::Key << "scale" << YAML::Value << c.scale;
    e << YAML::Key << "cx" << YAML::Value << c.cx;
    e << YAML::Key << "cy" << YAML::Value << c.cy;
    e << YAML::Key << "width" << YAML::Value << c.width;
    e << YAML::Key << "height" << YAML::Value << c.height;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  writeFileAtomic(path, std::string(e.c_str()) + "\n");
}

}  // namespace hairgraph
