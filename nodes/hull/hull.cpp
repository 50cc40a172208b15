#include "hull.h"

#include <hairgraph/node.h>

// OpenVDB's grid registry breaks when its templates are instantiated with hidden visibility
// (node libraries are built -fvisibility=hidden): openvdb::initialize() then crashes.
#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>
#pragma GCC visibility pop
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace hairgraph {
namespace detail {

struct PixelBox {
  bool empty = true;
  int c0 = 0, c1 = 0, r0 = 0, r1 = 0;  // inclusive
};

PixelBox hairBox(const cv::Mat& mask) {
  PixelBox box;
  // The box of the non-zero pixels straight from the image (no point list: 8 of these on a
  // one-view rerun's serial chain).
  const cv::Rect r = cv::boundingRect(mask >= 128);
  if (r.empty()) return box;
  box.empty = false;
  box.c0 = r.x;
  box.c1 = r.x + r.width - 1;
  box.r0 = r.y;
  box.r1 = r.y + r.height - 1;
  return box;
}

}  // namespace detail

GridFrame frameForBox(const Eigen::AlignedBox3d& box, int resolution) {
  if (resolution < 2) throw Error("hull: resolution must be >= 2");
  const Eigen::Vector3d ext = box.sizes().cwiseMax(1e-9);
  GridFrame f;
  f.voxel = ext.maxCoeff() / resolution;
  Eigen::Vector3i n;
  for (int d = 0; d < 3; ++d) n[d] = std::max(1, int(std::ceil(ext[d] / f.voxel - 1e-9)));
  f.nx = n[0];
  f.ny = n[1];
  f.nz = n[2];
  // Centre the (slightly larger) grid on the box; origin is voxel 0's centre.
  const Eigen::Vector3d span = f.voxel * n.cast<double>();
  f.origin = box.center() - 0.5 * span + Eigen::Vector3d::Constant(0.5 * f.voxel);
  return f;
}

GridFrame snappedFrameForBox(const Eigen::AlignedBox3d& box, int resolution, int rungs) {
  if (rungs <= 0) return frameForBox(box, resolution);
  if (resolution < 2) throw Error("hull: resolution must be >= 2");
  const double v0 = box.sizes().cwiseMax(1e-9).maxCoeff() / resolution;
  GridFrame f;
  f.voxel = std::exp2(std::round(std::log2(v0) * rungs) / rungs);
  int n[3];
  for (int d = 0; d < 3; ++d) {
    const double lo = std::floor(box.min()[d] / f.voxel), hi = std::ceil(box.max()[d] / f.voxel);
    f.origin[d] = lo * f.voxel;
    n[d] = std::max(1, int(hi - lo) + 1);
  }
  f.nx = n[0];
  f.ny = n[1];
  f.nz = n[2];
  return f;
}

namespace {
// int(std::floor(x)) for pixel coordinates (|x| far below INT_MAX) without the libm call:
// truncation rounds toward zero, one less is the floor where that rounded up.
inline int floorToInt(double x) {
  const int t = int(x);
  return t > x ? t - 1 : t;
}
}  // namespace

std::vector<uint8_t> countHairViews(const GridFrame& f, const std::vector<MaskView>& views) {
  std::vector<uint8_t> votes(f.size(), 0);
  // A voxel centre's x, y and z each depend on one index, and the projection is affine: its
  // products are taken once per index and view, and each voxel adds them in the order
  // AffineProjection's a * p + b does ((a0 x + a1 y) + a2 z) + b, so the pixels are the same
  // bit for bit (HullVotes.SeparableSumsAreTheProjection) at a fraction of the work.
  struct Terms {
    std::vector<double> x[2], y[2], z[2];
    double b[2];
  };
  std::vector<Terms> terms(views.size());
  for (size_t vi = 0; vi < views.size(); ++vi) {
    const detail::AffineProjection pr(views[vi].camera);
    Terms& t = terms[vi];
    for (int r = 0; r < 2; ++r) {
      t.b[r] = pr.b(r);
      t.x[r].resize(size_t(f.nx));
      t.y[r].resize(size_t(f.ny));
      t.z[r].resize(size_t(f.nz));
      for (int i = 0; i < f.nx; ++i)
        t.x[r][size_t(i)] = pr.a(r, 0) * (f.origin.x() + f.voxel * double(i));
      for (int j = 0; j < f.ny; ++j)
        t.y[r][size_t(j)] = pr.a(r, 1) * (f.origin.y() + f.voxel * double(j));
      for (int k = 0; k < f.nz; ++k)
        t.z[r][size_t(k)] = pr.a(r, 2) * (f.origin.z() + f.voxel * double(k));
    }
  }
  // Where a projection's row does not depend on x or its column not on y (every camera
  // turning about the vertical: a(1,0) = a(0,1) = 0, so those terms are +-0), the row is
  // taken once per (j, k) and the columns once per k: adding a signed zero changes at most
  // the sign of a zero sum, whose floor is the same, so the pixels are the ones the full sums
  // give (HullVotes.SeparableSumsAreTheProjection: its nominal views take this path, the tilted,
  // rolled ones the other).
  std::vector<char> row_free_of_x(views.size()), col_free_of_y(views.size());
  for (size_t vi = 0; vi < views.size(); ++vi) {
    const Terms& t = terms[vi];
    row_free_of_x[vi] = std::all_of(t.x[1].begin(), t.x[1].end(), [](double v) { return v == 0; });
    col_free_of_y[vi] = std::all_of(t.y[0].begin(), t.y[0].end(), [](double v) { return v == 0; });
  }
  tbb::parallel_for(0, f.nz, [&](int k) {
    std::vector<int> cols_of_x(size_t(f.nx));
    for (size_t vi = 0; vi < views.size(); ++vi) {
      const cv::Mat& m = views[vi].mask;
      const int cols = m.cols, rows = m.rows;
      const uint8_t* px = m.data;
      const size_t step = m.step[0];
      const Terms& t = terms[vi];
      const double* tx0 = t.x[0].data();
      const double* tx1 = t.x[1].data();
      const double z0 = t.z[0][size_t(k)], z1 = t.z[1][size_t(k)];
      if (row_free_of_x[vi] && col_free_of_y[vi]) {
        const double y00 = t.y[0][0];
        for (int i = 0; i < f.nx; ++i)
          cols_of_x[size_t(i)] = floorToInt(((tx0[i] + y00) + z0) + t.b[0]);
        for (int j = 0; j < f.ny; ++j) {
          const int r = floorToInt(((tx1[0] + t.y[1][size_t(j)]) + z1) + t.b[1]);
          if (r < 0 || r >= rows) continue;  // unseen = not hair
          const uint8_t* line = px + size_t(r) * step;
          uint8_t* out = &votes[f.index(0, j, k)];
          for (int i = 0; i < f.nx; ++i) {
            const int c = cols_of_x[size_t(i)];
            if (c < 0 || c >= cols) continue;
            if (line[c] >= 128) ++out[i];
          }
        }
        continue;
      }
      for (int j = 0; j < f.ny; ++j) {
        const double y0 = t.y[0][size_t(j)], y1 = t.y[1][size_t(j)];
        uint8_t* out = &votes[f.index(0, j, k)];
        for (int i = 0; i < f.nx; ++i) {
          const double col = ((tx0[i] + y0) + z0) + t.b[0];
          const double row = ((tx1[i] + y1) + z1) + t.b[1];
          const int c = floorToInt(col), r = floorToInt(row);
          if (c < 0 || r < 0 || c >= cols || r >= rows) continue;  // unseen = not hair
          if (px[size_t(r) * step + size_t(c)] >= 128) ++out[i];
        }
      }
    }
  });
  return votes;
}

void erodeDilate(const GridFrame& f, std::vector<uint8_t>& filled, int erode, int dilate) {
  if (erode <= 0 && dilate <= 0) return;
  openvdb::initialize();
  auto grid = openvdb::BoolGrid::create(false);
  {
    auto acc = grid->getAccessor();
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i)
          if (filled[f.index(i, j, k)]) acc.setValueOn(openvdb::Coord(i, j, k), true);
  }
  using namespace openvdb::tools;
  if (erode > 0) erodeActiveValues(grid->tree(), erode, NN_FACE, IGNORE_TILES);
  if (dilate > 0) dilateActiveValues(grid->tree(), dilate, NN_FACE, IGNORE_TILES);
  std::fill(filled.begin(), filled.end(), 0);
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    for (auto c = bb.begin(); c; ++c)
      if (f.inside((*c).x(), (*c).y(), (*c).z())) filled[f.index((*c).x(), (*c).y(), (*c).z())] = 1;
  }
}

