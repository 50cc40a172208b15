// TressFX .tfx header, sizes and round trip (against the real files' layout); USD .usda
// BasisCurves round trip.
#include "export.h"
#include "hairgraph/paths.h"
#include "test_util.h"
#include "tfx.h"
#include "usda.h"

#include <hairgraph/fs.h>
#include <hairgraph/hairio.h>
#include <hairgraph/node.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>

#include <cstring>

using namespace hairgraph;
using namespace hairgraph::test;

namespace {

Strands guides(int m) {
  const TriMesh growth = scalpPatch();
  return prepareGuides(templateStrands(growth), Pose{}, growth, m).strands;
}

// Decodes the positions as TressFX's loader does (float4 per vertex from offsetVertexPosition).
std::vector<Eigen::Vector4f> positions(const std::string& b, const TfxHeader& h) {
  std::vector<Eigen::Vector4f> p(size_t(h.num_strands) * h.vertices_per_strand);
  for (size_t i = 0; i < p.size(); ++i)
    std::memcpy(p[i].data(), b.data() + h.offset_position + 16 * i, 16);
  return p;
}

}  // namespace

TEST(Tfx, HeaderSizesAndInverseMass) {
  const Strands s = guides(8);
  const GrowthFaces f = growthFaces(scalpPatch());
  const std::string b = tfxBytes(s, f.vertex_uvs);
  const TfxHeader h = tfxHeader(b);
  EXPECT_EQ(h.version, 4.0f);
  EXPECT_EQ(h.num_strands, s.count());  // not padded to 64: the loader pads
  EXPECT_EQ(h.vertices_per_strand, 8u);
  EXPECT_EQ(h.offset_position, 160u);
  EXPECT_EQ(h.offset_strand_uv, 160u + s.count() * 8 * 16);
  EXPECT_EQ(h.offset_vertex_uv, 0u);
  EXPECT_EQ(h.offset_strand_thickness, 0u);
  EXPECT_EQ(h.offset_vertex_color, 0u);
  EXPECT_EQ(b.size(), 160u + s.count() * 8 * 16 + s.count() * 8);
  for (size_t i = 36; i < 160; ++i) EXPECT_EQ(b[i], 0) << "reserved byte " << i;
  const auto p = positions(b, h);
  for (size_t i = 0; i < s.count(); ++i)
    for (size_t k = 0; k < 8; ++k) {
      const Eigen::Vector4f q = p[i * 8 + k];
      EXPECT_EQ(q.head<3>(), s.strand(i)[k]);
      EXPECT_EQ(q.w(), k < 2 ? 0.0f : 1.0f);
    }
  for (size_t i = 0; i < s.count(); ++i) {
    Eigen::Vector2f uv;
    std::memcpy(uv.data(), b.data() + h.offset_strand_uv + 8 * i, 8);
    EXPECT_EQ(uv, f.vertex_uvs[i]);
  }
}

// Round trip through core's TressFX reader (hairio.h).
TEST(Tfx, RoundTripWithCoreReader) {
  for (int m : {4, 8, 32}) {
    const Strands s = guides(m);
    const GrowthFaces f = growthFaces(scalpPatch());
    TempDir dir;
    writeTfx(dir.file("h.tfx"), s, f.vertex_uvs);
    const TfxHair t = readTfx(dir.file("h.tfx"));
    EXPECT_EQ(t.vertices_per_strand, m);
    EXPECT_EQ(t.strands.offsets, s.offsets);
    ASSERT_EQ(t.strands.points.size(), s.points.size());
    for (size_t i = 0; i < s.points.size(); ++i) EXPECT_EQ(t.strands.points[i], s.points[i]);
    ASSERT_EQ(t.inverse_mass.size(), s.points.size());
    for (size_t i = 0; i < s.points.size(); ++i)
      EXPECT_EQ(t.inverse_mass[i], i % size_t(m) < 2 ? 0.f : 1.f);
    ASSERT_EQ(t.strand_uv.size(), s.count());
    for (size_t i = 0; i < s.count(); ++i) EXPECT_EQ(t.strand_uv[i], f.vertex_uvs[i]);
  }
}

TEST(Tfx, OnlyTressFxCountsAndEqualStrands) {
  EXPECT_THROW(tfxBytes(guides(10)), Error);
  for (int m : {4, 8, 16, 32, 64}) EXPECT_NO_THROW(tfxBytes(guides(m)));
  Strands s = guides(8);
  s.add(std::vector<Eigen::Vector3f>(4, Eigen::Vector3f::Zero()));
  EXPECT_THROW(tfxBytes(s), Error);
  EXPECT_THROW(tfxHeader(std::string(100, '\0')), Error);
}

