// Preloaded (LD_PRELOAD) by digest_failure_test: OpenSSL's one-shot EVP_Digest fails, as it
// may under memory pressure or a broken provider, once RMARL_FAIL_EVP_DIGEST is set; before,
// it forwards to the real one (so the test can write its tokens file first).
#include <dlfcn.h>

#include <cstddef>
#include <cstdlib>

extern "C" {

using DigestFn = int (*)(const void*, size_t, unsigned char*, unsigned int*, const void*, void*);

int EVP_Digest(const void* data, size_t count, unsigned char* md, unsigned int* size,
               const void* type, void* impl) {
  if (std::getenv("RMARL_FAIL_EVP_DIGEST") != nullptr) return 0;
  auto real = reinterpret_cast<DigestFn>(dlsym(RTLD_NEXT, "EVP_Digest"));
  return real == nullptr ? 0 : real(data, count, md, size, type, impl);
}

}  // extern "C"
