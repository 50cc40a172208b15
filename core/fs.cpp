// Atomic writes and content hashes.
#include "hairgraph/fs.h"

#include "hairgraph/node.h"

#include <xxhash.h>

#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

namespace hairgraph {

namespace {

std::string tempName(const std::string& path) {
  // Same folder (so rename is atomic), keep the extension last so writers that choose a
  // format by extension (OpenImageIO, OpenMesh) still see it.
  static thread_local std::mt19937_64 rng{std::random_device{}() ^ (uint64_t(::getpid()) << 32)};
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  std::string stem = path, ext;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    stem = path.substr(0, dot);
    ext = path.substr(dot);
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, ".tmp%d_%016llx", int(::getpid()),
                static_cast<unsigned long long>(rng()));
  return stem + buf + ext;
}

std::string hex128(XXH128_hash_t h) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}

}  // namespace

void writeAtomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = tempName(path);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write (rename failed: " + std::strerror(err) + ")");
  }
}

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  writeAtomic(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path + ": cannot open for writing: " + std::strerror(errno));
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) throw Error(path + ": write failed");
  });
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path + ": read failed");
  return ss.str();
}

std::string hashBytes(const std::string& bytes) {
  return hex128(XXH3_128bits(bytes.data(), bytes.size()));
}

std::string hashFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path + ": cannot open for hashing: " + std::strerror(errno));
  XXH3_state_t* st = XXH3_createState();
  XXH3_128bits_reset(st);
  std::vector<char> buf(1 << 16);
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) XXH3_128bits_update(st, buf.data(), n);
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  const XXH128_hash_t h = XXH3_128bits_digest(st);
  XXH3_freeState(st);
  if (bad) throw Error(path + ": read failed while hashing");
  return hex128(h);
}

}  // namespace hairgraph
