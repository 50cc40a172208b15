// Capture folders: the default scan, capture.yaml, and the errors.
#include "hairgraph/capture.h"

#include "helpers.h"

namespace hairgraph::test {
namespace {

std::string loadError(const std::string& dir) {
  try {
    Capture::load(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Capture, ScansViewsByAzimuthWithOptionalFiles) {
  TempDir d;
  makeCapture(d / "c", {"315", "000", "045"});
  writeGrey(d / "c/045.strokes.png", 16, 8, [](int, int) { return 0; });
  writeGrey(d / "c/000.mask.png", 16, 8, [](int, int) { return 255; });
  writeText(d / "c/315.landmarks.yaml", "points: []\n");
  writeText(d / "c/pose.yaml", "s: 1\n");
  writeText(d / "c/notes.txt", "ignored\n");
  Capture c = Capture::load(d / "c");
  ASSERT_EQ(c.views.size(), 3u);
  EXPECT_EQ(c.views[0].view.name, "000");
  EXPECT_EQ(c.views[1].view.azimuth_deg, 45.0);
  EXPECT_EQ(c.views[2].view.name, "315");
  EXPECT_EQ(c.views[1].strokes, c.dir + "/045.strokes.png");
  EXPECT_EQ(c.views[0].mask, c.dir + "/000.mask.png");
  EXPECT_EQ(c.views[2].landmarks, c.dir + "/315.landmarks.yaml");
  EXPECT_TRUE(c.views[0].strokes.empty());
  EXPECT_EQ(c.pose, c.dir + "/pose.yaml");
  EXPECT_TRUE(c.cameras.empty());
  EXPECT_EQ(c.width, 16);
  EXPECT_EQ(c.height, 8);
}

TEST(Capture, CaptureYamlGivesNamesAndAngles) {
  TempDir d;
  fs::create_directories(d / "c");
  writeGrey(d / "c/front.png", 16, 8, [](int, int) { return 1; });
  writeGrey(d / "c/side.png", 16, 8, [](int, int) { return 2; });
  writeGrey(d / "c/side_strokes.png", 16, 8, [](int, int) { return 0; });
  writeText(d / "c/capture.yaml",
            "views:\n  - { name: side, image: side.png, azimuth: 90, strokes: side_strokes.png }\n"
            "  - { name: front, image: front.png, azimuth: 0 }\n");
  Capture c = Capture::load(d / "c");
  ASSERT_EQ(c.views.size(), 2u);
  EXPECT_EQ(c.views[0].view.name, "front");
  EXPECT_EQ(c.views[1].view.azimuth_deg, 90.0);
  EXPECT_EQ(c.views[1].strokes, c.dir + "/side_strokes.png");
}

TEST(Capture, MissingFolderAndNoViews) {
  TempDir d;
  EXPECT_NE(loadError(d / "nope").find("does not exist"), std::string::npos);
  fs::create_directories(d / "empty");
  EXPECT_NE(loadError(d / "empty").find("has no views"), std::string::npos);
}

TEST(Capture, DuplicateViews) {
  TempDir d;
  makeCapture(d / "c", {"000", "045"});
  writeGrey(d / "c/045.jpg", 16, 8, [](int, int) { return 9; });
  EXPECT_NE(loadError(d / "c").find("duplicate view 045"), std::string::npos) << loadError(d / "c");
  fs::create_directories(d / "y");
  writeGrey(d / "y/a.png", 16, 8, [](int, int) { return 9; });
  writeText(d / "y/capture.yaml",
            "views:\n  - { name: a, image: a.png, azimuth: 0 }\n  - { name: a, image: a.png, "
            "azimuth: 10 }\n");
  EXPECT_NE(loadError(d / "y").find("capture.yaml:3:5: duplicate view 'a'"), std::string::npos)
      << loadError(d / "y");
}

TEST(Capture, MissingViewFiles) {
  TempDir d;
  makeCapture(d / "c", {"000"});
  writeGrey(d / "c/090.strokes.png", 16, 8, [](int, int) { return 0; });
  EXPECT_NE(loadError(d / "c").find("090.strokes.png belongs to view 090, which has no photo"),
            std::string::npos)
      << loadError(d / "c");
  fs::create_directories(d / "y");
  writeText(d / "y/capture.yaml", "views:\n  - { name: a, image: a.png, azimuth: 0 }\n");
  EXPECT_NE(
      loadError(d / "y").find("image file " + (d.path() / "y/a.png").string() + " does not exist"),
      std::string::npos)
      << loadError(d / "y");
}

TEST(Capture, UnreadablePhoto) {
  TempDir d;
  makeCapture(d / "c", {"000"});
  writeText(d / "c/045.jpg", "this is not a jpeg");
  EXPECT_NE(loadError(d / "c").find("cannot read photo " + fs::canonical(d.path()).string() +
                                    "/c/045.jpg"),
            std::string::npos)
      << loadError(d / "c");
}

TEST(Capture, MismatchedSizes) {
  TempDir d;
  makeCapture(d / "c", {"000", "045"});
  writeGrey(d / "c/090.png", 10, 8, [](int, int) { return 0; });
  std::string e = loadError(d / "c");
  EXPECT_NE(e.find("090.png is 10x8"), std::string::npos) << e;
  EXPECT_NE(e.find("is 16x8: all views must have one size"), std::string::npos) << e;
}

}  // namespace
}  // namespace hairgraph::test