std::vector<uint8_t> outerVoxels(const GridFrame& f, const std::vector<uint8_t>& filled) {
  std::vector<uint8_t> outer(f.size(), 0);
  static const int d6[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  tbb::parallel_for(0, f.nz, [&](int k) {
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        if (!filled[f.index(i, j, k)]) continue;
        for (const auto& d : d6) {
          const int a = i + d[0], b = j + d[1], c = k + d[2];
          if (!f.inside(a, b, c) || !filled[f.index(a, b, c)]) {
            outer[f.index(i, j, k)] = 1;
            break;
          }
        }
      }
  });
  return outer;
}

namespace {

std::vector<uint8_t> hullOnFrame(const GridFrame& f, const std::vector<MaskView>& views,
                                 int threshold, const HullParams& p) {
  std::vector<uint8_t> votes = countHairViews(f, views);
  for (auto& v : votes) v = v > threshold ? 1 : 0;
  erodeDilate(f, votes, p.erode, p.dilate);
  return votes;
}

}  // namespace

cv::Mat fillMaskHoles(const cv::Mat& mask, size_t* filled) {
  // Flood the not-hair region from a one-pixel frame around the image; what it does not
  // reach is enclosed by hair.
  cv::Mat hair = mask >= 128;
  cv::Mat padded;
  cv::copyMakeBorder(hair, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::floodFill(padded, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
  const cv::Mat inner = padded(cv::Rect(1, 1, mask.cols, mask.rows));
  cv::Mat out = mask.clone();
  out.setTo(255, inner == 0);
  if (filled) *filled = size_t(cv::countNonZero(inner == 0));
  return out;
}

HullResult computeHull(const std::vector<MaskView>& in_views, const HullParams& p) {
  HullResult res;
  if (in_views.empty()) throw Error("hull: no views given");
  std::vector<MaskView> holes_filled;
  if (p.fill_holes) {
    for (const auto& v : in_views) {
      if (v.mask.empty() || v.mask.type() != CV_8UC1)
        throw Error("hull: view " + v.camera.view + ": mask is empty or not 8-bit single channel");
      size_t n = 0;
      holes_filled.push_back({v.camera, fillMaskHoles(v.mask, &n)});
      res.filled_pixels.push_back(n);
    }
  }
  const std::vector<MaskView>& views = p.fill_holes ? holes_filled : in_views;
  std::vector<detail::PixelBox> boxes;
  int hair_views = 0;
  double reach = 0;  // every point any image sees lies within this of the origin, per axis
  for (const auto& v : views) {
    if (v.mask.empty() || v.mask.type() != CV_8UC1)
      throw Error("hull: view " + v.camera.view + ": mask is empty or not 8-bit single channel");
    if (v.mask.cols != v.camera.width || v.mask.rows != v.camera.height)
      throw Error("hull: view " + v.camera.view + ": mask is " + std::to_string(v.mask.cols) + "x" +
                  std::to_string(v.mask.rows) + " but its camera is " +
                  std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
    boxes.push_back(detail::hairBox(v.mask));
    if (cv::countNonZero(v.mask >= 128) > 0.95 * double(v.mask.total()))
      res.warnings.push_back("view " + v.camera.view +
                             ": mask is (almost) all hair; it constrains nothing");
    if (boxes.back().empty)
      res.warnings.push_back("view " + v.camera.view +
                             ": mask has no hair pixels; it counts as not-hair everywhere");
    else
      ++hair_views;
    const Camera& c = v.camera;
    reach = std::max({reach, std::abs(c.cx) / c.scale, std::abs(c.width - c.cx) / c.scale,
                      std::abs(c.cy) / c.scale, std::abs(c.height - c.cy) / c.scale});
  }
  if (hair_views == 0) throw Error("hull: no view has any hair in its mask");
  int threshold = p.min_views;
  if (hair_views <= threshold) {
    threshold = hair_views - 1;
    res.warnings.push_back("only " + std::to_string(hair_views) + " views have hair (min_views " +
                           std::to_string(p.min_views) +
                           "): a voxel is in when it is hair in all of them");
  }
  res.effective_min_views = threshold;

  // Box estimate: points whose projection falls inside the hair's pixel box in more than
  // `threshold` views (the slab test of each view's column/row extent), sampled on a cube.
  Eigen::AlignedBox3d box;
  {
    std::vector<MaskView> slabs;
    for (size_t vi = 0; vi < views.size(); ++vi) {
      MaskView s{views[vi].camera, cv::Mat::zeros(views[vi].mask.size(), CV_8UC1)};
      const auto& b = boxes[vi];
      if (!b.empty) s.mask(cv::Rect(b.c0, b.r0, b.c1 - b.c0 + 1, b.r1 - b.r0 + 1)).setTo(255);
      slabs.push_back(std::move(s));
    }
    const int n = 96;
    GridFrame cube = frameForBox(
        Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-reach), Eigen::Vector3d::Constant(reach)),
        n);
    std::vector<uint8_t> votes = countHairViews(cube, slabs);
    for (int k = 0; k < cube.nz; ++k)
      for (int j = 0; j < cube.ny; ++j)
        for (int i = 0; i < cube.nx; ++i)
          if (votes[cube.index(i, j, k)] > threshold) box.extend(cube.center(i, j, k));
    if (box.isEmpty()) throw Error("hull: the views' hair regions do not overlap in space");
    box.min() -= Eigen::Vector3d::Constant(cube.voxel);
    box.max() += Eigen::Vector3d::Constant(cube.voxel);
  }

  // First hull over the estimate, then tighten to the filled voxels (+ padding) and redo.
  GridFrame f = frameForBox(box, p.resolution);
  std::vector<uint8_t> filled = hullOnFrame(f, views, threshold, p);
  Eigen::AlignedBox3d tight;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i)
        if (filled[f.index(i, j, k)]) tight.extend(f.center(i, j, k));
  if (tight.isEmpty())
    throw Error("hull: the visual hull is empty (masks disagree or erosion removed everything)");
  // Padding in voxels of the final grid; its voxel is close to the first one's.
  const double pad =
      (p.padding + 0.5) * tight.sizes().maxCoeff() / std::max(1, p.resolution - 2 * p.padding - 1);
  tight.min() -= Eigen::Vector3d::Constant(pad);
  tight.max() += Eigen::Vector3d::Constant(pad);
  res.frame = snappedFrameForBox(tight, p.resolution, p.snap);
  res.hull = hullOnFrame(res.frame, views, threshold, p);
  res.outer = outerVoxels(res.frame, res.hull);
  return res;
}

