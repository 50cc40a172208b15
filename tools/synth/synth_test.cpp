// Tests of the synthetic captures: determinism, truth consistent with the geometry, and
// truth files that the core readers load.
#include "synth.h"

#include <hairgraph/camera.h>
#include <hairgraph/fs.h>
#include <hairgraph/hairio.h>
#include <hairgraph/image.h>
#include <hairgraph/landmarks.h>
#include <hairgraph/node.h>
#include <hairgraph/orient_map.h>
#include <hairgraph/pose.h>

#include <gtest/gtest.h>
#include <unistd.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>

namespace hairgraph {
namespace {

namespace fs = std::filesystem;

const SynthHead& ictHead() {
  static const SynthHead head =
      loadSynthHead(synthAssetDir() + "/ict/head.obj", synthAssetDir() + "/ict/landmarks.txt");
  return head;
}

HairStyle smallStyle(const std::string& name) {
  HairStyle s = hairStyleByName(name);
  s.guides = 300;
  s.strands = 3000;
  return s;
}

TEST(SynthHead, ScalpIsAboveTheHairlineAndLandmarksAreIct) {
  const SynthHead& h = ictHead();
  ASSERT_EQ(h.landmark_vertices.size(), 68u);
  EXPECT_NEAR(h.vertices[h.landmark_vertices[30]].z(), 13.07f, 0.05f);  // nose tip
  ASSERT_GT(h.scalp_triangles.size(), 500u);
  for (int ti : h.scalp_triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = h.vertices[h.triangles[ti][k]];
      EXPECT_TRUE(detail::onScalp(p));
      EXPECT_FALSE(p.z() > 6.f && p.y() < 9.f) << "scalp on the face";
    }
}

TEST(Hairstyles, DeterministicForASeedAndDifferentForAnother) {
  const HeadDistance sdf(ictHead());
  const Strands a = growHairstyle(ictHead(), sdf, smallStyle("bob"), 7);
  const Strands b = growHairstyle(ictHead(), sdf, smallStyle("bob"), 7);
  const Strands c = growHairstyle(ictHead(), sdf, smallStyle("bob"), 8);
  ASSERT_EQ(a.points.size(), b.points.size());
  EXPECT_EQ(a.offsets, b.offsets);
  for (size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]);
  EXPECT_NE(a.points.size() == c.points.size() && a.points == c.points, true);
}

TEST(Hairstyles, EveryStyleStaysOutsideTheHeadAndBobEndsAtTheCut) {
  const HeadDistance sdf(ictHead());
  for (const std::string& name : hairStyleNames()) {
    const HairStyle st = smallStyle(name);
    const Strands s = growHairstyle(ictHead(), sdf, st, 3);
    ASSERT_EQ(s.count(), size_t(st.strands)) << name;
    size_t inside = 0;
    for (const auto& p : s.points) inside += sdf.distance(p) < -0.2f;
    EXPECT_LT(double(inside) / double(s.points.size()), 0.002) << name;
    if (name == "bob") {
      for (const auto& p : s.points) ASSERT_GT(p.y(), st.cut_y + st.cut_slope_z * p.z() - 1.f);
    }
    if (name == "long") {
      float ymin = 1e9f;
      for (const auto& p : s.points) ymin = std::min(ymin, p.y());
      EXPECT_LT(ymin, -20.f) << "long hair reaches below the shoulders";
    }
  }
}

// A renderer of strands only, seen by the front camera of a 160 x 200 image.
struct StrandScene {
  Strands strands;
  ViewGeometry view{Camera::nominal("000", 0, 160, 200), 0.0};
};

TEST(Render, DeterministicForASeed) {
  const HeadDistance sdf(ictHead());
  Strands s = growHairstyle(ictHead(), sdf, smallStyle("bob"), 1);
  std::vector<Eigen::Vector3f> hv;
  for (const auto& v : ictHead().vertices) hv.push_back(v * 5.f);
  for (auto& p : s.points) p *= 5.f;
  const HairRenderer r(hv, ictHead().triangles, s, {}, 0.08f, Eigen::Vector3f(0, 15, 0));
  ViewGeometry v{Camera::nominal("045", 45, 160, 200), 0.0};
  RenderSettings rs;
  rs.supersample = 2;
  rs.noise = 2.f;
  const RenderResult a = r.render(v, rs), b = r.render(v, rs);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(a.mask), 1000);
}

