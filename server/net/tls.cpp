#include "server/net/tls.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace basintwin::server {

namespace {

std::string read_file(const std::filesystem::path& file, const char* flag) {
  std::error_code error;
  if (std::filesystem::is_directory(file, error)) {
    throw std::invalid_argument(std::string(flag) + " = " + file.string() +
                                ": is a directory, not a PEM file");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(std::string(flag) + " = " + file.string() +
                                ": cannot read the file");
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// OpenSSL's most recent error as text (and the queue cleared), for the messages.
std::string openssl_error() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return "no PEM block found";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  return text;
}

struct BioDeleter {
  void operator()(BIO* bio) const { BIO_free(bio); }
};
struct X509Deleter {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyDeleter {
  void operator()(EVP_PKEY* key) const { EVP_PKEY_free(key); }
};

std::unique_ptr<BIO, BioDeleter> memory_bio(const std::string& text) {
  return std::unique_ptr<BIO, BioDeleter>(
      BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// Refuses passphrase prompts: the server starts unattended, so the key must be unencrypted.
int no_passphrase(char*, int, int, void*) { return -1; }

}  // namespace

TlsFiles load_tls_files(const std::filesystem::path& cert_file,
                        const std::filesystem::path& key_file) {
  TlsFiles files{cert_file, key_file, read_file(cert_file, "tls-cert"),
                 read_file(key_file, "tls-key")};
  ERR_clear_error();
  const auto cert_bio = memory_bio(files.cert_pem);
  const std::unique_ptr<X509, X509Deleter> cert(
      PEM_read_bio_X509(cert_bio.get(), nullptr, no_passphrase, nullptr));
  if (!cert) {
    throw std::invalid_argument(
        "tls-cert = " + cert_file.string() +
        ": not a PEM certificate (-----BEGIN CERTIFICATE-----): " + openssl_error());
  }
  const auto key_bio = memory_bio(files.key_pem);
  const std::unique_ptr<EVP_PKEY, KeyDeleter> key(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, no_passphrase, nullptr));
  if (!key) {
    throw std::invalid_argument("tls-key = " + key_file.string() +
                                ": not an unencrypted PEM private key (-----BEGIN PRIVATE "
                                "KEY-----): " +
                                openssl_error());
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw std::invalid_argument("tls-key = " + key_file.string() +
                                ": is not the private key of the certificate in --tls-cert " +
                                cert_file.string());
  }
  return files;
}

}  // namespace basintwin::server
