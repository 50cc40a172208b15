// A process that links hairgraph_core alone (as the node plugins do): the pipeline's own
// image files (8-bit PNG, JPEG photos, orientation EXRs) never load OpenImageIO; another
// format loads it through libhairgraph_oiio.so and still reads.
#include "hairgraph/image.h"
#include "hairgraph/orient_map.h"

#include "../test_util.h"

#include <link.h>

#include <cstring>

using namespace hairgraph;

namespace {
bool loaded(const char* name) {
  struct Find {
    const char* name;
    bool found;
  } f{name, false};
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        auto* f = static_cast<Find*>(data);
        if (info->dlpi_name && std::strstr(info->dlpi_name, f->name)) f->found = true;
        return 0;
      },
      &f);
  return f.found;
}
}  // namespace

TEST(ImageAlone, PipelineFormatsNeedNoOpenImageIO) {
  detail::TempDir d;
  ASSERT_FALSE(loaded("libOpenImageIO"));
  const cv::Mat photo = readImage("samples/bob/045.jpg");
  EXPECT_EQ(photo.size(), cv::Size(540, 720));
  EXPECT_EQ(imageSize("samples/bob/045.jpg"), cv::Size(540, 720));
  const cv::Mat strokes = readImage("samples/bob/045.strokes.png");
  EXPECT_EQ(strokes.type(), CV_8UC3);
  writeImage(d.file("p.png"), photo);
  EXPECT_EQ(cv::norm(readImage(d.file("p.png")), photo, cv::NORM_INF), 0.0);
  OrientMap m;
  m.angle = cv::Mat(8, 9, CV_32F, cv::Scalar(0.5));
  m.confidence = cv::Mat(8, 9, CV_32F, cv::Scalar(2));
  writeOrientMap(d.file("o.exr"), m);
  EXPECT_EQ(readOrientMap(d.file("o.exr")).confidence.at<float>(7, 8), 2.f);
  EXPECT_FALSE(loaded("libOpenImageIO"));

  // TIFF is not core's own: the module loads OpenImageIO and the pixels come back.
  writeImage(d.file("p.tif"), photo);
  EXPECT_TRUE(loaded("libOpenImageIO"));
  EXPECT_EQ(cv::norm(readImage(d.file("p.tif")), photo, cv::NORM_INF), 0.0);
  EXPECT_EQ(imageSize(d.file("p.tif")), photo.size());
}
