// The studio's JSON API over a real server on a free loopback port: the listing, the
// checks on uploads (none of which may change a file), a stroke save rerunning only that
// view's segment, and a whole build with progress.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "hairgraph/fs.h"
#include "hairgraph/graph.h"
#include "hairgraph/mesh.h"
#include "hairgraph/paths.h"
#include "studio.h"
#include "tls.h"

// Last: it pulls in <resolv.h>, whose _res macro breaks Eigen headers included after it.
#include <httplib.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace hairgraph::studio {
namespace {

std::string encode(const cv::Mat& img, const std::string& ext) {
  std::vector<unsigned char> buf;
  EXPECT_TRUE(cv::imencode(ext, img, buf));
  return std::string(buf.begin(), buf.end());
}

TEST(StudioSniff, ReadsPngAndJpegHeaders) {
  cv::Mat img(30, 50, CV_8UC3, cv::Scalar(10, 20, 30));
  auto png = sniffImage(encode(img, ".png"));
  ASSERT_TRUE(png);
  EXPECT_EQ(png->format, "png");
  EXPECT_EQ(png->width, 50);
  EXPECT_EQ(png->height, 30);
  auto jpg = sniffImage(encode(img, ".jpg"));
  ASSERT_TRUE(jpg);
  EXPECT_EQ(jpg->format, "jpeg");
  EXPECT_EQ(jpg->width, 50);
  EXPECT_EQ(jpg->height, 30);
  EXPECT_FALSE(sniffImage("hello, this is not an image at all"));
  EXPECT_FALSE(sniffImage(encode(img, ".png").substr(0, 20)));           // cut inside IHDR
  EXPECT_FALSE(sniffImage(std::string("\xFF\xD8\xFF\xE0\x00\x10", 6)));  // cut inside APP0
  EXPECT_FALSE(sniffImage(""));
}

TEST(StudioSniff, ViewIdsAreTheEightAzimuths) {
  for (const char* v : {"000", "045", "090", "135", "180", "225", "270", "315"})
    EXPECT_TRUE(isViewId(v)) << v;
  for (const char* v : {"", "0", "360", "046", "../000", "000.jpg", "abc", "045/"})
    EXPECT_FALSE(isViewId(v)) << v;
}

class StudioApi : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string t = (fs::temp_directory_path() / "hairgraph-studio-XXXXXX").string();
    ASSERT_TRUE(mkdtemp(t.data()));
    dir = t;
    fs::create_directories(dir / "cap");
    const fs::path bob = fs::path(HAIRGRAPH_SOURCE_DIR) / "samples/bob";
    for (const auto& e : fs::directory_iterator(bob))
      if (e.is_regular_file()) fs::copy_file(e.path(), dir / "cap" / e.path().filename());
    StudioOptions o;
    o.capture = (dir / "cap").string();
    o.out = (dir / "out").string();
    o.cache = (dir / "cache").string();
    o.port = 0;
    o.jobs = 2;
    o.max_upload_bytes = 4u << 20;
    studio = std::make_unique<Studio>(o);
    port = studio->bind();
    thread = std::thread([this] { studio->serve(); });
    cli = std::make_unique<httplib::Client>("127.0.0.1", port);
    cli->set_read_timeout(300, 0);
  }
  void TearDown() override {
    studio->waitForBuild();
    studio->stop();
    thread.join();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }

  /// Every file of the capture folder with its content hash.
  std::map<std::string, std::string> snapshot() const {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::directory_iterator(dir / "cap"))
      m[e.path().filename().string()] = hashFile(e.path().string());
    return m;
  }
  httplib::Result put(const std::string& path, const std::string& body, const std::string& type) {
    return cli->Put(path.c_str(), {{"X-Hairgraph-Studio", "1"}}, body, type.c_str());
  }
  static std::string errorOf(const httplib::Result& r) {
    return r ? json::parse(r->body).value("error", std::string()) : std::string("no response");
  }
  /// The sample's strokes for a view with one more hair stroke.
  std::string editedStrokes(const std::string& view) const {
    cv::Mat s = cv::imread((dir / "cap" / (view + ".strokes.png")).string(), cv::IMREAD_UNCHANGED);
    EXPECT_FALSE(s.empty());
    cv::line(s, {250, 120}, {300, 110},
             s.channels() == 4 ? cv::Scalar(255, 0, 0, 255) : cv::Scalar(255, 0, 0), 8);
    return encode(s, ".png");
  }

  fs::path dir;
  std::unique_ptr<Studio> studio;
  int port = 0;
  std::thread thread;
  std::unique_ptr<httplib::Client> cli;
};

