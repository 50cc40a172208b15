#include "hairgraph/image.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "hairgraph/orient_map.h"
#include "hairgraph/paths.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

using namespace hairgraph;

namespace {
cv::Mat pattern(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      m.at<cv::Vec3b>(r, c) = cv::Vec3b(uchar(c * 5), uchar(r * 7), uchar(200));
  return m;
}
}  // namespace

TEST(Image, PngRoundTripKeepsBgr) {
  detail::TempDir d;
  cv::Mat m = pattern(31, 17);
  writeImage(d.file("a.png"), m);
  cv::Mat r = readImage(d.file("a.png"));
  ASSERT_EQ(r.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(r, m, cv::NORM_INF), 0.0);
  EXPECT_EQ(imageSize(d.file("a.png")), cv::Size(31, 17));
  cv::Mat g(5, 4, CV_8UC1, cv::Scalar(77));
  writeImage(d.file("g.png"), g);
  cv::Mat rg = readImage(d.file("g.png"));
  ASSERT_EQ(rg.type(), CV_8UC1);
  EXPECT_EQ(rg.at<uchar>(2, 2), 77);
  EXPECT_EQ(readImageBgr(d.file("g.png")).type(), CV_8UC3);
}

TEST(Image, JpegRoundTripIsClose) {
  detail::TempDir d;
  cv::Mat m(40, 40, CV_8UC3, cv::Scalar(10, 120, 230));
  writeImage(d.file("a.jpg"), m);
  cv::Mat r = readImage(d.file("a.jpg"));
  ASSERT_EQ(r.type(), CV_8UC3);
  EXPECT_LT(cv::norm(r, m, cv::NORM_INF), 6.0);
  EXPECT_GT(r.at<cv::Vec3b>(5, 5)[2], 200);  // red stays in channel 2 (BGR)
}

TEST(Image, ExrFloatRoundTrip) {
  detail::TempDir d;
  cv::Mat m(6, 9, CV_32FC1);
  for (int i = 0; i < m.rows * m.cols; ++i) m.at<float>(i) = float(i) * 0.37f - 3.f;
  writeImage(d.file("f.exr"), m);
  cv::Mat r = readImage(d.file("f.exr"));
  ASSERT_EQ(r.type(), CV_32FC1);
  EXPECT_EQ(cv::norm(r, m, cv::NORM_INF), 0.0);
}

