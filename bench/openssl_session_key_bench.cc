// Per-call cost on OpenSSL 3 of the two operations Fast DDS 2.9's AES-GCM-GMAC transform does for
// every protected message it decodes (docs/security.md, Cost; figures in docs/benchmarks.md,
// DDS-Security cost): the session key derivation, HMAC-SHA256 of 46 bytes ("SessionKey", a 32-byte
// master salt, a 4-byte session id) under a 32-byte master key, and the AES-256-GCM decryption of
// a message body. Each is measured the way Fast DDS 2.9 calls OpenSSL (an EVP_PKEY and a digest
// fetch per HMAC; a new cipher context and an implicit cipher fetch per decryption) and with the
// algorithm fetched once. Every variant is checked first (RFC 4231 vectors, an encrypt/decrypt
// round trip, a forged tag refused) and its last output again after the timed loop.
// Run: build/bench/openssl_session_key_bench.

#include <benchmark/benchmark.h>
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/params.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace {

using Bytes = std::vector<unsigned char>;
using Digest = std::array<unsigned char, 32>;

// ---- HMAC-SHA256 ------------------------------------------------------------------------------

// As Fast DDS 2.9 does it: an EVP_PKEY for the key and EVP_DigestSign with EVP_sha256(); every
// call creates and frees the key, the digest context and (inside DigestSignInit) a PKEY context.
bool hmacPkeyPerCall(const unsigned char* key, size_t key_len, const unsigned char* data,
                     size_t data_len, Digest& out) {
  EVP_PKEY* pkey = EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, nullptr, key, static_cast<int>(key_len));
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  size_t len = 0;
  bool ok = pkey != nullptr && ctx != nullptr &&
            EVP_DigestSignInit(ctx, nullptr, EVP_sha256(), nullptr, pkey) == 1 &&
            EVP_DigestSignUpdate(ctx, data, data_len) == 1 &&
            EVP_DigestSignFinal(ctx, nullptr, &len) == 1 && len == out.size() &&
            EVP_DigestSignFinal(ctx, out.data(), &len) == 1 && len == out.size();
  EVP_MD_CTX_free(ctx);
  EVP_PKEY_free(pkey);
  return ok;
}

// The HMAC EVP_MAC, fetched once by the caller. With `reused` the context is the caller's and
// only re-keyed here; otherwise a context is created and freed per call.
class MacHmac {
 public:
  MacHmac() : mac_(EVP_MAC_fetch(nullptr, "HMAC", nullptr)) {
    if (mac_ != nullptr) ctx_ = EVP_MAC_CTX_new(mac_);
  }
  ~MacHmac() {
    EVP_MAC_CTX_free(ctx_);
    EVP_MAC_free(mac_);
  }
  MacHmac(const MacHmac&) = delete;
  MacHmac& operator=(const MacHmac&) = delete;

  bool valid() const { return mac_ != nullptr && ctx_ != nullptr; }

  bool compute(bool reused, const unsigned char* key, size_t key_len, const unsigned char* data,
               size_t data_len, Digest& out) {
    char digest_name[] = "SHA256";
    const OSSL_PARAM params[] = {
        OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest_name, 0),
        OSSL_PARAM_construct_end()};
    EVP_MAC_CTX* ctx = reused ? ctx_ : EVP_MAC_CTX_new(mac_);
    // A reused context keeps its digest: only its first initialisation names it.
    const OSSL_PARAM* init_params = (reused && digest_set_) ? nullptr : params;
    size_t len = 0;
    bool ok = ctx != nullptr && EVP_MAC_init(ctx, key, key_len, init_params) == 1 &&
              EVP_MAC_update(ctx, data, data_len) == 1 &&
              EVP_MAC_final(ctx, out.data(), &len, out.size()) == 1 && len == out.size();
    if (reused) {
      digest_set_ = digest_set_ || ok;
    } else {
      EVP_MAC_CTX_free(ctx);
    }
    return ok;
  }

 private:
  EVP_MAC* mac_ = nullptr;
  EVP_MAC_CTX* ctx_ = nullptr;
  bool digest_set_ = false;
};

Bytes fromHex(const std::string& hex) {
  Bytes b(hex.size() / 2);
  for (size_t i = 0; i < b.size(); ++i)
    b[i] = static_cast<unsigned char>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return b;
}

Bytes fromText(const std::string& s) {
  return Bytes(s.begin(), s.end());
}

// RFC 4231 test cases 1 and 2 (HMAC-SHA-256).
struct HmacVector {
  Bytes key;
  Bytes data;
  Bytes expected;
};
std::vector<HmacVector> rfc4231() {
  return {{Bytes(20, 0x0b), fromText("Hi There"),
           fromHex("b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7")},
          {fromText("Jefe"), fromText("what do ya want for nothing?"),
           fromHex("5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843")}};
}

