#!/usr/bin/env bash
# size-report.sh IMAGE.elf [FLASH_GOAL RAM_GOAL]: flash (text + data), RAM (data + bss +
# stack reserve + noinit) of the MCU image against the goals (64 KiB, 16 KiB), and checks
# that no heap allocator was linked. Exit 1 when malloc/_sbrk are in the image.
set -euo pipefail
elf=$1 flash_goal=${2:-65536} ram_goal=${3:-16384}
sec() { arm-none-eabi-size -A "$elf" | awk -v s="$1" '$1 == s {print $2; f=1} END {if (!f) print 0}'; }
text=$(( $(sec .isr_vector) + $(sec .text) + $(sec .ARM.exidx) ))
data=$(sec .data) bss=$(sec .bss) stack=$(sec .stack) noinit=$(sec .noinit)
flash=$((text + data)) ram=$((data + bss + stack + noinit))
pct() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.1f", 100 * a / b}'; }
echo "vp-mcu size: flash $flash B ($(pct $flash $flash_goal) % of $flash_goal: text $text, data $data)"
echo "vp-mcu size: RAM $ram B ($(pct $ram $ram_goal) % of $ram_goal: data $data, bss $bss, stack reserve $stack, noinit $noinit)"
if arm-none-eabi-nm "$elf" | grep -qwE '(malloc|_malloc_r|_sbrk|_sbrk_r)'; then
  echo "vp-mcu size: a heap allocator is linked (malloc/_sbrk): not allowed" >&2
  exit 1
fi
[ "$flash" -le "$flash_goal" ] || echo "vp-mcu size: flash over the goal"
[ "$ram" -le "$ram_goal" ] || echo "vp-mcu size: RAM over the goal"
exit 0
