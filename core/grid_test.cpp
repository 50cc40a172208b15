#include "hairgraph/grid.h"

#include "hairgraph/node.h"
#include "test_util.h"

#include <openvdb/openvdb.h>

#include <cstring>
#include <random>

using namespace hairgraph;

namespace {
GridSet sample() {
  GridSet g;
  g.frame.nx = 7;
  g.frame.ny = 5;
  g.frame.nz = 4;
  g.frame.voxel = 2.5;
  g.frame.origin = Eigen::Vector3d(-10.25, 3.5, 100);
  std::vector<float> hull(g.frame.size(), 0.f), conf(g.frame.size(), 0.f);
  std::vector<Eigen::Vector3f> ori(g.frame.size(), Eigen::Vector3f::Zero());
  for (int k = 1; k < 3; ++k)  // borders empty: dims must still round-trip
    for (int j = 1; j < 4; ++j)
      for (int i = 1; i < 6; ++i) {
        hull[g.frame.index(i, j, k)] = 1.f;
        conf[g.frame.index(i, j, k)] = 0.1f * (i + j + k);
        ori[g.frame.index(i, j, k)] = Eigen::Vector3f(i, -j, k).normalized();
      }
  g.scalars["hull"] = hull;
  g.scalars["confidence"] = conf;
  g.vectors["orientation"] = ori;
  return g;
}
}  // namespace

TEST(Grid, RoundTrip) {
  detail::TempDir d;
  const GridSet g = sample();
  writeGrids(d.file("g.vdb"), g);
  const GridSet r = readGrids(d.file("g.vdb"));
  EXPECT_EQ(r.frame.nx, 7);
  EXPECT_EQ(r.frame.ny, 5);
  EXPECT_EQ(r.frame.nz, 4);
  EXPECT_NEAR(r.frame.voxel, 2.5, 1e-12);
  EXPECT_LT((r.frame.origin - g.frame.origin).norm(), 1e-9);
  EXPECT_EQ(r.scalar("hull"), g.scalar("hull"));
  EXPECT_EQ(r.scalar("confidence"), g.scalar("confidence"));
  EXPECT_EQ(r.vector("orientation"), g.vector("orientation"));
  EXPECT_THROW(r.scalar("nope"), Error);
  EXPECT_THROW(r.vector("hull"), Error);
}

TEST(Grid, SameGridsGiveSameBytes) {
  // The cache's early cutoff compares output hashes: OpenVDB's random header UUID must not
  // make two writes of one grid set differ. Another set must still give another file.
  detail::TempDir d;
  GridSet g = sample();
  writeGrids(d.file("a.vdb"), g);
  writeGrids(d.file("b.vdb"), g);
  EXPECT_EQ(readFile(d.file("a.vdb")), readFile(d.file("b.vdb")));
  g.scalars["confidence"][g.frame.index(2, 2, 2)] = 0.75f;
  writeGrids(d.file("c.vdb"), g);
  EXPECT_NE(readFile(d.file("a.vdb")), readFile(d.file("c.vdb")));
  EXPECT_EQ(readGrids(d.file("c.vdb")).scalar("confidence")[g.frame.index(2, 2, 2)], 0.75f);
  // OpenVDB itself still opens the file (the UUID keeps its 8-4-4-4-12 form).
  openvdb::io::File f(d.file("a.vdb"));
  f.open();
  EXPECT_EQ(f.getUniqueTag().size(), 36u);
  f.close();
}

TEST(Grid, WorldPositionOfVoxelCentre) {
  // A foreign reader (OpenVDB itself) puts voxel (i,j,k)'s value at frame.center(i,j,k).
  detail::TempDir d;
  const GridSet g = sample();
  writeGrids(d.file("g.vdb"), g);
  openvdb::io::File f(d.file("g.vdb"));
  f.open();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("confidence"));
  f.close();
  const Eigen::Vector3d c = g.frame.center(3, 2, 1);
  const openvdb::Vec3d idx = grid->transform().worldToIndex(openvdb::Vec3d(c.x(), c.y(), c.z()));
  EXPECT_NEAR(idx.x(), 3, 1e-9);
  EXPECT_NEAR(idx.y(), 2, 1e-9);
  EXPECT_NEAR(idx.z(), 1, 1e-9);
  EXPECT_FLOAT_EQ(grid->tree().getValue(openvdb::Coord(3, 2, 1)), 0.6f);
}

