// The server's TLS certificate and key (`serve --tls-cert FILE --tls-key FILE`), read and
// checked once at start-up with OpenSSL, so that a wrong file is a clear error naming the
// flag and the file rather than a failed handshake later.
#pragma once

#include <filesystem>
#include <string>

namespace basintwin::server {

struct TlsFiles {
  std::filesystem::path cert_file;
  std::filesystem::path key_file;
  // PEM text: the certificate chain (server certificate first) and its private key.
  std::string cert_pem;
  std::string key_pem;
};

// Reads both files and checks that the first holds a PEM certificate, the second a PEM
// private key (unencrypted), and that the key belongs to the certificate. Throws
// std::invalid_argument "tls-cert = FILE: ..." or "tls-key = FILE: ...".
TlsFiles load_tls_files(const std::filesystem::path& cert_file,
                        const std::filesystem::path& key_file);

}  // namespace basintwin::server
