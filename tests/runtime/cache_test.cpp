// Cache keys, manifests and entries.
#include "hairgraph/cache.h"

#include "hairgraph/fs.h"
#include "helpers.h"

namespace hairgraph::test {
namespace {

KeyIngredients sample() {
  KeyIngredients k;
  k.type = "orient2d";
  k.version = 3;
  k.view = "045";
  k.azimuth_deg = 45;
  k.views = {{"000", 0}, {"045", 45}};
  k.params = {{"kernel", "9"}, {"sigma_u", "1.8"}};
  k.inputs = {{"image", {{"0123456789abcdef0123456789abcdef", "045", "/some/path/045.png"}}},
              {"mask", {}}};
  return k;
}

TEST(CacheKey, SameIngredientsSameKeyWhateverThePaths) {
  KeyIngredients a = sample(), b = sample();
  b.inputs[0].second[0].source =
      "/elsewhere/on/another/machine.png";  // paths are not part of the key
  EXPECT_EQ(a.key(), b.key());
  EXPECT_EQ(a.key().size(), 32u);
  EXPECT_EQ(a.text(), b.text());
}

TEST(CacheKey, EveryIngredientChangesTheKey) {
  const std::string k0 = sample().key();
  std::vector<std::function<void(KeyIngredients&)>> changes = {
      [](KeyIngredients& k) { k.type = "orient3d"; },
      [](KeyIngredients& k) { k.version = 4; },
      [](KeyIngredients& k) { k.view = "000"; },
      [](KeyIngredients& k) { k.azimuth_deg = 46; },
      [](KeyIngredients& k) { k.views.pop_back(); },
      [](KeyIngredients& k) { k.params["kernel"] = "11"; },
      [](KeyIngredients& k) { k.params["extra"] = "1"; },
      [](KeyIngredients& k) { k.inputs[0].second[0].hash[5] = 'f'; },
      [](KeyIngredients& k) { k.inputs[0].second[0].view = "000"; },
      [](KeyIngredients& k) {
        k.inputs[1].second.push_back({"00000000000000000000000000000000", "", ""});
      },
      // No value can impersonate another field.
      [](KeyIngredients& k) {
        k.params = {{"kernel", "9\nparam 7:sigma_u 3:1.8"}};
      },
  };
  std::set<std::string> keys{k0};
  for (auto& change : changes) {
    KeyIngredients k = sample();
    change(k);
    EXPECT_TRUE(keys.insert(k.key()).second) << k.text();
  }
}

TEST(CacheKey, DifferencesSayWhatChanged) {
  KeyIngredients a = sample(), b = sample();
  b.params["kernel"] = "11";
  b.version = 4;
  b.inputs[0].second[0].hash = "ffffffffffffffffffffffffffffffff";
  auto d = b.differences(a);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0], "node version 3 -> 4");
  EXPECT_EQ(d[1], "parameter kernel: 9 -> 11");
  EXPECT_EQ(d[2], "input image: content of /some/path/045.png changed");
}

TEST(CacheManifest, RoundTripsThroughJson) {
  Manifest m;
  m.key = sample().key();
  m.id = "orient2d[045]";
  m.ingredients = sample();
  m.outputs["orient"] = {"outputs/orient.exr", "abc", 12};
  m.pictures = {"a.png"};
  m.warnings = {"careful"};
  m.seconds = 1.5;
  Manifest r = Manifest::fromJson(m.toJson());
  EXPECT_EQ(r.toJson(), m.toJson());
  EXPECT_EQ(r.ingredients.key(), m.key);
  EXPECT_THROW(Manifest::fromJson("{\"format\": 1}"), Error);
  EXPECT_THROW(Manifest::fromJson("not json"), Error);
}

TEST(CacheEntries, CommitLookupAndDamage) {
  TempDir d;
  Cache c(d / "cache");
  Manifest m;
  m.ingredients = sample();
  m.key = m.ingredients.key();
  m.id = "x";
  EXPECT_FALSE(c.lookup(m.key));
  std::string tmp = c.beginEntry(m.key);
  writeText(tmp + "/outputs/out.txt", "hello");
  m.outputs["out"] = {"outputs/out.txt", hashFile(tmp + "/outputs/out.txt"), 5};
  EXPECT_FALSE(c.lookup(m.key));  // not visible before the commit
  c.commitEntry(tmp, m);
  auto hit = c.lookup(m.key);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->outputs.at("out").hash, m.outputs["out"].hash);
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_TRUE(c.verify().empty());
  // A truncated output makes the entry unusable (recomputed), and verify says so.
  writeText(c.entryDir(m.key) + "/outputs/out.txt", "he");
  EXPECT_FALSE(c.lookup(m.key));
  EXPECT_EQ(c.verify().size(), 1u);
}

TEST(CacheEntries, StaleTemporariesOfDeadProcessesAreRemoved) {
  TempDir d;
  Cache c(d / "cache");
  fs::create_directories(d / "cache/tmp/abc.999999999.0/outputs");  // no such pid
  std::string mine = c.beginEntry("def");
  c.removeStaleTemporaries();
  EXPECT_FALSE(fs::exists(d / "cache/tmp/abc.999999999.0"));
  EXPECT_TRUE(fs::exists(mine));
}

