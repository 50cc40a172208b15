// U-shape trimming, paper 3.3.2, with the paper's 1-based indices mapped to 0-based ones.
#include "trim.h"

#include <algorithm>

namespace hairgraph {

size_t uShapeKeep(const Eigen::Vector3f* p, size_t n, double mu) {
  if (n < 3) return n;
  // 0-based: i0 = i - 1 is the first point lower than its predecessor.
  size_t i0 = 1;
  while (i0 < n && !(p[i0].y() - p[i0 - 1].y() < 0)) ++i0;
  if (i0 >= n) return n;  // never goes down: no U
  size_t rising = 0;
  for (size_t k = i0 + 1; k < n; ++k)
    if (p[k].y() - p[k - 1].y() > 0) ++rising;
  // n - i - 1 with the paper's 1-based i = i0 + 1.
  const double limit = mu * (double(n) - double(i0 + 1) - 1.0);
  if (!(double(rising) > limit)) return n;
  for (size_t j = i0 + 1; j + 1 < n; ++j)
    if (p[j + 1].y() - p[j].y() > 0) return std::max<size_t>(j + 1, 2);
  return n;  // unreachable when rising > 0, kept for safety
}

size_t deepUKeep(const Eigen::Vector3f* p, size_t n, double depth) {
  if (!(depth > 0)) return n;
  size_t j = firstDeepDip(p, n, depth);
  if (j >= n) return n;
  // The first such vertex can be on the dip's way down: keep on to its lowest point.
  while (j + 1 < n && p[j + 1].y() <= p[j].y()) ++j;
  return std::max<size_t>(j + 1, 2);
}

Strands trimStrands(const Strands& in, double mu, TrimStats* stats, double deep_u) {
  Strands out;
  out.points.reserve(in.points.size());
  out.offsets.reserve(in.offsets.size());
  TrimStats st;
  st.strands = in.count();
  for (size_t s = 0; s < in.count(); ++s) {
    const size_t n = in.size(s);
    const size_t paper = uShapeKeep(in.strand(s), n, mu);
    const size_t keep = deepUKeep(in.strand(s), paper, deep_u);
    if (keep < paper && paper == n) ++st.deep_trimmed;
    if (keep < n) {
      ++st.trimmed;
      st.points_removed += n - keep;
    }
    out.points.insert(out.points.end(), in.strand(s), in.strand(s) + keep);
    out.offsets.push_back(static_cast<uint32_t>(out.points.size()));
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace hairgraph