TEST(Grid, CoordsInvertIndex) {
  // Every voxel of an uneven frame: coords(index(i, j, k)) is (i, j, k), and the indices
  // run over 0 .. size() - 1 once each.
  GridFrame f;
  f.nx = 5;
  f.ny = 3;
  f.nz = 4;
  size_t expected = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const size_t v = f.index(i, j, k);
        EXPECT_EQ(v, expected++);
        EXPECT_EQ(f.coords(v), Eigen::Vector3i(i, j, k)) << v;
      }
  EXPECT_EQ(expected, f.size());
}

TEST(Grid, BadFilesAreErrors) {
  detail::TempDir d;
  const GridSet g = sample();
  writeGrids(d.file("g.vdb"), g);
  const size_t n = readFile(d.file("g.vdb")).size();
  EXPECT_THROW(readGrids(d.file("missing.vdb")), Error);
  writeFileAtomic(d.file("junk.vdb"), "this is not an OpenVDB file, just text......");
  EXPECT_THROW(readGrids(d.file("junk.vdb")), Error);
  for (size_t keep : {size_t(0), size_t(8), size_t(40), n / 3, n / 2, n - 8}) {
    detail::truncateCopy(d.file("g.vdb"), d.file("t.vdb"), keep);
    EXPECT_THROW(readGrids(d.file("t.vdb")), Error) << keep;
  }
  GridSet bad = g;
  bad.scalars["hull"].pop_back();
  EXPECT_THROW(writeGrids(d.file("b.vdb"), bad), Error);
  GridSet none;
  EXPECT_THROW(writeGrids(d.file("n.vdb"), none), Error);
}

TEST(Grid, InconsistentFileIsError) {
  // Two grids with different transforms, and a voxel outside the stored dims.
  openvdb::initialize();
  detail::TempDir d;
  auto a = openvdb::FloatGrid::create(0.f);
  a->setName("a");
  a->tree().setValue(openvdb::Coord(1, 1, 1), 1.f);
  auto b = openvdb::FloatGrid::create(0.f);
  b->setName("b");
  b->setTransform(openvdb::math::Transform::createLinearTransform(2.0));
  b->tree().setValue(openvdb::Coord(1, 1, 1), 1.f);
  {
    openvdb::io::File f(d.file("x.vdb"));
    f.write({a, b});
  }
  EXPECT_THROW(readGrids(d.file("x.vdb")), Error);
  a->insertMeta("hairgraph:nx", openvdb::Int32Metadata(1));
  a->insertMeta("hairgraph:ny", openvdb::Int32Metadata(1));
  a->insertMeta("hairgraph:nz", openvdb::Int32Metadata(1));
  {
    openvdb::io::File f(d.file("y.vdb"));
    f.write({a});
  }
  EXPECT_THROW(readGrids(d.file("y.vdb")), Error);
  // A foreign grid without dims metadata reads with its active bbox as the frame.
  auto c = openvdb::FloatGrid::create(0.f);
  c->setName("c");
  c->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  c->tree().setValue(openvdb::Coord(4, 5, 6), 2.f);
  c->tree().setValue(openvdb::Coord(5, 5, 7), 3.f);
  {
    openvdb::io::File f(d.file("z.vdb"));
    f.write({c});
  }
  GridSet z = readGrids(d.file("z.vdb"));
  EXPECT_EQ(z.frame.nx, 2);
  EXPECT_EQ(z.frame.ny, 1);
  EXPECT_EQ(z.frame.nz, 2);
  EXPECT_LT((z.frame.origin - Eigen::Vector3d(2, 2.5, 3)).norm(), 1e-12);
  EXPECT_EQ(z.scalar("c")[z.frame.index(1, 0, 1)], 3.f);
}