TEST(Render, TrueMaskMatchesTheProjectedStrands) {
  const HeadDistance sdf(ictHead());
  Strands s = growHairstyle(ictHead(), sdf, smallStyle("bob"), 2);
  for (auto& p : s.points) p = p * 5.f + Eigen::Vector3f(0, -10, 0);
  const float radius = 0.55f;  // a strand covers about a pixel's width
  const HairRenderer r({}, {}, s, {}, radius, Eigen::Vector3f(0, 5, 0));
  ViewGeometry v{Camera::nominal("045", 45, 160, 200), 0.0};
  RenderSettings rs;
  rs.supersample = 3;
  const RenderResult res = r.render(v, rs);
  cv::Mat proj = cv::Mat::zeros(res.mask.size(), CV_8UC1);
  for (size_t i = 0; i < s.count(); ++i)
    for (size_t j = 0; j + 1 < s.size(i); ++j) {
      const Eigen::Vector2d a = v.project(s.strand(i)[j].cast<double>());
      const Eigen::Vector2d b = v.project(s.strand(i)[j + 1].cast<double>());
      // Pixel (row, col) covers [col, col+1): OpenCV's integer point is its centre.
      cv::line(proj, cv::Point2d(a.x() - 0.5, a.y() - 0.5), cv::Point2d(b.x() - 0.5, b.y() - 0.5),
               255, 1, cv::LINE_8);
    }
  cv::Mat proj_d, mask_d;
  cv::dilate(proj, proj_d, cv::Mat::ones(3, 3, CV_8U));
  cv::dilate(res.mask, mask_d, cv::Mat::ones(3, 3, CV_8U));
  const double in_mask = cv::countNonZero(res.mask);
  ASSERT_GT(in_mask, 2000);
  cv::Mat a, b;
  cv::bitwise_and(res.mask, proj_d, a);
  cv::bitwise_and(proj, mask_d, b);
  EXPECT_GT(cv::countNonZero(a) / in_mask, 0.99) << "mask pixels away from every strand";
  EXPECT_GT(cv::countNonZero(b) / double(cv::countNonZero(proj)), 0.97)
      << "strands missing from mask";
}

TEST(Render, OrientationTruthOfStraightLinesIsTheirAngle) {
  for (double deg : {0.0, 30.0, 90.0, 135.0, 172.0}) {
    for (double az : {0.0, 45.0}) {
      const double th = deg * M_PI / 180.0;
      const Camera cam = Camera::nominal(viewName(az), az, 160, 200);
      // Parallel lines in the image plane through the origin, 4 px apart.
      const Eigen::Vector3d d = std::cos(th) * cam.right() + std::sin(th) * cam.up();
      const Eigen::Vector3d n = -std::sin(th) * cam.right() + std::cos(th) * cam.up();
      Strands s;
      for (int k = -20; k <= 20; ++k) {
        std::vector<Eigen::Vector3f> pts;
        for (int j = -30; j <= 30; ++j)
          pts.push_back((d * (4.0 * j) + n * (4.0 * k)).cast<float>());
        s.add(pts);
      }
      const HairRenderer r({}, {}, s, {}, 1.0f, Eigen::Vector3f::Zero());
      const ViewGeometry v{cam, 0.0};
      RenderSettings rs;
      rs.supersample = 2;
      const RenderResult res = r.render(v, rs);
      int on = 0;
      for (int y = 0; y < res.mask.rows; ++y)
        for (int x = 0; x < res.mask.cols; ++x)
          if (res.mask.at<uint8_t>(y, x)) {
            ++on;
            double e = std::abs(res.angle.at<float>(y, x) - th);
            e = std::min(e, M_PI - e);
            ASSERT_LT(e, 1e-3) << "line angle " << deg << " view " << az;
          } else {
            ASSERT_EQ(res.angle.at<float>(y, x), 0.f);
          }
      EXPECT_GT(on, 3000);
    }
  }
}