GridSet toGridSet(const HullResult& h) {
  GridSet g;
  g.frame = h.frame;
  g.scalars["hull"] = std::vector<float>(h.hull.begin(), h.hull.end());
  g.scalars["outer"] = std::vector<float>(h.outer.begin(), h.outer.end());
  return g;
}

namespace {

// Axis layout of the three pictures: (horizontal axis, vertical axis, slice axis, flip h).
struct View2 {
  int h, v, s;
  bool flip_h;
};
const View2 kViews[3] = {{0, 1, 2, false}, {2, 1, 0, true}, {0, 2, 1, false}};

int dim(const GridFrame& f, int a) { return a == 0 ? f.nx : a == 1 ? f.ny : f.nz; }

cv::Mat montage(const std::vector<cv::Mat>& parts, int zoom) {
  int w = 0, h = 0;
  for (const auto& m : parts) {
    w += m.cols * zoom + 4;
    h = std::max(h, m.rows * zoom);
  }
  cv::Mat out(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
  int x = 0;
  for (const auto& m : parts) {
    cv::Mat big;
    cv::resize(m, big, cv::Size(m.cols * zoom, m.rows * zoom), 0, 0, cv::INTER_NEAREST);
    big.copyTo(out(cv::Rect(x, 0, big.cols, big.rows)));
    x += big.cols + 4;
  }
  return out;
}

}  // namespace

cv::Mat slicePicture(const GridFrame& f, const std::function<cv::Vec3b(size_t)>& colour, int zoom) {
  std::vector<cv::Mat> parts;
  for (const auto& v : kViews) {
    const int W = dim(f, v.h), H = dim(f, v.v), s = dim(f, v.s) / 2;
    cv::Mat m(H, W, CV_8UC3);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        int c[3];
        c[v.h] = v.flip_h ? W - 1 - x : x;
        c[v.v] = v.v == 1 ? H - 1 - y : y;  // Y up; the top view has z growing downwards
        c[v.s] = s;
        m.at<cv::Vec3b>(y, x) = colour(f.index(c[0], c[1], c[2]));
      }
    parts.push_back(m);
  }
  return montage(parts, zoom);
}

cv::Mat projectionPicture(const GridFrame& f, const std::vector<uint8_t>& filled, int zoom) {
  std::vector<cv::Mat> parts;
  for (const auto& v : kViews) {
    const int W = dim(f, v.h), H = dim(f, v.v), S = dim(f, v.s);
    cv::Mat m(H, W, CV_8UC3);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        int c[3], n = 0;
        c[v.h] = v.flip_h ? W - 1 - x : x;
        c[v.v] = v.v == 1 ? H - 1 - y : y;
        for (c[v.s] = 0; c[v.s] < S; ++c[v.s]) n += filled[f.index(c[0], c[1], c[2])] ? 1 : 0;
        const uint8_t g = n ? uint8_t(60 + 195 * n / S) : 0;
        m.at<cv::Vec3b>(y, x) = cv::Vec3b(g, g, g);
      }
    parts.push_back(m);
  }
  return montage(parts, zoom);
}

double volumeIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) throw Error("volumeIoU: sizes differ");
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    inter += (a[i] && b[i]);
    uni += (a[i] || b[i]);
  }
  return uni ? double(inter) / double(uni) : 1.0;
}

}  // namespace hairgraph
