/* Linker script of the qemu board: ARM MPS2 AN386 (Cortex-M4F).
 * Code in the 4 MiB ZBT SSRAM1 at 0x0 (the board's "flash"), data and stack
 * in the SSRAM at 0x20000000. The firmware core has no heap: there is none. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

board_stack_size = 16K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text :
  {
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
  } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  board_data_load = LOADADDR(.data);
  .data : ALIGN(4)
  {
    board_data_start = .;
    *(.data*)
    . = ALIGN(4);
    board_data_end = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(4)
  {
    board_bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    board_bss_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . = . + board_stack_size;
    board_stack_top = .;
  } > RAM
}
