#!/usr/bin/env bash
# check-libm-only.sh LIB.a CC [CFLAGS...]: every symbol LIB.a uses but does not define must be
# defined by the C library's libm for these flags (newlib's for arm-none-eabi), or be one of
# memcpy/memset/memmove/memcmp (which GCC requires of any C environment) or of the compiler's
# runtime (__aeabi_*, libgcc). Prints the foreign symbols; exit 1 if any is from elsewhere.
set -euo pipefail
lib=$1 cc=$2; shift 2
nm=${cc%gcc}nm
libm=$("$cc" "$@" -print-file-name=libm.a)
libgcc=$("$cc" "$@" -print-libgcc-file-name)
[ -f "$libm" ] || { echo "check-libm-only: no libm.a for $cc $*" >&2; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$nm" -u "$lib" | awk 'NF == 2 && $1 == "U" { print $2 }' | sort -u >"$tmp/undef"
"$nm" --defined-only "$lib" | awk 'NF == 3 { print $3 }' | sort -u >"$tmp/own"
comm -23 "$tmp/undef" "$tmp/own" >"$tmp/foreign"
"$nm" --defined-only "$libm" 2>/dev/null | awk 'NF == 3 && $2 ~ /[TW]/ { print $3 }' | sort -u >"$tmp/libm"
"$nm" --defined-only "$libgcc" 2>/dev/null | awk 'NF == 3 && $2 ~ /[TW]/ { print $3 }' | sort -u >"$tmp/libgcc"
[ -s "$tmp/libm" ] || { echo "check-libm-only: no symbols read from $libm" >&2; exit 1; }
bad=0
while read -r s; do
  case "$s" in
    memcpy | memset | memmove | memcmp) continue ;;
  esac
  grep -qx -- "$s" "$tmp/libm" && continue
  grep -qx -- "$s" "$tmp/libgcc" && continue
  echo "check-libm-only: $(basename "$lib") needs $s, which is not in libm" >&2
  bad=1
done <"$tmp/foreign"
[ $bad -eq 0 ] || exit 1
echo "check-libm-only: $(basename "$lib"): $(wc -l <"$tmp/foreign") outside symbols, all from libm," \
  "libgcc or memcpy/memset: $(tr '\n' ' ' <"$tmp/foreign")"
