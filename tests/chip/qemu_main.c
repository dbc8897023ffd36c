/* The exported controller on a simulated chip (QEMU, an MPS2 board, semihosting): reads
 * the sample (and steering) lines of samples.txt, writes the command lines to commands.txt
 * (the example program's line protocol), and reports to stderr the SysTick counts each tick took. Run
 * with -icount shift=0 (one instruction per virtual nanosecond), the counts give the
 * instructions per tick; a calibration loop of known length checks the scale. */
#include <stdint.h>
#define main example_main
#include "example_main.c"
#undef main

#define SYST_CSR (*(volatile uint32_t *)0xE000E010)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018)

static uint32_t elapsed(uint32_t from) { return (from - SYST_CVR) & 0xFFFFFFu; }

int main(void) {
    static spotdog_state state;
    static char buf[4096];
    spotdog_sample sample;
    spotdog_command cmd;
    unsigned long line = 1, ticks = 0;
    uint32_t t, d, worst = 0, calib;
    uint64_t total = 0;
    volatile uint32_t n;
    FILE *in = fopen("samples.txt", "r");
    if (!in || !freopen("commands.txt", "w", stdout)) {
        fprintf(stderr, "cannot open samples.txt or commands.txt\n");
        return 2;
    }
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5; /* enabled, processor clock */
    /* Calibration: 100000 passes of a loop of known instructions. */
    t = SYST_CVR;
    for (n = 0; n < 100000u; n++) {
    }
    calib = elapsed(t);
    if (!read_line(in, buf, sizeof buf)) return 2;
    parse_sample(buf, &sample, line);
    spotdog_init(&state, &sample, &cmd);
    write_command(&state, &cmd);
    while (read_line(in, buf, sizeof buf)) {
        ++line;
        if (steer(&state, buf, line)) continue;
        parse_sample(buf, &sample, line);
        t = SYST_CVR;
        spotdog_step(&state, &sample, &cmd);
        d = elapsed(t);
        write_command(&state, &cmd);
        total += d;
        if (d > worst) worst = d;
        ticks++;
    }
    fclose(stdout);
    fprintf(stderr, "ticks %lu counts_total %lu counts_worst %lu calibration_counts %lu state_bytes %lu\n", ticks,
            (unsigned long)total, (unsigned long)worst, (unsigned long)calib, (unsigned long)sizeof state);
    return 0;
}
