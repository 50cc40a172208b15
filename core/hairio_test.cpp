#include "hairgraph/hairio.h"
#include "hairgraph/paths.h"

#include "hairgraph/node.h"
#include "test_util.h"

#include <cstring>
#include <fstream>

using namespace hairgraph;

namespace {

const std::string kHair = std::string(HAIRGRAPH_SHARED_DIR) + "/assets/hair/";

bool have(const std::string& p) { return bool(std::ifstream(p)); }

struct Extent {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  double median_length = 0;
};
Extent extent(const Strands& s) {
  Extent e;
  std::vector<double> len;
  for (size_t i = 0; i < s.count(); ++i) {
    double l = 0;
    for (size_t k = 0; k < s.size(i); ++k) {
      e.lo = e.lo.cwiseMin(s.strand(i)[k]);
      e.hi = e.hi.cwiseMax(s.strand(i)[k]);
      if (k) l += (s.strand(i)[k] - s.strand(i)[k - 1]).norm();
    }
    len.push_back(l);
  }
  std::nth_element(len.begin(), len.begin() + long(len.size() / 2), len.end());
  e.median_length = len[len.size() / 2];
  return e;
}

Strands sample() {
  Strands s;
  for (int i = 0; i < 7; ++i) {
    std::vector<Eigen::Vector3f> p;
    for (int k = 0; k < 3 + i; ++k) p.emplace_back(i * 0.5f, 20.f - k, k * 0.25f - i);
    s.add(p);
  }
  return s;
}

void expectEqual(const Strands& a, const Strands& b) {
  ASSERT_EQ(a.offsets, b.offsets);
  for (size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]);
}

// Every truncation and a byte-pattern overwrite give an Error or a valid result, no crash.
template <class Read>
void damageAll(const detail::TempDir& d, const std::string& good, const std::string& ext, Read read,
               bool exact_size = true) {
  const std::string b = readFile(good);
  for (size_t keep : {size_t(0), size_t(3), size_t(4), size_t(20), size_t(127), size_t(159),
                      b.size() / 2, b.size() - 1}) {
    if (keep >= b.size()) continue;
    detail::truncateCopy(good, d.file("t" + ext), keep);
    EXPECT_THROW(read(d.file("t" + ext)), Error) << keep;
  }
  std::string longer = b + "xyz";
  writeFileAtomic(d.file("l" + ext), longer);
  if (exact_size) {
    EXPECT_THROW(read(d.file("l" + ext)), Error);
  }
  for (size_t from : {size_t(0), size_t(4), size_t(8), size_t(16), b.size() / 3}) {
    detail::damageCopy(good, d.file("g" + ext), from);
    try {
      read(d.file("g" + ext));
    } catch (const Error&) {
    }
  }
  EXPECT_THROW(read(d.file("missing" + ext)), Error);
}

}  // namespace

TEST(HairIo, UscDataRealFile) {
  const std::string p = kHair + "harolongo/harolongo.data";
  if (!have(p)) GTEST_SKIP() << p;
  const Strands s = readUscData(p);
  ASSERT_EQ(s.count(), 7905u);
  for (size_t i = 0; i < s.count(); ++i) ASSERT_EQ(s.size(i), 21u);
  const Extent e = extent(s);
  // A long hairstyle on a life-size head, in cm.
  const Eigen::Vector3f size = e.hi - e.lo;
  EXPECT_GT(size.x(), 15);
  EXPECT_LT(size.x(), 60);
  EXPECT_GT(size.y(), 20);
  EXPECT_LT(size.y(), 100);
  EXPECT_GT(e.median_length, 5);
  EXPECT_LT(e.median_length, 100);
  std::printf("harolongo: extent [%.1f %.1f %.1f] .. [%.1f %.1f %.1f] cm, median length %.1f cm\n",
              e.lo.x(), e.lo.y(), e.lo.z(), e.hi.x(), e.hi.y(), e.hi.z(), e.median_length);
  EXPECT_EQ(readHairFile(p).count(), 7905u);
}

