// An ITT collector that tells ThreadSanitizer about oneTBB's hand-overs. Debian's libtbb is not
// built with TSan, so its task spawns, steals and waits are invisible and every access across them
// looks like a race. libtbb reports them through the ITT API when a collector is loaded (the
// INTEL_LIBITTNOTIFY64 variable names this library): the header code compiled with
// TBB_USE_PROFILING_TOOLS=2 (the tsan preset) reports "releasing" on spawning a task, on folding a
// parallel_for/parallel_reduce tree node and on releasing a wait, "acquired" after a wait and after
// each join; libtbb reports "acquired" on every task just before it runs. Mapping releasing to
// __tsan_release and acquired to __tsan_acquire on the same address gives TSan exactly these edges,
// and nothing else: races between bodies that run at the same time stay visible.
#include <pthread.h>

#include <cstring>

extern "C" void __tsan_acquire(void* address);
extern "C" void __tsan_release(void* address);

namespace {

void syncAcquired(void* address) {
  __tsan_acquire(address);
}

void syncReleasing(void* address) {
  __tsan_release(address);
}

// The leading fields of ittnotify's __itt_global and __itt_api_info (oneTBB
// src/tbb/tools_api/ittnotify_config.h, unchanged since 2010): the table of API entry points that
// a collector fills in __itt_api_init.
#pragma pack(push, 8)
struct IttApiInfo {
  const char* name;
  void** function;
  void* initFunction;
  void* nullFunction;
  int group;
};
struct IttGlobal {
  unsigned char magic[8];
  unsigned long version[3];
  volatile long state[3];
  pthread_mutex_t mutex;
  void* library;
  void* errorHandler;
  const char** dllPath;
  IttApiInfo* apiList;
};
#pragma pack(pop)

}  // namespace

// Called once by libtbb's ITT loader; entries not set here keep their no-op defaults.
extern "C" __attribute__((visibility("default"))) void __itt_api_init(IttGlobal* global,
                                                                      int /*groups*/) {
  for (IttApiInfo* api = global->apiList; api->name != nullptr; ++api) {
    if (std::strcmp(api->name, "__itt_sync_acquired") == 0) {
      *api->function = reinterpret_cast<void*>(&syncAcquired);
    } else if (std::strcmp(api->name, "__itt_sync_releasing") == 0) {
      *api->function = reinterpret_cast<void*>(&syncReleasing);
    }
  }
}