TEST_F(StudioApi, CaptureListsTheEightViews) {
  fs::remove(dir / "cap/090.jpg");
  auto r = cli->Get("/api/capture");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  auto j = json::parse(r->body);
  ASSERT_EQ(j["views"].size(), 8u);
  EXPECT_EQ(j["views"][0]["id"], "000");
  EXPECT_EQ(j["views"][7]["azimuth"], 315);
  EXPECT_EQ(j["views"][1]["strokes"], true);
  EXPECT_EQ(j["views"][1]["overlay"], false);  // nothing has run yet
  EXPECT_EQ(j["missing"], json::array({"090"}));
  EXPECT_EQ(j["width"], 540);
  EXPECT_EQ(j["height"], 720);
}

TEST_F(StudioApi, ServesTheWebAppAndPhotosButNothingOutsideThem) {
  auto r = cli->Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("<html"), std::string::npos);
  r = cli->Get("/api/views/045/photo");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/jpeg");
  EXPECT_EQ(r->body, readFile((dir / "cap/045.jpg").string()));
  for (const char* p :
       {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/api/views/..%2F..%2FCMakeLists.txt/photo",
        "/api/views/046/photo", "/api/views/045.jpg/photo"}) {
    r = cli->Get(p);
    ASSERT_TRUE(r) << p;
    EXPECT_GE(r->status, 400) << p;
    EXPECT_EQ(r->body.find("cmake_minimum_required"), std::string::npos) << p;
  }
  r = cli->Get("/api/views/123/strokes");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  EXPECT_NE(errorOf(r).find("no view '123'"), std::string::npos);
}