// The real files (AMD's Ratboy, Blender's Sintel) have the header layout we write: positions
// right after the 160-byte header, strand UVs (when present) right after the positions, the
// strand count not padded.
TEST(Tfx, RealFilesHaveOurLayout) {
  std::vector<std::pair<std::string, std::pair<uint32_t, uint32_t>>> files{
      {std::string(HAIRGRAPH_EXPORT_DIR) + "/tests/data/sintel_hair.tfx", {228, 32}}};
  const std::string ratboy =
      std::string(HAIRGRAPH_SHARED_DIR) + "/assets/hair/ratboy/Ratboy_mohawk.tfx";
  if (std::filesystem::exists(ratboy)) files.push_back({ratboy, {2226, 32}});
  for (const auto& [path, nm] : files) {
    const std::string b = readFile(path);
    const TfxHeader h = tfxHeader(b, path);
    EXPECT_EQ(h.version, 4.0f);
    EXPECT_EQ(h.num_strands, nm.first) << path;
    EXPECT_EQ(h.vertices_per_strand, nm.second) << path;
    EXPECT_EQ(h.offset_position, 160u);
    const size_t end_pos = 160 + size_t(h.num_strands) * h.vertices_per_strand * 16;
    if (h.offset_strand_uv) {
      EXPECT_EQ(h.offset_strand_uv, end_pos);
      EXPECT_EQ(b.size(), end_pos + size_t(h.num_strands) * 8);
    } else {
      EXPECT_EQ(b.size(), end_pos);
    }
    const auto p = positions(b, h);
    EXPECT_EQ(p[0].w(), 0.0f);  // the root is fixed
    EXPECT_EQ(p[2].w(), 1.0f);
  }
}

TEST(Usda, RoundTripNumbersAndMetadata) {
  const Strands s = guides(8);
  TempDir dir;
  writeUsda(dir.file("h.usda"), s, 0.1f, 0.01f);
  const std::string t = readFile(dir.file("h.usda"));
  EXPECT_EQ(t.rfind("#usda 1.0\n", 0), 0u);
  const UsdaCurves c = readUsda(dir.file("h.usda"));
  EXPECT_EQ(c.up_axis, "Y");
  EXPECT_EQ(c.meters_per_unit, 0.01);
  EXPECT_EQ(c.type, "linear");
  EXPECT_EQ(c.wrap, "nonperiodic");
  EXPECT_EQ(c.widths_interpolation, "vertex");
  EXPECT_EQ(c.strands.offsets, s.offsets);
  ASSERT_EQ(c.strands.points.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i) EXPECT_EQ(c.strands.points[i], s.points[i]);
  ASSERT_EQ(c.widths.size(), s.points.size());
  EXPECT_FLOAT_EQ(c.widths[0], 0.1f);
  EXPECT_FLOAT_EQ(c.widths[7], 0.01f);
  EXPECT_THROW(parseUsda("#usda 1.0\ndef BasisCurves \"x\" { int[] curveVertexCounts = [3]\n"
                         "point3f[] points = [(0,0,0)]\nfloat[] widths = [1] }",
                         "bad"),
               Error);
}

namespace {
// A Python with Pixar's USD (pip install usd-core): $HAIRGRAPH_USD_PYTHON, else python3.
std::string usdPython() {
  std::vector<std::string> cands;
  if (const char* e = std::getenv("HAIRGRAPH_USD_PYTHON")) cands.push_back(e);
  cands.push_back("python3");
  for (const auto& c : cands)
    if (std::system(("'" + c + "' -c 'import pxr.Usd' >/dev/null 2>&1").c_str()) == 0) return c;
  return "";
}
}  // namespace

// Pixar's own USD library opens the file: same curves, points, widths, metadata; the
// compliance checker finds nothing; the authored extent is what USD computes.
TEST(Usda, PixarUsdReadsIt) {
  const std::string py = usdPython();
  if (py.empty())
    GTEST_SKIP() << "no Python with pxr (pip install usd-core; or set HAIRGRAPH_USD_PYTHON)";
  const Strands s = guides(8);
  TempDir dir;
  writeUsda(dir.file("hair.usda"), s, 0.1f, 0.01f);
  const std::string cmd = "'" + py + "' '" + std::string(HAIRGRAPH_EXPORT_DIR) +
                          "/tests/usd_check.py' '" + dir.file("hair.usda") + "' '" +
                          dir.file("out.json") + "' > '" + dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << readFile(dir.file("log"));
  const auto j = nlohmann::json::parse(readFile(dir.file("out.json")));
  EXPECT_EQ(j.at("upAxis").get<std::string>(), "Y");
  EXPECT_DOUBLE_EQ(j.at("metersPerUnit").get<double>(), 0.01);
  EXPECT_NE(j.at("validators").get<int>(), 0);
  EXPECT_TRUE(j.at("errors").empty()) << j.at("errors").dump();
  EXPECT_TRUE(j.at("warnings").empty()) << j.at("warnings").dump();
  ASSERT_EQ(j.at("curves").size(), 1u);
  const auto& c = j.at("curves")[0];
  EXPECT_EQ(c.at("path").get<std::string>(), "/hairgraph/hair");
  EXPECT_EQ(c.at("type").get<std::string>(), "linear");
  EXPECT_EQ(c.at("wrap").get<std::string>(), "nonperiodic");
  EXPECT_EQ(c.at("widthsInterpolation").get<std::string>(), "vertex");
  const auto& counts = c.at("counts");
  ASSERT_EQ(counts.size(), s.count());
  for (size_t i = 0; i < s.count(); ++i) EXPECT_EQ(counts[i].get<size_t>(), s.size(i));
  const auto& pts = c.at("points");
  ASSERT_EQ(pts.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(pts[i][size_t(k)].get<float>(), s.points[i][k]);
  const auto& w = c.at("widths");
  ASSERT_EQ(w.size(), s.points.size());
  EXPECT_FLOAT_EQ(w[0].get<float>(), 0.1f);
  EXPECT_FLOAT_EQ(w[7].get<float>(), 0.01f);
  for (int e = 0; e < 2; ++e)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(c.at("extent")[size_t(e)][size_t(k)].get<double>(),
                  c.at("computedExtent")[size_t(e)][size_t(k)].get<double>(), 1e-4);
}