// The session key derivation's input: "SessionKey" | master salt (32 bytes) | session id (4).
struct SessionKeyInput {
  std::array<unsigned char, 32> master_key{};
  std::array<unsigned char, 46> source{};
  SessionKeyInput() {
    for (size_t i = 0; i < master_key.size(); ++i)
      master_key[i] = static_cast<unsigned char>(0xa0 + i);
    std::memcpy(source.data(), "SessionKey", 10);
    for (size_t i = 0; i < 32; ++i) source[10 + i] = static_cast<unsigned char>(3 * i + 1);
    const uint32_t session_id = 0x01020304;
    std::memcpy(source.data() + 42, &session_id, 4);
  }
};

template <typename Hmac>
bool hmacMatchesRfc4231(Hmac&& hmac) {
  for (const HmacVector& v : rfc4231()) {
    Digest out{};
    if (!hmac(v.key.data(), v.key.size(), v.data.data(), v.data.size(), out)) return false;
    if (!std::equal(out.begin(), out.end(), v.expected.begin(), v.expected.end())) return false;
  }
  return true;
}

// The session key by the Fast DDS way, against which every variant's last output is compared.
Digest referenceSessionKey(const SessionKeyInput& in) {
  Digest d{};
  hmacPkeyPerCall(in.master_key.data(), in.master_key.size(), in.source.data(), in.source.size(),
                  d);
  return d;
}