TEST_F(StudioApi, ChangesNeedTheStudioHeaderAndALoopbackHost) {
  auto before = snapshot();
  auto r = cli->Put("/api/views/045/strokes", editedStrokes("045"), "image/png");  // no header
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  EXPECT_NE(errorOf(r).find("X-Hairgraph-Studio"), std::string::npos);
  r = cli->Post("/api/build", "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  // DNS rebinding: another name pointing at 127.0.0.1.
  r = cli->Get("/api/capture", {{"Host", "evil.example:" + std::to_string(port)}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  r = cli->Get("/api/capture", {{"Host", "localhost:" + std::to_string(port)}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(snapshot(), before);
}

TEST_F(StudioApi, BadUploadsGetAClearErrorAndChangeNothing) {
  auto before = snapshot();
  cv::Mat photo = cv::imread((dir / "cap/045.jpg").string());
  ASSERT_FALSE(photo.empty());
  cv::Mat small(100, 80, CV_8UC3, cv::Scalar(0, 0, 255));
  // A PNG header claiming 100000 x 100000 pixels (a decompression bomb) and nothing else.
  std::string bomb = encode(small, ".png");
  for (int k = 0; k < 2; ++k) {
    bomb[16 + 4 * k] = 0, bomb[17 + 4 * k] = 1, bomb[18 + 4 * k] = (char)0x86,
                  bomb[19 + 4 * k] = (char)0xA0;
  }
  std::string huge = encode(small, ".png") + std::string(5u << 20, '\0');
  std::string jpeg_header_only = encode(small, ".jpg").substr(0, 200);
  struct Case {
    std::string path, body, type;
    int status;
    std::string says;
  };
  std::vector<Case> cases = {
      {"/api/views/045/strokes", "just some text", "text/plain", 415,
       "must be a PNG image (this is not an image)"},
      {"/api/views/045/strokes", encode(photo, ".jpg"), "image/png", 415, "(got jpeg)"},
      {"/api/views/045/strokes", encode(small, ".png"), "image/png", 422,
       "the strokes are 80 x 100 but the photo 045.jpg is 540 x 720"},
      {"/api/views/045/strokes", bomb, "image/png", 422, "100000 x 100000"},
      {"/api/views/045/strokes", huge, "image/png", 413, "allowed"},
      {"/api/views/045/strokes", "", "image/png", 400, "no body"},
      {"/api/views/999/strokes", encode(photo, ".png"), "image/png", 404, "no view '999'"},
      {"/api/views/..%2F045/strokes", encode(photo, ".png"), "image/png", 404, "no such API"},
      {"/api/views/045/photo", encode(photo, ".png"), "image/jpeg", 415,
       "must be a JPEG image (got png)"},
      {"/api/views/045/photo", encode(small, ".jpg"), "image/jpeg", 422,
       "the photo is 80 x 100 but the other views are 540 x 720"},
      {"/api/views/045/photo", jpeg_header_only, "image/jpeg", 415, "cannot be decoded"},
      {"/api/views/abc/photo", encode(photo, ".jpg"), "image/jpeg", 404, "no view 'abc'"},
  };
  for (const auto& c : cases) {
    auto r = put(c.path, c.body, c.type);
    ASSERT_TRUE(r) << c.path << " " << c.says;
    EXPECT_EQ(r->status, c.status) << c.path << ": " << r->body;
    EXPECT_NE(errorOf(r).find(c.says), std::string::npos) << c.path << ": " << r->body;
    EXPECT_EQ(snapshot(), before) << c.path << " " << c.says;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));  // nothing ran
}

TEST_F(StudioApi, SavingStrokesRerunsOnlyThatViewsSegment) {
  std::string strokes = editedStrokes("045");
  auto r = put("/api/views/045/strokes", strokes, "image/png");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  auto j = json::parse(r->body);
  // The first save also makes the view's automatic guess (the photo's; guess node).
  EXPECT_EQ(j["ran"], json::array({"guess[045]", "segment[045]"}));
  EXPECT_EQ(j["nodes"].size(), 2u);
  EXPECT_EQ(readFile((dir / "cap/045.strokes.png").string()), strokes);
  auto o = cli->Get(j["overlay"].get<std::string>().c_str());
  ASSERT_TRUE(o);
  ASSERT_EQ(o->status, 200);
  cv::Mat overlay = cv::imdecode(cv::Mat(1, (int)o->body.size(), CV_8UC1, (void*)o->body.data()),
                                 cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.size(), cv::Size(540, 720));
  EXPECT_FALSE(fs::exists(dir / "out/pictures/masks/000.png"));  // no other view ran
  // The same strokes again: the cache answers.
  r = put("/api/views/045/strokes", strokes, "image/png");
  ASSERT_TRUE(r);
  j = json::parse(r->body);
  EXPECT_EQ(j["cached"], json::array({"guess[045]", "segment[045]"}));
  EXPECT_TRUE(j["ran"].empty());
  // Other strokes: GrabCut reruns, the guess stays cached.
  cv::Mat more =
      cv::imdecode(cv::Mat(1, int(strokes.size()), CV_8UC1, strokes.data()), cv::IMREAD_UNCHANGED);
  cv::line(more, {240, 140}, {290, 130},
           more.channels() == 4 ? cv::Scalar(255, 0, 0, 255) : cv::Scalar(255, 0, 0), 8);
  r = put("/api/views/045/strokes", encode(more, ".png"), "image/png");
  ASSERT_TRUE(r);
  j = json::parse(r->body);
  EXPECT_EQ(j["ran"], json::array({"segment[045]"}));
  EXPECT_EQ(j["cached"], json::array({"guess[045]"}));
  auto c = json::parse(cli->Get("/api/capture")->body);
  EXPECT_EQ(c["views"][1]["overlay"], true);
  EXPECT_EQ(c["views"][0]["overlay"], false);
}

TEST_F(StudioApi, UploadingAMissingPhotoWritesItsFixedName) {
  std::string jpg = readFile((dir / "cap/090.jpg").string());
  fs::remove(dir / "cap/090.jpg");
  auto r = put("/api/views/090/photo", jpg, "image/jpeg");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(readFile((dir / "cap/090.jpg").string()), jpg);
  EXPECT_TRUE(json::parse(cli->Get("/api/capture")->body)["missing"].empty());
  fs::copy_file(dir / "cap/090.jpg", dir / "cap/135.png");  // a view with a photo in another format
  fs::remove(dir / "cap/135.jpg");
  r = put("/api/views/135/photo", jpg, "image/jpeg");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  EXPECT_NE(errorOf(r).find("already has 135.png"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "cap/135.jpg"));
}

TEST_F(StudioApi, BuildRunsTheWholeGraphWithProgress) {
  auto r = cli->Post("/api/build", {{"X-Hairgraph-Studio", "1"}}, "", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  size_t total = json::parse(r->body)["nodes"];
  EXPECT_GT(total, 20u);
  r = cli->Post("/api/build", {{"X-Hairgraph-Studio", "1"}}, "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);  // one run at a time
  r = put("/api/views/045/strokes", editedStrokes("045"), "image/png");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  json j;
  bool saw_running_node = false;
  for (int i = 0; i < 3000; ++i) {
    j = json::parse(cli->Get("/api/build")->body);
    for (const auto& n : j["nodes"]) saw_running_node |= n["state"] == "running";
    if (j["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(j["state"], "done") << j.dump();
  EXPECT_TRUE(saw_running_node);
  EXPECT_EQ(j["finished"], total);
  for (const auto& n : j["nodes"]) EXPECT_EQ(n["state"], "ran") << n.dump();
  auto s = cli->Get("/api/strands");
  ASSERT_TRUE(s);
  ASSERT_EQ(s->status, 200);
  auto strands = json::parse(s->body);
  EXPECT_GT(strands["count"].get<int>(), 50);
  EXPECT_EQ(strands["strands"][0].size() % 3, 0u);
  auto p = cli->Get("/api/views/045/strands");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->status, 200);
  auto h = cli->Get("/api/head.obj");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  EXPECT_NE(h->body.find("\nv "), std::string::npos);
}

TEST_F(StudioApi, GuideIsTheTemplateHeadSeenFromEachAzimuth) {
  auto r = cli->Get("/api/guide.json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  auto g = json::parse(r->body);
  ASSERT_EQ(g["views"].size(), 8u);
  // The mesh's own extents: the outlines must reach them (orthographic, camera.h's frame).
  TriMesh head = readMesh(assetDir() + "/ict/head.obj");
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  for (auto v : head.vertices())
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], head.point(v)[k]);
      hi[k] = std::max(hi[k], head.point(v)[k]);
    }
  EXPECT_NEAR(g["bottom"].get<double>(), hi[1] - lo[1], 0.02);
  EXPECT_GT(g["chin"].get<double>(), 15.0);  // crown to chin of an adult head
  EXPECT_LT(g["chin"].get<double>(), 30.0);
  std::map<int, std::array<double, 4>> range;  // azimuth -> min u, max u, min v, max v
  for (const auto& v : g["views"]) {
    const auto& o = v["outline"];
    ASSERT_GE(o.size(), 40u);
    std::array<double, 4> b = {1e9, -1e9, 1e9, -1e9};
    for (size_t i = 0; i + 1 < o.size(); i += 2) {
      b[0] = std::min(b[0], o[i].get<double>()), b[1] = std::max(b[1], o[i].get<double>());
      b[2] = std::min(b[2], o[i + 1].get<double>()), b[3] = std::max(b[3], o[i + 1].get<double>());
    }
    int az = v["azimuth"];
    range[az] = b;
    EXPECT_NEAR(b[2], 0.0, 0.1) << az;  // v counts down from the head's top
    EXPECT_NEAR(b[3], hi[1] - lo[1], 0.1) << az;
    EXPECT_EQ(v["features"].empty(), !(az == 0 || az == 45 || az == 315)) << az;
  }
  const double px = 0.1;  // the outline is traced on a 0.05 cm raster, simplified to 1 px
  EXPECT_NEAR(range[0][0], lo[0], px);  // front: the head's width
  EXPECT_NEAR(range[0][1], hi[0], px);
  // Left side (90): the face (+Z) points to the image's left, the back of the head right.
  EXPECT_NEAR(range[90][0], -hi[2], px);
  EXPECT_NEAR(range[90][1], -lo[2], px);
  EXPECT_NEAR(range[270][0], lo[2], px);  // the mirror view
  EXPECT_NEAR(range[270][1], hi[2], px);
}

// --https: a self-signed certificate made once and kept, valid for 127.0.0.1 (a client that
// trusts exactly it verifies the server), no plain http on the port, and a clear error for
// a certificate and key that are not a pair.
TEST(StudioHttps, SelfSignedCertificateServesTlsAndIsKept) {
  std::string t = (fs::temp_directory_path() / "hairgraph-studio-tls-XXXXXX").string();
  ASSERT_TRUE(mkdtemp(t.data()));
  const fs::path dir = t;
  StudioOptions o;
  o.capture = (dir / "cap").string();
  o.out = (dir / "out").string();
  o.cache = (dir / "cache").string();
  o.port = 0;
  o.https = true;
  std::string first_cert;
  for (int round = 0; round < 2; ++round) {
    Studio studio(o);
    const int port = studio.bind();
    std::thread serving([&] { studio.serve(); });
    const std::string cert = studio.options().tls_cert;
    ASSERT_TRUE(fs::exists(cert));
    EXPECT_EQ(fs::status(studio.options().tls_key).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write);
    {
      httplib::SSLClient cli("127.0.0.1", port);
      cli.set_ca_cert_path(cert.c_str());
      cli.enable_server_certificate_verification(true);
      auto r = cli.Get("/api/capture");
      ASSERT_TRUE(r) << "https request failed: " << httplib::to_string(r.error());
      EXPECT_EQ(r->status, 200);
    }
    {
      httplib::Client plain("127.0.0.1", port);
      plain.set_read_timeout(5, 0);
      auto r = plain.Get("/api/capture");
      EXPECT_FALSE(r && r->status == 200) << "plain http answered on the https port";
    }
    studio.stop();
    serving.join();
    std::ifstream in(cert);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    if (round == 0)
      first_cert = bytes;
    else
      EXPECT_EQ(bytes, first_cert) << "the certificate was made again";
  }
  // Another key than the certificate's.
  StudioOptions bad = o;
  bad.tls_cert = (dir / "cache/studio-tls/cert.pem").string();
  bad.tls_key = (dir / "other/key.pem").string();
  ensureSelfSignedCertificate({(dir / "other/cert.pem").string(), bad.tls_key}, {"localhost"});
  try {
    Studio studio(bad);
    ADD_FAILURE() << "a certificate with another key was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a pair"), std::string::npos) << e.what();
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace hairgraph::studio
