// The security files of a participant and their check before Fast DDS reads them
// (participant.hpp: SecurityFiles, security_files, check_security_files).
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "dds/participant.hpp"

namespace flexarm::dds {

namespace {

// The newest OpenSSL error as text; "" when there is none.
std::string openssl_error() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return {};
  char buf[256];
  ERR_error_string_n(code, buf, sizeof buf);
  return std::string(" (OpenSSL: ") + buf + ")";
}

using Bio = std::unique_ptr<BIO, decltype(&BIO_free)>;
using Cert = std::unique_ptr<X509, decltype(&X509_free)>;
using Store = std::unique_ptr<X509_STORE, decltype(&X509_STORE_free)>;

Bio open_file(const std::string& path, const char* what) {
  std::ifstream probe(path);
  if (!probe) {
    throw std::runtime_error("security: " + std::string(what) + " '" + path +
                             "' cannot be read (run tools/lab secure-init)");
  }
  Bio bio(BIO_new_file(path.c_str(), "r"), &BIO_free);
  if (!bio) {
    throw std::runtime_error("security: " + std::string(what) + " '" + path +
                             "' cannot be opened" + openssl_error());
  }
  return bio;
}

Cert read_certificate(const std::string& path, const char* what) {
  Bio bio = open_file(path, what);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr), &X509_free);
  if (!cert) {
    throw std::runtime_error("security: " + std::string(what) + " '" + path +
                             "' is not a PEM certificate" + openssl_error());
  }
  return cert;
}

Store store_of(const Cert& ca, const std::string& ca_path) {
  Store store(X509_STORE_new(), &X509_STORE_free);
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) {
    throw std::runtime_error("security: cannot use the CA '" + ca_path + "'" + openssl_error());
  }
  return store;
}

// A document signed with `openssl smime -sign -text` by the CA.
void verify_signed(const std::string& path, const char* what, const Cert& ca,
                   const std::string& ca_path) {
  Bio bio = open_file(path, what);
  BIO* content_raw = nullptr;
  std::unique_ptr<PKCS7, decltype(&PKCS7_free)> p7(SMIME_read_PKCS7(bio.get(), &content_raw),
                                                   &PKCS7_free);
  Bio content(content_raw, &BIO_free);
  if (!p7) {
    throw std::runtime_error("security: " + std::string(what) + " '" + path +
                             "' is not an S/MIME signed document" + openssl_error());
  }
  Store store = store_of(ca, ca_path);
  Bio out(BIO_new(BIO_s_mem()), &BIO_free);
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    throw std::runtime_error("security: " + std::string(what) + " '" + path +
                             "' does not verify against the CA '" + ca_path +
                             "': it was altered, or signed by another CA" + openssl_error());
  }
}

}  // namespace

SecurityFiles security_files(const std::string& dir, const std::string& identity) {
  SecurityFiles f;
  f.ca = dir + "/ca.cert.pem";
  f.certificate = dir + "/identities/" + identity + ".cert.pem";
  f.private_key = dir + "/identities/" + identity + ".key.pem";
  f.governance = dir + "/governance.smime";
  f.permissions = dir + "/permissions/" + identity + ".smime";
  return f;
}

void check_security_files(const SecurityFiles& files) {
  const Cert ca = read_certificate(files.ca, "CA certificate");
  const Cert cert = read_certificate(files.certificate, "identity certificate");
  {
    Store store = store_of(ca, files.ca);
    std::unique_ptr<X509_STORE_CTX, decltype(&X509_STORE_CTX_free)> ctx(X509_STORE_CTX_new(),
                                                                        &X509_STORE_CTX_free);
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1 ||
        X509_verify_cert(ctx.get()) != 1) {
      const int err = ctx ? X509_STORE_CTX_get_error(ctx.get()) : 0;
      throw std::runtime_error("security: identity certificate '" + files.certificate +
                               "' is not signed by the CA '" + files.ca +
                               "': " + X509_verify_cert_error_string(err));
    }
  }
  {
    Bio bio = open_file(files.private_key, "private key");
    std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)> key(
        PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr), &EVP_PKEY_free);
    if (!key) {
      throw std::runtime_error("security: private key '" + files.private_key +
                               "' is not a PEM private key" + openssl_error());
    }
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      throw std::runtime_error("security: private key '" + files.private_key +
                               "' does not belong to the certificate '" + files.certificate +
                               "'" + openssl_error());
    }
  }
  verify_signed(files.governance, "governance file", ca, files.ca);
  verify_signed(files.permissions, "permissions file", ca, files.ca);
}

}  // namespace flexarm::dds
