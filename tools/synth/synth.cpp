// Synthetic capture: grow (or read) hair, frame it, render the views, write the truth.
#include "synth.h"
#include "hairgraph/paths.h"

#include <hairgraph/fs.h>
#include <hairgraph/hairio.h>
#include <hairgraph/image.h>
#include <hairgraph/landmarks.h>
#include <hairgraph/node.h>
#include <hairgraph/orient_map.h>

#include <OpenImageIO/imageio.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

namespace hairgraph {

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;

namespace {

double seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// Keeps every k-th strand so the truth file stays small, spread over the whole scalp.
Strands subsetStrands(const Strands& s, size_t count) {
  if (count == 0 || count >= s.count()) return s;
  Strands out;
  const double step = double(s.count()) / double(count);
  for (size_t i = 0; i < count; ++i) {
    const size_t k = size_t(i * step);
    out.add(std::vector<Eigen::Vector3f>(s.strand(k), s.strand(k) + s.size(k)));
  }
  return out;
}

}  // namespace

void writeOrientTruth(const std::string& path, const OrientMap& map) {
  // orient_map.h's file form (channels, version attribute) in half floats: the truth of a
  // bundled sample stays small; readOrientMap reads it as float.
  const int w = map.angle.cols, h = map.angle.rows;
  std::vector<float> all(size_t(w) * h * 2);
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w; ++x) {
      all[(size_t(r) * w + x) * 2] = map.angle.at<float>(r, x);
      all[(size_t(r) * w + x) * 2 + 1] = map.confidence.at<float>(r, x);
    }
  writeAtomic(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create("exr");
    if (!out) throw Error(path + ": no EXR writer");
    OIIO::ImageSpec spec(w, h, 2, OIIO::TypeDesc::HALF);
    spec.channelnames = {"angle", "confidence"};
    spec.attribute("hairgraph:orient_map_version", 1);
    spec.attribute("compression", "zip");
    if (!out->open(tmp, spec)) throw Error(path + ": cannot open for writing: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, all.data()) || !out->close())
      throw Error(path + ": write failed: " + out->geterror());
  });
}

Strands densifyStrands(const Strands& s, size_t count, uint64_t seed) {
  std::vector<size_t> usable;
  for (size_t i = 0; i < s.count(); ++i)
    if (s.size(i) >= 2) usable.push_back(i);
  Strands out;
  for (size_t i : usable)
    out.add(std::vector<Eigen::Vector3f>(s.strand(i), s.strand(i) + s.size(i)));
  if (usable.size() < 4 || out.count() >= count) return out;
  // Neighbours by root (brute force on a coarse grid of candidates is plenty here).
  const size_t k = 6;
  std::vector<std::array<size_t, 6>> nb(usable.size());
  tbb::parallel_for(size_t(0), usable.size(), [&](size_t a) {
    std::array<float, 6> best;
    best.fill(1e30f);
    std::array<size_t, 6> idx{};
    const Eigen::Vector3f ra = s.strand(usable[a])[0];
    for (size_t b = 0; b < usable.size(); ++b) {
      if (b == a) continue;
      const float d = (s.strand(usable[b])[0] - ra).squaredNorm();
      if (d >= best[k - 1]) continue;
      size_t j = k - 1;
      while (j > 0 && d < best[j - 1]) best[j] = best[j - 1], idx[j] = idx[j - 1], --j;
      best[j] = d, idx[j] = b;
    }
    nb[a] = idx;
  });
  detail::Rng rng(seed * 2654435761u + 3);
  while (out.count() < count) {
    const size_t a = size_t(rng.uniform() * float(usable.size())) % usable.size();
    const size_t b = nb[a][size_t(rng.uniform() * float(k)) % k];
    const size_t c = nb[a][size_t(rng.uniform() * float(k)) % k];
    float wb = rng.uniform() * 0.7f, wc = rng.uniform() * 0.7f;
    if (wb + wc > 0.9f) wb *= 0.9f / (wb + wc), wc *= 0.9f / (wb + wc);
    const float wa = 1.f - wb - wc;
    const Eigen::Vector3f* pa = s.strand(usable[a]);
    const Eigen::Vector3f* pb = s.strand(usable[b]);
    const Eigen::Vector3f* pc = s.strand(usable[c]);
    const size_t na = s.size(usable[a]), nb_ = s.size(usable[b]), nc = s.size(usable[c]);
    std::vector<Eigen::Vector3f> pts(na);
    for (size_t j = 0; j < na; ++j) {
      // Same relative position along each strand; positions blend, so roots fall between
      // the model's roots (on its scalp, up to the chord's sag).
      const float t = float(j) / float(na - 1);
      auto at = [&](const Eigen::Vector3f* p, size_t n) {
        const float x = t * float(n - 1);
        const size_t i0 = std::min(size_t(x), n - 2);
        return Eigen::Vector3f(p[i0] + (p[i0 + 1] - p[i0]) * (x - float(i0)));
      };
      pts[j] = wa * pa[j] + wb * at(pb, nb_) + wc * at(pc, nc);
    }
    out.add(pts);
  }
  return out;
}