template <typename Hmac>
void runHmac(benchmark::State& state, Hmac&& hmac) {
  if (!hmacMatchesRfc4231(hmac)) {
    state.SkipWithError("HMAC-SHA256 does not match RFC 4231 test cases 1 and 2");
    return;
  }
  const SessionKeyInput in;
  Digest out{};
  for (auto _ : state) {
    if (!hmac(in.master_key.data(), in.master_key.size(), in.source.data(), in.source.size(),
              out)) {
      state.SkipWithError("HMAC-SHA256 failed");
      return;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  if (out != referenceSessionKey(in)) state.SkipWithError("session key differs from the reference");
}

void BM_SessionKeyHmac_PkeyPerCall_FastDds29(benchmark::State& state) {
  runHmac(state, hmacPkeyPerCall);
}

void BM_SessionKeyHmac_MacFetchedOnce_CtxPerCall(benchmark::State& state) {
  MacHmac mac;
  if (!mac.valid()) return state.SkipWithError("EVP_MAC_fetch(HMAC) failed");
  runHmac(state, [&mac](const unsigned char* k, size_t kl, const unsigned char* d, size_t dl,
                        Digest& o) { return mac.compute(false, k, kl, d, dl, o); });
}

void BM_SessionKeyHmac_MacFetchedOnce_CtxReused(benchmark::State& state) {
  MacHmac mac;
  if (!mac.valid()) return state.SkipWithError("EVP_MAC_fetch(HMAC) failed");
  runHmac(state, [&mac](const unsigned char* k, size_t kl, const unsigned char* d, size_t dl,
                        Digest& o) { return mac.compute(true, k, kl, d, dl, o); });
}

// ---- AES-256-GCM decryption of a message body -----------------------------------------------

constexpr size_t kBodyBytes = 200;  // about a protected vehicle_state RTPS message body
constexpr size_t kTagBytes = 16;

struct GcmMessage {
  std::array<unsigned char, 32> key{};
  std::array<unsigned char, 12> iv{};
  Bytes plain = Bytes(kBodyBytes);
  Bytes cipher = Bytes(kBodyBytes);
  std::array<unsigned char, kTagBytes> tag{};
  bool ok = false;

  GcmMessage() {
    for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<unsigned char>(7 * i + 5);
    for (size_t i = 0; i < iv.size(); ++i) iv[i] = static_cast<unsigned char>(i + 100);
    for (size_t i = 0; i < plain.size(); ++i) plain[i] = static_cast<unsigned char>(i * 13);
    EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
    int len = 0;
    int final_len = 0;
    ok = ctx != nullptr &&
         EVP_EncryptInit_ex(ctx, EVP_aes_256_gcm(), nullptr, key.data(), iv.data()) == 1 &&
         EVP_EncryptUpdate(ctx, cipher.data(), &len, plain.data(),
                           static_cast<int>(plain.size())) == 1 &&
         EVP_EncryptFinal_ex(ctx, cipher.data() + len, &final_len) == 1 &&
         static_cast<size_t>(len + final_len) == plain.size() &&
         EVP_CIPHER_CTX_ctrl(ctx, EVP_CTRL_GCM_GET_TAG, kTagBytes, tag.data()) == 1 &&
         cipher != plain;
    EVP_CIPHER_CTX_free(ctx);
  }
};

// Decrypts and verifies `tag` with `cipher` on `ctx` (cipher re-initialised with the key and IV).
bool gcmDecrypt(EVP_CIPHER_CTX* ctx, const EVP_CIPHER* cipher, const GcmMessage& m,
                const unsigned char* tag, Bytes& out) {
  int len = 0;
  int final_len = 0;
  return ctx != nullptr &&
         EVP_DecryptInit_ex(ctx, cipher, nullptr, m.key.data(), m.iv.data()) == 1 &&
         EVP_DecryptUpdate(ctx, out.data(), &len, m.cipher.data(),
                           static_cast<int>(m.cipher.size())) == 1 &&
         EVP_CIPHER_CTX_ctrl(ctx, EVP_CTRL_GCM_SET_TAG, kTagBytes,
                             const_cast<unsigned char*>(tag)) == 1 &&
         EVP_DecryptFinal_ex(ctx, out.data() + len, &final_len) == 1 &&
         static_cast<size_t>(len + final_len) == out.size();
}

enum class GcmWay { kFastDds29, kFetchedNewCtx, kFetchedReusedCtx };

// One decryption the given way: the context and cipher that way creates per call are created here.
bool decryptOnce(GcmWay way, const EVP_CIPHER* fetched, EVP_CIPHER_CTX* reused, const GcmMessage& m,
                 const unsigned char* tag, Bytes& out) {
  if (way == GcmWay::kFetchedReusedCtx) return gcmDecrypt(reused, fetched, m, tag, out);
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  const bool ok =
      gcmDecrypt(ctx, way == GcmWay::kFastDds29 ? EVP_aes_256_gcm() : fetched, m, tag, out);
  EVP_CIPHER_CTX_free(ctx);
  return ok;
}

void runGcm(benchmark::State& state, GcmWay way) {
  const GcmMessage m;
  if (!m.ok) return state.SkipWithError("AES-256-GCM encryption of the test message failed");
  EVP_CIPHER* fetched = EVP_CIPHER_fetch(nullptr, "AES-256-GCM", nullptr);
  EVP_CIPHER_CTX* reused = EVP_CIPHER_CTX_new();
  Bytes out(kBodyBytes);
  auto forged = m.tag;
  forged[0] ^= 1;
  if (fetched == nullptr || reused == nullptr) {
    state.SkipWithError("EVP_CIPHER_fetch(AES-256-GCM) or EVP_CIPHER_CTX_new failed");
  } else if (decryptOnce(way, fetched, reused, m, forged.data(), out)) {
    state.SkipWithError("a forged tag was accepted");
  } else if (!decryptOnce(way, fetched, reused, m, m.tag.data(), out) || out != m.plain) {
    state.SkipWithError("decryption does not give the plaintext back");
  } else {
    std::fill(out.begin(), out.end(), 0);
    for (auto _ : state) {
      if (!decryptOnce(way, fetched, reused, m, m.tag.data(), out)) {
        state.SkipWithError("decryption failed");
        break;
      }
      benchmark::DoNotOptimize(out.data());
      benchmark::ClobberMemory();
    }
    if (out != m.plain) state.SkipWithError("last decryption differs from the plaintext");
    state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                            static_cast<int64_t>(kBodyBytes));
  }
  EVP_CIPHER_CTX_free(reused);
  EVP_CIPHER_free(fetched);
}

void BM_AesGcmDecrypt_NewCtxImplicitFetch_FastDds29(benchmark::State& state) {
  runGcm(state, GcmWay::kFastDds29);
}
void BM_AesGcmDecrypt_FetchedOnce_NewCtx(benchmark::State& state) {
  runGcm(state, GcmWay::kFetchedNewCtx);
}
void BM_AesGcmDecrypt_FetchedOnce_CtxReused(benchmark::State& state) {
  runGcm(state, GcmWay::kFetchedReusedCtx);
}

}  // namespace

BENCHMARK(BM_SessionKeyHmac_PkeyPerCall_FastDds29);
BENCHMARK(BM_SessionKeyHmac_MacFetchedOnce_CtxPerCall);
BENCHMARK(BM_SessionKeyHmac_MacFetchedOnce_CtxReused);
BENCHMARK(BM_AesGcmDecrypt_NewCtxImplicitFetch_FastDds29);
BENCHMARK(BM_AesGcmDecrypt_FetchedOnce_NewCtx);
BENCHMARK(BM_AesGcmDecrypt_FetchedOnce_CtxReused);

BENCHMARK_MAIN();