TEST(Image, ExifOrientationApplied) {
  // A 4x2 image stored with Orientation 6 (rotate 90 CW to display) reads as 2x4.
  detail::TempDir d;
  const std::string p = d.file("o.jpg");
  {
    auto out = OIIO::ImageOutput::create(p);
    OIIO::ImageSpec spec(40, 20, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("Orientation", 6);
    std::vector<unsigned char> px(40 * 20 * 3, 0);
    for (int r = 0; r < 20; ++r)
      for (int c = 0; c < 10; ++c) px[(r * 40 + c) * 3] = 255;  // left quarter red
    ASSERT_TRUE(out->open(p, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  cv::Mat r = readImage(p);
  EXPECT_EQ(r.cols, 20);
  EXPECT_EQ(r.rows, 40);
  EXPECT_EQ(imageSize(p), cv::Size(20, 40));
  // Rotating 90 deg clockwise moves the stored left edge to the top.
  EXPECT_GT(r.at<cv::Vec3b>(2, 10)[2], 200);
  EXPECT_LT(r.at<cv::Vec3b>(37, 10)[2], 50);
}

// A long-lived process (the studio) rewrites a capture's files and reads them again: the read
// must see the new file, never a cached header of the old one (a stale 100x100 header on a
// 240x180 file once overran the pixel buffer).
TEST(Image, RewrittenFileReadsAnew) {
  detail::TempDir d;
  const std::string p = d.file("s.png");
  writeImage(p, pattern(100, 100));
  ASSERT_EQ(readImage(p).size(), cv::Size(100, 100));
  const cv::Mat bigger = pattern(180, 240);
  writeImage(p, bigger);
  const cv::Mat r = readImage(p);
  ASSERT_EQ(r.size(), cv::Size(180, 240));
  EXPECT_EQ(cv::norm(r, bigger, cv::NORM_INF), 0.0);
  const cv::Mat grey(50, 30, CV_8UC1, cv::Scalar(9));
  writeImage(p, grey);
  const cv::Mat g = readImage(p);
  ASSERT_EQ(g.type(), CV_8UC1);
  EXPECT_EQ(g.size(), cv::Size(30, 50));
  EXPECT_EQ(g.at<uchar>(40, 20), 9);
}

TEST(Image, MaskThresholds) {
  detail::TempDir d;
  cv::Mat m(3, 3, CV_8UC1);
  for (int i = 0; i < 9; ++i) m.at<uchar>(i) = uchar(i * 30);  // 0..240
  writeImage(d.file("m.png"), m);
  cv::Mat r = readMask(d.file("m.png"));
  ASSERT_EQ(r.type(), CV_8UC1);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(r.at<uchar>(i), i * 30 >= 128 ? 255 : 0) << i;
}

TEST(Image, BadFilesAreErrors) {
  detail::TempDir d;
  writeImage(d.file("a.png"), pattern(64, 64));
  detail::truncateCopy(d.file("a.png"), d.file("t.png"), 100);
  writeFileAtomic(d.file("junk.png"), "this is not a png at all");
  EXPECT_THROW(readImage(d.file("missing.png")), Error);
  EXPECT_THROW(readImage(d.file("t.png")), Error);
  EXPECT_THROW(readImage(d.file("junk.png")), Error);
  // The same through core's JPEG reader: a photo cut short is an error, not a grey half.
  writeImage(d.file("a.jpg"), pattern(64, 64));
  detail::truncateCopy(d.file("a.jpg"), d.file("t.jpg"), 200);
  EXPECT_THROW(readImage(d.file("t.jpg")), Error);
  EXPECT_THROW(readImageBgr(d.file("t.jpg")), Error);
  EXPECT_THROW(readMask(d.file("junk.png")), Error);
  EXPECT_THROW(imageSize(d.file("junk.png")), Error);
  EXPECT_THROW(writeImage(d.file("x.png"), cv::Mat()), Error);
  try {
    readImage(d.file("junk.png"));
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.png"), std::string::npos);
  }
}

// A photo cut short anywhere (a copy or upload that stopped) is an error naming it: libjpeg
// itself only warns and fills the missing rows with grey, which once passed silently into a
// whole run. Also through OpenImageIO, which reads the photos with an EXIF rotation.
TEST(Image, EveryCutOffPhotoIsAnError) {
  detail::TempDir d;
  for (const int orientation : {1, 6}) {
    const std::string p = d.file("p" + std::to_string(orientation) + ".jpg");
    {
      auto out = OIIO::ImageOutput::create(p);
      OIIO::ImageSpec spec(160, 120, 3, OIIO::TypeDesc::UINT8);
      if (orientation != 1) spec.attribute("Orientation", orientation);
      const cv::Mat m = pattern(160, 120);
      ASSERT_TRUE(out->open(p, spec));
      ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, m.data));
      out->close();
    }
    ASSERT_NO_THROW(readImage(p));
    const size_t size = std::filesystem::file_size(p);
    // The last two bytes are the end-of-image marker after the last pixel.
    for (size_t n = 0; n + 2 < size; n += 97) {
      const std::string cut = d.file("cut.jpg");
      detail::truncateCopy(p, cut, n);
      try {
        readImage(cut);
        ADD_FAILURE() << "orientation " << orientation << ": cut at " << n << " of " << size
                      << " read";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("cut.jpg"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(OrientMap, RoundTripAndPicture) {
  detail::TempDir d;
  OrientMap m;
  m.angle.create(20, 30, CV_32F);
  m.confidence.create(20, 30, CV_32F);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 30; ++c) {
      m.angle.at<float>(r, c) = float(std::fmod((r * 30 + c) * 0.01, M_PI));
      m.confidence.at<float>(r, c) = c < 5 ? 0.f : float(c);
    }
  writeOrientMap(d.file("o.exr"), m);
  OrientMap r = readOrientMap(d.file("o.exr"));
  EXPECT_EQ(cv::norm(r.angle, m.angle, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(r.confidence, m.confidence, cv::NORM_INF), 0.0);
  writeOrientPicture(d.file("o.png"), m);
  cv::Mat p = readImage(d.file("o.png"));
  ASSERT_EQ(p.type(), CV_8UC3);
  EXPECT_EQ(p.size(), m.angle.size());
  EXPECT_EQ(p.at<cv::Vec3b>(3, 2), cv::Vec3b(0, 0, 0));  // no confidence -> black
  // angle 0 -> hue 0 = red; angle pi/2 -> hue 180 = cyan.
  OrientMap h;
  h.angle = (cv::Mat_<float>(1, 2) << 0.f, float(M_PI / 2));
  h.confidence = (cv::Mat_<float>(1, 2) << 1.f, 1.f);
  writeOrientPicture(d.file("h.png"), h, 1.0);
  cv::Mat q = readImage(d.file("h.png"));
  EXPECT_EQ(q.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(q.at<cv::Vec3b>(0, 1), cv::Vec3b(255, 255, 0));
}

TEST(OrientMap, ForeignExrIsError) {
  detail::TempDir d;
  cv::Mat f(4, 4, CV_32FC1, cv::Scalar(1));
  writeImage(d.file("plain.exr"), f);
  EXPECT_THROW(readOrientMap(d.file("plain.exr")), Error);
  // Right channels but no version attribute.
  {
    auto out = OIIO::ImageOutput::create("exr");
    OIIO::ImageSpec spec(4, 4, 2, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"angle", "confidence"};
    std::vector<float> px(32, 0.5f);
    ASSERT_TRUE(out->open(d.file("nover.exr"), spec));
    out->write_image(OIIO::TypeDesc::FLOAT, px.data());
    out->close();
  }
  EXPECT_THROW(readOrientMap(d.file("nover.exr")), Error);
  OrientMap m;
  m.angle = cv::Mat(50, 50, CV_32F, cv::Scalar(1));
  m.confidence = cv::Mat(50, 50, CV_32F, cv::Scalar(1));
  writeOrientMap(d.file("ok.exr"), m);
  detail::truncateCopy(d.file("ok.exr"), d.file("t.exr"), readFile(d.file("ok.exr")).size() / 2);
  EXPECT_THROW(readOrientMap(d.file("t.exr")), Error);
  EXPECT_THROW(readOrientMap(d.file("missing.exr")), Error);
  writeFileAtomic(d.file("junk.exr"), "garbage");
  EXPECT_THROW(readOrientMap(d.file("junk.exr")), Error);
}

// ---- core's own PNG/JPEG/EXR codecs against OpenImageIO, which wrote and read them before ----

namespace {
// Decodes a file with OpenImageIO as core did before it had its own codecs (RGB order).
cv::Mat oiioPixels(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  const OIIO::ImageSpec spec = in->spec();
  const int keep = spec.nchannels >= 3 ? 3 : 1;
  cv::Mat m(spec.height, spec.width, CV_8UC(keep));
  if (!in->read_image(0, 0, 0, keep, OIIO::TypeDesc::UINT8, m.data)) return {};
  return m;
}
cv::Mat toRgb(const cv::Mat& bgr) {
  cv::Mat rgb;
  if (bgr.channels() == 3)
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  else
    rgb = bgr;
  return rgb;
}
// Writes with OpenImageIO as core's writeImage did (zlib level 1, SUB filter).
void oiioWritePng(const std::string& path, const cv::Mat& rgb) {
  auto out = OIIO::ImageOutput::create(path);
  OIIO::ImageSpec spec(rgb.cols, rgb.rows, rgb.channels(), OIIO::TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", 1);
  spec.attribute("png:filter", 0x10);
  ASSERT_TRUE(out && out->open(path, spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, rgb.data));
  ASSERT_TRUE(out->close());
}
}  // namespace

TEST(ImageCodecs, PngBytesAreOpenImageIOs) {
  detail::TempDir d;
  // A photo-like picture (several IDAT chunks) and a grey mask.
  cv::Mat noise(300, 220, CV_8UC3);
  cv::randu(noise, 0, 256);
  cv::Mat grey(97, 61, CV_8UC1, cv::Scalar(0));
  cv::circle(grey, {30, 40}, 20, cv::Scalar(255), -1);
  for (const cv::Mat& m : {noise, pattern(31, 17), grey}) {
    writeImage(d.file("ours.png"), m);
    oiioWritePng(d.file("oiio.png"), toRgb(m));
    EXPECT_EQ(readFile(d.file("ours.png")), readFile(d.file("oiio.png"))) << m.size();
  }
}

// A picture (writePicture) is a stored PNG: the same pixels as writeImage's compressed one,
// read back by us and by OpenImageIO, in a file of at least the raw pixels' size.
TEST(ImageCodecs, PicturesAreStoredPngsOfTheSamePixels) {
  detail::TempDir d;
  const cv::Mat photo = readImage("samples/bob/045.jpg");
  cv::Mat grey;
  cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
  for (const cv::Mat& m : {photo, grey, pattern(31, 17)}) {
    writeImage(d.file("packed.png"), m);
    writePicture(d.file("stored.png"), m);
    const cv::Mat ours = readImage(d.file("stored.png"));
    ASSERT_EQ(ours.type(), m.type()) << m.size();
    EXPECT_EQ(cv::norm(ours, m, cv::NORM_INF), 0.0) << m.size();
    EXPECT_EQ(cv::norm(toRgb(m), oiioPixels(d.file("stored.png")), cv::NORM_INF), 0.0) << m.size();
    const auto stored = std::filesystem::file_size(d.file("stored.png"));
    EXPECT_GE(stored, m.total() * m.elemSize()) << m.size();
    if (m.rows > 100) {
      EXPECT_GT(stored, std::filesystem::file_size(d.file("packed.png"))) << m.size();
    }
  }
}

TEST(ImageCodecs, SamplePhotosDecodeAsOpenImageIODecodesThem) {
  int n = 0;
  for (const char* v : {"000", "045", "180", "315"}) {
    const std::string p = std::string("samples/bob/") + v + ".jpg";
    const cv::Mat ours = readImage(p), theirs = oiioPixels(p);
    ASSERT_FALSE(theirs.empty()) << p;
    ASSERT_EQ(ours.size(), theirs.size()) << p;
    EXPECT_EQ(cv::norm(toRgb(ours), theirs, cv::NORM_INF), 0.0) << p;
    EXPECT_EQ(imageSize(p), ours.size()) << p;
    ++n;
    const std::string s = std::string("samples/bob/") + v + ".strokes.png";
    EXPECT_EQ(cv::norm(toRgb(readImage(s)), oiioPixels(s), cv::NORM_INF), 0.0) << s;
  }
  EXPECT_EQ(n, 4);
}

TEST(ImageCodecs, GreyJpegAndAlphaPngReadAsOpenImageIOReadsThem) {
  detail::TempDir d;
  // A grey JPEG (written by OpenImageIO through writeImage's module).
  cv::Mat g(40, 56, CV_8UC1);
  cv::randu(g, 0, 256);
  writeImage(d.file("g.jpg"), g);
  const cv::Mat gj = readImage(d.file("g.jpg"));
  ASSERT_EQ(gj.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(gj, oiioPixels(d.file("g.jpg")), cv::NORM_INF), 0.0);
  // RGBA PNGs: an opaque one is read natively, a translucent one goes to OpenImageIO, which
  // premultiplies; both must read as OpenImageIO reads them.
  cv::Mat rgba(20, 30, CV_8UC4);
  cv::randu(rgba, 0, 256);
  cv::Mat opaque = rgba.clone();
  opaque.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) { p[3] = 255; });
  for (const cv::Mat& m : {opaque, rgba}) {
    writeImage(d.file("a.png"), m);
    const cv::Mat r = readImage(d.file("a.png"));
    ASSERT_EQ(r.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(toRgb(r), oiioPixels(d.file("a.png")), cv::NORM_INF), 0.0);
  }
  cv::Mat back = readImage(d.file("a.png"));      // translucent: colour * alpha / 255
  const cv::Vec4b px = rgba.at<cv::Vec4b>(3, 4);  // BGRA as written
  EXPECT_NEAR(back.at<cv::Vec3b>(3, 4)[2], px[2] * px[3] / 255.0, 1.0);
}

TEST(ImageCodecs, OrientMapFilesReadBothWays) {
  detail::TempDir d;
  OrientMap m;
  m.angle.create(12, 17, CV_32F);
  m.confidence.create(12, 17, CV_32F);
  cv::randu(m.angle, 0, float(M_PI));
  cv::randu(m.confidence, 0, 3);
  writeOrientMap(d.file("ours.exr"), m);
  // OpenImageIO sees our file as the one it wrote: the channels and the version attribute.
  {
    auto in = OIIO::ImageInput::open(d.file("ours.exr"));
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    ASSERT_EQ(spec.nchannels, 2);
    EXPECT_EQ(spec.channel_name(0), "angle");
    EXPECT_EQ(spec.channel_name(1), "confidence");
    EXPECT_EQ(spec.get_int_attribute("hairgraph:orient_map_version", 0), 1);
    EXPECT_EQ(spec.get_string_attribute("compression"), "none");
    std::vector<float> px(12 * 17 * 2);
    ASSERT_TRUE(in->read_image(0, 0, 0, 2, OIIO::TypeDesc::FLOAT, px.data()));
    EXPECT_EQ(px[(5 * 17 + 3) * 2], m.angle.at<float>(5, 3));
    EXPECT_EQ(px[(5 * 17 + 3) * 2 + 1], m.confidence.at<float>(5, 3));
  }
  // A half-float map written by OpenImageIO (as hairgraph-synth writes the truth) reads here.
  {
    auto out = OIIO::ImageOutput::create("exr");
    OIIO::ImageSpec spec(17, 12, 2, OIIO::TypeDesc::HALF);
    spec.channelnames = {"angle", "confidence"};
    spec.attribute("hairgraph:orient_map_version", 1);
    std::vector<float> px(12 * 17 * 2);
    for (size_t i = 0; i < px.size(); ++i) px[i] = float(i % 7) * 0.25f;
    ASSERT_TRUE(out->open(d.file("half.exr"), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    out->close();
    const OrientMap h = readOrientMap(d.file("half.exr"));
    ASSERT_EQ(h.angle.size(), cv::Size(17, 12));
    EXPECT_EQ(h.angle.at<float>(2, 5), px[(2 * 17 + 5) * 2]);
    EXPECT_EQ(h.confidence.at<float>(2, 5), px[(2 * 17 + 5) * 2 + 1]);
  }
}

TEST(ImageCodecs, OrientMapFastReadIsTheLibrarysRead) {
  // readOrientMap reads its own scanline form through OpenEXR's core API; the values are
  // Imf::InputFile's bit for bit: every orientation map of samples/bob's truth (half floats,
  // zip, written by OpenImageIO), our RLE files of odd sizes (the last chunk short) with odd
  // values, and a half map of three channels. A truncated file falls back and still throws.
  detail::TempDir d;
  std::vector<std::string> files;
  const std::string truth = std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob/truth/";
  for (int az = 0; az < 360; az += 45) {
    char name[16];
    std::snprintf(name, sizeof name, "%03d.orient.exr", az);
    if (std::filesystem::exists(truth + name)) files.push_back(truth + name);
  }
  for (const cv::Size s :
       {cv::Size(17, 12), cv::Size(540, 720), cv::Size(1, 1), cv::Size(33, 47)}) {
    OrientMap m;
    m.angle.create(s, CV_32F);
    m.confidence.create(s, CV_32F);
    cv::randu(m.angle, 0, float(M_PI));
    cv::randu(m.confidence, 0, 3);
    m.confidence.at<float>(0, 0) = 1e-40f;
    m.angle.at<float>(s.height - 1, s.width - 1) = -0.f;
    files.push_back(d.file("ours" + std::to_string(s.width) + ".exr"));
    writeOrientMap(files.back(), m);
  }
  {
    auto out = OIIO::ImageOutput::create("exr");
    OIIO::ImageSpec spec(19, 23, 3, OIIO::TypeDesc::HALF);
    spec.channelnames = {"angle", "confidence", "extra"};
    spec.attribute("hairgraph:orient_map_version", 1);
    std::vector<float> px(19 * 23 * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = float(i % 11) * 0.125f;
    ASSERT_TRUE(out->open(d.file("three.exr"), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    out->close();
    files.push_back(d.file("three.exr"));
  }
  for (const auto& f : files) {
    const OrientMap a = readOrientMap(f), b = detail::readOrientMapImf(f);
    ASSERT_EQ(a.angle.size(), b.angle.size()) << f;
    EXPECT_EQ(std::memcmp(a.angle.data, b.angle.data, a.angle.total() * 4), 0) << f;
    EXPECT_EQ(std::memcmp(a.confidence.data, b.confidence.data, a.confidence.total() * 4), 0) << f;
  }
  const std::string bytes = readFile(files.back());
  writeFileAtomic(d.file("cut.exr"), bytes.substr(0, bytes.size() * 2 / 3));
  EXPECT_THROW(readOrientMap(d.file("cut.exr")), Error);
}
