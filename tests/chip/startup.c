/* Bare-metal start for QEMU's MPS2 boards (Cortex-M4F AN386, Cortex-M7 AN500): the
 * vector table, the FPU switched on, .bss cleared, newlib's semihosting opened, main. */
#include <stdint.h>
#include <stdlib.h>
extern int main(void);
extern void initialise_monitor_handles(void);
extern uint32_t __bss_start__, __bss_end__, __stack_top;
void Reset_Handler(void);
static void Default_Handler(void) { for (;;) { } }
__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    &__stack_top, (const void *)Reset_Handler, (const void *)Default_Handler, (const void *)Default_Handler,
    (const void *)Default_Handler, (const void *)Default_Handler, (const void *)Default_Handler, 0, 0, 0, 0,
    (const void *)Default_Handler, (const void *)Default_Handler, 0, (const void *)Default_Handler,
    (const void *)Default_Handler};
void Reset_Handler(void) {
    uint32_t *p;
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20; /* CPACR: CP10 and CP11 full access */
    __asm volatile("dsb\n isb");
    for (p = &__bss_start__; p < &__bss_end__; p++) *p = 0;
    initialise_monitor_handles();
    exit(main());
}
void _init(void) {} void _fini(void) {}
