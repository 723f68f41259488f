// Which kernels (kernels.h) this CPU runs, and which of them traces use.
#include <cstdint>
#include <cstdlib>
#include <string>

#if defined(OCTRACE_HAVE_ISA_KERNELS)
#include <cpuid.h>
#endif

#include "kernels.h"
#include "octrace/backend.h"
#include "octrace/error.h"

namespace octrace {

namespace {

#if defined(OCTRACE_HAVE_ISA_KERNELS)
/// The x86-64 levels of the psABI that the sets are compiled for (-march=x86-64-v3 and v4,
/// CMakeLists.txt): every instruction they may hold is there, and the operating system saves
/// the registers they use (XCR0). Read from cpuid here, as neither GCC's nor Clang's
/// __builtin_cpu_supports names every one in both compilers.
struct Levels {
  bool v3 = false, v4 = false;
};

Levels cpu_levels() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  Levels l;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return l;
  auto bit = [](unsigned word, int n) { return ((word >> n) & 1u) != 0; };
  // Leaf 1, ecx: FMA 12, MOVBE 22, POPCNT 23, OSXSAVE 27, AVX 28, F16C 29.
  const bool leaf1 = bit(c, 12) && bit(c, 22) && bit(c, 23) && bit(c, 27) && bit(c, 28) && bit(c, 29);
  if (!leaf1) return l;
  uint32_t xcr0_low = 0, xcr0_high = 0;
  __asm__("xgetbv" : "=a"(xcr0_low), "=d"(xcr0_high) : "c"(0));
  const bool ymm_saved = (xcr0_low & 0x6u) == 0x6u;     // SSE and AVX state
  const bool zmm_saved = (xcr0_low & 0xE6u) == 0xE6u;   // and the mask and upper-zmm state
  unsigned lzcnt = 0;
  if (__get_cpuid(0x80000001u, &a, &b, &c, &d)) lzcnt = bit(c, 5);  // ABM: LZCNT
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return l;
  // Leaf 7, ebx: BMI1 3, AVX2 5, BMI2 8, AVX512F 16, DQ 17, CD 28, BW 30, VL 31.
  l.v3 = ymm_saved && lzcnt && bit(b, 3) && bit(b, 5) && bit(b, 8);
  l.v4 = l.v3 && zmm_saved && bit(b, 16) && bit(b, 17) && bit(b, 28) && bit(b, 30) && bit(b, 31);
  return l;
}
#endif

/// Whether this CPU, and the operating system's saving of its registers, allows the set.
bool cpu_runs([[maybe_unused]] const Kernels& k) {
#if defined(OCTRACE_HAVE_ISA_KERNELS)
  static const Levels levels = cpu_levels();
  if (&k == &avx512_kernels()) return levels.v4;
  if (&k == &avx2_kernels()) return levels.v3;
#endif
  return true;
}

const Kernels& choose() {
  const std::vector<const Kernels*> runnable = runnable_kernels();
  const char* asked = std::getenv("OCTRACE_ISA");
  if (!asked || !*asked) return *runnable.front();
  std::string names;
  for (const Kernels* k : runnable) {
    if (std::string(asked) == k->name) return *k;
    names += (names.empty() ? "" : ", ") + std::string(k->name);
  }
  throw Error("OCTRACE_ISA=" + std::string(asked) + ": not a set of kernels this binary holds and this CPU runs (it runs: " +
              names + ")");
}

}  // namespace

std::vector<const Kernels*> runnable_kernels() {
  std::vector<const Kernels*> all;
#if defined(OCTRACE_HAVE_ISA_KERNELS)
  all = {&avx512_kernels(), &avx2_kernels()};
#endif
  all.push_back(&base_kernels());
  std::vector<const Kernels*> runnable;
  for (const Kernels* k : all)
    if (cpu_runs(*k)) runnable.push_back(k);
  return runnable;
}

const Kernels& kernels() {
  static const Kernels& chosen = choose();  // once: the environment and the CPU do not change
  return chosen;
}

std::string cpu_kernels() { return kernels().name; }

std::vector<std::string> runnable_cpu_kernels() {
  std::vector<std::string> names;
  for (const Kernels* k : runnable_kernels()) names.push_back(k->name);
  return names;
}

}  // namespace octrace
