// TLS credentials from PEM files, checked with OpenSSL before gRPC sees them (see tls.h).
#include "rescueplan/server/security/tls.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <fstream>
#include <sstream>

#include <grpcpp/security/server_credentials.h>

#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {
namespace {

Result<std::string> ReadPem(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(flag + ": cannot read " + api::Quoted(path, 200));
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().find("-----BEGIN ") == std::string::npos)
    return Status::InvalidArgument(flag + ": " + api::Quoted(path, 200) + " is not a PEM file");
  return text.str();
}

// Checks that `cert_pem` holds a certificate whose public key matches `key_pem`.
Status CheckKeyPair(const std::string& cert_pem, const std::string& key_pem) {
  BIO* cert_bio = BIO_new_mem_buf(cert_pem.data(), int(cert_pem.size()));
  X509* cert = PEM_read_bio_X509(cert_bio, nullptr, nullptr, nullptr);
  BIO_free(cert_bio);
  BIO* key_bio = BIO_new_mem_buf(key_pem.data(), int(key_pem.size()));
  EVP_PKEY* key = PEM_read_bio_PrivateKey(key_bio, nullptr, nullptr, nullptr);
  BIO_free(key_bio);
  Status s;
  if (cert == nullptr) s = Status::InvalidArgument("--tls-cert-file holds no PEM certificate");
  else if (key == nullptr)
    s = Status::InvalidArgument("--tls-key-file holds no PEM private key (or it is encrypted)");
  else if (X509_check_private_key(cert, key) != 1)
    s = Status::InvalidArgument(
        "--tls-key-file does not match the certificate of "
        "--tls-cert-file");
  X509_free(cert);
  EVP_PKEY_free(key);
  ERR_clear_error();
  return s;
}

Status CheckCaBundle(const std::string& pem) {
  BIO* bio = BIO_new_mem_buf(pem.data(), int(pem.size()));
  X509* first = PEM_read_bio_X509(bio, nullptr, nullptr, nullptr);
  BIO_free(bio);
  const bool ok = first != nullptr;
  X509_free(first);
  ERR_clear_error();
  if (!ok) return Status::InvalidArgument("--tls-client-ca-file holds no PEM certificate");
  return Status::Ok();
}

}  // namespace

Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerConfig& c) {
  if (c.tls_cert_file.empty()) return grpc::InsecureServerCredentials();
  Result<std::string> cert = ReadPem("--tls-cert-file", c.tls_cert_file);
  if (!cert.ok()) return cert.status();
  Result<std::string> key = ReadPem("--tls-key-file", c.tls_key_file);
  if (!key.ok()) return key.status();
  if (Status s = CheckKeyPair(*cert, *key); !s.ok()) return s;
  const bool mutual = !c.tls_client_ca_file.empty();
  grpc::SslServerCredentialsOptions options(
      mutual ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
             : GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  if (mutual) {
    Result<std::string> ca = ReadPem("--tls-client-ca-file", c.tls_client_ca_file);
    if (!ca.ok()) return ca.status();
    if (Status s = CheckCaBundle(*ca); !s.ok()) return s;
    options.pem_root_certs = *ca;
  }
  options.pem_key_cert_pairs.push_back({*key, *cert});
  return grpc::SslServerCredentials(options);
}

}  // namespace rescueplan::server
