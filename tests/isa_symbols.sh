#!/usr/bin/env bash
# The two rules that let one binary hold kernels for several instruction sets (src/cpu/kernels.h,
# device/config.h), checked on what the compiler and the linker made:
#  1. an object compiled for an instruction set defines no symbol outside that set's namespace
#     (isa_<set>) but its entry, <set>_kernels(): nothing the linker could pick in place of
#     another compilation's copy;
#  2. in the linked binary, no function outside those namespaces holds a VEX or EVEX encoded
#     instruction (AVX and later: v-prefixed mnemonics, ymm, zmm and mask registers), the entries
#     included, since the library calls them before it asks the CPU what it runs; but the AVX2
#     clones of the build's loops (src/cpu/clones.h), which the loader picks by the CPU.
# usage: isa_symbols.sh BINARY [--isa SET OBJECT...]...
set -euo pipefail
binary=$1
shift
failed=0
set_name=""
checked=0
# CMake passes a generator expression's list of objects as one argument, separated by ';'.
IFS=';' read -r -a args <<<"$(printf '%s;' "$@")"
for arg in "${args[@]}"; do
  [ -n "$arg" ] || continue
  if [ "$arg" = --isa ]; then set_name=next; continue; fi
  if [ "$set_name" = next ]; then set_name=$arg; continue; fi
  # Defined symbols with external linkage: text, weak, data, read-only data, bss, unique.
  symbols=$(nm -C --defined-only "$arg")  # a missing or unreadable object fails the check here
  stray=$(awk '$2 ~ /^[TWVuDBRG]$/ { $1 = ""; $2 = ""; print substr($0, 3) }' <<<"$symbols" |
    grep -v -e "::isa_${set_name}::" -e "^octrace::${set_name}_kernels()$" -e "^DW.ref.__gxx_personality_v0$" || true)
  if [ -n "$stray" ]; then
    echo "FAIL: $arg ($set_name) defines symbols outside namespace isa_${set_name}:"
    echo "$stray" | head -20
    failed=1
  fi
  checked=$((checked + 1))
done

disassembly=$(objdump -d --no-show-raw-insn -C "$binary")
vector_outside=$(awk '
  /^[0-9a-f]+ <.*>:$/ { fn = $0; next }
  /\t(v[a-z0-9]+|k[a-z]+[bwdq]?)[ \t]|%[yz]mm|%k[0-7]/ { if (fn !~ /::isa_avx2::|::isa_avx512::|\[clone \.arch_x86_64_v3\]/) bad[fn]++ }
  END { for (f in bad) print bad[f], f }' <<<"$disassembly")
if [ -n "$vector_outside" ]; then
  echo "FAIL: functions of $binary outside the kernels' namespaces hold AVX instructions (count, function):"
  echo "$vector_outside" | sort -rn | head -20
  failed=1
fi
vector_inside=$(grep -cE '%[yz]mm' <<<"$disassembly" || true)
echo "$checked kernel objects checked; $binary: $vector_inside instructions on ymm/zmm registers, all inside the kernels"
exit $failed
