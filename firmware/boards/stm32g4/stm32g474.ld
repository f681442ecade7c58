/* Linker script of the STM32G474RE board (Cortex-M4F, 512 KiB flash in two
 * banks, SRAM1 + SRAM2 = 96 KiB contiguous at 0x20000000). The last two
 * pages of bank 2 (0x0807F000, 4 KiB) hold the parameter storage
 * (flash_store.h): no code there. No heap. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 508K
  STORE (r)   : ORIGIN = 0x0807F000, LENGTH = 4K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
}

board_stack_size = 8K;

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