TEST(Capture, TruthFilesLoadWithTheCoreReadersAndAgree) {
  const fs::path dir =
      fs::temp_directory_path() / ("hairgraph_synth_test_capture_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  SynthOptions o;
  o.style = "bob";
  o.seed = 3;
  o.strands = 4000;
  o.width = 180;
  o.height = 240;
  o.azimuths = {0, 45, 180};
  o.render.supersample = 1;
  o.truth_strands = 500;
  o.jitter_deg = 2;  // the truth cameras must say how the views were really taken
  o.jitter_px = 3;
  const SynthStats st = makeSyntheticCapture(o, dir.string());
  const std::string t = (dir / "truth").string();
  const CameraSet cams = readCameras(t + "/cameras.yaml");
  ASSERT_EQ(cams.cameras.size(), 3u);
  const Pose pose = readPose(t + "/pose.yaml");
  EXPECT_NEAR(pose.scale, st.pose.scale, 1e-6);
  EXPECT_TRUE(pose.rotation.isApprox(Eigen::Matrix3d::Identity()));
  for (const auto& c : cams.cameras) {
    const cv::Mat img = readImageBgr((dir / (c.view + ".jpg")).string());
    EXPECT_EQ(img.cols, 180);
    EXPECT_EQ(img.rows, 240);
    const cv::Mat mask = readMask(t + "/" + c.view + ".mask.png");
    const OrientMap om = readOrientMap(t + "/" + c.view + ".orient.exr");
    EXPECT_EQ(om.angle.size(), mask.size());
    EXPECT_GT(cv::countNonZero(mask), 2000);
    const cv::Mat strokes = readImageBgr((dir / (c.view + ".strokes.png")).string());
    int blue_on_hair = 0, blue = 0, red_on_hair = 0, red = 0;
    for (int y = 0; y < strokes.rows; ++y)
      for (int x = 0; x < strokes.cols; ++x) {
        const cv::Vec3b v = strokes.at<cv::Vec3b>(y, x);
        const bool hair = mask.at<uint8_t>(y, x) > 0;
        if (v == cv::Vec3b(255, 0, 0)) ++blue, blue_on_hair += hair;
        if (v == cv::Vec3b(0, 0, 255)) ++red, red_on_hair += hair;
      }
    EXPECT_GT(blue, 20) << c.view;
    EXPECT_GT(red, 20) << c.view;
    EXPECT_GT(double(blue_on_hair) / blue, 0.97) << c.view;
    EXPECT_LT(double(red_on_hair) / red, 0.03) << c.view;
  }
  // Landmarks: the front views only; the true pose and camera project the ICT vertices.
  EXPECT_FALSE(fs::exists(t + "/180.landmarks.yaml"));
  const Landmarks lm = readLandmarks(t + "/000.landmarks.yaml");
  ASSERT_EQ(lm.points.size(), 68u);
  const Eigen::Vector3d nose = ictHead().vertices[ictHead().landmark_vertices[30]].cast<double>();
  const Eigen::Vector2d px = cams.find("000").project(pose.apply(nose));
  EXPECT_NEAR((px - lm.points[30]).norm(), 0.0, 1e-3);
  EXPECT_NEAR(px.x(), 90.0, 8.0);  // the face is centred (up to the jitter)
  EXPECT_NE(cams.find("000").roll_deg, 0.0);
  // The nose tip is seen in the front views, and the jaw's far end is not seen at 045.
  const std::string lm_text = readFile(t + "/045.landmarks.yaml");
  EXPECT_NE(lm_text.find("visible: ["), std::string::npos);
  // The true strands load with the core reader, in the template frame (cm, on the scalp).
  const Strands truth_strands = readUscData(t + "/strands.data");
  EXPECT_EQ(truth_strands.count(), 500u);
  const SynthHead head = loadSynthHead(t + "/head.obj", "", false);
  const HeadDistance sdf(head);
  size_t near_scalp = 0;
  for (size_t i = 0; i < truth_strands.count(); ++i)
    near_scalp += std::abs(sdf.distance(truth_strands.strand(i)[0])) < 0.05f;
  EXPECT_GT(near_scalp, 495u);
  // A procedural style renders its truth: no separate file of what was rendered.
  EXPECT_FALSE(fs::exists(t + "/rendered.data"));
  fs::remove_all(dir);
}

TEST(Capture, RealModelTruthKeepsWhatWasRendered) {
  // A "real model" of 20 strands (every 150th of a small bob), rendered densified to 600:
  // truth/strands.data is the file's strands, truth/rendered.data what the photos show.
  const fs::path dir =
      fs::temp_directory_path() / ("hairgraph_synth_test_real_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const HeadDistance sdf(ictHead());
  const Strands grown = growHairstyle(ictHead(), sdf, smallStyle("bob"), 5);
  Strands model;
  for (size_t i = 0; i < grown.count(); i += 150)
    model.add(std::vector<Eigen::Vector3f>(grown.strand(i), grown.strand(i) + grown.size(i)));
  ASSERT_EQ(model.count(), 20u);
  writeUscData((dir / "model.data").string(), model);
  SynthOptions o;
  o.hair_path = (dir / "model.data").string();
  o.strands = 600;
  o.width = 180;
  o.height = 240;
  o.azimuths = {0};
  o.render.supersample = 1;
  makeSyntheticCapture(o, (dir / "cap").string());
  const std::string t = (dir / "cap/truth").string();
  const Strands truth = readUscData(t + "/strands.data");
  const Strands rendered = readUscData(t + "/rendered.data");
  ASSERT_EQ(truth.count(), 20u);
  ASSERT_EQ(rendered.count(), 600u);
  for (size_t i = 0; i < truth.count(); ++i)
    for (size_t k = 0; k < truth.size(i); ++k) ASSERT_EQ(truth.strand(i)[k], rendered.strand(i)[k]);
  // The true mask is the rendered strands' footprint, not the file's: project both.
  const cv::Mat mask = readMask(t + "/000.mask.png");
  const Pose pose = readPose(t + "/pose.yaml");
  const Camera cam = readCameras(t + "/cameras.yaml").find("000");
  auto footprint = [&](const Strands& s) {
    cv::Mat m(mask.size(), CV_8UC1, cv::Scalar(0));
    for (size_t i = 0; i < s.count(); ++i)
      for (size_t k = 0; k + 1 < s.size(i); ++k)
        for (int f = 0; f <= 8; ++f) {
          const Eigen::Vector3f p =
              s.strand(i)[k] + (s.strand(i)[k + 1] - s.strand(i)[k]) * (f / 8.f);
          const Eigen::Vector2d px = cam.project(pose.apply(p.cast<double>()));
          const int x = int(std::floor(px.x())), y = int(std::floor(px.y()));
          if (x >= 0 && y >= 0 && x < m.cols && y < m.rows) m.at<uint8_t>(y, x) = 255;
        }
    cv::dilate(m, m, cv::Mat::ones(3, 3, CV_8UC1));
    cv::Mat both;
    cv::bitwise_and(m, mask, both);
    return double(cv::countNonZero(both)) / double(cv::countNonZero(mask));
  };
  const double by_rendered = footprint(rendered), by_file = footprint(truth);
  EXPECT_GT(by_rendered, 0.97);
  EXPECT_LT(by_file, 0.8 * by_rendered) << by_file << " " << by_rendered;
  fs::remove_all(dir);
}

TEST(Strokes, CorrectionLinesLieInTheWrongRegionsLargestFirst) {
  // True hair: a 200 x 300 block. Ours misses a 40 x 160 strip of it (needs blue), takes a
  // 30 x 120 strip of background (needs red) and a 2 px sliver (too thin for a line).
  cv::Mat truth = cv::Mat::zeros(480, 360, CV_8UC1), ours;
  truth(cv::Rect(80, 100, 200, 300)).setTo(255);
  ours = truth.clone();
  ours(cv::Rect(100, 150, 40, 160)).setTo(0);
  ours(cv::Rect(300, 200, 30, 120)).setTo(255);
  ours(cv::Rect(40, 100, 2, 200)).setTo(255);
  cv::Mat strokes = cv::Mat::zeros(truth.size(), CV_8UC3);
  cv::line(strokes, {200, 120}, {200, 300}, cv::Scalar(255, 0, 0), 4);  // an old hair stroke
  const cv::Mat old = strokes.clone();
  const CorrectionStats st = correctionStrokes(ours, truth, strokes, 4, 150);
  EXPECT_EQ(st.regions, 3u);  // the sliver counts, but no line fits in it
  EXPECT_EQ(st.blue, 1u);
  EXPECT_EQ(st.red, 1u);
  const cv::Mat missed = (truth > 0) & (ours == 0), extra = (ours > 0) & (truth == 0);
  int blue_in = 0, red_in = 0, wrong = 0;
  cv::Rect blue_box, red_box;
  for (int y = 0; y < strokes.rows; ++y)
    for (int x = 0; x < strokes.cols; ++x) {
      const cv::Vec3b v = strokes.at<cv::Vec3b>(y, x);
      if (v == old.at<cv::Vec3b>(y, x)) continue;
      const bool blue = v == cv::Vec3b(255, 0, 0), red = v == cv::Vec3b(0, 0, 255);
      if (blue && missed.at<uint8_t>(y, x)) {
        ++blue_in;
        blue_box |= cv::Rect(x, y, 1, 1);
      } else if (red && extra.at<uint8_t>(y, x)) {
        ++red_in;
        red_box |= cv::Rect(x, y, 1, 1);
      } else {
        ++wrong;
      }
    }
  EXPECT_EQ(wrong, 0);  // never on the wrong side, and only the palette's pure colours
  EXPECT_GT(blue_in, 200);
  EXPECT_GT(red_in, 200);
  // Along each region's long axis, most of its length.
  EXPECT_GT(blue_box.height, 100);
  EXPECT_GT(red_box.height, 70);
  // The old stroke stays where the new ones leave it.
  EXPECT_EQ(strokes.at<cv::Vec3b>(120, 200), cv::Vec3b(255, 0, 0));
  // At most max_strokes, the largest region first.
  cv::Mat one = cv::Mat::zeros(truth.size(), CV_8UC3);
  const CorrectionStats st1 = correctionStrokes(ours, truth, one, 1, 150);
  EXPECT_EQ(st1.blue, 1u);
  EXPECT_EQ(st1.red, 0u);
  cv::Mat small = cv::Mat::zeros(10, 10, CV_8UC3);
  EXPECT_THROW(correctionStrokes(ours, truth, small, 1, 150), Error);
}

TEST(Strokes, CorrectingABadCaptureIsAClearErrorAndWritesNothingBack) {
  const fs::path d =
      fs::temp_directory_path() / ("hairgraph_synth_test_correct_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "cap");
  cv::Mat strokes = cv::Mat::zeros(40, 30, CV_8UC3);
  writeImage((d / "cap/000.strokes.png").string(), strokes);
  auto message = [&](const std::string& cap, const std::string& masks, const std::string& out) {
    try {
      correctCapture(cap, masks, out, 2);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // No truth/: the error names the folder.
  EXPECT_NE(message((d / "cap").string(), (d / "masks").string(), (d / "out").string())
                .find((d / "cap/truth").string()),
            std::string::npos);
  // A view without the run's mask: the error names the mask and the view.
  cv::Mat truth = cv::Mat::zeros(40, 30, CV_8UC1);
  truth(cv::Rect(5, 5, 10, 20)).setTo(255);
  fs::create_directories(d / "cap/truth");
  writeImage((d / "cap/truth/000.mask.png").string(), truth);
  const std::string m = message((d / "cap").string(), (d / "masks").string(), (d / "out").string());
  EXPECT_NE(m.find("000.png"), std::string::npos);
  EXPECT_NE(m.find("view 000"), std::string::npos);
  // --out the capture itself: refused before anything is written; the strokes are intact.
  EXPECT_NE(message((d / "cap").string(), (d / "masks").string(), (d / "cap").string())
                .find("must not be the capture"),
            std::string::npos);
  EXPECT_EQ(cv::countNonZero(readImage((d / "cap/000.strokes.png").string()).reshape(1)), 0);
  fs::remove_all(d);
}

}  // namespace
}  // namespace hairgraph