TEST(Grid, WritesTheValuesItReads) {
  // The files are written without Blosc (active-mask compression only, hull 2, orient3d 3,
  // diffuse 3); the values read back must be the ones OpenVDB's default encoding (Blosc/LZ4
  // per leaf, what the files were before) gives, bit for bit, on a pipeline-sized frame with
  // sparse values of every kind: denormals, negatives, huge, signed zeros inside vectors.
  GridSet g;
  g.frame.nx = 90;
  g.frame.ny = 67;
  g.frame.nz = 61;
  g.frame.voxel = 3.137;
  g.frame.origin = Eigen::Vector3d(-140.5, -90.25, -95.125);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  const float odd[] = {1e-40f, -1e-42f, 3.4e38f, -0.f, 1.f, 0.5f, -7.25f};
  std::vector<float> hull(g.frame.size(), 0.f), conf(g.frame.size(), 0.f);
  std::vector<Eigen::Vector3f> ori(g.frame.size(), Eigen::Vector3f::Zero());
  for (size_t v = 0; v < g.frame.size(); ++v) {
    if (rng() % 3 == 0) continue;  // background
    hull[v] = 1.f;
    conf[v] = rng() % 5 == 0 ? odd[rng() % 7] : u(rng);
    ori[v] = rng() % 7 == 0 ? Eigen::Vector3f(-0.f, odd[rng() % 7], 0.f)
                            : Eigen::Vector3f(u(rng), u(rng), u(rng));
  }
  g.scalars["hull"] = hull;
  g.scalars["confidence"] = conf;
  g.vectors["orientation"] = ori;
  detail::TempDir d;
  writeGrids(d.file("new.vdb"), g);
  {
    // The old encoding: the same sparse grids through OpenVDB's default compression.
    openvdb::initialize();
    auto xform = openvdb::math::Transform::createLinearTransform(g.frame.voxel);
    xform->postTranslate(
        openvdb::Vec3d(g.frame.origin.x(), g.frame.origin.y(), g.frame.origin.z()));
    openvdb::GridPtrVec grids;
    for (const auto& [name, vals] : g.scalars) {
      auto s = openvdb::FloatGrid::create(0.f);
      s->setName(name);
      s->setTransform(xform->copy());
      auto acc = s->getAccessor();
      for (size_t v = 0; v < vals.size(); ++v)
        if (vals[v] != 0.f) {
          const Eigen::Vector3i c = g.frame.coords(v);
          acc.setValue(openvdb::Coord(c.x(), c.y(), c.z()), vals[v]);
        }
      grids.push_back(s);
    }
    auto o = openvdb::Vec3fGrid::create(openvdb::Vec3f(0.f));
    o->setName("orientation");
    o->setTransform(xform->copy());
    auto acc = o->getAccessor();
    for (size_t v = 0; v < ori.size(); ++v) {
      const openvdb::Vec3f x(ori[v].x(), ori[v].y(), ori[v].z());
      if (x != openvdb::Vec3f(0.f)) {
        const Eigen::Vector3i c = g.frame.coords(v);
        acc.setValue(openvdb::Coord(c.x(), c.y(), c.z()), x);
      }
    }
    grids.push_back(o);
    openvdb::MetaMap meta;
    meta.insertMeta("hairgraph:nx", openvdb::Int32Metadata(g.frame.nx));
    meta.insertMeta("hairgraph:ny", openvdb::Int32Metadata(g.frame.ny));
    meta.insertMeta("hairgraph:nz", openvdb::Int32Metadata(g.frame.nz));
    openvdb::io::File f(d.file("old.vdb"));
    EXPECT_TRUE(f.compression() & openvdb::io::COMPRESS_BLOSC);  // the default here
    f.write(grids, meta);
    f.close();
  }
  const GridSet a = readGrids(d.file("new.vdb")), b = readGrids(d.file("old.vdb"));
  auto sameBits = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  EXPECT_EQ(a.frame.nx, b.frame.nx);
  EXPECT_EQ(a.frame.voxel, b.frame.voxel);
  EXPECT_EQ(a.frame.origin, b.frame.origin);
  for (const char* n : {"hull", "confidence"}) EXPECT_TRUE(sameBits(a.scalar(n), b.scalar(n))) << n;
  EXPECT_TRUE(sameBits(a.vector("orientation"), b.vector("orientation")));
  // And they are the values written (zeros as +0: the background).
  std::vector<float> c0 = conf;
  for (auto& v : c0) v = v == 0.f ? 0.f : v;
  EXPECT_TRUE(sameBits(a.scalar("confidence"), c0));
  size_t differ = 0;  // non-zero vectors keep their bits, signed zeros included
  for (size_t v = 0; v < ori.size(); ++v)
    if (ori[v] != Eigen::Vector3f::Zero())
      differ += std::memcmp(a.vector("orientation")[v].data(), ori[v].data(), 12) != 0;
  EXPECT_EQ(differ, 0u);
}
