#include "rt/rt_audit.hpp"

#include <dlfcn.h>
#include <pthread.h>

namespace exo::rt {
namespace {

// Looked up at run time, not linked: the tool is optional, and a weak undefined symbol in a PIE
// is not resolved against a preloaded library on every linker version.
template <typename Fn>
Fn lookup(const char* name) noexcept {
  return reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, name));
}

}  // namespace

void audit_thread_begin(const char* service) noexcept {
  (void)pthread_setname_np(pthread_self(), "exo-rt");
  if (auto begin = lookup<void (*)(const char*)>("exo_rt_audit_begin")) begin(service);
}

void audit_thread_end() noexcept {
  if (auto end = lookup<void (*)()>("exo_rt_audit_end")) end();
}

}  // namespace exo::rt