TEST(HairIo, TfxRealFiles) {
  struct Case {
    std::string path;
    size_t strands;
    bool uv;
  };
  for (const Case& c : {Case{kHair + "sintel/sintel_hair.tfx", 228, false},
                        Case{kHair + "ratboy/Ratboy_mohawk.tfx", 2226, true}}) {
    if (!have(c.path)) continue;
    const TfxHair h = readTfx(c.path);
    ASSERT_EQ(h.strands.count(), c.strands) << c.path;
    EXPECT_EQ(h.vertices_per_strand, 32);
    EXPECT_EQ(h.strand_uv.empty(), !c.uv);
    for (size_t i = 0; i < h.strands.count(); ++i) {
      ASSERT_EQ(h.strands.size(i), 32u);
      // The root is pinned (inverse mass 0; ratboy pins the second vertex too, sintel
      // does not), the tip moves.
      EXPECT_EQ(h.inverse_mass[i * 32], 0.f);
      EXPECT_EQ(h.inverse_mass[i * 32 + 31], 1.f);
    }
    for (const auto& uv : h.strand_uv) {
      EXPECT_GE(uv.x(), -0.01f);
      EXPECT_LE(uv.x(), 1.01f);
    }
    const Extent e = extent(h.strands);
    const Eigen::Vector3f size = e.hi - e.lo;
    EXPECT_GT(size.minCoeff(), 5) << c.path;
    EXPECT_LT(size.maxCoeff(), 100) << c.path;
    EXPECT_GT(e.median_length, 2);
    EXPECT_LT(e.median_length, 80);
    std::printf("%s: extent [%.1f %.1f %.1f] .. [%.1f %.1f %.1f], median length %.1f\n",
                c.path.c_str(), e.lo.x(), e.lo.y(), e.lo.z(), e.hi.x(), e.hi.y(), e.hi.z(),
                e.median_length);
  }
}

TEST(HairIo, UscDataRoundTripAndDamage) {
  detail::TempDir d;
  const Strands s = sample();
  writeUscData(d.file("s.data"), s);
  expectEqual(readUscData(d.file("s.data")), s);
  expectEqual(readHairFile(d.file("s.data")), s);
  damageAll(d, d.file("s.data"), ".data", readUscData);
  std::string b = readFile(d.file("s.data"));
  int32_t neg = -5;
  std::memcpy(&b[0], &neg, 4);
  writeFileAtomic(d.file("n.data"), b);
  EXPECT_THROW(readUscData(d.file("n.data")), Error);
  int32_t huge = 0x7FFFFFFF;
  std::memcpy(&b[0], &huge, 4);
  writeFileAtomic(d.file("h.data"), b);
  EXPECT_THROW(readUscData(d.file("h.data")), Error);
}

TEST(HairIo, CyHairRoundTripAndDamage) {
  detail::TempDir d;
  CyHair h;
  h.strands = sample();
  h.info = "hairgraph test";
  for (size_t i = 0; i < h.strands.points.size(); ++i) {
    h.thickness.push_back(0.01f * float(i));
    h.colors.emplace_back(0.1f, 0.2f, float(i) / 100.f);
  }
  writeCyHair(d.file("s.hair"), h);
  const CyHair r = readCyHair(d.file("s.hair"));
  expectEqual(r.strands, h.strands);
  EXPECT_EQ(r.thickness, h.thickness);
  EXPECT_TRUE(r.transparency.empty());
  EXPECT_EQ(r.colors, h.colors);
  EXPECT_EQ(r.info, "hairgraph test");
  damageAll(d, d.file("s.hair"), ".hair", readCyHair);
  // Equal-length strands: no segments array, defaultSegments carries the length.
  CyHair u;
  for (int i = 0; i < 4; ++i) u.strands.add({{0, 0, float(i)}, {0, 1, float(i)}, {0, 2, float(i)}});
  writeCyHair(d.file("u.hair"), u);
  EXPECT_EQ(readFile(d.file("u.hair")).size(), 128u + 12u * 12u);
  expectEqual(readHairFile(d.file("u.hair")), u.strands);
  damageAll(d, d.file("u.hair"), ".hair", readCyHair);
  CyHair bad = u;
  bad.thickness = {1.f};
  EXPECT_THROW(writeCyHair(d.file("b.hair"), bad), Error);
}

TEST(HairIo, TfxDamage) {
  const std::string p = kHair + "sintel/sintel_hair.tfx";
  if (!have(p)) GTEST_SKIP() << p;
  detail::TempDir d;
  writeFileAtomic(d.file("s.tfx"), readFile(p));
  damageAll(d, d.file("s.tfx"), ".tfx", readTfx, false);  // offsets allow trailing data
  const std::string b = readFile(p);
  auto patched = [&](size_t at, uint32_t v) {
    std::string c = b;
    std::memcpy(&c[at], &v, 4);
    writeFileAtomic(d.file("p.tfx"), c);
    return d.file("p.tfx");
  };
  EXPECT_THROW(readTfx(patched(0, 0x40400000)), Error);         // version 3.0
  EXPECT_THROW(readTfx(patched(4, 229)), Error);                // one strand too many
  EXPECT_THROW(readTfx(patched(4, 0xFFFFFFFF)), Error);         // absurd strand count
  EXPECT_THROW(readTfx(patched(8, 33)), Error);                 // vertices per strand not allowed
  EXPECT_THROW(readTfx(patched(12, 0)), Error);                 // no positions
  EXPECT_THROW(readTfx(patched(12, 0xFFFFFF00)), Error);        // positions beyond the file
  EXPECT_THROW(readTfx(patched(16, 116890)), Error);            // strand UVs beyond the file
  EXPECT_THROW(readTfx(patched(160 + 12, 0x7FC00000)), Error);  // NaN inverse mass
  EXPECT_THROW(readHairFile(d.file("x.obj")), Error);
}
