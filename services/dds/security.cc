#include "services/dds/security.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>

namespace quad::services {

namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free_all(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct Pkcs7Free {
  void operator()(PKCS7* p) const { PKCS7_free(p); }
};
struct StoreFree {
  void operator()(X509_STORE* s) const { X509_STORE_free(s); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;

// OpenSSL's first queued error as text (and the queue cleared), or "" if none.
std::string opensslError() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return {};
  char buf[256];
  ERR_error_string_n(code, buf, sizeof buf);
  return std::string(" (") + buf + ")";
}

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw KeystoreError("keystore file '" + file + "': " + what);
}

Bio openFile(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    fail(file, "does not exist (create a keystore with: bash deploy/make_keystore.sh DIR)");
  }
  if (std::filesystem::is_directory(file, ec)) fail(file, "is a directory, not a file");
  // Bounded: every keystore file is a few kB.
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > (1u << 20)) fail(file, "is larger than 1 MiB: not a keystore file");
  Bio bio(BIO_new_file(file.c_str(), "r"));
  if (!bio) fail(file, "cannot be read" + opensslError());
  return bio;
}

Cert readCertificate(const std::string& file) {
  Bio bio = openFile(file);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(file, "is not a PEM X.509 certificate" + opensslError());
  return cert;
}

