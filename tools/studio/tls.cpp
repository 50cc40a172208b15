// Self-signed certificates for the studio, with OpenSSL (which cpp-httplib's SSLServer uses).
#include "tls.h"

#include <arpa/inet.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

namespace hairgraph::studio {
namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using PKey = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Ext = std::unique_ptr<X509_EXTENSION, Deleter<X509_EXTENSION, X509_EXTENSION_free>>;

void bioFree(BIO* b) { BIO_free(b); }
using Bio = std::unique_ptr<BIO, Deleter<BIO, bioFree>>;

[[noreturn]] void fail(const std::string& what) {
  throw Error("studio: cannot make a TLS certificate: " + what);
}

std::string bioText(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, size_t(n));
}

bool isIp(const std::string& s) {
  unsigned char buf[16];
  return inet_pton(AF_INET, s.c_str(), buf) == 1 || inet_pton(AF_INET6, s.c_str(), buf) == 1;
}

/// Both files readable as a certificate and a key that belong together.
bool usable(const TlsFiles& f) {
  Bio cb(BIO_new_file(f.cert.c_str(), "r")), kb(BIO_new_file(f.key.c_str(), "r"));
  if (!cb || !kb) return false;
  Cert c(PEM_read_bio_X509(cb.get(), nullptr, nullptr, nullptr));
  PKey k(PEM_read_bio_PrivateKey(kb.get(), nullptr, nullptr, nullptr));
  return c && k && X509_check_private_key(c.get(), k.get()) == 1;
}

}  // namespace

void ensureSelfSignedCertificate(const TlsFiles& files, const std::vector<std::string>& names) {
  if (usable(files)) return;
  PKey key(EVP_EC_gen("P-256"));
  if (!key) fail("no EC key");
  Cert cert(X509_new());
  if (!cert) fail("no certificate");
  X509_set_version(cert.get(), 2);  // v3, for subjectAltName
  unsigned char serial[8];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;  // positive
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -3600);  // a phone's clock a little behind
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), 10L * 365 * 24 * 3600);
  X509_set_pubkey(cert.get(), key.get());
  X509_NAME* subject = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(subject, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("hairgraph studio"), -1, -1, 0);
  X509_set_issuer_name(cert.get(), subject);
  std::string san;
  for (const std::string& n : names) {
    if (n.empty() || n == "0.0.0.0" || n == "::") continue;
    san += (san.empty() ? "" : ",") + std::string(isIp(n) ? "IP:" : "DNS:") + n;
  }
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, cert.get(), cert.get(), nullptr, nullptr, 0);
  if (!san.empty()) {
    Ext ext(X509V3_EXT_conf_nid(nullptr, &ctx, NID_subject_alt_name, san.c_str()));
    if (!ext) fail("bad names " + san);
    X509_add_ext(cert.get(), ext.get(), -1);
  }
  if (X509_sign(cert.get(), key.get(), EVP_sha256()) <= 0) fail("signing failed");

  Bio cb(BIO_new(BIO_s_mem())), kb(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(cb.get(), cert.get()) ||
      !PEM_write_bio_PrivateKey(kb.get(), key.get(), nullptr, nullptr, 0, nullptr, nullptr))
    fail("cannot encode PEM");
  for (const std::string* p : {&files.cert, &files.key}) {
    const std::filesystem::path dir = std::filesystem::path(*p).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  }
  // The key first, private from the start: writeAtomic's temporary file is chmod'ed before
  // anything is written to it.
  writeAtomic(files.key, [&](const std::string& tmp) {
    { std::ofstream(tmp, std::ios::binary | std::ios::trunc); }
    ::chmod(tmp.c_str(), 0600);
    std::ofstream(tmp, std::ios::binary | std::ios::trunc) << bioText(kb.get());
  });
  writeFileAtomic(files.cert, bioText(cb.get()));
}

}  // namespace hairgraph::studio