std::string synthAssetDir() {
  if (const char* e = std::getenv("HAIRGRAPH_ASSETS")) return e;
  return std::string(HAIRGRAPH_SOURCE_DIR) + "/assets";
}

std::string viewName(double az) {
  int a = int(std::lround(az)) % 360;
  if (a < 0) a += 360;
  char buf[8];
  std::snprintf(buf, sizeof buf, "%03d", a);
  return buf;
}

void writeObj(const std::string& path, const std::vector<Eigen::Vector3f>& v,
              const std::vector<Eigen::Vector3i>& f) {
  std::ostringstream o;
  o << "# hairgraph-synth head (template frame, cm)\n";
  char buf[96];
  for (const auto& p : v) {
    std::snprintf(buf, sizeof buf, "v %.6g %.6g %.6g\n", p.x(), p.y(), p.z());
    o << buf;
  }
  for (const auto& t : f) o << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  writeFileAtomic(path, o.str());
}

namespace detail {

// A wandering line from a point deep in `dist`, stopping before it nears the edge; drawn
// into `strokes` in `colour`. False when no point lies deep enough.
bool walkStroke(const cv::Mat& dist, float margin, int max_len, const cv::Scalar& colour, int thick,
                Rng& rng, cv::Mat& strokes) {
  double max_dist = 0;
  cv::minMaxLoc(dist, nullptr, &max_dist);
  margin = std::min(margin, float(0.45 * max_dist));  // small images, thin hair
  std::vector<cv::Point> cand;
  for (int r = 0; r < dist.rows; r += 3)
    for (int c = 0; c < dist.cols; c += 3)
      if (dist.at<float>(r, c) > margin * 1.8f) cand.emplace_back(c, r);
  if (cand.empty()) return false;
  cv::Point2f p = cand[size_t(rng.uniform() * float(cand.size())) % cand.size()];
  auto roomAt = [&](cv::Point2f q) {
    return q.x >= 0 && q.y >= 0 && q.x < dist.cols - 1 && q.y < dist.rows - 1 &&
           dist.at<float>(int(q.y), int(q.x)) >= margin;
  };
  // A user strokes along the region: pick among the directions with the longest free run.
  std::vector<std::pair<float, float>> runs;
  for (int k = 0; k < 24; ++k) {
    const float a = 6.2831853f * float(k) / 24.f;
    const cv::Point2f d(std::cos(a), std::sin(a));
    float len = 0;
    while (len < float(max_len) && roomAt(p + (len + 3.f) * d)) len += 3.f;
    runs.emplace_back(len, a);
  }
  std::sort(runs.rbegin(), runs.rend());
  float ang = runs[size_t(rng.uniform() * 3.f) % 3].second;
  const float turn = rng.uniform(-0.012f, 0.012f);
  // Sloppy: a line may stop a little short or run a little close to the edge.
  const float stop = margin * rng.uniform(0.5f, 1.0f);
  std::vector<cv::Point> line{cv::Point(int(p.x), int(p.y))};
  for (int k = 0; k < max_len; k += 3) {
    ang += 3.f * turn + 0.02f * rng.normal();
    const cv::Point2f q = p + 3.f * cv::Point2f(std::cos(ang), std::sin(ang));
    if (q.x < 0 || q.y < 0 || q.x >= dist.cols - 1 || q.y >= dist.rows - 1) break;
    if (dist.at<float>(int(q.y), int(q.x)) < stop) break;
    p = q;
    line.emplace_back(int(p.x), int(p.y));
  }
  if (line.size() < 8) return false;
  cv::polylines(strokes, line, false, colour, thick, cv::LINE_AA);
  return true;
}

// Anti-aliased edges would mix colours: keep pure blue / red / black.
cv::Mat pureStrokes(const cv::Mat& strokes) {
  cv::Mat out = cv::Mat::zeros(strokes.size(), CV_8UC3);
  for (int r = 0; r < strokes.rows; ++r)
    for (int c = 0; c < strokes.cols; ++c) {
      const cv::Vec3b v = strokes.at<cv::Vec3b>(r, c);
      if (v[0] >= 128 && v[0] >= v[2])
        out.at<cv::Vec3b>(r, c) = cv::Vec3b(255, 0, 0);
      else if (v[2] >= 128)
        out.at<cv::Vec3b>(r, c) = cv::Vec3b(0, 0, 255);
    }
  return out;
}

}  // namespace detail

