/*
 * startup_mps2_an386.c -- reset code for running ctgen_sim and ctgen_call on
 * a Cortex-M4F under QEMU's mps2-an386 board model (qemu-system-arm), with
 * newlib's semihosting C library (--specs=rdimon.specs) for stdio, command
 * line and exit status. Only `ctgen build --target cortex-m4f --run` uses
 * it; firmware has its own start-up and links libctgen_<r>_firmware.a.
 *
 * Link with -Wl,--section-start=.vectors=0x0: the M-profile core reads the
 * initial stack pointer and the reset vector from address 0.
 */

/* newlib's crt0 (rdimon): stack and heap from the debugger, .bss zeroed,
 * argv from the semihosting command line, then main() and exit(). */
extern void _start(void);

void ctgen_mps2_reset(void);

/* Coprocessor access control register of the Cortex-M4 (ARMv7-M SCB). */
#define CTGEN_CPACR (*(volatile unsigned long *)0xE000ED88UL)
/* End of the board's 4 MB of SSRAM at 0x20000000: the first stack. */
#define CTGEN_MPS2_STACK_TOP 0x20400000UL

void ctgen_mps2_reset(void)
{
    /* CP10 and CP11 full access: the FPU is off after reset, and the first
     * floating-point instruction would fault. */
    CTGEN_CPACR |= 0xFUL << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

/* Initial stack pointer and reset handler; no other exception is used. */
__attribute__((section(".vectors"), used)) static void (*const ctgen_mps2_vectors[2])(void) = {
    (void (*)(void))CTGEN_MPS2_STACK_TOP,
    ctgen_mps2_reset,
};