std::string timeText(const ASN1_TIME* t) {
  Bio mem(BIO_new(BIO_s_mem()));
  if (!mem || ASN1_TIME_print(mem.get(), t) != 1) return "<unprintable time>";
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string subjectRfc2253(X509* cert) {
  Bio mem(BIO_new(BIO_s_mem()));
  if (!mem || X509_NAME_print_ex(mem.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253) < 0) {
    return {};
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

void checkValidity(const std::string& file, X509* cert, std::time_t now) {
  if (X509_cmp_time(X509_get0_notBefore(cert), &now) > 0) {
    fail(file, "certificate not valid before " + timeText(X509_get0_notBefore(cert)));
  }
  if (X509_cmp_time(X509_get0_notAfter(cert), &now) < 0) {
    fail(file, "certificate expired on " + timeText(X509_get0_notAfter(cert)));
  }
}

// The signed text of an S/MIME document signed by `ca` (verified against it alone).
std::string verifiedDocument(const std::string& file, X509* ca, const std::string& ca_file,
                             std::time_t now) {
  Bio bio = openFile(file);
  BIO* content_raw = nullptr;
  std::unique_ptr<PKCS7, Pkcs7Free> p7(SMIME_read_PKCS7(bio.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) fail(file, "is not an S/MIME signed document" + opensslError());
  std::unique_ptr<X509_STORE, StoreFree> store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) {
    fail(file, "cannot set up its verification" + opensslError());
  }
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  Bio out(BIO_new(BIO_s_mem()));
  if (!out ||
      PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    fail(file, "is not signed by the keystore's CA '" + ca_file + "'" + opensslError());
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(std::max(n, 0L)));
}

// The text of the first <tag>...</tag> in xml, or "" if none.
std::string element(const std::string& xml, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const auto a = xml.find(open);
  if (a == std::string::npos) return {};
  const auto b = xml.find(close, a + open.size());
  if (b == std::string::npos) return {};
  return xml.substr(a + open.size(), b - a - open.size());
}

}  // namespace

const char* roleName(DdsRole role) {
  switch (role) {
    case DdsRole::kPlant: return "plant";
    case DdsRole::kController: return "controller";
    case DdsRole::kMonitor: return "monitor";
    case DdsRole::kOperator: return "operator";
  }
  return "unknown";
}

std::optional<DdsRole> roleOfName(const std::string& name) {
  for (DdsRole r : {DdsRole::kPlant, DdsRole::kController, DdsRole::kMonitor, DdsRole::kOperator}) {
    if (name == roleName(r)) return r;
  }
  return std::nullopt;
}

SecurityFiles keystoreFiles(const std::string& dir, DdsRole role) {
  std::error_code ec;
  std::filesystem::path d = std::filesystem::absolute(dir, ec);
  if (ec) d = dir;
  const std::filesystem::path r = d / roleName(role);
  const std::filesystem::path permissions_ca = d / "permissions_ca.pem";
  return {(d / "ca.pem").string(),
          (std::filesystem::exists(permissions_ca, ec) ? permissions_ca : d / "ca.pem").string(),
          (d / "governance.p7s").string(),
          (r / "cert.pem").string(),
          (r / "key.pem").string(),
          (r / "permissions.p7s").string()};
}

void checkKeystore(const SecurityFiles& files, std::optional<int64_t> now_unix_s) {
  ERR_clear_error();
  const std::time_t now = now_unix_s ? static_cast<std::time_t>(*now_unix_s) : std::time(nullptr);
  Cert ca = readCertificate(files.ca);
  checkValidity(files.ca, ca.get(), now);

  Cert cert = readCertificate(files.certificate);
  checkValidity(files.certificate, cert.get(), now);
  if (X509_check_issued(ca.get(), cert.get()) != X509_V_OK ||
      X509_verify(cert.get(), X509_get0_pubkey(ca.get())) != 1) {
    ERR_clear_error();
    fail(files.certificate, "identity certificate is not signed by the keystore's CA '" + files.ca +
                                "' (a certificate of another keystore?)");
  }

  {
    Bio bio = openFile(files.private_key);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail(files.private_key, "is not a PEM private key" + opensslError());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      fail(files.private_key, "is not the private key of '" + files.certificate + "'");
    }
  }

  Cert permissions_ca = readCertificate(files.permissions_ca);
  checkValidity(files.permissions_ca, permissions_ca.get(), now);
  const std::string governance =
      verifiedDocument(files.governance, permissions_ca.get(), files.permissions_ca, now);
  if (governance.find("<domain_access_rules>") == std::string::npos) {
    fail(files.governance, "is not a DDS-Security governance document (no domain_access_rules)");
  }
  const std::string permissions =
      verifiedDocument(files.permissions, permissions_ca.get(), files.permissions_ca, now);
  const std::string granted = element(permissions, "subject_name");
  if (granted.empty()) {
    fail(files.permissions, "is not a DDS-Security permissions document (no subject_name)");
  }
  const std::string subject = subjectRfc2253(cert.get());
  if (granted != subject) {
    fail(files.permissions, "grants '" + granted + "', but the identity certificate '" +
                                files.certificate + "' is '" + subject + "'");
  }
}

void addSecurityProperties(const SecurityFiles& files,
                           eprosima::fastrtps::rtps::PropertyPolicy* properties) {
  auto& p = properties->properties();
  // Fast DDS 2.9 takes "file://" URIs only; the paths are made absolute (keystoreFiles).
  const auto file = [](const std::string& path) { return "file://" + path; };
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(files.ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(files.certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(files.private_key));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                 file(files.permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(files.governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(files.permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

std::string resolveKeystore(const std::string& keystore_flag, bool insecure_flag) {
  if (insecure_flag && !keystore_flag.empty()) {
    throw std::invalid_argument("--keystore '" + keystore_flag +
                                "' and --insecure: give one of them, not both");
  }
  if (insecure_flag) return {};
  std::string source = "--keystore";
  std::string dir = keystore_flag;
  if (dir.empty()) {
    const char* insecure = std::getenv(kInsecureEnvVar);
    const std::string insecure_text = insecure != nullptr ? insecure : "";
    if (insecure_text == "1") return {};
    if (!insecure_text.empty() && insecure_text != "0") {
      throw std::invalid_argument(std::string("$") + kInsecureEnvVar + " = '" + insecure_text +
                                  "': allowed values are 1 (without DDS-Security) and 0");
    }
    const char* env = std::getenv(kKeystoreEnvVar);
    if (env != nullptr) dir = env;
    source = std::string("$") + kKeystoreEnvVar;
  }
  if (dir.empty()) {
    throw std::invalid_argument(
        std::string("DDS-Security is on and no keystore is given: pass --keystore DIR or set $") +
        kKeystoreEnvVar +
        " (create one with: bash deploy/make_keystore.sh DIR), or run without "
        "DDS-Security with --insecure or $" +
        kInsecureEnvVar + "=1");
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw std::invalid_argument(source + " = '" + dir +
                                "': not a keystore directory (create one with: bash "
                                "deploy/make_keystore.sh " +
                                dir + ")");
  }
  return dir;
}

std::string vehiclePartition(uint32_t vehicle_id) {
  return "quad_vehicle_" + std::to_string(vehicle_id);
}

}  // namespace quad::services