cv::Mat drawStrokes(const cv::Mat& hair, const cv::Mat& face, uint64_t seed) {
  detail::Rng rng(seed * 7919 + 17);
  cv::Mat strokes = cv::Mat::zeros(hair.size(), CV_8UC3);
  const int thick = std::max(2, hair.rows / 120);
  const cv::Scalar blue(255, 0, 0), red(0, 0, 255);
  // Distance inside (hair) and outside (background) the mask, to keep lines on their side.
  cv::Mat inside, outside, notHair, binHair;
  cv::threshold(hair, binHair, 127, 255, cv::THRESH_BINARY);
  cv::distanceTransform(binHair, inside, cv::DIST_L2, 5);
  cv::bitwise_not(binHair, notHair);
  if (!face.empty()) notHair.setTo(0, face);  // the face gets its own stroke
  cv::distanceTransform(notHair, outside, cv::DIST_L2, 5);
  auto walk = [&](const cv::Mat& dist, float margin, int max_len, const cv::Scalar& colour) {
    return detail::walkStroke(dist, margin, max_len, colour, thick, rng, strokes);
  };
  const int n_hair = 2 + int(rng.uniform() * 2.f);
  for (int i = 0, tries = 0; i < n_hair && tries < 20; ++tries)
    if (walk(inside, float(thick) * 2.5f, int(rng.uniform(60.f, 200.f)), blue)) ++i;
  const int n_bg = 1 + int(rng.uniform() * 2.f);
  for (int i = 0, tries = 0; i < n_bg && tries < 20; ++tries)
    if (walk(outside, float(thick) * 4.f, int(rng.uniform(80.f, 260.f)), red)) ++i;
  if (!face.empty() && cv::countNonZero(face) > 400) {
    cv::Mat fd;
    cv::distanceTransform(face, fd, cv::DIST_L2, 5);
    for (int tries = 0; tries < 10; ++tries)
      if (walk(fd, float(thick) * 2.5f, int(rng.uniform(40.f, 100.f)), red)) break;
  }
  return detail::pureStrokes(strokes);
}

