#include "obs/tls_server_context.h"

#include <openssl/bio.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace rmarl::obs {
namespace {

// An OpenSSL object freed by its free function `F`.
template <typename T, void (*F)(T*)>
struct FreeWith {
  void operator()(T* p) const { F(p); }
};
using OwnedBio = std::unique_ptr<BIO, FreeWith<BIO, BIO_free_all>>;
using OwnedX509 = std::unique_ptr<X509, FreeWith<X509, X509_free>>;
using OwnedKey = std::unique_ptr<EVP_PKEY, FreeWith<EVP_PKEY, EVP_PKEY_free>>;
using OwnedCtx = std::unique_ptr<SSL_CTX, FreeWith<SSL_CTX, SSL_CTX_free>>;

// OpenSSL's reasons for the last failure (its error queue, emptied).
std::string OpenSslError() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof(buf));
    absl::StrAppend(&out, out.empty() ? "" : "; ", buf);
  }
  return out.empty() ? "no PEM data" : out;
}

// The file's bytes, wiped when dropped: the key's among them.
struct Secret {
  std::string text;
  ~Secret() { OPENSSL_cleanse(text.data(), text.size()); }
};

absl::Status ReadFile(const std::string& what, const std::string& path, Secret* out) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  if (in) s << in.rdbuf();
  if (!in || in.bad()) {
    return absl::InvalidArgumentError(
        absl::StrCat("http: cannot read TLS ", what, " ", path, ": ", std::strerror(errno)));
  }
  out->text = s.str();
  return absl::OkStatus();
}

OwnedBio MemoryBio(const std::string& text) {
  return OwnedBio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// A passphrase callback that gives none: an encrypted key fails to load instead of prompting
// on a terminal from the I/O thread.
int NoPassphrase(char*, int, int, void*) { return 0; }

absl::StatusOr<std::shared_ptr<SSL_CTX>> Build(const TlsFiles& f, const Secret& cert,
                                               const Secret& key, const Secret& ca) {
  ERR_clear_error();
  OwnedCtx ctx(SSL_CTX_new(TLS_server_method()));
  if (ctx == nullptr) return absl::InternalError("http: SSL_CTX_new: " + OpenSslError());
  SSL_CTX* c = ctx.get();
  SSL_CTX_set_min_proto_version(c, TLS1_2_VERSION);
  SSL_CTX_set_options(
      c, SSL_OP_NO_RENEGOTIATION | SSL_OP_NO_COMPRESSION | SSL_OP_CIPHER_SERVER_PREFERENCE);
  // Nonblocking writes may be partial and resumed from a moved buffer; idle connections keep
  // no read and write buffers (many may be open at once).
  SSL_CTX_set_mode(c, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER |
                          SSL_MODE_RELEASE_BUFFERS);
  // Session resumption with client certificates needs an id context (else OpenSSL refuses).
  static const unsigned char kSessionContext[] = "rmarl-http";
  SSL_CTX_set_session_id_context(c, kSessionContext, sizeof(kSessionContext) - 1);

  // The certificate chain: the leaf first, then its intermediates (as
  // SSL_CTX_use_certificate_chain_file reads a file).
  OwnedBio bio = MemoryBio(cert.text);
  OwnedX509 leaf(PEM_read_bio_X509_AUX(bio.get(), nullptr, NoPassphrase, nullptr));
  if (leaf == nullptr || SSL_CTX_use_certificate(c, leaf.get()) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("http: cannot load TLS certificate ", f.cert, ": ", OpenSslError()));
  }
  while (X509* extra = PEM_read_bio_X509(bio.get(), nullptr, NoPassphrase, nullptr)) {
    if (SSL_CTX_add0_chain_cert(c, extra) != 1) {
      X509_free(extra);
      return absl::InvalidArgumentError(
          absl::StrCat("http: cannot load TLS certificate chain ", f.cert, ": ", OpenSslError()));
    }
  }
  ERR_clear_error();  // The end of the file, reached by the loop.

  bio = MemoryBio(key.text);
  OwnedKey pkey(PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassphrase, nullptr));
  if (pkey == nullptr || SSL_CTX_use_PrivateKey(c, pkey.get()) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("http: cannot load TLS key ", f.key, ": ", OpenSslError()));
  }
  if (SSL_CTX_check_private_key(c) != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "http: TLS key ", f.key, " does not match certificate ", f.cert, ": ", OpenSslError()));
  }

  if (!f.ca.empty()) {
    bio = MemoryBio(ca.text);
    int n = 0;
    while (X509* x = PEM_read_bio_X509_AUX(bio.get(), nullptr, NoPassphrase, nullptr)) {
      const OwnedX509 owned(x);
      // The CA list goes in the CertificateRequest, so that a client with several
      // certificates (a browser) offers the right one.
      if (X509_STORE_add_cert(SSL_CTX_get_cert_store(c), x) != 1 ||
          SSL_CTX_add_client_CA(c, x) != 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("http: cannot load TLS CA ", f.ca, ": ", OpenSslError()));
      }
      ++n;
    }
    ERR_clear_error();
    if (n == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("http: cannot load TLS CA ", f.ca, ": no certificate in it"));
    }
    SSL_CTX_set_verify(
        c, SSL_VERIFY_PEER | (f.require_client_cert ? SSL_VERIFY_FAIL_IF_NO_PEER_CERT : 0),
        nullptr);
  }
  return std::shared_ptr<SSL_CTX>(ctx.release(), SSL_CTX_free);
}

