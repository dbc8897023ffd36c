/*
 * Example program for the exported spotdog controller: reads one sensor sample per line
 * from standard input and writes one servo command per line to standard output.
 *
 * A sample line has 18 numbers separated by spaces:
 *   gyro x y z (rad/s)  accel x y z (m/s^2)  8 servo angles (rad)  4 foot contacts (0/1)
 * The first line is the sample taken at rest before the first tick (spotdog_init); every
 * further line is the sample read after a tick (spotdog_step).
 * A command line has 16 numbers: 8 servo target angles (rad), then 8 pulse widths (us).
 * Servo order: FL theta1, FL theta2, FR theta1, FR theta2, RL ..., RR ...; legs FL FR RL RR.
 *
 * On a robot, replace read_sample() with your IMU, encoder and switch drivers, and the
 * printf with your servo driver (e.g. a PCA9685 at 50-333 Hz), and call spotdog_step()
 * every SPOTDOG_DT_S seconds.
 */
#include <stdio.h>
#include <stdlib.h>

#include "spotdog.h"

static int read_sample(FILE *in, spotdog_sample *s, unsigned long line) {
    char buf[4096];
    char *p, *end;
    double v[18];
    int i;
    if (!fgets(buf, sizeof buf, in)) return 0;
    p = buf;
    for (i = 0; i < 18; i++) {
        v[i] = strtod(p, &end);
        if (end == p) {
            fprintf(stderr, "spotdog_example: line %lu: expected 18 numbers, found %d\n", line, i);
            exit(2);
        }
        p = end;
    }
    for (i = 0; i < 3; i++) {
        s->gyro_rad_s[i] = (spotdog_real)v[i];
        s->accel_mps2[i] = (spotdog_real)v[3 + i];
    }
    for (i = 0; i < SPOTDOG_SERVOS; i++) s->servo_rad[i] = (spotdog_real)v[6 + i];
    for (i = 0; i < SPOTDOG_LEGS; i++) s->contact[i] = v[14 + i] != 0.0;
    return 1;
}

static void write_command(const spotdog_command *c) {
    int i;
    for (i = 0; i < SPOTDOG_SERVOS; i++) printf("%.17g ", (double)c->servo_rad[i]);
    for (i = 0; i < SPOTDOG_SERVOS; i++) printf(i + 1 < SPOTDOG_SERVOS ? "%.17g " : "%.17g\n", (double)c->pulse_us[i]);
    fflush(stdout);
}

int main(void) {
    static spotdog_state state;
    spotdog_sample sample;
    spotdog_command cmd;
    unsigned long line = 1;
    if (!read_sample(stdin, &sample, line)) return 0;
    spotdog_init(&state, &sample, &cmd);
    write_command(&cmd);
    while (read_sample(stdin, &sample, ++line)) {
        spotdog_step(&state, &sample, &cmd);
        write_command(&cmd);
    }
    return 0;
}