CorrectionStats correctionStrokes(const cv::Mat& ours, const cv::Mat& truth, cv::Mat& strokes,
                                  int max_strokes, int min_area) {
  if (ours.size() != truth.size() || strokes.size() != truth.size() || ours.type() != CV_8UC1 ||
      truth.type() != CV_8UC1 || strokes.type() != CV_8UC3)
    throw Error("correction strokes: the mask, the true mask and the strokes differ in size");
  const int thick = std::max(2, truth.rows / 120);
  cv::Mat o = ours > 127, t = truth > 127;
  // Wrong regions, the largest first: hair we missed takes a blue line, what we took for
  // hair a red one, each drawn along the region's inside as a user would after the overlay.
  struct Region {
    int area;
    bool missed;
    cv::Mat mask;
  };
  std::vector<Region> regions;
  for (const bool missed : {true, false}) {
    const cv::Mat wrong = missed ? (t & ~o) : (o & ~t);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(wrong, labels, stats, centroids, 8);
    for (int k = 1; k < n; ++k)
      if (stats.at<int>(k, cv::CC_STAT_AREA) >= min_area)
        regions.push_back({stats.at<int>(k, cv::CC_STAT_AREA), missed, labels == k});
  }
  std::sort(regions.begin(), regions.end(),
            [](const Region& a, const Region& b) { return a.area > b.area; });
  CorrectionStats st;
  st.regions = regions.size();
  cv::Mat drawn = cv::Mat::zeros(strokes.size(), CV_8UC3);
  const cv::Mat close3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
  for (const Region& r : regions) {
    if (int(st.blue + st.red) >= max_strokes) break;
    // The region as a person sees it (speckle merged), and its centre line: the mean of its
    // deep points in each 12 px step along its long axis, neighbouring steps joined.
    cv::Mat m, dist;
    cv::morphologyEx(r.mask, m, cv::MORPH_CLOSE, close3);
    cv::distanceTransform(m, dist, cv::DIST_L2, 5);
    double max_d = 0;
    cv::minMaxLoc(dist, nullptr, &max_d);
    if (max_d < 2) continue;
    // Deep points: where a line of the strokes' width fits.
    const int width = std::clamp(int(0.8 * max_d), 2, thick);
    std::vector<cv::Point> pts;
    for (int y = 0; y < dist.rows; ++y)
      for (int x = 0; x < dist.cols; ++x)
        if (dist.at<float>(y, x) >= 0.5f * float(width) + 0.5f) pts.emplace_back(x, y);
    if (pts.size() < 8) continue;
    cv::Mat data(int(pts.size()), 2, CV_32F);
    for (size_t i = 0; i < pts.size(); ++i) {
      data.at<float>(int(i), 0) = float(pts[i].x);
      data.at<float>(int(i), 1) = float(pts[i].y);
    }
    const cv::PCA pca(data, cv::noArray(), cv::PCA::DATA_AS_ROW, 1);
    const cv::Point2f mean(pca.mean.at<float>(0), pca.mean.at<float>(1)),
        axis(pca.eigenvectors.at<float>(0, 0), pca.eigenvectors.at<float>(0, 1));
    std::map<int, std::pair<cv::Point2f, int>> bins;
    for (const cv::Point& q : pts) {
      auto& b = bins[int(std::floor((cv::Point2f(q) - mean).dot(axis) / 12.f))];
      b.first += cv::Point2f(q);
      ++b.second;
    }
    std::vector<std::pair<int, cv::Point>> ridge;
    for (const auto& [bin, b] : bins) ridge.emplace_back(bin, cv::Point(b.first / float(b.second)));
    cv::Mat line = cv::Mat::zeros(strokes.size(), CV_8UC3);
    const cv::Scalar colour = r.missed ? cv::Scalar(255, 0, 0) : cv::Scalar(0, 0, 255);
    int segments = 0;
    for (size_t i = 1; i < ridge.size(); ++i)
      if (ridge[i].first == ridge[i - 1].first + 1) {
        const auto a = ridge.begin() + long(i - 1), b = ridge.begin() + long(i);
        cv::line(line, a->second, b->second, colour, width, cv::LINE_8);
        ++segments;
      }
    if (segments == 0) continue;
    // Never on the wrong side: the line is kept within the region.
    line.setTo(0, m == 0);
    line.copyTo(drawn, m);
    ++(r.missed ? st.blue : st.red);
  }
  // New lines over the old strokes; the old ones stay where the new leave them.
  const cv::Mat pure = detail::pureStrokes(drawn);
  cv::Mat any;
  cv::cvtColor(pure, any, cv::COLOR_BGR2GRAY);
  pure.copyTo(strokes, any > 0);
  return st;
}

