// Landmark detection tests: a real photo (Debian's skimage astronaut), coordinate
// conventions under known image transforms, the no-face case, and (when the synthetic
// samples exist) the video trick against true landmarks.
#include "landmarks.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "flat_predictor.h"
#include "hairgraph/dlib_models.h"
#include "hairgraph/face_detect.h"
#include "hairgraph/node.h"

using namespace hairgraph;

namespace {

const char* kAstronaut = "/usr/lib/python3/dist-packages/skimage/data/astronaut.png";

Eigen::Vector2d mean(const Landmarks& lm, int a, int b) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int i = a; i <= b; ++i) m += lm.points[i];
  return m / (b - a + 1);
}

}  // namespace

TEST(Landmarks, RealPhoto) {
  if (!std::filesystem::exists(kAstronaut)) GTEST_SKIP() << "python3-skimage not installed";
  const cv::Mat img = cv::imread(kAstronaut, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  LandmarkOptions opt;
  auto r = detectLandmarks(img, opt);
  ASSERT_TRUE(r.has_value());
  const Landmarks& lm = r->landmarks;
  ASSERT_EQ(lm.points.size(), 68u);
  // Anatomy: the subject's right eye (36-41) is on the image's left, eyes above the nose tip
  // above the mouth, everything inside the (slightly grown) face box.
  const Eigen::Vector2d reye = mean(lm, 36, 41), leye = mean(lm, 42, 47), mouth = mean(lm, 48, 67);
  EXPECT_LT(reye.x(), leye.x());
  EXPECT_LT(reye.y(), lm.points[30].y());
  EXPECT_LT(lm.points[30].y(), mouth.y());
  EXPECT_GT(lm.points[30].x(), reye.x());
  EXPECT_LT(lm.points[30].x(), leye.x());
  const cv::Rect2d grown(r->face.x - 0.3 * r->face.width, r->face.y - 0.3 * r->face.height,
                         1.6 * r->face.width, 1.6 * r->face.height);
  for (const auto& p : lm.points) EXPECT_TRUE(grown.contains(cv::Point2d(p.x(), p.y())));
  EXPECT_GT(lm.confidence, 0.5);
  std::cout << "astronaut: face " << r->face.width << " px, spread " << r->spread
            << " of face, confidence " << lm.confidence << ", video vs single shot RMS "
            << landmarkRms(lm, r->single_shot) << " px\n";
  EXPECT_LT(landmarkRms(lm, r->single_shot), 0.05 * r->face.width);
  if (const char* out = std::getenv("HAIRGRAPH_LANDMARK_PICTURE"))
    cv::imwrite(out, drawLandmarks(img, lm));
}

TEST(Landmarks, CoordinatesFollowImageTransforms) {
  if (!std::filesystem::exists(kAstronaut)) GTEST_SKIP() << "python3-skimage not installed";
  const cv::Mat img = cv::imread(kAstronaut, cv::IMREAD_COLOR);
  LandmarkOptions opt;
  opt.jitter_crops = 32;
  auto base = detectLandmarks(img, opt);
  ASSERT_TRUE(base.has_value());
  // Shift by (37, 23) pixels on a larger canvas, and scale by 1.5.
  cv::Mat shifted(img.rows + 60, img.cols + 60, CV_8UC3, cv::Scalar(0, 0, 0));
  img.copyTo(shifted(cv::Rect(37, 23, img.cols, img.rows)));
  cv::copyMakeBorder(img, shifted, 23, 37, 37, 23, cv::BORDER_REPLICATE);
  auto s = detectLandmarks(shifted, opt);
  ASSERT_TRUE(s.has_value());
  Landmarks expect = base->landmarks;
  for (auto& p : expect.points) p += Eigen::Vector2d(37, 23);
  EXPECT_LT(landmarkRms(s->landmarks, expect), 1.5);
  cv::Mat big;
  cv::resize(img, big, cv::Size(), 1.5, 1.5, cv::INTER_CUBIC);
  auto z = detectLandmarks(big, opt);
  ASSERT_TRUE(z.has_value());
  expect = base->landmarks;
  for (auto& p : expect.points) p *= 1.5;
  EXPECT_LT(landmarkRms(z->landmarks, expect), 1.5 * 1.5);
}

TEST(Landmarks, NoFace) {
  cv::Mat img(480, 360, CV_8UC3, cv::Scalar(120, 140, 160));
  cv::circle(img, cv::Point(180, 200), 80, cv::Scalar(40, 50, 60), cv::FILLED);
  EXPECT_FALSE(detectLandmarks(img, LandmarkOptions{}).has_value());
  const std::string msg = noFaceMessage("045", "x/045.png");
  EXPECT_NE(msg.find("045.landmarks.yaml"), std::string::npos);
  EXPECT_NE(msg.find("no face"), std::string::npos);
}

TEST(Landmarks, BadModelFile) {
  LandmarkOptions opt;
  opt.model = "/nonexistent/model.dat";
  EXPECT_THROW(detectLandmarks(cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 0, 0)), opt), Error);
}

