/*
 * STM32F405xG: 1 MiB flash at 0x0800 0000, 112 + 16 KiB SRAM1/SRAM2 at 0x2000 0000
 * (contiguous), 64 KiB CCM at 0x1000 0000 (not used). No heap: there is no heap
 * section and _sbrk is never linked (the image's link checks that malloc is absent).
 * The stack sits at the bottom of SRAM, below .data/.bss: an overflow runs off the
 * start of SRAM into a bus fault instead of silently corrupting the variables.
 * Startup paints it (hal/mcu/stm32f4/startup.c); the high-water mark is measured at run time.
 */
ENTRY(Reset_Handler)

VP_STACK_SIZE = DEFINED(VP_STACK_SIZE) ? VP_STACK_SIZE : 4096;

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

SECTIONS
{
    .isr_vector : ALIGN(4)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .stack (NOLOAD) : ALIGN(8)
    {
        _sstack = .;
        . = . + VP_STACK_SIZE;
        . = ALIGN(8);
        _estack = .;
    } > RAM

    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* survives a watchdog reset: the last fault record */
    .noinit (NOLOAD) : ALIGN(4)
    {
        *(.noinit .noinit.*)
        . = ALIGN(4);
        _end_ram_used = .;
    } > RAM

    /DISCARD/ : { *(.ARM.attributes.discard) }
}