CorrectionStats correctCapture(const std::string& capture, const std::string& masks,
                               const std::string& out, int strokes_per_view,
                               const std::function<void(const std::string&)>& log) {
  namespace fs = std::filesystem;
  const fs::path cap(capture), truth = fs::path(capture) / "truth";
  if (!fs::is_directory(truth))
    throw Error("--correct: " + truth.string() + " is missing (a capture with truth/ is needed)");
  if (fs::exists(out) && fs::equivalent(out, capture))
    throw Error("--correct: --out must not be the capture itself");
  fs::create_directories(out);
  // Everything but the strokes as it was (truth/ included, for scoring the new round).
  fs::copy(capture, out, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  CorrectionStats total;
  for (const auto& e : fs::directory_iterator(truth)) {
    const std::string name = e.path().filename().string();
    const size_t dot = name.find(".mask.png");
    if (dot == std::string::npos || dot + 9 != name.size()) continue;
    const std::string view = name.substr(0, dot);
    const cv::Mat t = readMask(e.path().string());
    const std::string ours_path = (fs::path(masks) / (view + ".png")).string();
    if (!fs::exists(ours_path))
      throw Error("--correct: no mask " + ours_path + " for view " + view);
    cv::Mat ours = readMask(ours_path);
    if (ours.size() != t.size()) cv::resize(ours, ours, t.size(), 0, 0, cv::INTER_NEAREST);
    const std::string sp = (cap / (view + ".strokes.png")).string();
    cv::Mat strokes = fs::exists(sp) ? readImageBgr(sp) : cv::Mat::zeros(t.size(), CV_8UC3);
    if (strokes.size() != t.size())
      throw Error("--correct: " + sp + " is not the size of the view's true mask");
    const CorrectionStats st = correctionStrokes(ours, t, strokes, strokes_per_view, 150);
    writeImage((fs::path(out) / (view + ".strokes.png")).string(), strokes);
    if (log)
      log(view + ": " + std::to_string(st.regions) + " wrong regions, " + std::to_string(st.blue) +
          " blue and " + std::to_string(st.red) + " red lines added");
    total.regions += st.regions;
    total.blue += st.blue;
    total.red += st.red;
  }
  return total;
}

SynthStats makeSyntheticCapture(const SynthOptions& opt, const std::string& out_dir,
                                const std::function<void(const std::string&)>& log_fn) {
  auto log = [&](const std::string& s) {
    if (log_fn) log_fn(s);
  };
  const auto t0 = std::chrono::steady_clock::now();
  SynthStats stats;
  const std::string assets = synthAssetDir();

  // --- Head.
  std::string head_path = opt.head_path;
  if (head_path.empty()) {
    if (opt.identity >= 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "ict/identity%03d.obj", opt.identity);
      head_path = assets + "/" + buf;
    } else {
      head_path = assets + "/ict/head.obj";
    }
  }
  std::string lm_path = opt.head_landmarks;
  const bool ict_default = opt.head_path.empty();
  if (lm_path.empty() && ict_default) lm_path = assets + "/ict/landmarks.txt";
  SynthHead head = loadSynthHead(head_path, lm_path, ict_default || !lm_path.empty());
  // The head proper (truth head.obj, framing): without eyeballs and clothing.
  const size_t head_triangles =
      head.eye_end > head.eye_begin ? head.eye_begin : head.triangles.size();
  if (ict_default) addTorso(head, -15.f, 30.f);  // the ICT bust is open below
  log("head " + head_path + ": " + std::to_string(head.vertices.size()) + " vertices, " +
      std::to_string(head.triangles.size()) + " triangles, " +
      std::to_string(head.scalp_triangles.size()) + " scalp triangles");

  // --- Hair (template frame).
  Strands hair;         // the truth, template frame
  Strands render_hair;  // what is rendered (denser for real models)
  std::vector<Eigen::Vector3f> colours;
  if (!opt.hair_path.empty()) {
    const auto tg = std::chrono::steady_clock::now();
    hair = readHairFile(opt.hair_path);
    if (hair.count() == 0) throw Error(opt.hair_path + ": no strands");
    render_hair = densifyStrands(hair, size_t(opt.strands > 0 ? opt.strands : 40000), opt.seed);
    const HairStyle look = hairStyleByName(opt.style);
    detail::Rng rng(opt.seed + 99);
    for (size_t i = 0; i < render_hair.count(); ++i)
      colours.push_back(look.colour * std::max(0.3f, 1.f + look.colour_jitter * rng.normal()));
    stats.grow_seconds = seconds(tg);
    log("hair " + opt.hair_path + ": " + std::to_string(hair.count()) + " strands, rendered as " +
        std::to_string(render_hair.count()));
  } else {
    HairStyle style = hairStyleByName(opt.style);
    if (opt.strands > 0) style.strands = opt.strands;
    const auto tg = std::chrono::steady_clock::now();
    HeadDistance sdf(head);
    hair = growHairstyle(head, sdf, style, opt.seed, &colours);
    render_hair = hair;
    stats.grow_seconds = seconds(tg);
    log("style " + style.name + ": " + std::to_string(hair.count()) + " strands, " +
        std::to_string(hair.points.size()) + " points, grown in " +
        std::to_string(stats.grow_seconds).substr(0, 5) + " s");
  }
  stats.strands = hair.count();
  stats.points = hair.points.size();

  // --- Framing: the pose maps template cm to the world (pixels of the nominal camera).
  Eigen::Vector3f hmin = Eigen::Vector3f::Constant(1e30f), hmax = -hmin;
  for (size_t i = 0; i < head_triangles; ++i)
    for (int k = 0; k < 3; ++k) {
      hmin = hmin.cwiseMin(head.vertices[head.triangles[i][k]]);
      hmax = hmax.cwiseMax(head.vertices[head.triangles[i][k]]);
    }
  float ytop = hmax.y(), ybot = hmin.y();
  for (const auto& p : hair.points) ytop = std::max(ytop, p.y()), ybot = std::min(ybot, p.y());
  ytop += 1.5f;
  ybot -= 1.5f;
  // A portrait: long hair and the body leave the picture below the chest.
  ybot = std::max(ybot, ytop - 44.f);
  Eigen::Vector3d c(0.5 * (hmin.x() + hmax.x()), 0.5 * (ytop + ybot), 0.5 * (hmin.z() + hmax.z()));
  double radius = 0;
  auto grow_radius = [&](const Eigen::Vector3f& p) {
    if (p.y() < ybot || p.y() > ytop) return;
    radius = std::max(radius, std::hypot(p.x() - c.x(), p.z() - c.z()));
  };
  for (const auto& t : head.triangles)
    for (int k = 0; k < 3; ++k) grow_radius(head.vertices[t[k]]);
  for (const auto& p : hair.points) grow_radius(p);
  double s = opt.px_per_cm;
  if (s <= 0)
    s = std::min(0.96 * opt.height / double(ytop - ybot), 0.96 * opt.width / (2 * radius + 2.0));
  Pose pose;
  pose.scale = s;
  pose.translation = -s * c;
  stats.pose = pose;
  log("frame: " + std::to_string(s).substr(0, 6) + " px/cm, centre (" +
      std::to_string(c.x()).substr(0, 5) + ", " + std::to_string(c.y()).substr(0, 5) + ", " +
      std::to_string(c.z()).substr(0, 5) + ") cm");

  std::vector<Eigen::Vector3f> head_world(head.vertices.size());
  for (size_t i = 0; i < head.vertices.size(); ++i)
    head_world[i] = pose.apply(head.vertices[i].cast<double>()).cast<float>();
  Strands hair_world = render_hair;
  for (auto& p : hair_world.points) p = pose.apply(p.cast<double>()).cast<float>();
  // Skull centre, for the highlights' shift: the ICT skull, or the middle of the roots.
  Eigen::Vector3d skull(0, 3, 0);
  if (!opt.hair_path.empty()) {
    skull.setZero();
    for (size_t i = 0; i < hair.count(); ++i) skull += hair.strand(i)[0].cast<double>();
    skull /= double(hair.count());
    skull.y() -= 4.0;
  }
  const Eigen::Vector3f centre_world = pose.apply(skull).cast<float>();
  HairRenderer renderer(head_world, head.triangles, hair_world, colours,
                        float(opt.hair_radius_cm * s), centre_world, head.cloth_begin);
  if (head.eye_end > head.eye_begin) {
    std::vector<Eigen::Vector3f> eyes;
    for (const auto& e : head.eye_centres)
      eyes.push_back(pose.apply(e.cast<double>()).cast<float>());
    renderer.setEyes(head.eye_begin, head.eye_end, eyes, Eigen::Vector3f(0, 0, 1));
  }
  if (head.landmark_vertices.size() == 68) {
    // Eyebrows along landmarks 17-21 and 22-26 (their upper edge on the points, as iBUG
    // annotates them), in the hair's colour, so a face detector finds them where the truth is.
    std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> brows;
    const Eigen::Vector3d down(0, -0.28, 0.05);
    for (int a = 17; a < 26; ++a) {
      if (a == 21) continue;
      const Eigen::Vector3d p = head.vertices[head.landmark_vertices[a]].cast<double>() + down;
      const Eigen::Vector3d q = head.vertices[head.landmark_vertices[a + 1]].cast<double>() + down;
      brows.emplace_back(pose.apply(p).cast<float>(), pose.apply(q).cast<float>());
    }
    Eigen::Vector3f brow_colour(0.06f, 0.035f, 0.02f);
    if (!colours.empty()) brow_colour = 0.8f * colours[0];
    renderer.setSkinMarks(brows, float(0.4 * s), brow_colour);
  }

  // --- Views.
  fs::create_directories(fs::path(out_dir) / "truth");
  const std::string truth = (fs::path(out_dir) / "truth").string();
  CameraSet cams;
  detail::Rng jit(opt.seed * 1000003 + 5);
  const double perspective_distance =
      opt.focal_mm > 0 ? (opt.focal_mm / 36.0 * std::max(opt.width, opt.height)) : 0.0;
  const auto tr = std::chrono::steady_clock::now();
  for (double az : opt.azimuths) {
    const std::string view = viewName(az);
    Camera cam = Camera::nominal(view, az, opt.width, opt.height);
    if (opt.jitter_deg > 0) {
      cam.azimuth_deg += jit.uniform(-1.f, 1.f) * opt.jitter_deg;
      cam.elevation_deg += jit.uniform(-1.f, 1.f) * opt.jitter_deg;
      cam.roll_deg += jit.uniform(-1.f, 1.f) * opt.jitter_deg;
    }
    if (opt.jitter_px > 0) {
      cam.cx += jit.uniform(-1.f, 1.f) * opt.jitter_px;
      cam.cy += jit.uniform(-1.f, 1.f) * opt.jitter_px;
    }
    cams.cameras.push_back(cam);
    ViewGeometry vg{cam, perspective_distance};
    RenderSettings rs = opt.render;
    rs.seed = opt.seed * 131 + uint64_t(std::lround(az));
    const auto tv = std::chrono::steady_clock::now();
    int last = -1;
    RenderResult rr = renderer.render(vg, rs, [&](int done, int total) {
      const int pct = done * 100 / total;
      if (pct / 25 != last / 25) {
        last = pct;
        if (log_fn) log_fn("  view " + view + ": " + std::to_string(pct) + "%");
      }
    });
    log("view " + view + " rendered in " + std::to_string(seconds(tv)).substr(0, 5) + " s");

    const std::string base = (fs::path(out_dir) / view).string();
    writeAtomic(base + ".jpg", [&](const std::string& tmp) {
      if (!cv::imwrite(tmp + ".jpg", rr.image, {cv::IMWRITE_JPEG_QUALITY, opt.jpeg_quality}))
        throw Error("cannot write " + base + ".jpg");
      fs::rename(tmp + ".jpg", tmp);
    });
    writeImage(truth + "/" + view + ".mask.png", rr.mask);
    OrientMap om;
    // Quantised to pi/2048 (0.09 deg, about half-float precision, far below any method's
    // error) so the compressed EXR stays small.
    om.angle = rr.angle.clone();
    for (int r = 0; r < om.angle.rows; ++r)
      for (int q = 0; q < om.angle.cols; ++q) {
        float& a = om.angle.at<float>(r, q);
        a = float(std::fmod(std::round(a * (2048.0 / M_PI)), 2048.0) * (M_PI / 2048.0));
      }
    rr.mask.convertTo(om.confidence, CV_32F, 1.0 / 255.0);
    writeOrientTruth(truth + "/" + view + ".orient.exr", om);

    // Face pixels: the head seen first and not hair, inside the landmarks' hull.
    cv::Mat face;
    std::vector<cv::Point> lm_px;
    if (head.landmark_vertices.size() == 68) {
      const double a = std::fmod(std::fmod(az, 360.0) + 360.0, 360.0);
      if (a <= 90.0 + 1e-6 || a >= 270.0 - 1e-6) {
        Landmarks lm;
        lm.view = view;
        std::vector<int> visible;
        for (int idx : head.landmark_vertices) {
          const Eigen::Vector3d pw = head_world[idx].cast<double>();
          const Eigen::Vector2d px = vg.project(pw);
          lm.points.push_back(px);
          const bool vis = renderer.visible(vg, pw, 0.4 * s) && px.x() >= 0 && px.y() >= 0 &&
                           px.x() < opt.width && px.y() < opt.height;
          visible.push_back(vis ? 1 : 0);
          if (vis) lm_px.emplace_back(int(px.x()), int(px.y()));
        }
        const std::string lm_file = truth + "/" + view + ".landmarks.yaml";
        writeLandmarks(lm_file, lm);
        // Compatible extension: which points the camera sees (not hidden by hair or head).
        std::string text = readFile(lm_file);
        if (!text.empty() && text.back() != '\n') text += '\n';
        text += "visible: [";
        for (size_t i = 0; i < visible.size(); ++i)
          text += (i ? ", " : "") + std::to_string(visible[i]);
        writeFileAtomic(lm_file, text + "]\n");
      }
    }
    if (opt.strokes) {
      if (lm_px.size() >= 20) {
        std::vector<cv::Point> hull;
        cv::convexHull(lm_px, hull);
        face = cv::Mat::zeros(rr.mask.size(), CV_8UC1);
        cv::fillConvexPoly(face, hull, 255);
        face.setTo(0, rr.mask);
      }
      writeImage(base + ".strokes.png", drawStrokes(rr.mask, face, rs.seed));
    }
  }
  stats.render_seconds = seconds(tr);

  // --- Capture-level truth.
  writeCameras(truth + "/cameras.yaml", cams);
  if (perspective_distance > 0) {
    // Compatible extension: camera.h is orthographic; say how the views were really taken.
    // Pinhole at `distance` world units from the origin along towardCamera; focal_px =
    // distance * scale, so the plane through the origin keeps the camera's scale.
    std::string text = readFile(truth + "/cameras.yaml");
    if (!text.empty() && text.back() != '\n') text += '\n';
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "perspective: {focal_mm_35: %.6g, distance: %.10g, focal_px: %.10g}\n",
                  opt.focal_mm, perspective_distance, perspective_distance);
    writeFileAtomic(truth + "/cameras.yaml", text + buf);
  }
  writePose(truth + "/pose.yaml", pose);
  writeUscData(truth + "/strands.data",
               subsetStrands(hair, size_t(std::max(0, opt.truth_strands))));
  // A real model's photos show its strands densified (densifyStrands): the hair volume the
  // photos hold is that of what was rendered, which the file's strands alone leave thin
  // (sintel: 228 strands). hairgraph-eval's true hair volume is built from this file.
  if (!opt.hair_path.empty()) writeUscData(truth + "/rendered.data", render_hair);
  // Vertices past the last rendered one (ICT eyes, teeth) are left out; indices are kept.
  // The clothing is not part of the head.
  const std::vector<Eigen::Vector3i> head_tris(head.triangles.begin(),
                                               head.triangles.begin() + long(head_triangles));
  int last_vertex = 0;
  for (const auto& t : head_tris) last_vertex = std::max({last_vertex, t[0], t[1], t[2]});
  writeObj(
      truth + "/head.obj",
      std::vector<Eigen::Vector3f>(head.vertices.begin(), head.vertices.begin() + last_vertex + 1),
      head_tris);
  stats.total_seconds = seconds(t0);
  log("capture written to " + out_dir + " in " + std::to_string(stats.total_seconds).substr(0, 5) +
      " s");
  return stats;
}

}  // namespace hairgraph