// The detector the build decoded once (dlib_models.h) is dlib's model, bit for bit, and
// every thread gets its own copy of it.
TEST(FaceDetector, BuildCopyIsDlibsModel) {
  ASSERT_TRUE(std::filesystem::exists(faceDetectorDataPath()))
      << faceDetectorDataPath() << " is missing: the build target hairgraph_dlib_models "
      << "writes it";
  std::ostringstream mine, dlibs;
  dlib::serialize(threadFaceDetector(), mine);
  dlib::serialize(dlib::get_frontal_face_detector(), dlibs);
  EXPECT_GT(threadFaceDetector().num_detectors(), 0u);
  EXPECT_EQ(mine.str(), dlibs.str());
  const dlib::frontal_face_detector* other = nullptr;
  std::thread([&] { other = &threadFaceDetector(); }).join();
  EXPECT_NE(other, &threadFaceDetector());
}

// The build's fast copy of the shape predictor (dlib_models.h) gives dlib's model bit for bit,
// and a damaged copy is refused (the model then loads the slow way).
TEST(ShapeModel, FastCopyIsDlibsModel) {
  const std::string model = kDefaultShapeModel;
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "libdlib-data not installed";
  const std::string fast = fastShapeModelPath(model);
  ASSERT_TRUE(std::filesystem::exists(fast))
      << fast << " is missing: the build target hairgraph_dlib_models writes it";
  dlib::shape_predictor quick, slow;
  ASSERT_TRUE(detail::readFastShapeModel(fast, model, &quick));
  dlib::deserialize(model) >> slow;
  std::ostringstream a, b;
  dlib::serialize(quick, a);
  dlib::serialize(slow, b);
  EXPECT_EQ(a.str().size(), b.str().size());
  EXPECT_TRUE(a.str() == b.str());

  // Truncated, or made of another file: refused.
  const std::string dir = ::testing::TempDir();
  const std::string cut = dir + "/cut.hgsp";
  {
    std::ifstream in(fast, std::ios::binary);
    std::string head(1 << 20, '\0');
    in.read(head.data(), std::streamsize(head.size()));
    std::ofstream(cut, std::ios::binary).write(head.data(), std::streamsize(head.size()));
  }
  dlib::shape_predictor none;
  EXPECT_FALSE(detail::readFastShapeModel(cut, model, &none));
  EXPECT_FALSE(detail::readFastShapeModel(fast, kAstronaut, &none));
  std::filesystem::remove(cut);
}

