// comb: straight strands hanging from the roots (the baseline of issue 7's quality table).
#include "comb.h"

#include <algorithm>
#include <cmath>

#include "hairgraph/node.h"

namespace hairgraph {
namespace {
bool insideHull(const GridFrame& f, const std::vector<float>& hull, const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = f.toVoxel(p);
  const int i = int(std::lround(v.x())), j = int(std::lround(v.y())), k = int(std::lround(v.z()));
  return f.inside(i, j, k) && hull[f.index(i, j, k)] > 0.5f;
}
}  // namespace

Strands combStrands(const std::vector<Eigen::Vector3d>& roots,
                    const std::vector<Eigen::Vector3d>& normals, const CombParams& p,
                    const GridSet* hull, CombStats* stats) {
  if (roots.size() != normals.size()) throw Error("comb: roots and normals differ in count");
  if (!(p.step > 0) || !(p.length >= 0) || !(p.lift >= 0))
    throw Error("comb: step must be > 0, length and lift >= 0");
  const std::vector<float>* h = hull ? &hull->scalar("hull") : nullptr;
  const int falls = int(std::floor(p.length / p.step + 1e-9));
  Strands out;
  CombStats st;
  std::vector<Eigen::Vector3f> pts;
  for (size_t r = 0; r < roots.size(); ++r) {
    pts.clear();
    const Eigen::Vector3d n =
        normals[r].norm() > 0 ? normals[r].normalized() : Eigen::Vector3d(0, 1, 0);
    const Eigen::Vector3d top = roots[r] + p.lift * n;
    pts.push_back(roots[r].cast<float>());
    pts.push_back(top.cast<float>());
    for (int k = 1; k <= falls; ++k) {
      const Eigen::Vector3d q = top - Eigen::Vector3d(0, k * p.step, 0);
      if (h && !insideHull(hull->frame, *h, q)) {
        ++st.left_hull;
        break;
      }
      pts.push_back(q.cast<float>());
    }
    out.add(pts);
    st.points += pts.size();
  }
  st.strands = out.count();
  if (stats) *stats = st;
  return out;
}

}  // namespace hairgraph
