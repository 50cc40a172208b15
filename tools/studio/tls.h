/// @file tls.h
/// @brief A self-signed certificate for `hairgraph studio --https`: phones give a page the
/// live camera (getUserMedia) only in a secure context, and a plain-http studio on the
/// network is not one.
#pragma once

#include <string>
#include <vector>

namespace hairgraph::studio {

/// Where a certificate and its key live.
struct TlsFiles {
  std::string cert;  ///< PEM certificate
  std::string key;   ///< PEM private key (mode 0600)
};

/// Makes `files` hold a self-signed certificate (EC P-256, SHA-256, ten years, subject
/// "hairgraph studio") valid for `names`: host names, and IPv4/IPv6 addresses written as
/// such. Existing readable files are kept, so a phone that accepted the certificate once
/// keeps accepting it. Both are written under temporary names, then renamed. Throws Error.
void ensureSelfSignedCertificate(const TlsFiles& files, const std::vector<std::string>& names);

}  // namespace hairgraph::studio