// The flat predictor (flat_predictor.h) gives dlib's points bit for bit: on the real photo's
// face box, on jittered and zoomed boxes as the video trick makes them, and on boxes that
// reach past the image (feature pixels outside read 0).
TEST(ShapeModel, FlatPredictorGivesDlibsPoints) {
  const std::string model = kDefaultShapeModel;
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "libdlib-data not installed";
  if (!std::filesystem::exists(kAstronaut)) GTEST_SKIP() << "python3-skimage not installed";
  dlib::shape_predictor dlibs;
  loadShapeModel(model, &dlibs);
  const detail::FlatShapePredictor flat(loadShapeModelParts(model));
  ASSERT_EQ(flat.num_parts(), dlibs.num_parts());
  cv::Mat grey = cv::imread(kAstronaut, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(grey.empty());
  dlib::cv_image<unsigned char> img(grey);
  std::vector<dlib::rect_detection> faces;
  threadFaceDetector()(img, faces);
  ASSERT_FALSE(faces.empty());
  const dlib::rectangle face = faces[0].rect;
  std::vector<dlib::rectangle> boxes = {
      face, dlib::rectangle(-40, -30, 120, 140),
      dlib::rectangle(grey.cols - 90, grey.rows - 60, grey.cols + 70, grey.rows + 100)};
  for (int k = 0; k < 24; ++k) {
    const long dx = (k % 5 - 2) * 7, dy = (k % 3 - 1) * 9, grow = (k % 4 - 1) * 11;
    boxes.emplace_back(face.left() + dx - grow, face.top() + dy - grow, face.right() + dx + grow,
                       face.bottom() + dy + grow);
  }
  const dlib::full_object_detection ref = dlibs(img, face);
  size_t moved = 0;
  for (const auto& box : boxes) {
    const dlib::full_object_detection a = dlibs(img, box), b = flat(img, box);
    ASSERT_EQ(a.num_parts(), b.num_parts());
    EXPECT_EQ(a.get_rect(), b.get_rect());
    for (unsigned long i = 0; i < a.num_parts(); ++i) {
      EXPECT_EQ(a.part(i), b.part(i)) << "part " << i << " of box " << box;
      // The shapes differ from box to box: the comparison is not of the mean shape alone.
      if (a.part(i) != ref.part(i)) ++moved;
    }
  }
  EXPECT_GT(moved, 68u * 10);
}

// detectFaces (face_detect.h) answers as the detector does, searches an image once per
// process, and tells images apart by every pixel: segment's search of a front view serves
// landmarks' search of the same photo.
TEST(FaceSearch, RemembersExactlyTheImagesSearched) {
  if (!std::filesystem::exists(kAstronaut)) GTEST_SKIP() << "python3-skimage not installed";
  cv::Mat grey = cv::imread(kAstronaut, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(grey.empty());
  auto direct = [](const cv::Mat& g) {
    dlib::cv_image<unsigned char> img(g);
    std::vector<dlib::rect_detection> faces;
    threadFaceDetector()(img, faces);
    return faces;
  };
  auto same = [](const std::vector<dlib::rect_detection>& a,
                 const std::vector<dlib::rect_detection>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].rect != b[i].rect || a[i].detection_confidence != b[i].detection_confidence ||
          a[i].weight_index != b[i].weight_index)
        return false;
    return true;
  };
  const auto truth = direct(grey);
  ASSERT_FALSE(truth.empty());
  std::vector<FaceHit> hits;
  // A crop of the photo, so that no earlier test has searched it in this process.
  const cv::Mat face = grey(cv::Rect(0, 0, grey.cols - 3, grey.rows - 5)).clone();
  const auto face_truth = direct(face);
  const uint64_t key = faceSearchKey(face);
  EXPECT_FALSE(findFaceHits(key, &hits));
  EXPECT_TRUE(same(detectFaces(face), face_truth));
  ASSERT_TRUE(findFaceHits(key, &hits));
  EXPECT_EQ(hits.size(), face_truth.size());
  EXPECT_TRUE(same(detectFaces(face), face_truth));  // from the memo
  // A view of the same pixels with another stride has the same key.
  cv::Mat wide(face.rows, face.cols + 16, CV_8U, cv::Scalar(7));
  face.copyTo(wide(cv::Rect(0, 0, face.cols, face.rows)));
  EXPECT_EQ(faceSearchKey(wide(cv::Rect(0, 0, face.cols, face.rows))), key);
  EXPECT_TRUE(same(detectFaces(wide(cv::Rect(0, 0, face.cols, face.rows))), face_truth));
  // One pixel changed, or the face painted over: another image, searched again.
  cv::Mat other = face.clone();
  other.at<uint8_t>(100, 100) ^= 1;
  EXPECT_NE(faceSearchKey(other), key);
  cv::Mat blank = face.clone();
  blank(cv::Rect(truth[0].rect.left(), truth[0].rect.top(), truth[0].rect.width(),
                 truth[0].rect.height()) &
        cv::Rect(0, 0, blank.cols, blank.rows))
      .setTo(128);
  EXPECT_TRUE(same(detectFaces(blank), direct(blank)));
  EXPECT_FALSE(same(detectFaces(blank), face_truth));
  EXPECT_THROW(faceSearchKey(cv::Mat(4, 4, CV_8UC3)), Error);
}