// A digest of the three files' bytes (their lengths too, so that no two contents collide by
// moving bytes between files), to see a change without keeping a copy of the key.
std::string Digest(const Secret& cert, const Secret& key, const Secret& ca) {
  std::string lengths = absl::StrCat(cert.text.size(), ",", key.text.size(), ",", ca.text.size());
  EVP_MD_CTX* md = EVP_MD_CTX_new();
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  const bool ok = md != nullptr && EVP_DigestInit_ex(md, EVP_sha256(), nullptr) == 1 &&
                  EVP_DigestUpdate(md, lengths.data(), lengths.size()) == 1 &&
                  EVP_DigestUpdate(md, cert.text.data(), cert.text.size()) == 1 &&
                  EVP_DigestUpdate(md, key.text.data(), key.text.size()) == 1 &&
                  EVP_DigestUpdate(md, ca.text.data(), ca.text.size()) == 1 &&
                  EVP_DigestFinal_ex(md, out, &n) == 1;
  EVP_MD_CTX_free(md);
  // Without a digest every read counts as a change: reloads happen, none is missed.
  if (!ok) return "";
  return std::string(reinterpret_cast<const char*>(out), n);
}

struct Contents {
  Secret cert, key, ca;
  absl::Status read;  // The first file that could not be read.
};

void ReadAll(const TlsFiles& f, Contents* c) {
  c->read = ReadFile("certificate", f.cert, &c->cert);
  if (c->read.ok()) c->read = ReadFile("key", f.key, &c->key);
  if (c->read.ok() && !f.ca.empty()) c->read = ReadFile("CA", f.ca, &c->ca);
}

}  // namespace

absl::StatusOr<std::unique_ptr<TlsServerContext>> TlsServerContext::Load(TlsFiles files) {
  std::unique_ptr<TlsServerContext> t(new TlsServerContext(std::move(files)));
  Contents c;
  ReadAll(t->files_, &c);
  if (!c.read.ok()) return c.read;
  absl::StatusOr<std::shared_ptr<SSL_CTX>> ctx = Build(t->files_, c.cert, c.key, c.ca);
  if (!ctx.ok()) return ctx.status();
  absl::MutexLock r(&t->reload_mu_);
  t->seen_digest_ = Digest(c.cert, c.key, c.ca);
  absl::MutexLock l(&t->mu_);
  t->ctx_ = *std::move(ctx);
  return t;
}

std::shared_ptr<SSL_CTX> TlsServerContext::Get() const {
  absl::MutexLock l(&mu_);
  return ctx_;
}

TlsServerContext::Reloaded TlsServerContext::Reload(std::string* error) {
  absl::MutexLock r(&reload_mu_);
  Contents c;
  ReadAll(files_, &c);
  // A file that cannot be read is a content of its own (its error), reported once.
  const std::string digest =
      c.read.ok() ? Digest(c.cert, c.key, c.ca) : std::string(c.read.message());
  if (!digest.empty() && digest == seen_digest_) return Reloaded::kUnchanged;
  seen_digest_ = digest;
  if (!c.read.ok()) {
    *error = std::string(c.read.message());
    return Reloaded::kFailed;
  }
  absl::StatusOr<std::shared_ptr<SSL_CTX>> ctx = Build(files_, c.cert, c.key, c.ca);
  if (!ctx.ok()) {
    *error = std::string(ctx.status().message());
    return Reloaded::kFailed;
  }
  absl::MutexLock l(&mu_);
  ctx_ = *std::move(ctx);
  return Reloaded::kReloaded;
}

}  // namespace rmarl::obs