TEST(CacheEntries, GcKeepsWhatTheLatestRunsUse) {
  TempDir d;
  Cache c(d / "cache");
  for (const char* id : {"a", "b"}) {
    Manifest m;
    m.ingredients = sample();
    m.ingredients.view = id;
    m.key = m.ingredients.key();
    m.id = id;
    c.commitEntry(c.beginEntry(m.key), m);
    if (std::string(id) == "a") c.recordLast("a", m.key);
  }
  EXPECT_EQ(c.usage().entries, 2u);
  // The stat memo forgets removed files.
  writeText(d / "gone.txt", "x");
  writeText(d / "kept.txt", "y");
  ageFile(d / "gone.txt");
  ageFile(d / "kept.txt");
  c.hashInput(d / "gone.txt");
  c.hashInput(d / "kept.txt");
  c.saveMemo();
  fs::remove(d / "gone.txt");
  c.gc();
  EXPECT_EQ(c.usage().entries, 1u);
  EXPECT_TRUE(c.lookup(*c.lastKey("a")));
  const std::string memo = readText(d / "cache/hashmemo.json");
  EXPECT_EQ(memo.find("gone.txt"), std::string::npos) << memo;
  EXPECT_NE(memo.find("kept.txt"), std::string::npos) << memo;
  EXPECT_EQ(c.hashInput(d / "kept.txt"), hashBytes("y"));
  c.clear();
  EXPECT_EQ(c.usage().entries, 0u);
  EXPECT_FALSE(c.lastKey("a"));
}

TEST(CacheMemo, HashesByContentNotByPath) {
  TempDir d;
  Cache c(d / "cache");
  writeText(d / "a.txt", "same bytes");
  writeText(d / "b.txt", "same bytes");
  EXPECT_EQ(c.hashInput(d / "a.txt"), c.hashInput(d / "b.txt"));
  writeText(d / "a.txt", "other bytes");
  EXPECT_NE(c.hashInput(d / "a.txt"), c.hashInput(d / "b.txt"));
  EXPECT_EQ(c.hashInput(d / "a.txt"), hashBytes("other bytes"));
}

// A file rewritten in the same timestamp tick keeps its size and mtime: only files quiet for
// more than 2 s are remembered, the others are hashed again.
TEST(CacheMemo, AFreshlyWrittenFileIsHashedAgainEvenWithTheSameStat) {
  TempDir d;
  Cache c(d / "cache");
  const std::string f = d / "a.txt";
  writeText(f, "first bytes");
  ageFile(f, -60);  // fresh however slowly this runs: a future mtime is as fresh as now
  const auto mtime = fs::last_write_time(f);
  EXPECT_EQ(c.hashInput(f), hashBytes("first bytes"));
  writeText(f, "other bytes");  // same size, same inode
  fs::last_write_time(f, mtime);
  EXPECT_EQ(c.hashInput(f), hashBytes("other bytes"));
  c.saveMemo();
  Cache again(d / "cache");
  EXPECT_EQ(again.hashInput(f), hashBytes("other bytes"));
}

TEST(CacheMemo, RemembersQuietFilesUntilTheirStatChanges) {
  TempDir d;
  const std::string f = d / "a.txt";
  writeText(f, "first bytes");
  ageFile(f, 10);
  {
    Cache c(d / "cache");
    EXPECT_EQ(c.hashInput(f), hashBytes("first bytes"));
    c.saveMemo();
  }
  ASSERT_TRUE(fs::is_regular_file(d / "cache/hashmemo.json"));
  writeText(f, "other bytes");  // same size, new mtime
  ageFile(f, 5);
  Cache c(d / "cache");
  EXPECT_EQ(c.hashInput(f), hashBytes("other bytes"));
}

TEST(CacheMemo, PhotoSizesAreRememberedAndFollowTheFile) {
  TempDir d;
  const std::string f = d / "000.png";
  writeGrey(f, 16, 8, [](int x, int) { return x; });
  ageFile(f);
  {
    Cache c(d / "cache");
    EXPECT_EQ(c.photoSize(f), std::make_pair(16, 8));
    EXPECT_EQ(c.hashInput(f), hashFile(f));
    c.saveMemo();
  }
  {
    Cache c(d / "cache");
    EXPECT_EQ(c.photoSize(f), std::make_pair(16, 8));
  }
  writeGrey(f, 20, 10, [](int x, int) { return x; });
  Cache c(d / "cache");
  EXPECT_EQ(c.photoSize(f), std::make_pair(20, 10));
  EXPECT_EQ(c.hashInput(f), hashFile(f));
  writeText(d / "bad.png", "not a picture");
  EXPECT_THROW(c.photoSize(d / "bad.png"), Error);
}

}  // namespace
}  // namespace hairgraph::test

namespace hairgraph::test {
namespace {

// The key of fixed ingredients is a constant: the same on every machine and every run
// (xxHash3-128 of the canonical text). If this changes, every cache in the world is void:
// only do it on purpose (bump the "hairgraph-cache-key" version line).
TEST(CacheKey, IsPinned) {
  EXPECT_EQ(hashBytes("hairgraph"), "9adaa4f1df1404f439b3303fd0da2f7e");
  EXPECT_EQ(sample().key(), "1cc6b5db29cc2bc5f72274bf75c42e1d");
}

}  // namespace
}  // namespace hairgraph::test
